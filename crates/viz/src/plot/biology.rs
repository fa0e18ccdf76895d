//! Studies of the biology beyond the paper (docs/biology.md), in steady traffic: the flux through
//! the middle and the density of the central half per direction, and the fraction of time a jam
//! is present, against one parameter of the model (mean ± std over the replicates):
//! - `stationary`: the fraction of mitochondria anchored at t = 0
//!   (`configs/studies/stationary.toml`);
//! - `pausing`: the rate at which a run pauses, the same in both directions
//!   (`configs/studies/pausing.toml`).

use super::chart::{Figure, Kind, LinePanel, Panel, Series};
use super::data::{Point, Sweep};
use super::style::{ANTEROGRADE, INK, RETROGRADE};
use super::PlotError;
use axonjam_io::results::axis::{PAUSE_RATE_ANTERO, STATIONARY_FRACTION};
use std::path::{Path, PathBuf};

/// A (mean, std) pair of a point.
type Stat = fn(&Point) -> (Option<f64>, Option<f64>);

/// The series of `stat` against `axis` over the points that have both, in order of x.
fn series(
    points: &[&Point],
    axis: &str,
    stat: Stat,
    label: &str,
    color: plotters::style::RGBColor,
) -> Series {
    let mut pts: Vec<(f64, f64, f64)> = points
        .iter()
        .filter_map(|p| {
            let (m, s) = stat(p);
            let x = p.value(axis);
            x.is_finite().then_some((x, m?, s.unwrap_or(0.0)))
        })
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    Series {
        label: label.into(),
        color,
        x: pts.iter().map(|q| q.0).collect(),
        y: pts.iter().map(|q| q.1).collect(),
        std: Some(pts.iter().map(|q| q.2).collect()),
        kind: Kind::Line,
    }
}

/// The three panels of a steady-traffic response to `axis`: flux, central density and jams.
pub fn steady_response(
    sweep: &Sweep,
    name: &str,
    axis: &str,
    x_label: &str,
) -> Result<Figure, PlotError> {
    let points: Vec<&Point> = sweep
        .points
        .iter()
        .filter(|p| p.flux_antero.0.is_some() && p.value(axis).is_finite())
        .collect();
    if points.is_empty() {
        return Err(PlotError::new(format!(
            "{}: no steady-traffic points with {axis} (no flux_middle_antero_per_s_mean in \
             conditions_summary.csv)",
            sweep.dir.display()
        )));
    }
    let per_direction = |title: &str, y_label: &str, antero: Stat, retro: Stat| {
        Panel::Line(LinePanel {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: vec![
                series(&points, axis, antero, "anterograde", ANTEROGRADE),
                series(&points, axis, retro, "retrograde", RETROGRADE),
            ],
            ..Default::default()
        })
    };
    let flux = per_direction(
        "flux through the middle",
        "net flux (beads/s)",
        |p| p.flux_antero,
        |p| p.flux_retro,
    );
    let density = per_direction(
        "density of the central half",
        "beads/µm",
        |p| p.density_antero,
        |p| p.density_retro,
    );
    let jams = Panel::Line(LinePanel {
        title: "jams".into(),
        x_label: x_label.into(),
        y_label: "fraction of time with a jam".into(),
        series: vec![series(
            &points,
            axis,
            |p| p.jam_time_fraction,
            "jam present",
            INK,
        )],
        y_range: Some((0.0, 1.0)),
        ..Default::default()
    });
    Ok(Figure {
        name: name.into(),
        panels: vec![flux, density, jams],
        cols: 3,
    })
}

/// The figure `stationary`: steady traffic against the fraction anchored at t = 0.
pub fn stationary_of(sweep: &Sweep, out: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let x = "fraction of mitochondria anchored at t = 0";
    steady_response(sweep, "stationary", STATIONARY_FRACTION, x)?.save(out)
}

/// The figure `pausing`: steady traffic against the rate at which runs pause.
pub fn pausing_of(sweep: &Sweep, out: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let x = "rate of a run pausing (1/s, both directions)";
    steady_response(sweep, "pausing", PAUSE_RATE_ANTERO, x)?.save(out)
}
