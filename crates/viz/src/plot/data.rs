//! Reading a sweep directory (docs/sweeps.md): `conditions.csv` (one row per run),
//! `conditions_summary.csv` (one row per point) and `aggregate/pPPP.csv` (mean and std time
//! series per point), in the formats of `axonjam_io::results`. Only these three are needed to
//! draw every figure.

use super::PlotError;
use axonjam_io::results::{
    mean_column, stat, Ensemble, PointConditions, RunConditions, CONDITIONS_SUMMARY_FILE,
};
use axonjam_io::sweep::aggregate_file_name;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn plot_error(e: std::io::Error) -> PlotError {
    PlotError::new(e.to_string())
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
    /// Complete replicates that jammed (the relieved fraction is over these).
    pub jammed: usize,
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
    /// Time of the largest dilation and the dilation at the last sample (deformable axon).
    pub t_peak_dilation_mean: Option<f64>,
    pub t_peak_dilation_std: Option<f64>,
    pub dilation_end_mean: Option<f64>,
    pub dilation_end_std: Option<f64>,
    /// Steady traffic: the net flux through the middle (beads/s) and the density of the central
    /// half (beads/µm) per direction, and the fraction of the window with a jam present.
    pub flux_antero: (Option<f64>, Option<f64>),
    pub flux_retro: (Option<f64>, Option<f64>),
    pub density_antero: (Option<f64>, Option<f64>),
    pub density_retro: (Option<f64>, Option<f64>),
    pub jam_time_fraction: (Option<f64>, Option<f64>),
    /// Per-replicate relief times (None: never relieved, or never jammed).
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
        dir.join(CONDITIONS_SUMMARY_FILE).is_file()
    }

    /// Reads `conditions_summary.csv` and `conditions.csv` of `dir`.
    pub fn load(dir: &Path) -> Result<Sweep, PlotError> {
        let summary = PointConditions::read(dir).map_err(plot_error)?;
        let conditions = RunConditions::read(dir).map_err(plot_error)?;
        let mut points = Vec::new();
        for row in &summary.rows {
            let index = row.point;
            let mut values = BTreeMap::new();
            let mut labels = BTreeMap::new();
            for (a, cell) in summary.axes.iter().zip(&row.axes) {
                if let Ok(v) = cell.parse::<f64>() {
                    values.insert(a.clone(), v);
                } else if cell == "true" || cell == "false" {
                    values.insert(a.clone(), if cell == "true" { 1.0 } else { 0.0 });
                }
                labels.insert(a.clone(), cell.clone());
            }
            let mut relief_times = Vec::new();
            let mut t_min_nematic = Vec::new();
            for run in conditions.rows.iter().filter(|r| r.point == index) {
                relief_times.push(run.row.relief_time_s);
                if let Some(t) = run.row.t_min_nematic_order_s {
                    t_min_nematic.push(t);
                }
            }
            let p = &row.row;
            let min_nematic = p.get(stat::MIN_NEMATIC_ORDER);
            let min_nematic_loaded = p.get(stat::MIN_NEMATIC_ORDER_LOADED);
            let sf_at_min = p.get(stat::SHAPE_FACTOR_AT_MIN_NEMATIC);
            let max_dilation = p.get(stat::MAX_DILATION);
            let t_peak = p.get(stat::T_PEAK_DILATION_S);
            let ms = |st| {
                let v = p.get(st);
                (v.mean, v.std)
            };
            let dilation_end = p.get(stat::DILATION_END);
            points.push(Point {
                index,
                values,
                labels,
                n: p.relief.n,
                jammed: p.relief.jammed.unwrap_or(p.relief.n),
                relieved_fraction: p.relief.relieved_fraction,
                relief_mean: p.relief.relief_time_mean_s,
                relief_std: p.relief.relief_time_std_s,
                min_nematic_mean: min_nematic.mean,
                min_nematic_std: min_nematic.std,
                min_nematic_loaded_mean: min_nematic_loaded.mean,
                min_nematic_loaded_std: min_nematic_loaded.std,
                sf_at_min_mean: sf_at_min.mean,
                sf_at_min_std: sf_at_min.std,
                max_dilation_mean: max_dilation.mean,
                max_dilation_std: max_dilation.std,
                t_peak_dilation_mean: t_peak.mean,
                t_peak_dilation_std: t_peak.std,
                dilation_end_mean: dilation_end.mean,
                dilation_end_std: dilation_end.std,
                flux_antero: ms(stat::FLUX_MIDDLE_ANTERO),
                flux_retro: ms(stat::FLUX_MIDDLE_RETRO),
                density_antero: ms(stat::CENTRAL_DENSITY_ANTERO),
                density_retro: ms(stat::CENTRAL_DENSITY_RETRO),
                jam_time_fraction: ms(stat::JAM_TIME_FRACTION),
                relief_times,
                t_min_nematic,
            });
        }
        Ok(Sweep {
            dir: dir.to_path_buf(),
            axes: summary.axes,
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
    pub fn aggregate(&self, point: usize) -> Result<Ensemble, PlotError> {
        Ensemble::read(&self.dir.join(aggregate_file_name(point))).map_err(plot_error)
    }

    /// The mean ± std series of timeseries column `column` (e.g. `mean_abs_vx`) of `point`.
    pub fn band(&self, point: usize, column: &str) -> Result<Band, PlotError> {
        let e = self.aggregate(point)?;
        let ts = e.t_s().ok_or_else(|| {
            PlotError::new(format!(
                "{}: aggregate p{point:03} has no t_s",
                self.dir.display()
            ))
        })?;
        let mean = e.mean(column).ok_or_else(|| {
            PlotError::new(format!(
                "{}: aggregate p{point:03} has no {}",
                self.dir.display(),
                mean_column(column)
            ))
        })?;
        let std = e.std(column).unwrap_or_else(|| vec![None; ts.len()]);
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
