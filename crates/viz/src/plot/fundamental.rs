//! The fundamental diagram of steady traffic (`fundamental`, `configs/studies/fundamental.toml`):
//! per chain length, the net flux through the middle of the axon against the density of its
//! central half, per direction and traffic split (anterograde share of the entries), in order of
//! density (the points of an inflow sweep from an empty axon and of filled starts alike); and
//! the fraction of time a jam is present against the total density. The jam onset of a split is
//! the density of its least dense point whose mean jam-time fraction reaches
//! [`JAM_ONSET_FRACTION`], drawn as a vertical line.

use super::chart::{Figure, Kind, LinePanel, Panel, RefLine, Series};
use super::data::{close, Point, Sweep};
use super::style::{self, num, ANTEROGRADE, GREY, INK, RETROGRADE};
use super::PlotError;
use axonjam_io::results::axis::{ANTERO_RATE, CHAIN, RETRO_RATE};
use std::path::{Path, PathBuf};

/// A jam present at least this fraction of the statistics window marks the jam onset.
pub const JAM_ONSET_FRACTION: f64 = 0.5;

/// The anterograde share of a point's entries, in percent, rounded (50 for 50/50).
pub fn split_percent(p: &Point) -> f64 {
    let (a, r) = (p.value(ANTERO_RATE), p.value(RETRO_RATE));
    (100.0 * a / (a + r)).round()
}

/// The total central density of a point (both directions, beads/µm).
fn total_density(p: &Point) -> Option<f64> {
    Some(p.density_antero.0? + p.density_retro.0?)
}

/// The jam onset of `points` (ordered by density): the total density of the first whose mean
/// jam-time fraction reaches [`JAM_ONSET_FRACTION`].
pub fn jam_onset(points: &[&Point]) -> Option<f64> {
    points
        .iter()
        .find(|p| {
            p.jam_time_fraction
                .0
                .is_some_and(|f| f >= JAM_ONSET_FRACTION)
        })
        .and_then(|p| total_density(p))
}

/// Draws [`fundamental_figure`] into `out`.
pub fn fundamental_of(sweep: &Sweep, out: &Path) -> Result<Vec<PathBuf>, PlotError> {
    fundamental_figure(sweep)?.save(out)
}

/// The figure `fundamental`: a flux–density panel per chain length, then the jam-time fraction
/// against the total density.
pub fn fundamental_figure(sweep: &Sweep) -> Result<Figure, PlotError> {
    let steady: Vec<&Point> = sweep
        .points
        .iter()
        .filter(|p| p.flux_antero.0.is_some() && p.density_antero.0.is_some())
        .collect();
    if steady.is_empty() {
        return Err(PlotError::new(format!(
            "{}: no steady-traffic points (no flux_middle_antero_per_s_mean in \
             conditions_summary.csv)",
            sweep.dir.display()
        )));
    }
    let mut splits: Vec<f64> = steady.iter().map(|p| split_percent(p)).collect();
    splits.sort_by(f64::total_cmp);
    splits.dedup();
    let chains = sweep.values(CHAIN);
    let density = |p: &Point| total_density(p).unwrap_or(f64::NAN);
    let group = |n: f64, split: f64| -> Vec<&Point> {
        let mut g: Vec<&Point> = steady
            .iter()
            .copied()
            .filter(|p| close(p.value(CHAIN), n) && split_percent(p) == split)
            .collect();
        g.sort_by(|a, b| density(a).total_cmp(&density(b)));
        g
    };
    let mut panels = Vec::new();
    let mut jams = LinePanel {
        title: "jams against density".into(),
        x_label: "central density, both directions (beads/µm)".into(),
        y_label: "fraction of time with a jam".into(),
        hlines: vec![RefLine {
            at: JAM_ONSET_FRACTION,
            color: GREY,
        }],
        y_range: Some((0.0, 1.0)),
        ..Default::default()
    };
    for (ci, &n) in chains.iter().enumerate() {
        let mut panel = LinePanel {
            title: format!("N = {}: flux against density", num(n)),
            x_label: "central density (beads/µm)".into(),
            y_label: "net flux through the middle (beads/s)".into(),
            ..Default::default()
        };
        let mut onsets = Vec::new();
        for (si, &split) in splits.iter().enumerate() {
            let g = group(n, split);
            if g.is_empty() {
                continue;
            }
            let kind = if si == 0 { Kind::Line } else { Kind::Dashed };
            let tag = format!("{}/{}", num(split), num(100.0 - split));
            for (dir, color, density, flux) in [
                (
                    "antero",
                    ANTEROGRADE,
                    (|p: &Point| p.density_antero) as fn(&Point) -> (Option<f64>, Option<f64>),
                    (|p: &Point| p.flux_antero) as fn(&Point) -> (Option<f64>, Option<f64>),
                ),
                ("retro", RETROGRADE, |p| p.density_retro, |p| p.flux_retro),
            ] {
                let pts: Vec<(f64, f64, f64)> = g
                    .iter()
                    .filter_map(|p| {
                        let (f, s) = flux(p);
                        Some((density(p).0?, f?, s.unwrap_or(0.0)))
                    })
                    .collect();
                panel.series.push(Series {
                    label: format!("{tag} {dir}"),
                    color,
                    x: pts.iter().map(|q| q.0).collect(),
                    y: pts.iter().map(|q| q.1).collect(),
                    std: Some(pts.iter().map(|q| q.2).collect()),
                    kind,
                });
            }
            if let Some(at) = jam_onset(&g) {
                panel.vlines.push(RefLine {
                    at,
                    color: if si == 0 { GREY } else { INK },
                });
                onsets.push(format!("{tag} at {:.2} beads/µm", at));
            }
            let pts: Vec<(f64, f64, f64)> = g
                .iter()
                .filter_map(|p| {
                    let (f, s) = p.jam_time_fraction;
                    Some((total_density(p)?, f?, s.unwrap_or(0.0)))
                })
                .collect();
            jams.series.push(Series {
                label: format!("N = {}, {tag}", num(n)),
                color: style::categorical(ci),
                x: pts.iter().map(|q| q.0).collect(),
                y: pts.iter().map(|q| q.1).collect(),
                std: Some(pts.iter().map(|q| q.2).collect()),
                kind,
            });
        }
        panel.note = Some(if onsets.is_empty() {
            "no jam onset in the range".into()
        } else {
            format!("jam onset (total density): {}", onsets.join("; "))
        });
        panels.push(Panel::Line(panel));
    }
    panels.push(Panel::Line(jams));
    Ok(Figure {
        name: "fundamental".into(),
        panels,
        cols: 2,
    })
}
