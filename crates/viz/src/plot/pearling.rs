//! Jams in a pearled axon as a figure (`pearling`): the paper's dense default in an axon of
//! pearls of amplitude a (`configs/studies/pearling.toml`), or steady traffic through one
//! (`configs/studies/pearling_steady.toml`), against a.
//!
//! Burst points (no steady fluxes): the relief time of each replicate (a run that never
//! relieved is drawn at t_max, the run's end) and their median, the fraction relieved, and the
//! minimum nematic order while the axon is loaded (mean ± std; an emptied axon's order of 0
//! left out); one colour per injection disc (the default, and a disc
//! held fixed across amplitudes). Steady points: the flux through the middle and the central
//! density per direction and the fraction of time a jam is present (mean ± std;
//! [`super::biology::steady_response`]).

use super::chart::{Figure, Kind, LinePanel, Panel, Series};
use super::data::{close, Point, Sweep};
use super::style::{self, num};
use super::PlotError;
use axonjam_io::config::Config;
use axonjam_io::results::axis::{INJECTION_DISC, PEARL_AMPLITUDE};
use std::path::{Path, PathBuf};

/// Draws [`pearling_figure`] into `out`.
pub fn pearling_of(sweep: &Sweep, out: &Path) -> Result<Vec<PathBuf>, PlotError> {
    pearling_figure(sweep)?.save(out)
}

/// The simulated time of the sweep's runs (s): `run.t_max_s` of its first run's config.toml,
/// else the default.
fn t_max_s(sweep: &Sweep) -> f64 {
    let first = sweep.dir.join("runs").join("p000-r00").join("config.toml");
    std::fs::read_to_string(first)
        .ok()
        .and_then(|t| Config::from_toml_str(&t).ok())
        .unwrap_or_default()
        .run
        .t_max_s
}

/// `g` in ascending pearl amplitude.
fn by_a(mut g: Vec<&Point>) -> Vec<&Point> {
    g.sort_by(|a, b| {
        a.value(PEARL_AMPLITUDE)
            .total_cmp(&b.value(PEARL_AMPLITUDE))
    });
    g
}

/// The median of `xs` (NaN for none).
pub fn median(xs: &[f64]) -> f64 {
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

/// The relief times of a point's replicates, a run that never relieved at `t_max`.
pub fn relief_or_t_max(p: &Point, t_max: f64) -> Vec<f64> {
    p.relief_times.iter().map(|r| r.unwrap_or(t_max)).collect()
}

/// The figure `pearling` from a sweep over axon.pearl_amplitude (and, for burst points,
/// protocol.injection_disc_radius_nm).
pub fn pearling_figure(sweep: &Sweep) -> Result<Figure, PlotError> {
    let points: Vec<&Point> = sweep
        .points
        .iter()
        .filter(|p| p.value(PEARL_AMPLITUDE).is_finite())
        .collect();
    if points.is_empty() {
        return Err(PlotError::new(format!(
            "{}: no point with axon.pearl_amplitude",
            sweep.dir.display()
        )));
    }
    let x_label = "pearl amplitude a (R(x) = R0·(1 + a·sin 2πx/λ))";
    let steady = points.iter().all(|p| p.flux_antero.0.is_some());
    let mut panels = Vec::new();
    if steady {
        return super::biology::steady_response(sweep, "pearling-steady", PEARL_AMPLITUDE, x_label);
    }
    let t_max = t_max_s(sweep);
    // One group per injection disc: the default (no value) first.
    let mut discs: Vec<f64> = vec![f64::NAN];
    discs.extend(sweep.values(INJECTION_DISC));
    let group = |d: f64| -> Vec<&Point> {
        by_a(
            points
                .iter()
                .copied()
                .filter(|p| {
                    let v = p.value(INJECTION_DISC);
                    (d.is_nan() && v.is_nan()) || close(v, d)
                })
                .collect(),
        )
    };
    let name = |d: f64| {
        if d.is_nan() {
            "default disc".to_string()
        } else {
            format!("disc {} nm", num(d))
        }
    };
    let mut relief = LinePanel {
        title: "relief time".into(),
        x_label: x_label.into(),
        y_label: "relief time (s)".into(),
        note: Some(format!(
            "dots: replicates (never relieved: at {} s); line: median",
            num(t_max)
        )),
        ..Default::default()
    };
    let mut relieved = LinePanel {
        title: "runs relieved".into(),
        x_label: x_label.into(),
        y_label: "fraction relieved by t_max".into(),
        y_range: Some((0.0, 1.05)),
        ..Default::default()
    };
    let mut order = LinePanel {
        title: "minimum nematic order, loaded axon".into(),
        x_label: x_label.into(),
        y_label: "min S_x while loaded".into(),
        ..Default::default()
    };
    for (k, &d) in discs.iter().enumerate() {
        let g = group(d);
        if g.is_empty() {
            continue;
        }
        let color = style::categorical(k);
        let shift = 0.006 * (k as f64 - 0.5);
        let a: Vec<f64> = g.iter().map(|p| p.value(PEARL_AMPLITUDE)).collect();
        let (mut dx, mut dy) = (Vec::new(), Vec::new());
        for (p, &ai) in g.iter().zip(&a) {
            let times = relief_or_t_max(p, t_max);
            let n = times.len().max(1) as f64;
            for (r, t) in times.iter().enumerate() {
                dx.push(ai + shift + 0.004 * (r as f64 / n - 0.5));
                dy.push(*t);
            }
        }
        relief.series.push(Series {
            label: format!("{}: median", name(d)),
            color,
            x: a.clone(),
            y: g.iter()
                .map(|p| median(&relief_or_t_max(p, t_max)))
                .collect(),
            std: None,
            kind: Kind::Line,
        });
        relief.series.push(Series {
            label: format!("{}: replicates", name(d)),
            color,
            x: dx,
            y: dy,
            std: None,
            kind: Kind::Points,
        });
        relieved.series.push(Series {
            label: name(d),
            color,
            x: a.clone(),
            y: g.iter()
                .map(|p| p.relieved_fraction.unwrap_or(0.0))
                .collect(),
            std: None,
            kind: Kind::Line,
        });
        let nematic: Vec<(f64, f64, f64)> = g
            .iter()
            .zip(&a)
            .filter_map(|(p, &ai)| {
                Some((ai, p.min_nematic_mean?, p.min_nematic_std.unwrap_or(0.0)))
            })
            .collect();
        order.series.push(Series {
            label: name(d),
            color,
            x: nematic.iter().map(|p| p.0).collect(),
            y: nematic.iter().map(|p| p.1).collect(),
            std: Some(nematic.iter().map(|p| p.2).collect()),
            kind: Kind::Line,
        });
    }
    panels.push(Panel::Line(relief));
    panels.push(Panel::Line(relieved));
    panels.push(Panel::Line(order));
    Ok(Figure {
        name: "pearling".into(),
        panels,
        cols: 3,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_even_and_censored_replicates() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
        assert!(median(&[]).is_nan());
        // Two of three never relieved: the median is the end of the run.
        assert_eq!(median(&[12.0, 30.0, 30.0]), 30.0);
    }
}
