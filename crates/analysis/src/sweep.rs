//! The aggregation of a sweep directory's complete runs (docs/sweeps.md): `conditions.csv`
//! (one row per run), `conditions_summary.csv` (mean ± std per point), `aggregate/pPPP.csv`
//! (mean ± std time series per point) and `sweep_summary.json`, in the formats of
//! [`axonjam_io::results`].

use axonjam_core::model::Model;
use axonjam_core::observe::RELIEF_FRACTION;
use axonjam_io::column;
use axonjam_io::config::Config;
use axonjam_io::results::{
    write_csv, EnsembleRow, EnsembleTime, FailedRun, MeanStd, PointConditions, PointRow,
    ReliefConditions, RunConditions, Summary, SweepSummary, Table, TimeseriesRow, CONDITIONS_FILE,
    CONDITIONS_SUMMARY_FILE, PER_BEAD_COLUMNS, SUMMARY_STATS, TIMESERIES_FILE,
};
use axonjam_io::sweep::{aggregate_file_name, run_status, Plan, RunStatus, AGGREGATE_DIR};
use std::collections::HashMap;
use std::fs;
use std::io;
use std::path::Path;

/// What [`aggregate`] found.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AggregateReport {
    pub runs: usize,
    pub complete: usize,
    /// (run index, dir, message).
    pub failed: Vec<(usize, String, String)>,
    /// Run directories without a result (never run, killed, or running).
    pub missing: Vec<String>,
}

/// The loaded window of a run: the samples with `n_beads ≥ LOADED_FRACTION · target_beads`
/// (or `LOADED_FRACTION` of the run's peak `n_beads` if it never gets there; [`loaded_order`]).
pub const LOADED_FRACTION: f64 = 0.5;

/// The minimum nematic order of a run over its loaded window (see [`loaded_order`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadedOrder {
    /// The bead count N the window is defined from.
    pub target_beads: usize,
    /// True if `target_beads` is the configured N (`protocol` and density settings of the run's
    /// `config.toml`); false if it fell back to the largest `n_beads` of the time series.
    pub target_from_config: bool,
    /// The window's threshold: samples with `n_beads ≥ min_beads` (≥ 1).
    pub min_beads: f64,
    /// True if the axon never held half of `target_beads`, so the window is the samples with at
    /// least half of the run's peak `n_beads` instead (e.g. N_chain = 1 at the paper's injection
    /// rate: single beads leave about as fast as they enter and at most ≈ 20 % of N are present).
    pub window_from_peak: bool,
    /// min of `nematic_order` over the loaded samples (`None`: no sample is loaded).
    pub min_nematic_order: Option<f64>,
    /// The time of that minimum (the first, on ties).
    pub t_min_s: Option<f64>,
    /// `shape_factor` at that sample.
    pub shape_factor_at_min: Option<f64>,
}

/// The configured bead count N of a run directory: `Protocol::target_beads` of the model its
/// `config.toml` resolves to, N = floor(x·φmax·πR²L / (4/3·π r_m³)) (Table 1; the injector aims
/// for it, as N directly with `protocol.stop_generation = "present"` and as round(N/N_chain)
/// chains with `"generated"`; summary.json does not carry it). `None` if the file is missing or
/// does not resolve.
pub fn run_target_beads(run_dir: &Path) -> Option<usize> {
    let model = run_model(run_dir)?;
    Some(model.protocol.target_beads(&model.force, &model.axon))
}

/// The model a run directory's `config.toml` resolves to (`None` if missing or invalid).
fn run_model(run_dir: &Path) -> Option<Model> {
    let config = Config::load::<&str>(&run_dir.join(axonjam_io::results::CONFIG_FILE), &[]).ok()?;
    config.to_model().ok()
}

/// A run's time series as it enters the ensemble: only the samples on the run's sampling grid
/// (multiples of `run.sample_interval_s`). A run that stops between two samples (every bead has
/// left) writes one more row at its end time; that time is its own and would otherwise enter the
/// union of sample times as a point where one replicate stands for the whole ensemble.
fn on_sampling_grid(mut series: Series, sample_interval: Option<f64>) -> Series {
    if let Some(dt) = sample_interval.filter(|dt| *dt > 0.0) {
        series.rows.retain(|r| {
            r.first().copied().flatten().is_some_and(|t| {
                let k = t / dt;
                (k - k.round()).abs() <= 1e-6 * k.abs().max(1.0)
            })
        });
    }
    series
}

/// The minimum of `nematic_order` over the samples of a time series (`t_s`, `n_beads`,
/// `nematic_order`, `shape_factor` columns; `rows` of numbers, `None` where a cell is not one)
/// whose `n_beads` is at least half of `target_beads` (and at least 1). This leaves out the
/// filling start and the draining tail, where a few beads (or none with bonds, S_x = 0) remain
/// and S_x is noise. `target_beads = None`: N is the largest `n_beads` of the series
/// (`target_from_config` false). If no sample reaches N/2, the window is the samples with at
/// least half of the series' largest `n_beads` (`window_from_peak`), so every run with beads
/// has a value. `None` if the series has no `n_beads` or `nematic_order` column, or no
/// `n_beads` at all.
pub fn loaded_order(
    header: &[String],
    rows: &[Vec<Option<f64>>],
    target_beads: Option<usize>,
) -> Option<LoadedOrder> {
    let col = |name: &str| header.iter().position(|h| h == name);
    let (ct, cn, cs) = (
        col(column!(TimeseriesRow, t_s))?,
        col(column!(TimeseriesRow, n_beads))?,
        col(column!(TimeseriesRow, nematic_order))?,
    );
    let csf = col(column!(TimeseriesRow, shape_factor));
    let cell = |r: &Vec<Option<f64>>, c: usize| r.get(c).copied().flatten();
    let peak = rows
        .iter()
        .filter_map(|r| cell(r, cn))
        .fold(f64::NEG_INFINITY, f64::max);
    if !peak.is_finite() {
        return None;
    }
    let (target, from_config) = match target_beads {
        Some(n) => (n, true),
        None => (peak.max(0.0).round() as usize, false),
    };
    let mut threshold = (LOADED_FRACTION * target as f64).max(1.0);
    let window_from_peak = peak + 1e-9 < threshold;
    if window_from_peak {
        threshold = (LOADED_FRACTION * peak).max(1.0);
    }
    let mut best: Option<(f64, Option<f64>, Option<f64>)> = None;
    for r in rows {
        let (Some(n), Some(sx)) = (cell(r, cn), cell(r, cs)) else {
            continue;
        };
        if n + 1e-9 < threshold || sx.is_nan() {
            continue;
        }
        if best.is_none_or(|(b, _, _)| sx < b) {
            best = Some((sx, cell(r, ct), csf.and_then(|c| cell(r, c))));
        }
    }
    Some(LoadedOrder {
        target_beads: target,
        target_from_config: from_config,
        min_beads: threshold,
        window_from_peak,
        min_nematic_order: best.map(|b| b.0),
        t_min_s: best.and_then(|b| b.1),
        shape_factor_at_min: best.and_then(|b| b.2),
    })
}

/// The end of the loaded window: its samples within this many seconds before the plateau ends
/// ([`late_window`]).
pub const END_WINDOW_S: f64 = 2.0;

/// The plateau after the loaded minimum ends at the last sample holding at least this fraction
/// of the most beads present at or after the minimum ([`late_window`]): from there on chains
/// leave the axon bead by bead, and a chain cut short by the exit has a smaller SF whatever its
/// morphology.
pub const PLATEAU_FRACTION: f64 = 0.9;

/// A run's order and shape after its loaded minimum ([`late_window`]); means over samples.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LateWindow {
    /// Mean S_x over the end of the plateau: the loaded samples with
    /// t_end − [`END_WINDOW_S`] ≤ t ≤ t_end, t_end the last loaded sample at or after the
    /// loaded minimum with n_beads ≥ [`PLATEAU_FRACTION`] × the most beads present at or after
    /// it (what the run recovered, or kept, before its axon began to drain or the run ended).
    pub nematic_order_end: Option<f64>,
    /// Mean SF over the same samples.
    pub shape_factor_end: Option<f64>,
    /// Mean SF over the whole loaded window.
    pub shape_factor_mean: Option<f64>,
    /// Mean SF over the draining tail: the samples after the last loaded one with at least one
    /// bead (`None`: the axon never drained below the window within the run).
    pub shape_factor_tail: Option<f64>,
}

/// The [`LateWindow`] of a time series (`t_s`, `n_beads`, `nematic_order`, `shape_factor`
/// columns; `rows` as in [`loaded_order`]) for the loaded window `n_beads ≥ min_beads` and its
/// minimum of S_x at `t_min_s` ([`LoadedOrder::min_beads`], [`LoadedOrder::t_min_s`]; `None`:
/// the plateau is sought over the whole window). Empty cells (no beads, no value) are left out
/// of every mean. All `None` without the columns or without a loaded sample.
pub fn late_window(
    header: &[String],
    rows: &[Vec<Option<f64>>],
    min_beads: f64,
    t_min_s: Option<f64>,
) -> LateWindow {
    let col = |name: &str| header.iter().position(|h| h == name);
    let (Some(ct), Some(cn)) = (
        col(column!(TimeseriesRow, t_s)),
        col(column!(TimeseriesRow, n_beads)),
    ) else {
        return LateWindow::default();
    };
    let (cs, csf) = (
        col(column!(TimeseriesRow, nematic_order)),
        col(column!(TimeseriesRow, shape_factor)),
    );
    let cell = |r: &Vec<Option<f64>>, c: Option<usize>| {
        c.and_then(|c| r.get(c).copied().flatten())
            .filter(|x| x.is_finite())
    };
    let t = |r: &Vec<Option<f64>>| cell(r, Some(ct));
    let n = |r: &Vec<Option<f64>>| cell(r, Some(cn));
    let loaded =
        |r: &Vec<Option<f64>>| t(r).is_some() && n(r).is_some_and(|n| n + 1e-9 >= min_beads);
    let after_min = |r: &Vec<Option<f64>>| {
        loaded(r) && t_min_s.is_none_or(|m| t(r).is_some_and(|t| t >= m - 1e-9))
    };
    let Some(t_last) = rows
        .iter()
        .filter(|r| loaded(r))
        .filter_map(t)
        .reduce(f64::max)
    else {
        return LateWindow::default();
    };
    let n_max = rows
        .iter()
        .filter(|r| after_min(r))
        .filter_map(n)
        .reduce(f64::max)
        .unwrap_or(min_beads);
    let t_end = rows
        .iter()
        .filter(|r| after_min(r) && n(r).is_some_and(|n| n + 1e-9 >= PLATEAU_FRACTION * n_max))
        .filter_map(t)
        .reduce(f64::max)
        .unwrap_or(t_last);
    let mean = |keep: &dyn Fn(&Vec<Option<f64>>) -> bool, c: Option<usize>| {
        let xs: Vec<f64> = rows
            .iter()
            .filter(|r| keep(r))
            .filter_map(|r| cell(r, c))
            .collect();
        (!xs.is_empty()).then(|| xs.iter().sum::<f64>() / xs.len() as f64)
    };
    let end = |r: &Vec<Option<f64>>| {
        loaded(r) && t(r).is_some_and(|t| t >= t_end - END_WINDOW_S - 1e-9 && t <= t_end + 1e-9)
    };
    let tail =
        |r: &Vec<Option<f64>>| t(r).is_some_and(|t| t > t_last) && n(r).is_some_and(|n| n >= 1.0);
    LateWindow {
        nematic_order_end: mean(&end, cs),
        shape_factor_end: mean(&end, csf),
        shape_factor_mean: mean(&loaded, csf),
        shape_factor_tail: mean(&tail, csf),
    }
}

/// The course of a run's dilation: when it peaked and where it ended.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DilationCourse {
    /// The time of the first sample at the largest `max_dilation`.
    pub t_peak_s: Option<f64>,
    /// `max_dilation` at the last sample.
    pub end: Option<f64>,
}

/// The [`DilationCourse`] of a time series (`t_s`, `max_dilation` columns); both `None` without
/// those columns or when the dilation never exceeds 0 (a fixed axon, or no swelling).
pub fn dilation_course(header: &[String], rows: &[Vec<Option<f64>>]) -> DilationCourse {
    let col = |name: &str| header.iter().position(|h| h == name);
    let (Some(ct), Some(cd)) = (
        col(column!(TimeseriesRow, t_s)),
        col(column!(TimeseriesRow, max_dilation)),
    ) else {
        return DilationCourse::default();
    };
    let samples: Vec<(f64, f64)> = rows
        .iter()
        .filter_map(|r| Some((r.get(ct).copied().flatten()?, r.get(cd).copied().flatten()?)))
        .filter(|(t, d)| t.is_finite() && d.is_finite())
        .collect();
    let mut peak: Option<(f64, f64)> = None;
    for &(t, d) in &samples {
        if peak.is_none_or(|(_, p)| d > p) {
            peak = Some((t, d));
        }
    }
    match peak {
        Some((t, d)) if d > 0.0 => DilationCourse {
            t_peak_s: Some(t),
            end: samples.last().map(|s| s.1),
        },
        _ => DilationCourse::default(),
    }
}

/// The time a run spent stalled: the sum of the sample intervals (t_{k−1}, t_k], t_k > 0, whose
/// end sample has beads and ⟨|v_x|⟩ below `threshold` (the relief threshold, [`RELIEF_FRACTION`]
/// of v0, in the units of the `mean_abs_vx` column). At most the run's length, so never
/// censored, unlike the relief time. `None` without `t_s` and `mean_abs_vx` columns.
pub fn stalled_time(header: &[String], rows: &[Vec<Option<f64>>], threshold: f64) -> Option<f64> {
    let col = |name: &str| header.iter().position(|h| h == name);
    let (ct, cv) = (
        col(column!(TimeseriesRow, t_s))?,
        col(column!(TimeseriesRow, mean_abs_vx))?,
    );
    let cn = col(column!(TimeseriesRow, n_beads));
    let cell = |r: &Vec<Option<f64>>, c: usize| r.get(c).copied().flatten();
    let mut stalled = 0.0;
    let mut prev: Option<f64> = None;
    for r in rows {
        let Some(t) = cell(r, ct) else { continue };
        let beads = cn.is_none_or(|c| cell(r, c).is_some_and(|n| n >= 1.0));
        if let (Some(p), Some(v)) = (prev, cell(r, cv)) {
            if t > 0.0 && beads && v < threshold {
                stalled += t - p;
            }
        }
        prev = Some(t);
    }
    Some(stalled)
}

fn invalid(message: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidData, message)
}

/// Mean and sample standard deviation (n − 1); the mean is `None` without values, the std
/// `None` with fewer than two.
pub fn mean_std(xs: &[f64]) -> MeanStd {
    if xs.is_empty() {
        return MeanStd::default();
    }
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    if xs.len() < 2 {
        return MeanStd {
            mean: Some(mean),
            std: None,
        };
    }
    let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0);
    MeanStd {
        mean: Some(mean),
        std: Some(var.sqrt()),
    }
}

/// A float of summary.json as a cell: `None` for null (read as NaN).
fn present(x: f64) -> Option<f64> {
    (!x.is_nan()).then_some(x)
}

/// A replicate's time series: header and rows of numbers (`None` where a cell is not a number).
struct Series {
    header: Vec<String>,
    rows: Vec<Vec<Option<f64>>>,
}

fn read_series(path: &Path) -> io::Result<Series> {
    let table = Table::read(path)?;
    let header = table.columns();
    if header.first().map(String::as_str) != Some(column!(TimeseriesRow, t_s)) {
        return Err(invalid(format!(
            "{}: the first column is not t_s",
            path.display()
        )));
    }
    Ok(Series {
        header,
        rows: table.numbers(),
    })
}

/// Mean ± sample std of every numeric column over the replicates, on the union of their sample
/// times; `n` = the replicates with a sample at that time (a run that ended early contributes
/// nothing after its end). The [`PER_BEAD_COLUMNS`] skip samples with `n_beads` = 0. Returns the
/// numeric columns and the rows.
fn aggregate_series(series: &[(String, Series)]) -> io::Result<(Vec<String>, Vec<EnsembleRow>)> {
    let Some((first_dir, first)) = series.first() else {
        return Ok((Vec::new(), Vec::new()));
    };
    for (dir, s) in series {
        if s.header != first.header {
            return Err(invalid(format!(
                "{dir}/timeseries.csv: its columns differ from those of {first_dir}/timeseries.csv"
            )));
        }
    }
    let ncol = first.header.len();
    let per_bead: Vec<bool> = first
        .header
        .iter()
        .map(|h| PER_BEAD_COLUMNS.contains(&h.as_str()))
        .collect();
    // Numeric columns: every cell of every replicate parses (t_s must), but for the per-bead
    // means, whose cell is empty where there were no beads to average over.
    let numeric: Vec<usize> = (1..ncol)
        .filter(|&c| {
            per_bead[c]
                || series
                    .iter()
                    .all(|(_, s)| s.rows.iter().all(|r| r.get(c).copied().flatten().is_some()))
        })
        .collect();
    let mut times: Vec<f64> = Vec::new();
    let mut index: Vec<HashMap<u64, usize>> = Vec::new();
    for (dir, s) in series {
        let mut map = HashMap::new();
        for (i, row) in s.rows.iter().enumerate() {
            let t = row.first().copied().flatten().ok_or_else(|| {
                invalid(format!(
                    "{dir}/timeseries.csv: row {}: t_s is not a number",
                    i + 2
                ))
            })?;
            map.insert(t.to_bits(), i);
            times.push(t);
        }
        index.push(map);
    }
    times.sort_by(f64::total_cmp);
    times.dedup();
    let columns: Vec<String> = numeric.iter().map(|&c| first.header[c].clone()).collect();
    let n_beads = first
        .header
        .iter()
        .position(|h| h == column!(TimeseriesRow, n_beads));
    let mut rows = Vec::with_capacity(times.len());
    for t in times {
        let present: Vec<&Vec<Option<f64>>> = series
            .iter()
            .zip(&index)
            .filter_map(|((_, s), map)| map.get(&t.to_bits()).map(|&i| &s.rows[i]))
            .collect();
        let values = numeric
            .iter()
            .map(|&c| {
                let xs: Vec<f64> = present
                    .iter()
                    .filter(|r| !per_bead[c] || n_beads.and_then(|nb| r[nb]) != Some(0.0))
                    .filter_map(|r| r[c])
                    .collect();
                mean_std(&xs)
            })
            .collect();
        rows.push(EnsembleRow {
            time: EnsembleTime {
                t_s: t,
                n: present.len(),
            },
            values,
        });
    }
    Ok((columns, rows))
}

/// Whether a run jammed: summary.json's `jammed`, or for a file of an older version (without the
/// key) whether its minimum ⟨|v_x|⟩ (in units of v0 = (v_a + v_r)/2, the paper's equal speeds)
/// fell below [`RELIEF_FRACTION`].
pub fn run_jammed(s: &Summary) -> bool {
    s.jammed.unwrap_or(s.min_mean_abs_vx < RELIEF_FRACTION)
}

/// The `conditions.csv` row of a complete run: its summary and its loaded window.
fn run_conditions(
    replicate: usize,
    seed: u64,
    s: &Summary,
    window: Option<LoadedOrder>,
    late: (LateWindow, Option<f64>, DilationCourse),
) -> RunConditions {
    let (late, stalled_s, dilation) = late;
    // A file of an older version may hold a relief time for a run that never jammed (the time of
    // its minimum): not a relief.
    let jammed = run_jammed(s);
    let relief_time_s = s.relief_time_s.filter(|_| jammed);
    // Steady traffic only; its columns are empty for a burst run.
    let steady = s.steady.as_ref();
    RunConditions {
        replicate,
        seed,
        relief_time_s,
        relieved: relief_time_s.is_some() as u8,
        jammed: jammed as u8,
        min_nematic_order: present(s.min_nematic_order),
        t_min_nematic_order_s: present(s.t_min_nematic_order_s),
        shape_factor_at_min_nematic: present(s.shape_factor_at_min_nematic),
        target_beads: window.map(|l| l.target_beads),
        loaded_min_beads: window.map(|l| l.min_beads),
        min_nematic_order_loaded: window.and_then(|l| l.min_nematic_order),
        t_min_nematic_order_loaded_s: window.and_then(|l| l.t_min_s),
        shape_factor_at_min_nematic_loaded: window.and_then(|l| l.shape_factor_at_min),
        nematic_order_end_loaded: late.nematic_order_end,
        shape_factor_end_loaded: late.shape_factor_end,
        mean_shape_factor_loaded: late.shape_factor_mean,
        mean_shape_factor_tail: late.shape_factor_tail,
        stalled_s,
        max_dilation: present(s.max_dilation),
        t_peak_dilation_s: dilation.t_peak_s,
        dilation_end: dilation.end,
        min_mean_abs_vx: present(s.min_mean_abs_vx),
        exits_back: Some(s.exits_back_antero + s.exits_back_retro),
        exits_far: Some(s.exits_far_antero + s.exits_far_retro),
        max_leaked_beads: Some(s.max_leaked_beads),
        steps: Some(s.steps),
        retried_steps: Some(s.retried_steps),
        flux_middle_antero_per_s: steady.map(|t| t.flux_middle_antero_per_s),
        flux_middle_retro_per_s: steady.map(|t| t.flux_middle_retro_per_s),
        inflow_antero_per_s: steady.map(|t| t.inflow_antero_per_s),
        inflow_retro_per_s: steady.map(|t| t.inflow_retro_per_s),
        outflow_antero_per_s: steady.map(|t| t.outflow_antero_per_s),
        outflow_retro_per_s: steady.map(|t| t.outflow_retro_per_s),
        central_density_antero_per_um: steady.map(|t| t.central_density_antero_per_um),
        central_density_retro_per_um: steady.map(|t| t.central_density_retro_per_um),
        refused_antero: steady.map(|t| t.refused_antero),
        refused_retro: steady.map(|t| t.refused_retro),
        jam_count: steady.map(|t| t.jam_count),
        jam_mean_lifetime_s: steady.and_then(|t| t.jam_mean_lifetime_s),
        jam_time_fraction: steady.map(|t| t.jam_time_fraction),
        wall_s: present(s.wall_s),
    }
}

/// The `conditions_summary.csv` columns of a point from the rows of its complete runs. The
/// relieved fraction is over the runs that jammed (a run that never slowed down was neither
/// relieved nor not); the relief time statistics over the relieved ones.
pub fn point_conditions(done: &[&RunConditions]) -> PointConditions {
    let jammed: Vec<&&RunConditions> = done.iter().filter(|r| r.jammed == 1).collect();
    let relief: Vec<f64> = jammed.iter().filter_map(|r| r.relief_time_s).collect();
    let MeanStd { mean, std } = mean_std(&relief);
    PointConditions {
        relief: ReliefConditions {
            n: done.len(),
            jammed: Some(jammed.len()),
            relieved_fraction: (!jammed.is_empty())
                .then(|| relief.len() as f64 / jammed.len() as f64),
            relief_time_mean_s: mean,
            relief_time_std_s: std,
        },
        stats: SUMMARY_STATS
            .iter()
            .map(|stat| {
                let xs: Vec<f64> = done.iter().filter_map(|r| (stat.of)(r)).collect();
                mean_std(&xs)
            })
            .collect(),
    }
}

/// Aggregates the complete runs of a sweep directory: writes `conditions.csv`,
/// `conditions_summary.csv`, `aggregate/p{point:03}.csv` and `sweep_summary.json`, each
/// atomically. `wall_s`: the sweep's wall time, recorded in `sweep_summary.json` (null if
/// unknown). Incomplete and failed runs are left out and listed in the report.
pub fn aggregate(
    sweep_dir: &Path,
    plan: &Plan,
    wall_s: Option<f64>,
) -> io::Result<AggregateReport> {
    let mut report = AggregateReport {
        runs: plan.runs.len(),
        ..Default::default()
    };
    let mut summaries: HashMap<usize, Summary> = HashMap::new();
    for run in &plan.runs {
        let dir = sweep_dir.join(&run.dir);
        match run_status(&dir) {
            RunStatus::Complete => {
                summaries.insert(run.index, Summary::read(&dir)?);
                report.complete += 1;
            }
            RunStatus::Failed(msg) => report.failed.push((run.index, run.dir.clone(), msg)),
            RunStatus::Incomplete | RunStatus::Missing => report.missing.push(run.dir.clone()),
        }
    }
    // One pass over the complete runs, point by point, reading each run's timeseries.csv and
    // config.toml once: the per-run statistics of the loaded window (existing run directories
    // need no rerun) and the point's mean time series, aggregate/p{point}.csv.
    fs::create_dir_all(sweep_dir.join(AGGREGATE_DIR))?;
    let mut loaded: HashMap<usize, Option<LoadedOrder>> = HashMap::new();
    let mut late: HashMap<usize, (LateWindow, Option<f64>, DilationCourse)> = HashMap::new();
    for point in &plan.points {
        let mut series = Vec::new();
        for run in plan.runs_of(point.point) {
            if summaries.contains_key(&run.index) {
                let dir = sweep_dir.join(&run.dir);
                let raw = read_series(&dir.join(TIMESERIES_FILE))?;
                let model = run_model(&dir);
                let target = model
                    .as_ref()
                    .map(|m| m.protocol.target_beads(&m.force, &m.axon));
                let window = loaded_order(&raw.header, &raw.rows, target);
                let threshold = model.as_ref().map_or(RELIEF_FRACTION, |m| {
                    RELIEF_FRACTION * 0.5 * (m.force.v_a + m.force.v_r)
                });
                late.insert(
                    run.index,
                    (
                        window.map_or_else(LateWindow::default, |w| {
                            late_window(&raw.header, &raw.rows, w.min_beads, w.t_min_s)
                        }),
                        stalled_time(&raw.header, &raw.rows, threshold),
                        dilation_course(&raw.header, &raw.rows),
                    ),
                );
                loaded.insert(run.index, window);
                let interval = model.map(|m| m.run.sample_interval);
                series.push((run.dir.clone(), on_sampling_grid(raw, interval)));
            }
        }
        let (columns, rows) = aggregate_series(&series)?;
        write_csv(
            &sweep_dir.join(aggregate_file_name(point.point)),
            &EnsembleRow::header(&columns),
            &rows,
        )?;
    }

    // conditions.csv
    let rows: Vec<PointRow<RunConditions>> = plan
        .runs
        .iter()
        .filter_map(|run| {
            let s = summaries.get(&run.index)?;
            let window = loaded.get(&run.index).copied().flatten();
            Some(PointRow {
                point: run.point,
                axes: plan.axis_cells(run.point),
                row: run_conditions(
                    run.replicate,
                    run.seed,
                    s,
                    window,
                    late.get(&run.index).copied().unwrap_or_default(),
                ),
            })
        })
        .collect();
    write_csv(
        &sweep_dir.join(CONDITIONS_FILE),
        &RunConditions::header(&plan.columns),
        &rows,
    )?;

    // conditions_summary.csv
    let points: Vec<PointRow<PointConditions>> = plan
        .points
        .iter()
        .map(|point| {
            let done: Vec<&RunConditions> = rows
                .iter()
                .filter(|r| r.point == point.point)
                .map(|r| &r.row)
                .collect();
            PointRow {
                point: point.point,
                axes: plan.axis_cells(point.point),
                row: point_conditions(&done),
            }
        })
        .collect();
    write_csv(
        &sweep_dir.join(CONDITIONS_SUMMARY_FILE),
        &PointConditions::header(&plan.columns),
        &points,
    )?;

    SweepSummary {
        axes: plan.axes.clone(),
        columns: plan.columns.clone(),
        design: plan.design.clone(),
        failed: report
            .failed
            .iter()
            .map(|(index, dir, message)| FailedRun {
                dir: dir.clone(),
                index: *index,
                message: message.clone(),
            })
            .collect(),
        master_seed: plan.master_seed,
        missing: report.missing.clone(),
        name: plan.name.clone(),
        points: plan.points.len(),
        replicates: plan.replicates,
        runs: plan.runs.len(),
        runs_complete: report.complete,
        runs_failed: report.failed.len(),
        runs_missing: report.missing.len(),
        wall_s,
    }
    .write(sweep_dir)?;
    Ok(report)
}
