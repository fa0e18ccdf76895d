//! Sweeps: replicates × a parameter grid (or a list of points), expanded into a plan of runs, and
//! the layout of a sweep directory (the aggregation of its finished runs is
//! `axonjam_analysis::sweep`). See docs/sweeps.md.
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
//!                             (and the extra replicates of some points, `replicates_at`)
//! sweep.toml                  a copy of the sweep file
//! axonjam.lock                the lock of the running sweep (crate::lock)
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
use crate::results::{fmt_f64, SUMMARY_FILE};
use crate::run_dir::{read_json, write_atomic};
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

/// The most runs (points × replicates) a sweep file may ask for: a larger grid is refused when
/// the file is read, before anything is expanded. (The paper's figures take 1,120 runs in all.)
pub const MAX_RUNS: usize = 100_000;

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
    /// Its position in [`Plan::runs`]: `point · replicates + replicate` for the base runs (the
    /// extra ones of [`Plan::replicates_at`] follow).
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
    /// The points with more replicates than `replicates` (point → its replicate count), added
    /// to a sweep directory by `axonjam reproduce --adaptive` ([`Plan::with_replicates_at`]);
    /// their extra runs follow the others in `runs`. Absent from plan.json when empty.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub replicates_at: BTreeMap<usize, usize>,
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

/// The directory of the points' mean time series, relative to the sweep directory.
pub const AGGREGATE_DIR: &str = "aggregate";

/// The aggregate file of a point, relative to the sweep directory.
pub fn aggregate_file_name(point: usize) -> String {
    format!("{AGGREGATE_DIR}/p{point:03}.csv")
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
        check_size(&design, replicates)?;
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
            replicates_at: BTreeMap::new(),
        })
    }
}

/// Refuses a sweep of more than [`MAX_RUNS`] runs (counted without overflow).
fn check_size(design: &Design, replicates: usize) -> Result<(), ConfigError> {
    let (points, what) = match design {
        Design::Single => (Some(1), "1 point".to_string()),
        Design::Points(p) => (Some(p.len()), format!("{} points", p.len())),
        Design::Grid(axes) => {
            let lengths: Vec<String> = axes.iter().map(|a| a.values.len().to_string()).collect();
            let points = axes
                .iter()
                .try_fold(1usize, |n, a| n.checked_mul(a.values.len()));
            (points, format!("a grid of {} points", lengths.join(" × ")))
        }
    };
    match points.and_then(|p| p.checked_mul(replicates)) {
        Some(runs) if runs <= MAX_RUNS => Ok(()),
        runs => {
            let runs = runs.map_or_else(|| "too many".to_string(), |r| r.to_string());
            err(format!(
                "the sweep asks for {runs} runs ({what} × replicates = {replicates}), more than \
                 the {MAX_RUNS} allowed; split it into several sweep files"
            ))
        }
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
        read_json(&sweep_dir.join(PLAN_FILE))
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

    /// The replicate count of a point: `replicates`, or more where [`Plan::replicates_at`] says.
    pub fn replicates_of(&self, point: usize) -> usize {
        self.replicates_at
            .get(&point)
            .copied()
            .unwrap_or(self.replicates)
            .max(self.replicates)
    }

    /// The plan without its extra replicates: what the sweep file expands to.
    pub fn base(&self) -> Plan {
        let mut plan = self.clone();
        plan.replicates_at.clear();
        plan.runs.retain(|r| r.replicate < plan.replicates);
        plan
    }

    /// The plan with at least `at[point]` replicates at each listed point (counts at or below
    /// the current ones, and unknown points, change nothing). Replicate r of point p is the run
    /// it would be in a sweep of more replicates: seed [`run_seed`]`(master_seed, p, r)`,
    /// directory [`run_dir_name`]`(p, r)`, whenever it is added. The extra runs follow the base
    /// runs ordered by (point, replicate); `index` is the position in `runs`.
    pub fn with_replicates_at(&self, at: &BTreeMap<usize, usize>) -> Plan {
        let mut plan = self.base();
        let mut counts = self.replicates_at.clone();
        for (&p, &n) in at {
            if p < plan.points.len() && n > self.replicates_of(p) {
                counts.insert(p, n);
            }
        }
        counts.retain(|&p, n| p < plan.points.len() && *n > plan.replicates);
        for (&p, &n) in &counts {
            let Some(overrides) = plan.runs_of(p).next().map(|r| r.overrides.clone()) else {
                continue;
            };
            for r in plan.replicates..n {
                plan.runs.push(PlannedRun {
                    index: plan.runs.len(),
                    point: p,
                    replicate: r,
                    seed: run_seed(plan.master_seed, p, r),
                    overrides: overrides.clone(),
                    dir: run_dir_name(p, r),
                });
            }
        }
        plan.replicates_at = counts;
        plan
    }

    /// The runs of a point.
    pub fn runs_of(&self, point: usize) -> impl Iterator<Item = &PlannedRun> {
        self.runs.iter().filter(move |r| r.point == point)
    }

    /// The cells of a point's [`Plan::columns`] in the results files: numbers in shortest form,
    /// strings without quotes, empty where the configuration has no such key (or no such point).
    pub fn axis_cells(&self, point: usize) -> Vec<String> {
        let cell = |v: &Option<Value>| match v {
            None => String::new(),
            Some(Value::String(s)) => s.clone(),
            Some(other) => show(other),
        };
        self.points
            .get(point)
            .map(|pt| pt.values.iter().map(cell).collect())
            .unwrap_or_else(|| vec![String::new(); self.columns.len()])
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
    if dir.join(SUMMARY_FILE).is_file() {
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

/// The default sweep directory of a sweep file: `sweeps/<file stem>`.
pub fn default_sweep_dir(sweep_file: &Path) -> PathBuf {
    let stem = sweep_file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "sweep".into());
    PathBuf::from("sweeps").join(stem)
}
