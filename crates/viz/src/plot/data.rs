//! Reading a sweep directory (docs/sweeps.md): `conditions.csv` (one row per run),
//! `conditions_summary.csv` (one row per point) and `aggregate/pPPP.csv` (mean and std time
//! series per point). Only these three are needed to draw every figure.

use super::PlotError;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Density φ/φmax.
pub const DENSITY: &str = "mitochondria.density_fraction";
/// Beads per mitochondrion N_chain.
pub const CHAIN: &str = "mitochondria.beads_per_mitochondrion";
/// Chain bending rigidity k_b,mito [N·m²].
pub const STIFFNESS: &str = "mitochondria.bending_rigidity_n_m2";
/// Fission rate [1/s].
pub const FISSION: &str = "lifecycle.fission_rate_per_s";
/// Fusion rate [1/s].
pub const FUSION: &str = "lifecycle.fusion_rate_per_s";

/// One CSV table: header and rows of cells (empty cell = no value).
#[derive(Clone, Debug, Default)]
pub struct Table {
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl Table {
    pub fn read(path: &Path) -> Result<Table, PlotError> {
        let mut r = csv::ReaderBuilder::new()
            .has_headers(true)
            .from_path(path)
            .map_err(|e| PlotError::new(format!("{}: {e}", path.display())))?;
        let header = r
            .headers()
            .map_err(|e| PlotError::new(format!("{}: {e}", path.display())))?
            .iter()
            .map(str::to_string)
            .collect();
        let mut rows = Vec::new();
        for rec in r.records() {
            let rec = rec.map_err(|e| PlotError::new(format!("{}: {e}", path.display())))?;
            rows.push(rec.iter().map(str::to_string).collect());
        }
        Ok(Table { header, rows })
    }

    pub fn col(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// The cell of `row` in column `name` as a number (None if empty, absent or not a number).
    pub fn num(&self, row: usize, name: &str) -> Option<f64> {
        let c = self.col(name)?;
        self.rows[row].get(c)?.trim().parse().ok()
    }

    /// The whole column `name` as numbers.
    pub fn column(&self, name: &str) -> Option<Vec<Option<f64>>> {
        let c = self.col(name)?;
        Some(
            self.rows
                .iter()
                .map(|r| r.get(c).and_then(|s| s.trim().parse().ok()))
                .collect(),
        )
    }
}

/// A time series with ±1 std: (t, mean, std) for the samples where the mean has a value.
#[derive(Clone, Debug, Default)]
pub struct Band {
    pub t: Vec<f64>,
    pub mean: Vec<f64>,
    pub std: Vec<f64>,
}

/// One point (condition) of a sweep.
#[derive(Clone, Debug)]
pub struct Point {
    pub index: usize,
    /// The varied keys and their values in this point (numbers; text values such as
    /// `protocol.exit = "far"` are kept in `labels`).
    pub values: BTreeMap<String, f64>,
    pub labels: BTreeMap<String, String>,
    /// Replicates complete.
    pub n: usize,
    pub relieved_fraction: Option<f64>,
    pub relief_mean: Option<f64>,
    pub relief_std: Option<f64>,
    pub min_nematic_mean: Option<f64>,
    pub min_nematic_std: Option<f64>,
    /// Minimum Sₓ over the loaded window (n_beads ≥ N/2; `min_nematic_order_loaded`), if the
    /// sweep has the column.
    pub min_nematic_loaded_mean: Option<f64>,
    pub min_nematic_loaded_std: Option<f64>,
    pub sf_at_min_mean: Option<f64>,
    pub sf_at_min_std: Option<f64>,
    pub max_dilation_mean: Option<f64>,
    pub max_dilation_std: Option<f64>,
    /// Per-replicate relief times (None: never relieved).
    pub relief_times: Vec<Option<f64>>,
    /// Per-replicate times of minimum nematic order.
    pub t_min_nematic: Vec<f64>,
}

impl Point {
    /// The value of key `axis` (NaN if this point does not set it).
    pub fn value(&self, axis: &str) -> f64 {
        self.values.get(axis).copied().unwrap_or(f64::NAN)
    }

    /// Mean time of minimum nematic order over replicates.
    pub fn t_min_nematic_mean(&self) -> Option<f64> {
        if self.t_min_nematic.is_empty() {
            None
        } else {
            Some(self.t_min_nematic.iter().sum::<f64>() / self.t_min_nematic.len() as f64)
        }
    }
}

/// A sweep directory, read.
#[derive(Clone, Debug)]
pub struct Sweep {
    pub dir: PathBuf,
    /// The varied keys (the axis columns of `conditions_summary.csv`), in file order.
    pub axes: Vec<String>,
    pub points: Vec<Point>,
}

impl Sweep {
    /// True if `dir` looks like a sweep directory (has `conditions_summary.csv`).
    pub fn is_sweep_dir(dir: &Path) -> bool {
        dir.join("conditions_summary.csv").is_file()
    }

    /// Reads `conditions_summary.csv` and `conditions.csv` of `dir`.
    pub fn load(dir: &Path) -> Result<Sweep, PlotError> {
        let summary = Table::read(&dir.join("conditions_summary.csv"))?;
        let conditions = Table::read(&dir.join("conditions.csv"))?;
        let fixed = axonjam_io::sweep::summary_stat_columns();
        let axes: Vec<String> = summary
            .header
            .iter()
            .filter(|h| !fixed.contains(h))
            .cloned()
            .collect();
        let mut points = Vec::new();
        for (r, row) in summary.rows.iter().enumerate() {
            let index = summary
                .num(r, "point")
                .ok_or_else(|| PlotError::new(format!("{}: row {r} has no point", dir.display())))?
                as usize;
            let mut values = BTreeMap::new();
            let mut labels = BTreeMap::new();
            for a in &axes {
                let cell = row[summary.col(a).unwrap()].trim().to_string();
                if let Ok(v) = cell.parse::<f64>() {
                    values.insert(a.clone(), v);
                } else if cell == "true" || cell == "false" {
                    values.insert(a.clone(), if cell == "true" { 1.0 } else { 0.0 });
                }
                labels.insert(a.clone(), cell);
            }
            let mut relief_times = Vec::new();
            let mut t_min_nematic = Vec::new();
            for cr in 0..conditions.rows.len() {
                if conditions.num(cr, "point").map(|p| p as usize) == Some(index) {
                    relief_times.push(conditions.num(cr, "relief_time_s"));
                    if let Some(t) = conditions.num(cr, "t_min_nematic_order_s") {
                        t_min_nematic.push(t);
                    }
                }
            }
            points.push(Point {
                index,
                values,
                labels,
                n: summary.num(r, "n").unwrap_or(0.0) as usize,
                relieved_fraction: summary.num(r, "relieved_fraction"),
                relief_mean: summary.num(r, "relief_time_mean_s"),
                relief_std: summary.num(r, "relief_time_std_s"),
                min_nematic_mean: summary.num(r, "min_nematic_order_mean"),
                min_nematic_std: summary.num(r, "min_nematic_order_std"),
                min_nematic_loaded_mean: summary.num(r, "min_nematic_order_loaded_mean"),
                min_nematic_loaded_std: summary.num(r, "min_nematic_order_loaded_std"),
                sf_at_min_mean: summary.num(r, "shape_factor_at_min_nematic_mean"),
                sf_at_min_std: summary.num(r, "shape_factor_at_min_nematic_std"),
                max_dilation_mean: summary.num(r, "max_dilation_mean"),
                max_dilation_std: summary.num(r, "max_dilation_std"),
                relief_times,
                t_min_nematic,
            });
        }
        Ok(Sweep {
            dir: dir.to_path_buf(),
            axes,
            points,
        })
    }

    /// The axes that take more than one value (the ones a figure can be told apart by).
    pub fn varied_axes(&self) -> Vec<String> {
        self.axes
            .iter()
            .filter(|a| self.values(a).len() > 1)
            .cloned()
            .collect()
    }

    pub fn has_axis(&self, axis: &str) -> bool {
        self.axes.iter().any(|a| a == axis)
    }

    /// The distinct values of `axis`, ascending.
    pub fn values(&self, axis: &str) -> Vec<f64> {
        let mut v: Vec<f64> = self
            .points
            .iter()
            .map(|p| p.value(axis))
            .filter(|x| x.is_finite())
            .collect();
        v.sort_by(|a, b| a.partial_cmp(b).unwrap());
        v.dedup_by(|a, b| close(*a, *b));
        v
    }

    /// The points whose values match every `(axis, value)` of `filter`.
    pub fn select(&self, filter: &[(&str, f64)]) -> Vec<&Point> {
        self.points
            .iter()
            .filter(|p| filter.iter().all(|(a, v)| close(p.value(a), *v)))
            .collect()
    }

    /// The single point matching `filter` (the first if several).
    pub fn find(&self, filter: &[(&str, f64)]) -> Option<&Point> {
        self.select(filter).into_iter().next()
    }

    /// Reads `aggregate/pPPP.csv` of `point`.
    pub fn aggregate(&self, point: usize) -> Result<Table, PlotError> {
        Table::read(&self.dir.join("aggregate").join(format!("p{point:03}.csv")))
    }

    /// The mean ± std series of timeseries column `column` (e.g. `mean_abs_vx`) of `point`.
    pub fn band(&self, point: usize, column: &str) -> Result<Band, PlotError> {
        let t = self.aggregate(point)?;
        let ts = t.column("t_s").ok_or_else(|| {
            PlotError::new(format!(
                "{}: aggregate p{point:03} has no t_s",
                self.dir.display()
            ))
        })?;
        let mean = t.column(&format!("{column}_mean")).ok_or_else(|| {
            PlotError::new(format!(
                "{}: aggregate p{point:03} has no {column}_mean",
                self.dir.display()
            ))
        })?;
        let std = t
            .column(&format!("{column}_std"))
            .unwrap_or_else(|| vec![None; ts.len()]);
        let mut b = Band::default();
        for i in 0..ts.len() {
            if let (Some(x), Some(m)) = (ts[i], mean[i]) {
                b.t.push(x);
                b.mean.push(m);
                b.std.push(std[i].unwrap_or(0.0));
            }
        }
        Ok(b)
    }
}

/// Values equal up to relative rounding (config values written in shortest form).
pub fn close(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

/// The value of `values` closest to `target` (log distance if all positive and `log`).
pub fn nearest(values: &[f64], target: f64) -> Option<f64> {
    values
        .iter()
        .copied()
        .min_by(|a, b| (a - target).abs().partial_cmp(&(b - target).abs()).unwrap())
}
