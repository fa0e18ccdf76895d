//! Sweeps: replicates × a parameter grid (or a list of points), expanded into a plan of runs, and
//! the aggregation of the finished runs. See docs/sweeps.md.
//!
//! ```text
//! replicates = 10                 # required, ≥ 1
//! master_seed = 1                 # optional (default 1)
//! name = "density"                # optional (default: the file stem)
//! [base]                          # dotted config overrides applied to every run
//! "run.t_max_s" = 30
//! [axes]                          # dotted key → list of values: the full grid, file order,
//! "mitochondria.density_fraction" = [0.3, 0.6, 0.9]   # last axis fastest
//! # or, instead of [axes]: points = [{ "a.b" = 1 }, { "a.b" = 2, "c.d" = true }]
//! ```
//!
//! A sweep directory:
//!
//! ```text
//! plan.json                   the expansion: every run with its point, replicate, seed, overrides, dir
//! sweep.toml                  a copy of the sweep file
//! runs/p{point:03}-r{rep:02}/ one run directory each (complete iff summary.json exists;
//!                             FAILED holds the message of a failed run)
//! conditions.csv              one row per complete run
//! conditions_summary.csv      one row per point: mean and sample std over replicates
//! aggregate/p{point:03}.csv   mean and sample std of every timeseries.csv column over replicates
//! sweep_summary.json          counts, axes, wall time, failed and missing runs
//! ```
//!
//! Seeds: run (point p, replicate r) gets `derive_seed(master_seed, p, r)` with the top bit
//! cleared ([`run_seed`]): config seeds are TOML integers (i64), and a cleared top bit keeps the
//! seed a pure function of (master seed, point, replicate).

use crate::config::{check_key, parse_toml, set_value, Config, ConfigError};
use crate::run_dir::write_atomic;
use axonjam_core::rng::derive_seed;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap};
use std::fs;
use std::io;
use std::path::{Path, PathBuf};
use toml::{Table, Value};

/// The keys a sweep file may hold at the top level.
pub const TOP_LEVEL_KEYS: [&str; 6] = [
    "name",
    "replicates",
    "master_seed",
    "base",
    "axes",
    "points",
];

/// Name of the file that marks a failed run (its content: the message).
pub const FAILED_FILE: &str = "FAILED";
/// The plan of a sweep directory.
pub const PLAN_FILE: &str = "plan.json";

fn err<T>(message: impl Into<String>) -> Result<T, ConfigError> {
    Err(ConfigError::new(message))
}

/// A value on one line, for messages and CSV cells (strings without quotes in CSV cells).
fn show(v: &Value) -> String {
    match v {
        Value::Float(f) => fmt_f64(*f),
        other => {
            let s = other.to_string();
            if s.chars().count() > 80 {
                format!("{}…", s.chars().take(80).collect::<String>())
            } else {
                s
            }
        }
    }
}

/// A float, shortest round-trip form (`0.3`, `30.0`, `1e-19`).
pub fn fmt_f64(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        format!("{x:?}")
    }
}

/// One axis of a grid: a dotted config key and its values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    pub key: String,
    pub values: Vec<Value>,
}

/// Grid, list of points, or neither (replicates of the base only).
#[derive(Clone, Debug, PartialEq)]
pub enum Design {
    /// Only `[base]`: one point.
    Single,
    /// `[axes]`: the full grid, axes in file order, last axis fastest.
    Grid(Vec<Axis>),
    /// `points = [...]`: each a list of dotted overrides (file order).
    Points(Vec<Vec<(String, Value)>>),
}

/// A parsed sweep file.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepSpec {
    pub name: Option<String>,
    pub replicates: usize,
    pub master_seed: u64,
    /// Dotted overrides applied to every run (file order).
    pub base: Vec<(String, Value)>,
    pub design: Design,
}

/// A point of the plan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanPoint {
    pub point: usize,
    /// The point's own overrides (without the base).
    pub overrides: BTreeMap<String, Value>,
    /// The resolved value of every column of [`Plan::columns`] (null when the config has none).
    pub values: Vec<Option<Value>>,
}

/// One run of the plan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlannedRun {
    /// `point · replicates + replicate`.
    pub index: usize,
    pub point: usize,
    pub replicate: usize,
    /// [`run_seed`]`(master_seed, point, replicate)`, set as the run's `seed`.
    pub seed: u64,
    /// Base and point overrides (the point's win), without the seed.
    pub overrides: BTreeMap<String, Value>,
    /// The run directory relative to the sweep directory: `runs/p{point:03}-r{replicate:02}`.
    pub dir: String,
}

/// The expansion of a sweep file: `plan.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    pub name: String,
    pub replicates: usize,
    pub master_seed: u64,
    /// `"grid"`, `"points"` or `"single"`.
    pub design: String,
    /// Grid only: the axes in file order (last fastest).
    pub axes: Vec<Axis>,
    /// The varied keys, one CSV column each: the grid's axes, or every key some point sets
    /// (first appearance order).
    pub columns: Vec<String>,
    pub base: BTreeMap<String, Value>,
    pub points: Vec<PlanPoint>,
    pub runs: Vec<PlannedRun>,
}

/// The seed of run (point, replicate): [`derive_seed`] with the top bit cleared (TOML integers
/// are i64).
pub fn run_seed(master_seed: u64, point: usize, replicate: usize) -> u64 {
    derive_seed(master_seed, point as u64, replicate as u64) & (i64::MAX as u64)
}

/// The run directory name of (point, replicate), relative to the sweep directory.
pub fn run_dir_name(point: usize, replicate: usize) -> String {
    format!("runs/p{point:03}-r{replicate:02}")
}

/// The aggregate file of a point, relative to the sweep directory.
pub fn aggregate_file_name(point: usize) -> String {
    format!("aggregate/p{point:03}.csv")
}

/// Flattens nested tables into dotted keys (`a = { b = 1 }` and `a.b = 1` both give `a.b`).
fn flatten(prefix: &str, table: &Table, out: &mut Vec<(String, Value)>) {
    for (k, v) in table {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            Value::Table(t) => flatten(&key, t, out),
            other => out.push((key, other.clone())),
        }
    }
}

/// File positions of the flattened keys of a spanned table (toml's `Table` sorts its keys).
fn positions(prefix: &str, table: &toml::de::DeTable<'_>, out: &mut HashMap<String, usize>) {
    for (k, v) in table {
        let key = if prefix.is_empty() {
            k.get_ref().to_string()
        } else {
            format!("{prefix}.{}", k.get_ref())
        };
        match v.get_ref() {
            toml::de::DeValue::Table(t) => positions(&key, t, out),
            _ => {
                out.insert(key, k.span().start);
            }
        }
    }
}

/// Sorts flattened entries by their position in the file (unknown positions last, stable).
fn in_file_order(entries: &mut [(String, Value)], pos: &HashMap<String, usize>) {
    entries.sort_by_key(|(k, _)| pos.get(k).copied().unwrap_or(usize::MAX));
}

/// Checks a list of dotted overrides: known keys, no `seed`, no duplicates.
fn check_overrides(context: &str, entries: &[(String, Value)]) -> Result<(), ConfigError> {
    for (i, (key, _)) in entries.iter().enumerate() {
        check_key(key).map_err(|e| ConfigError::new(format!("{context}: {}", e.message())))?;
        if key == "seed" {
            return err(format!(
                "{context}: `seed` cannot be set in a sweep (each run's seed is derived from \
                 master_seed, point and replicate); set master_seed instead"
            ));
        }
        if entries[..i].iter().any(|(k, _)| k == key) {
            return err(format!("{context}: `{key}` is given twice"));
        }
    }
    Ok(())
}

fn as_table<'a>(context: &str, v: &'a Value, example: &str) -> Result<&'a Table, ConfigError> {
    match v {
        Value::Table(t) => Ok(t),
        other => err(format!(
            "{context} = {}: expected a table of dotted config overrides, e.g. {example}",
            show(other)
        )),
    }
}

impl SweepSpec {
    /// Parses a sweep file. Unknown top-level keys, unknown config keys, `seed`, non-list axis
    /// values and ill-typed sweep keys are rejected with one line naming the key. Config values
    /// are checked by [`SweepSpec::expand`].
    pub fn parse(text: &str) -> Result<SweepSpec, ConfigError> {
        let table = parse_toml(text)?;
        let spanned = toml::de::DeTable::parse(text)
            .map_err(|e| ConfigError::new(format!("TOML syntax error: {}", e.message().trim())))?;
        for key in table.keys() {
            if !TOP_LEVEL_KEYS.contains(&key.as_str()) {
                return err(format!(
                    "unknown key `{}` in the sweep file (allowed at the top level: {}; config keys \
                     go in [base], [axes] or points)",
                    key.escape_debug(),
                    TOP_LEVEL_KEYS.join(", ")
                ));
            }
        }
        let replicates = match table.get("replicates") {
            Some(Value::Integer(n)) if *n >= 1 => *n as usize,
            Some(other) => {
                return err(format!(
                    "replicates = {}: expected a positive integer",
                    show(other)
                ))
            }
            None => return err("missing `replicates` (a positive integer, e.g. replicates = 10)"),
        };
        let master_seed = match table.get("master_seed") {
            Some(Value::Integer(n)) if *n >= 0 => *n as u64,
            Some(other) => {
                return err(format!(
                    "master_seed = {}: expected a non-negative integer",
                    show(other)
                ))
            }
            None => 1,
        };
        let name = match table.get("name") {
            Some(Value::String(s)) => Some(s.clone()),
            Some(other) => return err(format!("name = {}: expected a string", show(other))),
            None => None,
        };
        let mut pos = HashMap::new();
        positions("", spanned.get_ref(), &mut pos);
        let mut base = Vec::new();
        if let Some(v) = table.get("base") {
            flatten(
                "",
                as_table("base", v, "[base] \"run.t_max_s\" = 5")?,
                &mut base,
            );
        }
        let base_pos: HashMap<String, usize> = base
            .iter()
            .map(|(k, _)| {
                let p = pos.get(&format!("base.{k}")).copied().unwrap_or(usize::MAX);
                (k.clone(), p)
            })
            .collect();
        in_file_order(&mut base, &base_pos);
        check_overrides("[base]", &base)?;

        let design = match (table.get("axes"), table.get("points")) {
            (Some(_), Some(_)) => {
                return err("give either [axes] (a grid) or points = [...], not both");
            }
            (Some(v), None) => {
                let mut entries = Vec::new();
                let example = "[axes] \"mitochondria.density_fraction\" = [0.3, 0.6]";
                flatten("", as_table("axes", v, example)?, &mut entries);
                let axes_pos: HashMap<String, usize> = entries
                    .iter()
                    .map(|(k, _)| {
                        let p = pos.get(&format!("axes.{k}")).copied().unwrap_or(usize::MAX);
                        (k.clone(), p)
                    })
                    .collect();
                in_file_order(&mut entries, &axes_pos);
                check_overrides("[axes]", &entries)?;
                if entries.is_empty() {
                    return err("[axes] is empty: give at least one key with a list of values");
                }
                let mut axes = Vec::new();
                for (key, value) in entries {
                    match value {
                        Value::Array(values) if !values.is_empty() => {
                            axes.push(Axis { key, values });
                        }
                        Value::Array(_) => {
                            return err(format!("axes.\"{key}\" = []: the list of values is empty"))
                        }
                        other => {
                            return err(format!(
                                "axes.\"{key}\" = {}: expected a list of values, e.g. [{}]",
                                show(&other),
                                show(&other)
                            ))
                        }
                    }
                }
                Design::Grid(axes)
            }
            (None, Some(v)) => {
                let Value::Array(list) = v else {
                    return err(format!(
                        "points = {}: expected a list of tables, e.g. points = [{{ \"run.t_max_s\" = 5 }}]",
                        show(v)
                    ));
                };
                if list.is_empty() {
                    return err("points = []: give at least one point");
                }
                let point_pos = point_positions(spanned.get_ref());
                let mut points = Vec::new();
                for (i, p) in list.iter().enumerate() {
                    let context = format!("points[{i}]");
                    let mut entries = Vec::new();
                    flatten(
                        "",
                        as_table(&context, p, "{ \"run.t_max_s\" = 5 }")?,
                        &mut entries,
                    );
                    if let Some(pp) = point_pos.get(i) {
                        in_file_order(&mut entries, pp);
                    }
                    check_overrides(&context, &entries)?;
                    points.push(entries);
                }
                Design::Points(points)
            }
            (None, None) => Design::Single,
        };
        Ok(SweepSpec {
            name,
            replicates,
            master_seed,
            base,
            design,
        })
    }

    /// Reads and parses a sweep file; errors are prefixed with the path. A missing `name` takes
    /// the file stem.
    pub fn load(path: &Path) -> Result<SweepSpec, ConfigError> {
        let text = fs::read_to_string(path).map_err(|e| {
            ConfigError::new(format!("cannot read sweep file {}: {e}", path.display()))
        })?;
        let mut spec = Self::parse(&text)
            .map_err(|e| ConfigError::new(format!("{}: {}", path.display(), e.message())))?;
        if spec.name.is_none() {
            spec.name = path.file_stem().map(|s| s.to_string_lossy().into_owned());
        }
        Ok(spec)
    }

    /// The points: each a list of dotted overrides (without the base).
    pub fn point_overrides(&self) -> Vec<Vec<(String, Value)>> {
        match &self.design {
            Design::Single => vec![Vec::new()],
            Design::Points(points) => points.clone(),
            Design::Grid(axes) => {
                let mut points: Vec<Vec<(String, Value)>> = vec![Vec::new()];
                for axis in axes {
                    let mut next = Vec::with_capacity(points.len() * axis.values.len());
                    for p in &points {
                        for v in &axis.values {
                            let mut q = p.clone();
                            q.push((axis.key.clone(), v.clone()));
                            next.push(q);
                        }
                    }
                    points = next;
                }
                points
            }
        }
    }

    /// Expands into the plan, validating every run's configuration (types, ranges, stability) as
    /// `axonjam run` would. Errors name the point and the key.
    pub fn expand(&self) -> Result<Plan, ConfigError> {
        let points = self.point_overrides();
        let columns: Vec<String> = match &self.design {
            Design::Single => Vec::new(),
            Design::Grid(axes) => axes.iter().map(|a| a.key.clone()).collect(),
            Design::Points(points) => {
                let mut cols: Vec<String> = Vec::new();
                for p in points {
                    for (k, _) in p {
                        if !cols.contains(k) {
                            cols.push(k.clone());
                        }
                    }
                }
                cols
            }
        };
        let base: BTreeMap<String, Value> = self.base.iter().cloned().collect();
        let mut plan_points = Vec::new();
        let mut runs = Vec::new();
        for (p, own) in points.iter().enumerate() {
            let mut overrides = base.clone();
            for (k, v) in own {
                overrides.insert(k.clone(), v.clone());
            }
            let describe = || {
                own.iter()
                    .map(|(k, v)| format!("{k} = {}", show(v)))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let mut values = Vec::new();
            for r in 0..self.replicates {
                let run = PlannedRun {
                    index: p * self.replicates + r,
                    point: p,
                    replicate: r,
                    seed: run_seed(self.master_seed, p, r),
                    overrides: overrides.clone(),
                    dir: run_dir_name(p, r),
                };
                let config = run_config(&run).and_then(|c| c.to_model().map(|_| c));
                let config = config.map_err(|e| {
                    let what = describe();
                    if what.is_empty() {
                        ConfigError::new(e.message())
                    } else {
                        ConfigError::new(format!("point {p} ({what}): {}", e.message()))
                    }
                })?;
                if r == 0 {
                    values = resolved_values(&config, &columns);
                }
                runs.push(run);
            }
            plan_points.push(PlanPoint {
                point: p,
                overrides: own.iter().cloned().collect(),
                values,
            });
        }
        let (design, axes) = match &self.design {
            Design::Single => ("single", Vec::new()),
            Design::Grid(axes) => ("grid", axes.clone()),
            Design::Points(_) => ("points", Vec::new()),
        };
        Ok(Plan {
            name: self.name.clone().unwrap_or_else(|| "sweep".into()),
            replicates: self.replicates,
            master_seed: self.master_seed,
            design: design.into(),
            axes,
            columns,
            base,
            points: plan_points,
            runs,
        })
    }
}

/// File positions of each point's keys (`points = [{...}, ...]`).
fn point_positions(doc: &toml::de::DeTable<'_>) -> Vec<HashMap<String, usize>> {
    let mut out = Vec::new();
    for (k, v) in doc {
        if k.get_ref() != "points" {
            continue;
        }
        if let toml::de::DeValue::Array(list) = v.get_ref() {
            for item in list {
                let mut pos = HashMap::new();
                if let toml::de::DeValue::Table(t) = item.get_ref() {
                    positions("", t, &mut pos);
                }
                out.push(pos);
            }
        }
    }
    out
}

/// The configuration of one run: its overrides and its seed on the embedded default.
pub fn run_config(run: &PlannedRun) -> Result<Config, ConfigError> {
    let mut table = Table::new();
    for (k, v) in &run.overrides {
        set_value(&mut table, k, v.clone())?;
    }
    set_value(&mut table, "seed", Value::Integer(run.seed as i64))?;
    Config::from_table(&table)
}

/// The resolved value of each dotted key in a configuration.
fn resolved_values(config: &Config, columns: &[String]) -> Vec<Option<Value>> {
    let table = config.to_table();
    columns
        .iter()
        .map(|key| match key.split_once('.') {
            Some((section, name)) => table
                .get(section)
                .and_then(Value::as_table)
                .and_then(|t| t.get(name))
                .cloned(),
            None => table.get(key).cloned(),
        })
        .collect()
}

impl Plan {
    /// `plan.json` text.
    pub fn to_json(&self) -> String {
        // Plain maps, numbers and strings: serialising cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_default() + "\n"
    }

    /// Reads `plan.json` of a sweep directory.
    pub fn load(sweep_dir: &Path) -> io::Result<Plan> {
        let path = sweep_dir.join(PLAN_FILE);
        let text = fs::read_to_string(&path)?;
        serde_json::from_str(&text).map_err(|e| {
            io::Error::new(
                io::ErrorKind::InvalidData,
                format!("{}: {e}", path.display()),
            )
        })
    }

    /// Writes `plan.json` atomically.
    pub fn write(&self, sweep_dir: &Path) -> io::Result<()> {
        fs::create_dir_all(sweep_dir)?;
        write_atomic(&sweep_dir.join(PLAN_FILE), self.to_json().as_bytes())
    }

    /// `None` if `other` expands to the same runs (index, point, replicate, seed, overrides,
    /// dir); otherwise the first difference, in words.
    pub fn expansion_difference(&self, other: &Plan) -> Option<String> {
        if self.runs.len() != other.runs.len() {
            return Some(format!(
                "{} runs ({} points × {} replicates) against {} ({} × {})",
                self.runs.len(),
                self.points.len(),
                self.replicates,
                other.runs.len(),
                other.points.len(),
                other.replicates
            ));
        }
        let json = |r: &PlannedRun| serde_json::to_value(r).unwrap_or_default();
        for (a, b) in self.runs.iter().zip(&other.runs) {
            if json(a) != json(b) {
                let what = if a.seed != b.seed {
                    format!("seed {} against {}", a.seed, b.seed)
                } else if a.overrides != b.overrides {
                    format!(
                        "overrides {} against {}",
                        overrides_text(&a.overrides),
                        overrides_text(&b.overrides)
                    )
                } else {
                    "point, replicate or directory".to_string()
                };
                return Some(format!("run {} ({}): {what}", a.index, a.dir));
            }
        }
        None
    }

    /// The runs of a point.
    pub fn runs_of(&self, point: usize) -> impl Iterator<Item = &PlannedRun> {
        self.runs.iter().filter(move |r| r.point == point)
    }
}

fn overrides_text(o: &BTreeMap<String, Value>) -> String {
    let items: Vec<String> = o
        .iter()
        .map(|(k, v)| format!("{k} = {}", show(v)))
        .collect();
    format!("{{{}}}", items.join(", "))
}

// ---------------------------------------------------------------------------------------------
// Run status
// ---------------------------------------------------------------------------------------------

/// The state of a run directory.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum RunStatus {
    /// `summary.json` exists.
    Complete,
    /// No `summary.json`, a `FAILED` file (its message).
    Failed(String),
    /// The directory exists without `summary.json` or `FAILED` (killed, or still running).
    Incomplete,
    /// No directory.
    Missing,
}

/// The state of the run directory `dir`.
pub fn run_status(dir: &Path) -> RunStatus {
    if dir.join("summary.json").is_file() {
        RunStatus::Complete
    } else if let Ok(msg) = fs::read_to_string(dir.join(FAILED_FILE)) {
        RunStatus::Failed(msg.trim().to_string())
    } else if dir.exists() {
        RunStatus::Incomplete
    } else {
        RunStatus::Missing
    }
}

/// Records a failed run: `dir/FAILED` holding the (one-line) message.
pub fn record_failure(dir: &Path, message: &str) -> io::Result<()> {
    fs::create_dir_all(dir)?;
    let line = message.replace(['\n', '\r'], " ");
    write_atomic(&dir.join(FAILED_FILE), format!("{line}\n").as_bytes())
}

// ---------------------------------------------------------------------------------------------
// Aggregation
// ---------------------------------------------------------------------------------------------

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

/// Columns of `conditions.csv` after `point` and the axis columns, `replicate` and `seed`.
/// `target_beads` and the `*_loaded` columns are computed at aggregation time from the run's
/// `config.toml` and `timeseries.csv` ([`loaded_order`]); the others come from `summary.json`.
pub const CONDITION_COLUMNS: [&str; 16] = [
    "relief_time_s",
    "relieved",
    "min_nematic_order",
    "t_min_nematic_order_s",
    "shape_factor_at_min_nematic",
    "target_beads",
    "loaded_min_beads",
    "min_nematic_order_loaded",
    "t_min_nematic_order_loaded_s",
    "shape_factor_at_min_nematic_loaded",
    "max_dilation",
    "min_mean_abs_vx",
    "exits_back",
    "exits_far",
    "steps",
    "wall_s",
];

/// The columns of `conditions_summary.csv` that are not varied keys, in file order: `point`, then
/// (after the axis columns) `n`, the relief statistics and `<stat>_mean`, `<stat>_std` for every
/// [`SUMMARY_STATS`]. Readers (the claims report, the plots) use this list to tell axis columns
/// from statistics.
pub fn summary_stat_columns() -> Vec<String> {
    let mut cols: Vec<String> = [
        "point",
        "n",
        "relieved_fraction",
        "relief_time_mean_s",
        "relief_time_std_s",
    ]
    .map(String::from)
    .to_vec();
    for s in SUMMARY_STATS {
        cols.push(format!("{s}_mean"));
        cols.push(format!("{s}_std"));
    }
    cols
}

/// Statistics of `conditions_summary.csv`, each as `<name>_mean`, `<name>_std` (over the complete
/// replicates that have a value).
pub const SUMMARY_STATS: [&str; 5] = [
    "min_nematic_order",
    "min_nematic_order_loaded",
    "shape_factor_at_min_nematic",
    "shape_factor_at_min_nematic_loaded",
    "max_dilation",
];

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
fn run_model(run_dir: &Path) -> Option<axonjam_core::model::Model> {
    let config = Config::load::<&str>(&run_dir.join("config.toml"), &[]).ok()?;
    config.to_model().ok()
}

/// Columns of timeseries.csv that are averages over the beads present: undefined when the axon
/// is empty (`n_beads` = 0, e.g. the last sample of a run that ended because every bead left,
/// which the run writes with zeros). The ensemble mean leaves such samples out instead of
/// averaging a zero speed or order in.
pub const PER_BEAD_COLUMNS: [&str; 7] = [
    "mean_abs_vx",
    "mean_speed",
    "nematic_order",
    "shape_factor",
    "mean_chain_length",
    "mean_abs_vx_antero",
    "mean_abs_vx_retro",
];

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
    let (ct, cn, cs) = (col("t_s")?, col("n_beads")?, col("nematic_order")?);
    let csf = col("shape_factor");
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

fn invalid(message: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidData, message)
}

fn csv_err(path: &Path, e: csv::Error) -> io::Error {
    invalid(format!("{}: {e}", path.display()))
}

/// Mean and sample standard deviation (n − 1); the mean is `None` without values, the std
/// `None` with fewer than two.
pub fn mean_std(xs: &[f64]) -> (Option<f64>, Option<f64>) {
    if xs.is_empty() {
        return (None, None);
    }
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    if xs.len() < 2 {
        return (Some(mean), None);
    }
    let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0);
    (Some(mean), Some(var.sqrt()))
}

fn cell(x: Option<f64>) -> String {
    x.map(fmt_f64).unwrap_or_default()
}

fn value_cell(v: &Option<Value>) -> String {
    match v {
        None => String::new(),
        Some(Value::String(s)) => s.clone(),
        Some(other) => show(other),
    }
}

/// A number field of summary.json (`None` if absent or null).
fn num(summary: &serde_json::Value, key: &str) -> Option<f64> {
    summary.get(key).and_then(serde_json::Value::as_f64)
}

fn int(summary: &serde_json::Value, key: &str) -> Option<u64> {
    summary.get(key).and_then(serde_json::Value::as_u64)
}

fn sum_ints(summary: &serde_json::Value, keys: &[&str]) -> Option<u64> {
    keys.iter().map(|k| int(summary, k)).sum()
}

fn read_summary(path: &Path) -> io::Result<serde_json::Value> {
    let text = fs::read_to_string(path)
        .map_err(|e| io::Error::new(e.kind(), format!("{}: {e}", path.display())))?;
    serde_json::from_str(&text).map_err(|e| invalid(format!("{}: {e}", path.display())))
}

fn write_csv(path: &Path, header: &[String], rows: &[Vec<String>]) -> io::Result<()> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header).map_err(|e| csv_err(path, e))?;
    for row in rows {
        w.write_record(row).map_err(|e| csv_err(path, e))?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| invalid(format!("{}: {e}", path.display())))?;
    write_atomic(path, &bytes)
}

/// A replicate's time series: header and rows of numbers (`None` where a cell is not a number).
struct Series {
    header: Vec<String>,
    rows: Vec<Vec<Option<f64>>>,
}

fn read_series(path: &Path) -> io::Result<Series> {
    let mut r = csv::Reader::from_path(path).map_err(|e| csv_err(path, e))?;
    let header: Vec<String> = r
        .headers()
        .map_err(|e| csv_err(path, e))?
        .iter()
        .map(str::to_string)
        .collect();
    if header.first().map(String::as_str) != Some("t_s") {
        return Err(invalid(format!(
            "{}: the first column is not t_s",
            path.display()
        )));
    }
    let mut rows = Vec::new();
    for rec in r.records() {
        let rec = rec.map_err(|e| csv_err(path, e))?;
        rows.push(rec.iter().map(|c| c.trim().parse::<f64>().ok()).collect());
    }
    Ok(Series { header, rows })
}

/// Mean ± sample std of every numeric column over the replicates, on the union of their sample
/// times; `n` = the replicates with a sample at that time (a run that ended early contributes
/// nothing after its end). The [`PER_BEAD_COLUMNS`] skip samples with `n_beads` = 0.
fn aggregate_series(series: &[(String, Series)]) -> io::Result<(Vec<String>, Vec<Vec<String>>)> {
    let Some((first_dir, first)) = series.first() else {
        return Ok((vec!["t_s".into(), "n".into()], Vec::new()));
    };
    for (dir, s) in series {
        if s.header != first.header {
            return Err(invalid(format!(
                "{dir}/timeseries.csv: its columns differ from those of {first_dir}/timeseries.csv"
            )));
        }
    }
    let ncol = first.header.len();
    // Numeric columns: every cell of every replicate parses (t_s must).
    let numeric: Vec<usize> = (1..ncol)
        .filter(|&c| {
            series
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
    let mut header = vec!["t_s".to_string(), "n".to_string()];
    for &c in &numeric {
        header.push(format!("{}_mean", first.header[c]));
        header.push(format!("{}_std", first.header[c]));
    }
    let n_beads = first.header.iter().position(|h| h == "n_beads");
    let per_bead: Vec<bool> = first
        .header
        .iter()
        .map(|h| PER_BEAD_COLUMNS.contains(&h.as_str()))
        .collect();
    let mut rows = Vec::with_capacity(times.len());
    for t in times {
        let present: Vec<&Vec<Option<f64>>> = series
            .iter()
            .zip(&index)
            .filter_map(|((_, s), map)| map.get(&t.to_bits()).map(|&i| &s.rows[i]))
            .collect();
        let mut row = vec![fmt_f64(t), present.len().to_string()];
        for &c in &numeric {
            let xs: Vec<f64> = present
                .iter()
                .filter(|r| !per_bead[c] || n_beads.and_then(|nb| r[nb]) != Some(0.0))
                .filter_map(|r| r[c])
                .collect();
            let (m, s) = mean_std(&xs);
            row.push(cell(m));
            row.push(cell(s));
        }
        rows.push(row);
    }
    Ok((header, rows))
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
    let mut summaries: HashMap<usize, serde_json::Value> = HashMap::new();
    for run in &plan.runs {
        let dir = sweep_dir.join(&run.dir);
        match run_status(&dir) {
            RunStatus::Complete => {
                summaries.insert(run.index, read_summary(&dir.join("summary.json"))?);
                report.complete += 1;
            }
            RunStatus::Failed(msg) => report.failed.push((run.index, run.dir.clone(), msg)),
            RunStatus::Incomplete | RunStatus::Missing => report.missing.push(run.dir.clone()),
        }
    }
    // One pass over the complete runs, point by point, reading each run's timeseries.csv and
    // config.toml once: the per-run statistics of the loaded window (existing run directories
    // need no rerun) and the point's mean time series, aggregate/p{point}.csv.
    fs::create_dir_all(sweep_dir.join("aggregate"))?;
    let mut loaded: HashMap<usize, Option<LoadedOrder>> = HashMap::new();
    for point in &plan.points {
        let mut series = Vec::new();
        for run in plan.runs_of(point.point) {
            if summaries.contains_key(&run.index) {
                let dir = sweep_dir.join(&run.dir);
                let raw = read_series(&dir.join("timeseries.csv"))?;
                let model = run_model(&dir);
                let target = model
                    .as_ref()
                    .map(|m| m.protocol.target_beads(&m.force, &m.axon));
                loaded.insert(run.index, loaded_order(&raw.header, &raw.rows, target));
                let interval = model.map(|m| m.run.sample_interval);
                series.push((run.dir.clone(), on_sampling_grid(raw, interval)));
            }
        }
        let (header, rows) = aggregate_series(&series)?;
        write_csv(
            &sweep_dir.join(aggregate_file_name(point.point)),
            &header,
            &rows,
        )?;
    }
    let loaded_stat = |index: usize, key: &str| -> Option<f64> {
        let l = loaded.get(&index).copied().flatten()?;
        match key {
            "min_nematic_order_loaded" => l.min_nematic_order,
            "t_min_nematic_order_loaded_s" => l.t_min_s,
            "shape_factor_at_min_nematic_loaded" => l.shape_factor_at_min,
            _ => None,
        }
    };
    // A statistic of a run: from the loaded window or from summary.json.
    let stat = |index: usize, s: &serde_json::Value, key: &str| -> Option<f64> {
        if key.contains("_loaded") {
            loaded_stat(index, key)
        } else {
            num(s, key)
        }
    };
    let values_of = |p: usize| -> Vec<String> {
        plan.points
            .get(p)
            .map(|pt| pt.values.iter().map(value_cell).collect())
            .unwrap_or_else(|| vec![String::new(); plan.columns.len()])
    };

    // conditions.csv
    let mut header: Vec<String> = vec!["point".into()];
    header.extend(plan.columns.iter().cloned());
    header.push("replicate".into());
    header.push("seed".into());
    header.extend(CONDITION_COLUMNS.iter().map(|c| c.to_string()));
    let mut rows = Vec::new();
    for run in &plan.runs {
        let Some(s) = summaries.get(&run.index) else {
            continue;
        };
        let relief = num(s, "relief_time_s");
        let mut row = vec![run.point.to_string()];
        row.extend(values_of(run.point));
        row.push(run.replicate.to_string());
        row.push(run.seed.to_string());
        row.push(cell(relief));
        row.push(if relief.is_some() { "1" } else { "0" }.into());
        for key in [
            "min_nematic_order",
            "t_min_nematic_order_s",
            "shape_factor_at_min_nematic",
        ] {
            row.push(cell(num(s, key)));
        }
        let window = loaded.get(&run.index).copied().flatten();
        row.push(
            window
                .map(|l| l.target_beads.to_string())
                .unwrap_or_default(),
        );
        row.push(cell(window.map(|l| l.min_beads)));
        for key in [
            "min_nematic_order_loaded",
            "t_min_nematic_order_loaded_s",
            "shape_factor_at_min_nematic_loaded",
        ] {
            row.push(cell(loaded_stat(run.index, key)));
        }
        for key in ["max_dilation", "min_mean_abs_vx"] {
            row.push(cell(num(s, key)));
        }
        let ints = [
            sum_ints(s, &["exits_back_antero", "exits_back_retro"]),
            sum_ints(s, &["exits_far_antero", "exits_far_retro"]),
            int(s, "steps"),
        ];
        row.extend(
            ints.iter()
                .map(|x| x.map(|v| v.to_string()).unwrap_or_default()),
        );
        row.push(cell(num(s, "wall_s")));
        rows.push(row);
    }
    write_csv(&sweep_dir.join("conditions.csv"), &header, &rows)?;

    // conditions_summary.csv
    let mut header: Vec<String> = vec!["point".into()];
    header.extend(plan.columns.iter().cloned());
    header.extend(summary_stat_columns().into_iter().skip(1));
    let mut rows = Vec::new();
    for point in &plan.points {
        let done: Vec<(usize, &serde_json::Value)> = plan
            .runs_of(point.point)
            .filter_map(|r| summaries.get(&r.index).map(|s| (r.index, s)))
            .collect();
        let relief: Vec<f64> = done
            .iter()
            .filter_map(|(_, s)| num(s, "relief_time_s"))
            .collect();
        let mut row = vec![point.point.to_string()];
        row.extend(values_of(point.point));
        row.push(done.len().to_string());
        row.push(if done.is_empty() {
            String::new()
        } else {
            fmt_f64(relief.len() as f64 / done.len() as f64)
        });
        let (m, s) = mean_std(&relief);
        row.push(cell(m));
        row.push(cell(s));
        for key in SUMMARY_STATS {
            let xs: Vec<f64> = done.iter().filter_map(|(i, s)| stat(*i, s, key)).collect();
            let (m, s) = mean_std(&xs);
            row.push(cell(m));
            row.push(cell(s));
        }
        rows.push(row);
    }
    write_csv(&sweep_dir.join("conditions_summary.csv"), &header, &rows)?;

    // sweep_summary.json
    let failed: Vec<serde_json::Value> = report
        .failed
        .iter()
        .map(|(i, dir, msg)| serde_json::json!({"index": i, "dir": dir, "message": msg}))
        .collect();
    let summary = serde_json::json!({
        "name": plan.name,
        "design": plan.design,
        "points": plan.points.len(),
        "replicates": plan.replicates,
        "runs": plan.runs.len(),
        "master_seed": plan.master_seed,
        "columns": plan.columns,
        "axes": plan.axes,
        "wall_s": wall_s,
        "runs_complete": report.complete,
        "runs_failed": report.failed.len(),
        "runs_missing": report.missing.len(),
        "failed": failed,
        "missing": report.missing,
    });
    let text = serde_json::to_string_pretty(&summary).map_err(io::Error::other)? + "\n";
    write_atomic(&sweep_dir.join("sweep_summary.json"), text.as_bytes())?;
    Ok(report)
}

/// The default sweep directory of a sweep file: `sweeps/<file stem>`.
pub fn default_sweep_dir(sweep_file: &Path) -> PathBuf {
    let stem = sweep_file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "sweep".into());
    PathBuf::from("sweeps").join(stem)
}
