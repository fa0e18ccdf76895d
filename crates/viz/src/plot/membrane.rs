//! The membrane-constants study as a figure (`fig6_membrane`): Fig 6's two morphologies with one
//! membrane constant at a time scaled from Table 1's value (`configs/studies/fig6_membrane.toml`).
//! Per chain length, three panels against log10 of the scale factor, one line per constant: the
//! run's largest dilation (with the paper's value as a reference line), the dilation at the end
//! of the run (below the largest when the membrane came back), and the time of the largest.

use super::chart::{Figure, Kind, LinePanel, Panel, RefLine, Series};
use super::data::{close, Point, Sweep};
use super::style::{self, num, GREY};
use super::PlotError;
use axonjam_analysis::claims::{DILATION_N1, DILATION_N5};
use axonjam_io::config::Config;
use axonjam_io::results::axis::{CHAIN, MEMBRANE_CONSTANTS};
use std::path::{Path, PathBuf};

/// The range of Fig 6B's claim for a chain length (≈ 30 % for chains, N = 5; up to ≈ 60 % for
/// granular mitochondria, N = 1), drawn as two reference lines.
pub fn paper_dilation(n_chain: f64) -> Option<(f64, f64)> {
    if close(n_chain, 1.0) {
        Some(DILATION_N1)
    } else if close(n_chain, 5.0) {
        Some(DILATION_N5)
    } else {
        None
    }
}

/// The embedded default (Table 1) value of a dotted membrane key.
pub fn table_value(key: &str) -> Result<f64, PlotError> {
    let value = serde_json::to_value(Config::default())
        .map_err(|e| PlotError::new(format!("the default config: {e}")))?;
    let (section, name) = key.split_once('.').unwrap_or(("", key));
    value
        .get(section)
        .and_then(|s| s.get(name))
        .and_then(serde_json::Value::as_f64)
        .ok_or_else(|| PlotError::new(format!("{key}: not a number in the default config")))
}

/// The scale factor of `point` along `key`: its value over Table 1's, 1 where the point leaves
/// the key at the default.
fn factor(point: &Point, key: &str, table: f64) -> f64 {
    let v = point.value(key);
    if v.is_finite() {
        v / table
    } else {
        1.0
    }
}

/// Whether `point` keeps every membrane constant other than `key` at Table 1.
fn only_along(point: &Point, key: &str, tables: &[(&str, f64)]) -> bool {
    tables
        .iter()
        .filter(|(k, _)| *k != key)
        .all(|(k, t)| close(factor(point, k, *t), 1.0))
}

/// A short name of a membrane key for legends.
fn short(key: &str) -> &str {
    match key {
        "membrane.bending_rigidity_j" => "bending k_b",
        "membrane.area_modulus_j" => "area k_AE",
        "membrane.spectrin_n_per_m" => "spectrin k_S",
        "membrane.actin_n_per_m" => "actin k_A",
        "membrane.drag_kg_per_s" => "drag γ_a",
        _ => key,
    }
}

type Stat = fn(&Point) -> (Option<f64>, Option<f64>);

/// Draws [`membrane_figure`] into `out`.
pub fn membrane_of(sweep: &Sweep, out: &Path) -> Result<Vec<PathBuf>, PlotError> {
    membrane_figure(sweep)?.save(out)
}

/// The figure `fig6_membrane` from a sweep whose points vary one membrane constant at a time
/// (and N_chain): a row of three panels per chain length, longest chains first; in each, a line
/// per constant through the points that leave every other constant at Table 1.
pub fn membrane_figure(sweep: &Sweep) -> Result<Figure, PlotError> {
    let tables: Vec<(&str, f64)> = MEMBRANE_CONSTANTS
        .iter()
        .filter(|k| sweep.has_axis(k))
        .map(|k| table_value(k).map(|t| (*k, t)))
        .collect::<Result<_, _>>()?;
    if tables.is_empty() || sweep.points.is_empty() {
        return Err(PlotError::new(format!(
            "{}: no membrane constant among the axes [{}]",
            sweep.dir.display(),
            sweep.axes.join(", ")
        )));
    }
    let chains = if sweep.has_axis(CHAIN) {
        sweep.values(CHAIN)
    } else {
        vec![f64::NAN]
    };
    let stats: [(&str, &str, Stat); 3] = [
        ("largest dilation", "max dilation ρ/R0 − 1", |p| {
            (p.max_dilation_mean, p.max_dilation_std)
        }),
        (
            "dilation at the end",
            "dilation at the end ρ/R0 − 1",
            |p| (p.dilation_end_mean, p.dilation_end_std),
        ),
        (
            "time of the largest dilation",
            "t of the largest (s)",
            |p| (p.t_peak_dilation_mean, p.t_peak_dilation_std),
        ),
    ];
    let mut panels = Vec::new();
    for &n in chains.iter().rev() {
        let of_n: Vec<&Point> = sweep
            .points
            .iter()
            .filter(|p| n.is_nan() || close(p.value(CHAIN), n))
            .collect();
        for (j, (title, y_label, stat)) in stats.into_iter().enumerate() {
            let mut panel = LinePanel {
                title: if n.is_nan() {
                    title.to_string()
                } else {
                    format!("N = {}: {title}", num(n))
                },
                x_label: "log10(value / Table 1)".into(),
                y_label: y_label.into(),
                ..Default::default()
            };
            for (i, &(key, table)) in tables.iter().enumerate() {
                let mut line: Vec<(f64, f64, f64)> = of_n
                    .iter()
                    .filter(|p| only_along(p, key, &tables))
                    .filter_map(|p| {
                        let (m, s) = stat(p);
                        m.map(|m| (factor(p, key, table).log10(), m, s.unwrap_or(0.0)))
                    })
                    .collect();
                line.sort_by(|a, b| a.0.total_cmp(&b.0));
                if line.len() < 2 {
                    continue;
                }
                panel.series.push(Series {
                    label: short(key).into(),
                    color: style::categorical(i),
                    x: line.iter().map(|l| l.0).collect(),
                    y: line.iter().map(|l| l.1).collect(),
                    std: Some(line.iter().map(|l| l.2).collect()),
                    kind: Kind::Line,
                });
            }
            // The dilation panels (not the time) carry the paper's range.
            if let (true, Some((lo, hi))) = (j < 2, paper_dilation(n)) {
                for at in [lo, hi] {
                    panel.hlines.push(RefLine { at, color: GREY });
                }
            }
            panels.push(Panel::Line(panel));
        }
    }
    Ok(Figure {
        name: "fig6_membrane".into(),
        panels,
        cols: 3,
    })
}
