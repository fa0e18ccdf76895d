//! Loading a preset's data through the results schema ([`axonjam_io::results`]): a sweep
//! directory's `conditions_summary.csv` ([`PointConditions`], with t_max per point from
//! `plan.json`), its `aggregate/` time series ([`Ensemble`]) and its runs' `config.toml` and
//! `summary.json` ([`Summary`]).

use crate::survival::{log_rank, KaplanMeier, Obs};
use axonjam_io::results::{
    stat, Ensemble, PointConditions, PointRow, RunConditions, Stat, Summary,
    CONDITIONS_SUMMARY_FILE,
};
use axonjam_io::sweep::{aggregate_file_name, run_dir_name, Plan};
use std::collections::BTreeMap;
use std::fs;
use std::io;
use std::path::{Path, PathBuf};

/// The sweep axes the claims look up.
pub(super) use axonjam_io::results::axis::{
    CHAIN, DENSITY, EXIT, FISSION, FUSION, INJECTION_SPACING, STIFFNESS, STOP_GENERATION,
};

/// The preset (sweep directory) names, in report order.
pub const PRESETS: [&str; 8] = [
    "fig2",
    "fig3",
    "fig4",
    "fig5_fission",
    "fig5_fusion",
    "fig5_grid",
    "fig6",
    "protocol",
];

/// t_max when a sweep directory does not say (the presets' 30 s).
pub const DEFAULT_T_MAX_S: f64 = 30.0;

/// The densities of Fig 2, 3, 4 and the protocol study, as fractions of φmax.
pub(super) const DENS: [f64; 3] = [0.3, 0.6, 0.9];

/// The measured text of a claim whose preset has no data: "no fig2/conditions_summary.csv".
pub(super) fn no_summary(preset: &str) -> String {
    format!("no {preset}/{CONDITIONS_SUMMARY_FILE}")
}

/// One row of `conditions_summary.csv`, with the point's t_max.
#[derive(Clone, Debug, PartialEq)]
pub struct PointStats {
    /// The preset (sweep directory name) of the point.
    pub preset: String,
    pub point: usize,
    /// The varied-key columns as text (numbers in shortest form, strings without quotes).
    pub values: BTreeMap<String, String>,
    pub n: usize,
    /// Complete replicates that jammed (⟨|v_x|⟩ below 0.95 v0 after t = 0): the ones that can
    /// be relieved.
    pub jammed: usize,
    /// Relieved / jammed replicates.
    pub relieved_fraction: Option<f64>,
    /// Over the relieved replicates only.
    pub relief_mean_s: Option<f64>,
    pub relief_std_s: Option<f64>,
    /// Whole-run minimum of S_x (summary.json), mean over replicates.
    pub min_nematic_mean: Option<f64>,
    /// Minimum of S_x over the loaded window (n_beads ≥ N/2), mean over replicates.
    pub min_nematic_loaded_mean: Option<f64>,
    /// SF at the whole-run minimum of S_x, mean over replicates.
    pub shape_factor_mean: Option<f64>,
    /// SF at the loaded-window minimum of S_x, mean over replicates.
    pub shape_factor_loaded_mean: Option<f64>,
    pub max_dilation_mean: Option<f64>,
    /// Mean S_x over the end of the plateau (`nematic_order_end_loaded`), mean over
    /// replicates.
    pub nematic_end_loaded_mean: Option<f64>,
    /// Mean SF over the end of the plateau (`shape_factor_end_loaded`).
    pub shape_factor_end_loaded_mean: Option<f64>,
    /// Time mean of SF over the loaded window (`mean_shape_factor_loaded`).
    pub shape_factor_over_loaded_mean: Option<f64>,
    /// Time mean of SF over the draining tail (`mean_shape_factor_tail`), over the replicates
    /// that drained.
    pub shape_factor_over_tail_mean: Option<f64>,
    /// Time stalled below 0.95 v0 (`stalled_s`).
    pub stalled_mean_s: Option<f64>,
    /// Minimum of ⟨|v_x|⟩ in v0 (`min_mean_abs_vx`).
    pub min_speed_mean: Option<f64>,
    pub t_max_s: f64,
    /// The point's complete runs (`conditions.csv`; empty without that file): the replicates
    /// the intervals are taken over.
    pub runs: Vec<RunConditions>,
}

impl PointStats {
    /// A varied key as a number.
    pub fn num(&self, key: &str) -> Option<f64> {
        self.values.get(key).and_then(|v| v.trim().parse().ok())
    }
    /// A varied key as text (quotes removed).
    pub fn text(&self, key: &str) -> Option<&str> {
        self.values.get(key).map(|v| v.trim().trim_matches('"'))
    }
    /// τ_c = f·τ̄_relieved + (1 − f)·t_max over the jammed replicates (f the relieved
    /// fraction of them); `None` without jammed replicates (a condition that never jams has no
    /// relief to time).
    pub fn censored_relief_s(&self) -> Option<f64> {
        if self.jammed == 0 {
            return None;
        }
        let f = self.relieved_fraction?;
        if f <= 0.0 {
            return Some(self.t_max_s);
        }
        Some(f * self.relief_mean_s? + (1.0 - f) * self.t_max_s)
    }
    /// The standard error of τ_c: the sample std of the censored values of the jammed
    /// replicates (relieved ones as measured, unrelieved ones at t_max; reconstructed from their
    /// number n, f, τ̄ and its std) over √n. `None` with fewer than 2 jammed replicates, or 2 or
    /// more relieved without a std.
    pub fn censored_relief_se_s(&self) -> Option<f64> {
        let n = self.jammed;
        if n < 2 {
            return None;
        }
        let f = self.relieved_fraction?;
        let k = (f * n as f64).round() as usize;
        let t = self.t_max_s;
        let (sum, ss) = if k == 0 {
            (n as f64 * t, n as f64 * t * t)
        } else {
            let m = self.relief_mean_s?;
            let var = match (k, self.relief_std_s) {
                (1, _) => 0.0,
                (_, Some(sd)) => sd * sd,
                _ => return None,
            };
            let u = (n - k) as f64;
            (
                k as f64 * m + u * t,
                (k - 1) as f64 * var + k as f64 * m * m + u * t * t,
            )
        };
        let mean = sum / n as f64;
        let var = ((ss - n as f64 * mean * mean) / (n - 1) as f64).max(0.0);
        Some((var / n as f64).sqrt())
    }
    /// The relief times of the jammed replicates as survival data: a relieved one is an event
    /// at its relief time (at most t_max), an unrelieved one is censored at t_max.
    pub fn relief_obs(&self) -> Vec<Obs> {
        self.runs
            .iter()
            .filter(|r| r.jammed == 1)
            .map(
                |r| match r.relief_time_s.filter(|t| t.is_finite() && *t >= 0.0) {
                    Some(t) if r.relieved == 1 => Obs::event(t.min(self.t_max_s)),
                    _ => Obs::censored(self.t_max_s),
                },
            )
            .collect()
    }
    /// The Kaplan–Meier curve of [`Self::relief_obs`] (`None` without jammed replicates).
    pub fn km(&self) -> Option<KaplanMeier> {
        let obs = self.relief_obs();
        (!obs.is_empty())
            .then(|| KaplanMeier::fit(&obs).ok())
            .flatten()
    }
    /// The RMST up to t_max and its standard error.
    pub fn rmst(&self) -> Option<(f64, f64)> {
        self.km().map(|k| k.rmst(self.t_max_s))
    }
    /// "KM median 12.30 s [8.00, > 30.00], RMST 14.20 ± 2.10 s; τ_c 14.20 s (relieved 8/10, …)":
    /// the Kaplan–Meier figures (median with its Brookmeyer–Crowley 95 % interval, RMST up to
    /// t_max ± SE) and then [`Self::relief_text`] as the reference.
    pub fn km_text(&self) -> String {
        match self.km() {
            None if self.runs.is_empty() && self.jammed > 0 => {
                format!("no per-replicate data; {}", self.relief_text())
            }
            None => self.relief_text(),
            Some(km) => {
                let (r, se) = km.rmst(self.t_max_s);
                format!(
                    "KM median {}, RMST {r:.2} ± {se:.2} s; {}",
                    km.median_ci().text(self.t_max_s),
                    self.relief_text()
                )
            }
        }
    }
    /// "τ_c 12.3 s (relieved 8/10, τ̄ 11.0 ± 2.0 s over relieved)"; "relieved 8/9 jammed of 10"
    /// when a replicate never jammed.
    pub fn relief_text(&self) -> String {
        let Some(tc) = self.censored_relief_s() else {
            return if self.n == 0 {
                "no runs".into()
            } else {
                format!("never jammed (0/{} replicates)", self.n)
            };
        };
        let f = self.relieved_fraction.unwrap_or(0.0);
        let k = (f * self.jammed as f64).round() as usize;
        let of = if self.jammed == self.n {
            format!("{k}/{}", self.n)
        } else {
            format!("{k}/{} jammed of {}", self.jammed, self.n)
        };
        let over = match (self.relief_mean_s, self.relief_std_s) {
            (Some(m), Some(s)) => format!(", τ̄ {m:.2} ± {s:.2} s over relieved"),
            (Some(m), None) => format!(", τ̄ {m:.2} s over relieved"),
            _ => String::new(),
        };
        format!("τ_c {tc:.2} s (relieved {of}{over})")
    }
}

/// The log-rank test of the relief times of `points` (those with jammed replicates), as text:
/// "log-rank χ² 3.20 (2 df), p 0.20"; empty with fewer than 2 such points.
pub(super) fn log_rank_text(points: &[&PointStats]) -> String {
    let obs: Vec<Vec<Obs>> = points.iter().map(|p| p.relief_obs()).collect();
    let groups: Vec<&[Obs]> = obs.iter().map(|o| o.as_slice()).collect();
    log_rank(&groups).map(|l| l.text()).unwrap_or_default()
}

/// A sweep directory read back.
#[derive(Clone, Debug)]
pub struct Preset {
    pub name: String,
    pub dir: PathBuf,
    pub points: Vec<PointStats>,
}

/// Equal within a relative 1e-9 (the sweep writes the keys in shortest form).
pub(super) fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-30)
}

impl Preset {
    /// The first point whose numeric keys equal `want` (relative 1e-9).
    pub fn find(&self, want: &[(&str, f64)]) -> Option<&PointStats> {
        self.points.iter().find(|p| {
            want.iter()
                .all(|(k, v)| p.num(k).is_some_and(|x| close(x, *v)))
        })
    }
    /// The points matching `want`, sorted by `key`.
    pub fn series(&self, key: &str, want: &[(&str, f64)]) -> Vec<&PointStats> {
        let mut v: Vec<&PointStats> = self
            .points
            .iter()
            .filter(|p| p.n > 0)
            .filter(|p| {
                want.iter()
                    .all(|(k, x)| p.num(k).is_some_and(|y| close(y, *x)))
            })
            .filter(|p| p.num(key).is_some())
            .collect();
        v.sort_by(|a, b| a.num(key).unwrap().total_cmp(&b.num(key).unwrap()));
        v
    }
    /// Mean over t ≥ `t0` and maximum of the ensemble mean of time series column `column` at a
    /// point (`aggregate/pPPP.csv`; empty cells skipped).
    pub fn late_mean_and_max(&self, point: usize, column: &str, t0: f64) -> Option<(f64, f64)> {
        let ens = Ensemble::read(&self.dir.join(aggregate_file_name(point))).ok()?;
        let (ts, xs) = (ens.t_s()?, ens.mean(column)?);
        let (mut sum, mut k, mut max) = (0.0, 0usize, f64::NEG_INFINITY);
        for (t, x) in ts.into_iter().zip(xs) {
            let (Some(t), Some(x)) = (finite(t), finite(x)) else {
                continue;
            };
            max = max.max(x);
            if t >= t0 - 1e-9 {
                sum += x;
                k += 1;
            }
        }
        (k > 0).then(|| (sum / k as f64, max))
    }
    /// The late mean of [`Self::late_mean_and_max`] with a conservative standard error:
    /// (mean over the window of the per-sample std across replicates)/√n, n the fewest
    /// replicates at a sample of the window. The std of a time average of each replicate is at
    /// most the time average of the per-sample stds (Minkowski), so the interval is wide, never
    /// narrow. Returns (late mean, max, SE bound, n).
    pub fn late_mean_bound(
        &self,
        point: usize,
        column: &str,
        t0: f64,
    ) -> Option<(f64, f64, f64, usize)> {
        let (mean, max) = self.late_mean_and_max(point, column, t0)?;
        let ens = Ensemble::read(&self.dir.join(aggregate_file_name(point))).ok()?;
        let (ts, sd) = (ens.t_s()?, ens.std(column)?);
        let ns = ens.table.column("n")?;
        let (mut sum, mut k, mut n) = (0.0, 0usize, usize::MAX);
        for ((t, s), c) in ts.into_iter().zip(sd).zip(ns) {
            let (Some(t), Some(c)) = (finite(t), finite(c)) else {
                continue;
            };
            if t >= t0 - 1e-9 && c >= 1.0 {
                sum += finite(s).unwrap_or(0.0);
                k += 1;
                n = n.min(c as usize);
            }
        }
        (k > 0).then(|| (mean, max, sum / k as f64 / (n as f64).sqrt(), n))
    }
    /// The run directories of a point (every replicate, extra ones included), in replicate
    /// order.
    fn run_dirs(&self, point: usize) -> Vec<PathBuf> {
        let first = self.dir.join(run_dir_name(point, 0));
        let (Some(parent), Some(name)) = (first.parent(), first.file_name()) else {
            return Vec::new();
        };
        let name = name.to_string_lossy();
        // "p003-r00" without its trailing zeros: "p003-r", then any replicate number.
        let prefix = name.trim_end_matches('0');
        let mut dirs: Vec<(usize, PathBuf)> = fs::read_dir(parent)
            .into_iter()
            .flatten()
            .filter_map(|e| {
                let e = e.ok()?;
                let r = e.file_name().to_str()?.strip_prefix(prefix)?.parse().ok()?;
                Some((r, e.path()))
            })
            .collect();
        dirs.sort();
        dirs.into_iter().map(|(_, p)| p).collect()
    }
    /// The bead count N of a point: the `# n_beads = N` line of its first run's config.toml.
    pub fn target_beads(&self, point: usize) -> Option<usize> {
        for dir in self.run_dirs(point) {
            let path = dir.join(axonjam_io::results::CONFIG_FILE);
            let Ok(text) = fs::read_to_string(&path) else {
                continue;
            };
            for line in text.lines() {
                let l = line.trim_start_matches('#').trim();
                if let Some(rest) = l.strip_prefix("n_beads") {
                    let v = rest.trim_start().trim_start_matches('=').trim();
                    let v = v.split_whitespace().next().unwrap_or("");
                    if let Ok(n) = v.parse() {
                        return Some(n);
                    }
                }
            }
        }
        None
    }
    /// Mean `generated_beads` of the point's complete runs (summary.json).
    pub fn generated_beads_mean(&self, point: usize) -> Option<f64> {
        let (mut sum, mut k) = (0.0, 0);
        for dir in self.run_dirs(point) {
            let Ok(summary) = Summary::read(&dir) else {
                continue;
            };
            sum += summary.generated_beads as f64;
            k += 1;
        }
        (k > 0).then(|| sum / k as f64)
    }
}

/// A finite number (an empty, non-numeric or non-finite cell is missing).
fn finite(x: Option<f64>) -> Option<f64> {
    x.filter(|x| x.is_finite())
}

/// One row of `conditions_summary.csv` as the claims read it, with the point's t_max.
fn point_stats(
    preset: &str,
    axes: &[String],
    row: PointRow<PointConditions>,
    t_max_s: f64,
) -> PointStats {
    let relief = &row.row.relief;
    let mean = |s: Stat| finite(row.row.get(s).mean);
    PointStats {
        preset: preset.to_string(),
        point: row.point,
        values: axes.iter().cloned().zip(row.axes.iter().cloned()).collect(),
        n: relief.n,
        jammed: relief.jammed.unwrap_or(relief.n),
        relieved_fraction: finite(relief.relieved_fraction),
        relief_mean_s: finite(relief.relief_time_mean_s),
        relief_std_s: finite(relief.relief_time_std_s),
        min_nematic_mean: mean(stat::MIN_NEMATIC_ORDER),
        min_nematic_loaded_mean: mean(stat::MIN_NEMATIC_ORDER_LOADED),
        shape_factor_mean: mean(stat::SHAPE_FACTOR_AT_MIN_NEMATIC),
        shape_factor_loaded_mean: mean(stat::SHAPE_FACTOR_AT_MIN_NEMATIC_LOADED),
        max_dilation_mean: mean(stat::MAX_DILATION),
        nematic_end_loaded_mean: mean(stat::NEMATIC_ORDER_END_LOADED),
        shape_factor_end_loaded_mean: mean(stat::SHAPE_FACTOR_END_LOADED),
        shape_factor_over_loaded_mean: mean(stat::MEAN_SHAPE_FACTOR_LOADED),
        shape_factor_over_tail_mean: mean(stat::MEAN_SHAPE_FACTOR_TAIL),
        stalled_mean_s: mean(stat::STALLED_S),
        min_speed_mean: mean(stat::MIN_MEAN_ABS_VX),
        t_max_s,
        runs: Vec::new(),
    }
}

/// Reads `dir/conditions_summary.csv`, its runs from `dir/conditions.csv` (none if absent) and
/// t_max per point from `plan.json` (else 30 s).
pub fn load_preset(dir: &Path, name: &str) -> io::Result<Preset> {
    let table = PointConditions::read(dir)?;
    let plan = Plan::load(dir).ok();
    let t_max_s = |point: usize| {
        plan.as_ref()
            .and_then(|p| p.runs.iter().find(|r| r.point == point))
            .and_then(|r| r.overrides.get("run.t_max_s"))
            .and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
            .unwrap_or(DEFAULT_T_MAX_S)
    };
    let runs = RunConditions::read(dir).map(|t| t.rows).unwrap_or_default();
    let points = table
        .rows
        .into_iter()
        .map(|row| {
            let t = t_max_s(row.point);
            let point = row.point;
            let mut p = point_stats(name, &table.axes, row, t);
            p.runs = runs
                .iter()
                .filter(|r| r.point == point)
                .map(|r| r.row.clone())
                .collect();
            p
        })
        .collect();
    Ok(Preset {
        name: name.to_string(),
        dir: dir.to_path_buf(),
        points,
    })
}

/// All presets found under `root` (missing ones are left out).
pub fn load_all(root: &Path) -> BTreeMap<String, Preset> {
    PRESETS
        .iter()
        .filter_map(|name| {
            load_preset(&root.join(name), name)
                .ok()
                .map(|p| (name.to_string(), p))
        })
        .collect()
}
