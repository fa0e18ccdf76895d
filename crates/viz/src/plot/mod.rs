//! Plots of sweeps: the paper's data panels (Figs 2–6, S2, S3) drawn from the saved aggregates
//! of a sweep directory (docs/sweeps.md), as PNG and SVG, with plotters and the embedded
//! DejaVu Sans (no system fonts needed).
//!
//! - [`style`]: colours (anterograde green, retrograde plum, one palette per parameter), sizes.
//! - [`data`]: reading `conditions.csv`, `conditions_summary.csv`, `aggregate/pPPP.csv`.
//! - [`chart`]: figures as data (curves with ±1 std bands, bars, heat maps) and their renderer.
//! - [`fit`]: the relief-time sigmoid (Levenberg–Marquardt), re-exported from
//!   `axonjam_analysis::fit`.
//! - [`figures`]: one function per figure; the table there lists the axes each expects.
//! - [`fundamental`]: the fundamental diagram of steady traffic (`fundamental`: N_chain, the
//!   two entry rates and the density of a filled start).
//! - [`membrane`]: the membrane-constants study (`fig6_membrane`: N_chain and the five membrane
//!   constants of Table 1, one at a time).
//! - [`biology`]: steady traffic against the stationary fraction (`stationary`) and the pause
//!   rate (`pausing`), docs/biology.md.
//!
//! [`plot_dir`] redraws every figure whose data is in a directory: a sweep directory, or a
//! directory whose subdirectories are sweep directories (as `axonjam reproduce` writes them).

pub mod atlas;
pub mod biology;
pub mod chart;
pub mod data;
pub mod figures;
pub mod fit;
pub mod fundamental;
pub mod kymograph;
pub mod membrane;
pub mod pearling;
pub mod style;

use axonjam_io::results::axis::{
    ANTERO_RATE, CHAIN, DENSITY, FISSION, FUSION, INJECTION_DISC, MEMBRANE_CONSTANTS,
    PAUSE_RATE_ANTERO, PAUSE_RATE_RETRO, PEARL_AMPLITUDE, RETRO_RATE, STATIONARY_FRACTION,
    STIFFNESS,
};
use data::Sweep;
use std::path::{Path, PathBuf};

/// A plotting failure: one line naming the file or the figure and the reason.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotError(pub String);

impl PlotError {
    pub fn new(message: impl Into<String>) -> PlotError {
        PlotError(message.into())
    }
}

impl std::fmt::Display for PlotError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for PlotError {}

/// One figure that can be drawn from a sweep.
pub struct FigureDef {
    /// Name for `axonjam plot --figure` (`fig2`, `fig5-fission`, `s3`, …).
    pub name: &'static str,
    /// The axes it expects; it is drawn automatically when these are exactly the sweep's varied
    /// axes (axes with more than one value).
    pub axes: &'static [&'static str],
    /// Axes that may also vary without hiding the figure (e.g. the density of a filled start
    /// beside an inflow sweep).
    pub also: &'static [&'static str],
    pub draw: fn(&Sweep, &Path) -> Result<Vec<PathBuf>, PlotError>,
}

/// Every figure, in the paper's order.
pub const FIGURES: &[FigureDef] = &[
    FigureDef {
        name: "fig2",
        axes: &[DENSITY],
        also: &[],
        draw: figures::fig2_of,
    },
    FigureDef {
        name: "fig3",
        axes: &[DENSITY, STIFFNESS],
        also: &[],
        draw: figures::fig3_of,
    },
    FigureDef {
        name: "fig4",
        axes: &[CHAIN, DENSITY],
        also: &[],
        draw: figures::fig4_of,
    },
    FigureDef {
        name: "fig5-fission",
        axes: &[FISSION],
        also: &[],
        draw: figures::fig5_fission_of,
    },
    FigureDef {
        name: "fig5-fusion",
        axes: &[FUSION],
        also: &[],
        draw: figures::fig5_fusion_of,
    },
    FigureDef {
        name: "fig5-grid",
        axes: &[FISSION, FUSION],
        also: &[],
        draw: figures::fig5_grid_of,
    },
    FigureDef {
        name: "fig6",
        axes: &[CHAIN, FISSION],
        also: &[],
        draw: figures::fig6_of,
    },
    FigureDef {
        name: "fig6_membrane",
        axes: &[
            CHAIN,
            MEMBRANE_CONSTANTS[0],
            MEMBRANE_CONSTANTS[1],
            MEMBRANE_CONSTANTS[2],
            MEMBRANE_CONSTANTS[3],
            MEMBRANE_CONSTANTS[4],
        ],
        also: &[],
        draw: membrane::membrane_of,
    },
    FigureDef {
        name: "stationary",
        axes: &[STATIONARY_FRACTION],
        also: &[],
        draw: biology::stationary_of,
    },
    FigureDef {
        name: "pausing",
        axes: &[PAUSE_RATE_ANTERO, PAUSE_RATE_RETRO],
        also: &[],
        draw: biology::pausing_of,
    },
    FigureDef {
        name: "fundamental",
        axes: &[CHAIN, ANTERO_RATE, RETRO_RATE],
        also: &[DENSITY],
        draw: fundamental::fundamental_of,
    },
    FigureDef {
        name: "pearling",
        axes: &[PEARL_AMPLITUDE],
        also: &[INJECTION_DISC],
        draw: pearling::pearling_of,
    },
    FigureDef {
        name: "s2",
        axes: &[DENSITY, STIFFNESS],
        also: &[],
        draw: figures::s2_of,
    },
    FigureDef {
        name: "s3",
        axes: &[CHAIN, DENSITY],
        also: &[],
        draw: figures::s3_of,
    },
];

/// The names accepted by [`plot_sweep`]'s `only` (a prefix selects several: `fig5`).
pub fn figure_names() -> Vec<&'static str> {
    FIGURES.iter().map(|f| f.name).collect()
}

/// The figures drawn automatically for `sweep`: those whose axes all vary and whose axes and
/// [`FigureDef::also`] hold every varied axis, leaving out the `run.` keys (numerics such as `run.membrane_interval_steps`, which a study
/// may set per point where a stiffer membrane needs it).
pub fn detect(sweep: &Sweep) -> Vec<&'static FigureDef> {
    let mut varied = sweep.varied_axes();
    varied.retain(|a| !a.starts_with("run."));
    varied.sort();
    FIGURES
        .iter()
        .filter(|f| {
            f.axes.iter().all(|a| varied.iter().any(|v| v == a))
                && varied
                    .iter()
                    .all(|v| f.axes.contains(&v.as_str()) || f.also.contains(&v.as_str()))
        })
        .collect()
}

fn matches(name: &str, only: &str) -> bool {
    name == only || name.starts_with(only)
}

/// Draws the figures of one sweep directory into `out_dir`: the detected ones, or with `only`
/// the named ones (any whose axes the sweep has, extra varied axes held at their smallest value).
/// Returns the files written.
pub fn plot_sweep(
    sweep_dir: &Path,
    out_dir: &Path,
    only: Option<&str>,
) -> Result<Vec<PathBuf>, PlotError> {
    let sweep = Sweep::load(sweep_dir)?;
    let defs: Vec<&FigureDef> = match only {
        None => detect(&sweep),
        Some(o) => FIGURES
            .iter()
            .filter(|f| matches(f.name, o) && f.axes.iter().all(|a| sweep.has_axis(a)))
            .collect(),
    };
    let mut paths = Vec::new();
    for def in defs {
        paths.extend((def.draw)(&sweep, out_dir).map_err(|e| {
            PlotError::new(format!("{} from {}: {e}", def.name, sweep_dir.display()))
        })?);
    }
    Ok(paths)
}

/// The sweep directories in `dir`: `dir` itself if it is one, else its subdirectories that are
/// (sorted by name).
pub fn sweep_dirs(dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
    if Sweep::is_sweep_dir(dir) {
        return Ok(vec![dir.to_path_buf()]);
    }
    let rd =
        std::fs::read_dir(dir).map_err(|e| PlotError::new(format!("{}: {e}", dir.display())))?;
    let mut dirs: Vec<PathBuf> = rd
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| Sweep::is_sweep_dir(p))
        .collect();
    dirs.sort();
    Ok(dirs)
}

/// Redraws every figure whose data is in `dir` (a sweep directory or a directory of them) into
/// `dir/figures/`. With `only`, just the named figures (prefix match: `fig5`). Errors if nothing
/// could be drawn.
pub fn plot_dir(dir: &Path, only: Option<&str>) -> Result<Vec<PathBuf>, PlotError> {
    if let Some(o) = only {
        if !FIGURES.iter().any(|f| matches(f.name, o)) {
            return Err(PlotError::new(format!(
                "unknown figure {o:?}; figures: {}",
                figure_names().join(", ")
            )));
        }
    }
    let dirs = sweep_dirs(dir)?;
    if dirs.is_empty() {
        return Err(PlotError::new(format!(
            "{}: no sweep directory here (no conditions_summary.csv in it or its subdirectories)",
            dir.display()
        )));
    }
    let out = dir.join("figures");
    let mut paths = Vec::new();
    for d in &dirs {
        paths.extend(plot_sweep(d, &out, only)?);
    }
    if paths.is_empty() {
        return Err(PlotError::new(format!(
            "{}: no figure matches the axes of {}",
            dir.display(),
            dirs.iter()
                .map(|d| d.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    Ok(paths)
}
