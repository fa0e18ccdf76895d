//! The claims report: `REPRODUCTION.md`, one row per claim of the paper, written from the sweep
//! directories of `axonjam reproduce` (`DIR/<preset>/conditions_summary.csv`, `aggregate/`,
//! `plan.json`, the runs' `config.toml` and `summary.json`). Every rule (threshold) is written
//! into the report so a reader can check the verdict against the numbers.
//!
//! Relief times: `conditions_summary.csv` holds the mean over the **relieved** replicates only
//! and the relieved fraction f. Trends are judged on the censored mean
//! τ_c = f·τ̄_relieved + (1 − f)·t_max, i.e. an unrelieved replicate counts as t_max (a lower
//! bound of its relief time), so a condition that rarely relieves is not ranked as fast.

use crate::fit::{fit_sigmoid, Sigmoid};
use axonjam_io::sweep::{aggregate_file_name, Plan};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::fs;
use std::io;
use std::path::{Path, PathBuf};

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

/// Name of the report file.
pub const REPORT_FILE: &str = "REPRODUCTION.md";

/// Minimum nematic order above which a condition "keeps" its order (Fig 3C, 4B). The order
/// rows (Fig 3C, 3D, 4B, 4C, 5C, 5E, 5F) use the minimum over the *loaded window* (samples with
/// n_beads ≥ N/2, `min_nematic_order_loaded` of the sweep) and print the whole-run minimum next
/// to it.
pub const ORDER_KEPT: f64 = 0.9;
/// |Kendall τ| at least this: a monotonic trend (Fig 5C, F; printed for 5G, H).
pub const TREND_TAU: f64 = 0.6;
/// Fig 4D: the ratio τ(N = 1)/τ(N = 5) counts as "3–4×" inside this range.
pub const RATIO_RANGE: (f64, f64) = (2.5, 4.5);
/// Fig 4C: shape factor at min S_x "insensitive to density": spread over densities at most this.
pub const SF_SPREAD: f64 = 0.05;
/// Fig 5A: mean chain length at most this counts as fragmented to single beads.
pub const FRAGMENTED: f64 = 1.1;
/// Fig 5E: spread of min S_x over fusion rates at most this counts as insensitive.
pub const ORDER_SPREAD: f64 = 0.1;
/// Late window of the mean chain length (Fig 5A, D): samples with t ≥ this.
pub const LATE_T_S: f64 = 5.0;
/// Fig 6B: ≈ 30 % and ≈ 60 % as ranges of max dilation.
pub const DILATION_N5: (f64, f64) = (0.2, 0.4);
pub const DILATION_N1: (f64, f64) = (0.4, 0.8);
/// t_max when a sweep directory does not say (the presets' 30 s).
pub const DEFAULT_T_MAX_S: f64 = 30.0;
/// Fig 5G, H: the sigmoid fit of τ_c(log10 k) must explain at least this fraction of the variance
/// of the condition means (R²).
pub const SIGMOID_R2: f64 = 0.8;
/// Fig 5G, H: the fitted curve's change over the swept range must be at least this many pooled
/// standard errors of the condition means (≈ 2 standard errors of a difference of two means),
/// else the "sigmoid" is fitted noise.
pub const SIGMOID_STEP_SE: f64 = 3.0;

/// The sigmoid check of Fig 5G, H on the condition means τ_c at rates k > 0.
#[derive(Clone, Debug, PartialEq)]
pub struct SigmoidCheck {
    /// The fitted curve τ(x), x = log10 k (None: fewer than 4 rates k > 0, or no fit).
    pub fit: Option<Sigmoid>,
    /// R² of the curve on the condition means (None: no fit, or the means are all equal).
    pub r2: Option<f64>,
    /// |τ(x_max) − τ(x_min)|: the fitted change over the swept range [s].
    pub step_s: Option<f64>,
    /// Pooled standard error of the condition means, √(mean SE²) [s] (None: no replicate spread).
    pub se_s: Option<f64>,
    /// The positive rates fitted [1/s], ascending.
    pub rates: Vec<f64>,
    /// The conditions of the rule that failed (empty with a fit: holds).
    pub failed: Vec<String>,
    pub verdict: Verdict,
}

/// Fits the sigmoid to the condition means `means` (τ_c) at `rates` with standard errors `ses`,
/// and applies the rule of Fig 5G (`sign` = +1: relief time rises with the rate) or 5H (−1).
/// Rates ≤ 0 cannot go on the log axis: they are left out (the plots draw rate 0 as a reference
/// line; the report prints its τ_c). Holds iff: a fit exists (≥ 4 positive rates), R² ≥
/// [`SIGMOID_R2`], the midpoint 10^x0 lies inside [min k, max k], the fitted change over that
/// range is ≥ [`SIGMOID_STEP_SE`] pooled standard errors (not tested when no error is known),
/// the width w is below its upper bound (the x range: otherwise the data show no plateau, the
/// curve is a straight line), and sign·(τ_hi − τ_lo) > 0. Flat means give "no sigmoid", never
/// a NaN.
pub fn sigmoid_check(rates: &[f64], means: &[f64], ses: &[Option<f64>], sign: f64) -> SigmoidCheck {
    let mut pts: Vec<(f64, f64, Option<f64>)> = rates
        .iter()
        .zip(means)
        .zip(ses.iter().chain(std::iter::repeat(&None)))
        .filter(|((k, m), _)| **k > 0.0 && k.is_finite() && m.is_finite())
        .map(|((k, m), se)| (*k, *m, *se))
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let rates: Vec<f64> = pts.iter().map(|p| p.0).collect();
    let x: Vec<f64> = rates.iter().map(|k| k.log10()).collect();
    let y: Vec<f64> = pts.iter().map(|p| p.1).collect();
    let se2: Vec<f64> = pts.iter().filter_map(|p| p.2).map(|e| e * e).collect();
    let se_s = (!se2.is_empty()).then(|| (se2.iter().sum::<f64>() / se2.len() as f64).sqrt());
    let mut out = SigmoidCheck {
        fit: None,
        r2: None,
        step_s: None,
        se_s,
        rates,
        failed: Vec::new(),
        verdict: Verdict::NoData,
    };
    let finite = |f: &Sigmoid| {
        [f.tau_lo, f.tau_hi, f.x0, f.w, f.sse]
            .iter()
            .all(|v| v.is_finite())
    };
    if x.len() < 4 {
        out.failed.push(format!(
            "no fit: {} rates k > 0 with data (need ≥ 4)",
            x.len()
        ));
        return out;
    }
    let Some(fit) = fit_sigmoid(&x, &y).filter(finite) else {
        out.failed
            .push("no sigmoid: the fit did not converge".into());
        out.verdict = Verdict::Differs;
        return out;
    };
    out.fit = Some(fit);
    let (x_lo, x_hi) = (x[0], x[x.len() - 1]);
    let spread = y.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        - y.iter().cloned().fold(f64::INFINITY, f64::min);
    out.r2 = fit.r_squared(&x, &y);
    if out.r2.is_none() || spread <= 1e-12 * y.iter().fold(1.0f64, |m, v| m.max(v.abs())) {
        out.r2 = None;
        out.failed
            .push("no sigmoid: the condition means are all equal".into());
        out.verdict = Verdict::Differs;
        return out;
    }
    let step = (fit.eval(x_hi) - fit.eval(x_lo)).abs();
    out.step_s = Some(step);
    if let Some(se) = se_s {
        if step < SIGMOID_STEP_SE * se {
            out.failed.push(format!(
                "no sigmoid: fitted change {step:.2} s < {SIGMOID_STEP_SE}·SE = {:.2} s \
                 (within the replicate noise)",
                SIGMOID_STEP_SE * se
            ));
        }
    }
    let r2 = out.r2.unwrap_or(f64::NEG_INFINITY);
    if r2 < SIGMOID_R2 {
        out.failed.push(format!("R² {r2:.2} < {SIGMOID_R2}"));
    }
    if fit.x0 < x_lo || fit.x0 > x_hi {
        out.failed.push(format!(
            "midpoint {} s⁻¹ outside the swept {}–{} s⁻¹",
            sig3(fit.midpoint_rate()),
            sig3(out.rates[0]),
            sig3(out.rates[out.rates.len() - 1])
        ));
    }
    if fit.w_at_upper_bound(x_hi - x_lo) {
        out.failed
            .push("w at its upper bound (no plateau in the range: a straight line)".into());
    }
    if sign * (fit.tau_hi - fit.tau_lo) <= 0.0 {
        out.failed.push(format!(
            "wrong direction: τ_hi − τ_lo = {:.2} s (the paper: {})",
            fit.tau_hi - fit.tau_lo,
            if sign > 0.0 { "> 0" } else { "< 0" }
        ));
    }
    out.verdict = Verdict::of(out.failed.is_empty());
    out
}

/// A number in 3 significant digits, plain (0.0316, 3.16, 316).
fn sig3(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let d = (2 - x.abs().log10().floor() as i32).max(0) as usize;
    format!("{x:.d$}")
}

impl SigmoidCheck {
    /// The smallest spacing of the fitted rates in decades (0 with fewer than 2).
    fn min_gap(&self) -> f64 {
        self.rates
            .windows(2)
            .map(|w| (w[1] / w[0]).log10())
            .fold(None, |m: Option<f64>, g| Some(m.map_or(g, |m| m.min(g))))
            .unwrap_or(0.0)
    }

    /// The measured text: the fit, its quality and what failed.
    pub fn text(&self) -> String {
        let Some(f) = self.fit else {
            return self.failed.join("; ");
        };
        let mut m = format!(
            "sigmoid on τ_c at k > 0 ({} rates): midpoint k0 = {} s⁻¹ (log10 k0 = {:.2}), slope \
             {:.2} s per decade at k0 (w = {} decades{}), plateaus τ_lo {:.2} s (low k), τ_hi \
             {:.2} s (high k), R² {} on the condition means",
            self.rates.len(),
            sig3(f.midpoint_rate()),
            f.x0,
            f.midpoint_slope(),
            sig3(f.w),
            if f.w < 0.1 * self.min_gap() {
                ": a step between two rates, its width not resolved"
            } else {
                ""
            },
            f.tau_lo,
            f.tau_hi,
            self.r2
                .map(|r| format!("{r:.2}"))
                .unwrap_or_else(|| "—".into()),
        );
        match (self.step_s, self.se_s) {
            (Some(st), Some(se)) => {
                let _ = write!(
                    m,
                    ", fitted change over the range {st:.2} s vs {SIGMOID_STEP_SE}·SE {:.2} s",
                    SIGMOID_STEP_SE * se
                );
            }
            (Some(st), None) => {
                let _ = write!(
                    m,
                    ", fitted change over the range {st:.2} s (no SE: step not tested)"
                );
            }
            _ => {}
        }
        if !self.failed.is_empty() {
            let _ = write!(m, "; fails: {}", self.failed.join(", "));
        }
        m
    }
}

/// The verdict of one claim.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    Holds,
    Differs,
    NoData,
}

impl Verdict {
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Holds => "holds",
            Verdict::Differs => "differs",
            Verdict::NoData => "no data",
        }
    }
    fn of(ok: bool) -> Verdict {
        if ok {
            Verdict::Holds
        } else {
            Verdict::Differs
        }
    }
}

/// One row of the report.
#[derive(Clone, Debug, PartialEq)]
pub struct Claim {
    /// Figure panel, e.g. "Fig 2D".
    pub figure: String,
    /// What the paper says.
    pub claim: String,
    /// The rule the verdict applies.
    pub rule: String,
    /// The measured numbers.
    pub measured: String,
    pub verdict: Verdict,
}

/// One row of `conditions_summary.csv`, with the point's t_max.
#[derive(Clone, Debug, PartialEq)]
pub struct PointStats {
    pub point: usize,
    /// The varied-key columns as text (numbers in shortest form, strings as written).
    pub values: BTreeMap<String, String>,
    pub n: usize,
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
    pub t_max_s: f64,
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
    /// τ_c = f·τ̄_relieved + (1 − f)·t_max; `None` without complete replicates.
    pub fn censored_relief_s(&self) -> Option<f64> {
        if self.n == 0 {
            return None;
        }
        let f = self.relieved_fraction?;
        if f <= 0.0 {
            return Some(self.t_max_s);
        }
        Some(f * self.relief_mean_s? + (1.0 - f) * self.t_max_s)
    }
    /// The standard error of τ_c: the sample std of the censored replicate values (relieved
    /// ones as measured, unrelieved ones at t_max; reconstructed from n, f, τ̄ and its std) over
    /// √n. `None` with fewer than 2 replicates, or 2 or more relieved without a std.
    pub fn censored_relief_se_s(&self) -> Option<f64> {
        let n = self.n;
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
    /// "τ_c 12.3 s (f 8/10, τ̄ 11.0 ± 2.0 s over relieved)".
    pub fn relief_text(&self) -> String {
        let Some(tc) = self.censored_relief_s() else {
            return "no runs".into();
        };
        let f = self.relieved_fraction.unwrap_or(0.0);
        let k = (f * self.n as f64).round() as usize;
        let over = match (self.relief_mean_s, self.relief_std_s) {
            (Some(m), Some(s)) => format!(", τ̄ {m:.2} ± {s:.2} s over relieved"),
            (Some(m), None) => format!(", τ̄ {m:.2} s over relieved"),
            _ => String::new(),
        };
        format!("τ_c {tc:.2} s (relieved {k}/{}{over})", self.n)
    }
}

/// A sweep directory read back.
#[derive(Clone, Debug)]
pub struct Preset {
    pub name: String,
    pub dir: PathBuf,
    pub points: Vec<PointStats>,
}

fn close(a: f64, b: f64) -> bool {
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
    /// Mean over t ≥ `t0` and maximum of an aggregate column of a point (empty cells skipped).
    pub fn late_mean_and_max(&self, point: usize, column: &str, t0: f64) -> Option<(f64, f64)> {
        let table = Table::read(&self.dir.join(aggregate_file_name(point))).ok()?;
        let ct = table.col("t_s")?;
        let cc = table.col(column)?;
        let (mut sum, mut k, mut max) = (0.0, 0usize, f64::NEG_INFINITY);
        for row in &table.rows {
            let (Some(t), Some(x)) = (cell_num(row, ct), cell_num(row, cc)) else {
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
    /// The bead count N of a point: the `# n_beads = N` line of its first run's config.toml.
    pub fn target_beads(&self, point: usize) -> Option<usize> {
        for r in 0..100 {
            let path = self
                .dir
                .join(axonjam_io::sweep::run_dir_name(point, r))
                .join("config.toml");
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
        for r in 0..100 {
            let path = self
                .dir
                .join(axonjam_io::sweep::run_dir_name(point, r))
                .join("summary.json");
            let Ok(text) = fs::read_to_string(&path) else {
                continue;
            };
            let Ok(v) = serde_json::from_str::<serde_json::Value>(&text) else {
                continue;
            };
            if let Some(g) = v.get("generated_beads").and_then(|g| g.as_f64()) {
                sum += g;
                k += 1;
            }
        }
        (k > 0).then(|| sum / k as f64)
    }
}

/// A CSV file as text cells.
#[derive(Clone, Debug, Default)]
pub struct Table {
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl Table {
    pub fn read(path: &Path) -> io::Result<Table> {
        let text = fs::read_to_string(path)?;
        let mut lines = text.lines().filter(|l| !l.trim().is_empty());
        let header = lines
            .next()
            .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidData, "empty CSV"))?
            .split(',')
            .map(|s| s.trim().to_string())
            .collect();
        let rows = lines
            .map(|l| l.split(',').map(|s| s.trim().to_string()).collect())
            .collect();
        Ok(Table { header, rows })
    }
    pub fn col(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }
}

fn cell_num(row: &[String], c: usize) -> Option<f64> {
    row.get(c)
        .and_then(|s| s.parse::<f64>().ok())
        .filter(|x| x.is_finite())
}

/// Reads `dir/conditions_summary.csv` (and t_max per point from `plan.json`, else 30 s).
pub fn load_preset(dir: &Path, name: &str) -> io::Result<Preset> {
    let table = Table::read(&dir.join("conditions_summary.csv"))?;
    let fixed = axonjam_io::sweep::summary_stat_columns();
    let plan = Plan::load(dir).ok();
    let get = |row: &Vec<String>, name: &str| table.col(name).and_then(|c| cell_num(row, c));
    let mut points = Vec::new();
    for row in &table.rows {
        let point = get(row, "point").unwrap_or(0.0) as usize;
        let values = table
            .header
            .iter()
            .zip(row)
            .filter(|(h, _)| !fixed.contains(h))
            .map(|(h, v)| (h.clone(), v.clone()))
            .collect();
        let t_max_s = plan
            .as_ref()
            .and_then(|p| p.runs.iter().find(|r| r.point == point))
            .and_then(|r| r.overrides.get("run.t_max_s"))
            .and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
            .unwrap_or(DEFAULT_T_MAX_S);
        points.push(PointStats {
            point,
            values,
            n: get(row, "n").unwrap_or(0.0) as usize,
            relieved_fraction: get(row, "relieved_fraction"),
            relief_mean_s: get(row, "relief_time_mean_s"),
            relief_std_s: get(row, "relief_time_std_s"),
            min_nematic_mean: get(row, "min_nematic_order_mean"),
            min_nematic_loaded_mean: get(row, "min_nematic_order_loaded_mean"),
            shape_factor_mean: get(row, "shape_factor_at_min_nematic_mean"),
            shape_factor_loaded_mean: get(row, "shape_factor_at_min_nematic_loaded_mean"),
            max_dilation_mean: get(row, "max_dilation_mean"),
            t_max_s,
        });
    }
    Ok(Preset {
        name: name.to_string(),
        dir: dir.to_path_buf(),
        points,
    })
}

/// Kendall's τ_a of (x, y): concordant minus discordant pairs over all pairs; `None` below 3
/// points.
pub fn kendall_tau(xs: &[f64], ys: &[f64]) -> Option<f64> {
    let n = xs.len().min(ys.len());
    if n < 3 {
        return None;
    }
    let mut s = 0.0;
    for i in 0..n {
        for j in i + 1..n {
            let a = (xs[j] - xs[i]).signum() * (ys[j] - ys[i]).signum();
            if (xs[j] - xs[i]).abs() > 0.0 && (ys[j] - ys[i]).abs() > 0.0 {
                s += a;
            }
        }
    }
    Some(s / (n * (n - 1) / 2) as f64)
}

fn f2(x: Option<f64>) -> String {
    x.map(|x| format!("{x:.3}")).unwrap_or_else(|| "—".into())
}

fn strictly_increasing(v: &[f64]) -> bool {
    v.windows(2).all(|w| w[1] > w[0])
}

const DENS: [f64; 3] = [0.3, 0.6, 0.9];
const DENSITY: &str = "mitochondria.density_fraction";
const KB: &str = "mitochondria.bending_rigidity_n_m2";
const NCHAIN: &str = "mitochondria.beads_per_mitochondrion";
const FISSION: &str = "lifecycle.fission_rate_per_s";
const FUSION: &str = "lifecycle.fusion_rate_per_s";

fn claim(fig: &str, claim: &str, rule: &str, measured: String, verdict: Verdict) -> Claim {
    Claim {
        figure: fig.into(),
        claim: claim.into(),
        rule: rule.into(),
        measured,
        verdict,
    }
}

fn no_data(fig: &str, c: &str, rule: &str, why: &str) -> Claim {
    claim(fig, c, rule, why.into(), Verdict::NoData)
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

/// Relief-time trend over a key: (Kendall τ, measured text).
fn relief_trend(series: &[&PointStats], key: &str) -> (Option<f64>, String) {
    let xs: Vec<f64> = series.iter().map(|p| p.num(key).unwrap()).collect();
    let ys: Vec<f64> = series
        .iter()
        .filter_map(|p| p.censored_relief_s())
        .collect();
    let text = series
        .iter()
        .map(|p| format!("k={}: {}", p.values[key], p.relief_text()))
        .collect::<Vec<_>>()
        .join("; ");
    if ys.len() != xs.len() {
        return (None, text);
    }
    (kendall_tau(&xs, &ys), text)
}

/// Evaluates every claim from the presets under `root`.
pub fn evaluate(root: &Path) -> Vec<Claim> {
    let presets = load_all(root);
    let mut out = Vec::new();
    let miss = |name: &str| format!("no {name}/conditions_summary.csv");

    // --- Fig 2 ---
    let c = "N = 81, 162, 243 beads at φ = 0.3, 0.6, 0.9 φmax";
    let r = "N (the runs' resolved `n_beads`) equals 81, 162, 243 exactly";
    match presets.get("fig2") {
        None => out.push(no_data("Table 1 / Fig 2", c, r, &miss("fig2"))),
        Some(p) => {
            let got: Vec<(f64, Option<usize>, Option<f64>)> = DENS
                .iter()
                .map(|&d| {
                    let pt = p.find(&[(DENSITY, d)]);
                    (
                        d,
                        pt.and_then(|pt| p.target_beads(pt.point)),
                        pt.and_then(|pt| p.generated_beads_mean(pt.point)),
                    )
                })
                .collect();
            let measured = got
                .iter()
                .map(|(d, n, g)| {
                    format!(
                        "φ {d}: N {} (generated {})",
                        n.map(|n| n.to_string()).unwrap_or("—".into()),
                        g.map(|g| format!("{g:.1}")).unwrap_or("—".into())
                    )
                })
                .collect::<Vec<_>>()
                .join("; ");
            let verdict = if got.iter().any(|g| g.1.is_none()) {
                Verdict::NoData
            } else {
                Verdict::of(got.iter().map(|g| g.1.unwrap()).eq([81, 162, 243]))
            };
            out.push(claim("Table 1 / Fig 2", c, r, measured, verdict));
        }
    }
    let c = "relief time rises with density";
    let r = "τ_c(0.3) < τ_c(0.6) < τ_c(0.9) φmax (N_chain = 5)";
    match presets.get("fig2") {
        None => out.push(no_data("Fig 2D", c, r, &miss("fig2"))),
        Some(p) => out.push(density_trend(p, &[], "Fig 2D", c, r)),
    }

    // --- Fig 3 ---
    let c = "stiff chains (k_b = 1e-19 N·m²) keep S_x ≈ 1";
    let r = "loaded min S_x (mean) > 0.9 at every density";
    match presets.get("fig3") {
        None => out.push(no_data("Fig 3C", c, r, &miss("fig3"))),
        Some(p) => {
            let pts: Vec<Option<&PointStats>> = DENS
                .iter()
                .map(|&d| p.find(&[(KB, 1e-19), (DENSITY, d)]))
                .collect();
            let v: Vec<Option<f64>> = pts
                .iter()
                .map(|x| x.and_then(|x| x.min_nematic_loaded_mean))
                .collect();
            let measured = DENS
                .iter()
                .zip(&pts)
                .map(|(d, x)| format!("φ {d}: {}", order_text(*x)))
                .collect::<Vec<_>>()
                .join("; ");
            let verdict = if v.iter().any(|x| x.is_none()) {
                Verdict::NoData
            } else {
                Verdict::of(v.iter().all(|x| x.unwrap() > ORDER_KEPT))
            };
            out.push(claim("Fig 3C", c, r, measured, verdict));
        }
    }
    let c = "flexible chains (k_b = 1e-21) lose more order at high density";
    let r = "loaded min S_x: (1e-21, 0.9 φmax) < (1e-21, 0.3 φmax) and < (1e-19, 0.9 φmax)";
    match presets.get("fig3") {
        None => out.push(no_data("Fig 3D / S2", c, r, &miss("fig3"))),
        Some(p) => {
            let pt = |kb: f64, d: f64| p.find(&[(KB, kb), (DENSITY, d)]);
            let g = |kb: f64, d: f64| pt(kb, d).and_then(|x| x.min_nematic_loaded_mean);
            let (a, b, s) = (g(1e-21, 0.9), g(1e-21, 0.3), g(1e-19, 0.9));
            let measured = format!(
                "1e-21 at 0.9: {}; 1e-21 at 0.3: {}; 1e-19 at 0.9: {}",
                order_text(pt(1e-21, 0.9)),
                order_text(pt(1e-21, 0.3)),
                order_text(pt(1e-19, 0.9))
            );
            let verdict = match (a, b, s) {
                (Some(a), Some(b), Some(s)) => Verdict::of(a < b && a < s),
                _ => Verdict::NoData,
            };
            out.push(claim("Fig 3D / S2", c, r, measured, verdict));
        }
    }

    // --- Fig 4 ---
    let c = "N_chain ≤ 3 loses nematic order, N_chain > 3 retains it";
    let r = "at every density: loaded min S_x < 0.9 for N = 1, 2, 3 (N = 1 has no bonds: \
             S_x ≡ 0) and ≥ 0.9 for N = 4, 5";
    match presets.get("fig4") {
        None => out.push(no_data("Fig 4B / S3", c, r, &miss("fig4"))),
        Some(p) => {
            let mut parts = Vec::new();
            let mut ok = true;
            let mut any_missing = false;
            for &d in &DENS {
                let pts: Vec<Option<&PointStats>> = (1..=5)
                    .map(|n| p.find(&[(NCHAIN, n as f64), (DENSITY, d)]))
                    .collect();
                let v: Vec<Option<f64>> = pts
                    .iter()
                    .map(|x| x.and_then(|x| x.min_nematic_loaded_mean))
                    .collect();
                any_missing |= v.iter().any(|x| x.is_none());
                for (i, x) in v.iter().enumerate() {
                    if let Some(x) = x {
                        ok &= if i < 3 {
                            *x < ORDER_KEPT
                        } else {
                            *x >= ORDER_KEPT
                        };
                    }
                }
                parts.push(format!(
                    "φ {d}: N=1..5 loaded {} (whole run {})",
                    v.iter().map(|x| f2(*x)).collect::<Vec<_>>().join(", "),
                    pts.iter()
                        .map(|x| f2(x.and_then(|x| x.min_nematic_mean)))
                        .collect::<Vec<_>>()
                        .join(", ")
                ));
            }
            let verdict = if any_missing {
                Verdict::NoData
            } else {
                Verdict::of(ok)
            };
            out.push(claim("Fig 4B / S3", c, r, parts.join("; "), verdict));
        }
    }
    let c = "shape factor at min S_x scales with N_chain and is insensitive to density";
    let r = "SF at the loaded min S_x: at every density strictly increasing in N = 1..5, and \
             for every N the spread (max − min) over densities ≤ 0.05";
    match presets.get("fig4") {
        None => out.push(no_data("Fig 4C", c, r, &miss("fig4"))),
        Some(p) => {
            let grid: Vec<Vec<Option<f64>>> = DENS
                .iter()
                .map(|&d| {
                    (1..=5)
                        .map(|n| {
                            p.find(&[(NCHAIN, n as f64), (DENSITY, d)])
                                .and_then(|x| x.shape_factor_loaded_mean)
                        })
                        .collect()
                })
                .collect();
            if grid.iter().flatten().any(|x| x.is_none()) {
                out.push(no_data("Fig 4C", c, r, "missing points in fig4"));
            } else {
                let g: Vec<Vec<f64>> = grid
                    .iter()
                    .map(|r| r.iter().map(|x| x.unwrap()).collect())
                    .collect();
                let rising = g.iter().all(|r| strictly_increasing(r));
                let spreads: Vec<f64> = (0..5)
                    .map(|n| {
                        let col: Vec<f64> = g.iter().map(|r| r[n]).collect();
                        col.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
                            - col.iter().cloned().fold(f64::INFINITY, f64::min)
                    })
                    .collect();
                let flat = spreads.iter().all(|s| *s <= SF_SPREAD);
                let mut m = DENS
                    .iter()
                    .zip(&g)
                    .map(|(&d, r)| {
                        let whole = (1..=5)
                            .map(|n| {
                                f2(p.find(&[(NCHAIN, n as f64), (DENSITY, d)])
                                    .and_then(|x| x.shape_factor_mean))
                            })
                            .collect::<Vec<_>>()
                            .join(", ");
                        format!(
                            "φ {d}: SF N=1..5 {} (at the whole-run min {whole})",
                            r.iter()
                                .map(|x| format!("{x:.3}"))
                                .collect::<Vec<_>>()
                                .join(", ")
                        )
                    })
                    .collect::<Vec<_>>()
                    .join("; ");
                let _ = write!(
                    m,
                    "; spread over densities N=1..5 {}",
                    spreads
                        .iter()
                        .map(|x| format!("{x:.3}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                );
                out.push(claim("Fig 4C", c, r, m, Verdict::of(rising && flat)));
            }
        }
    }
    let c = "N_chain = 5 relieves 3–4× faster than N_chain = 1 (0.9 φmax)";
    let r = "τ_c(N = 1) / τ_c(N = 5) in [2.5, 4.5] (τ_c = the mean relief time when every \
             replicate relieved)";
    match presets.get("fig4") {
        None => out.push(no_data("Fig 4D", c, r, &miss("fig4"))),
        Some(p) => out.push(ratio_claim(
            p.find(&[(NCHAIN, 1.0), (DENSITY, 0.9)]),
            p.find(&[(NCHAIN, 5.0), (DENSITY, 0.9)]),
            "Fig 4D",
            c,
            r,
        )),
    }

    // --- Fig 5 ---
    let late = |p: &Preset, pt: &PointStats| {
        p.late_mean_and_max(pt.point, "mean_chain_length_mean", LATE_T_S)
    };
    let c = "fission fragments chains (mean chain length → 1 at high rate)";
    let r = "late mean chain length (mean over t ≥ 5 s of the ensemble mean) ≤ 1.1 at \
             k_fission = 100 s⁻¹";
    match presets.get("fig5_fission") {
        None => out.push(no_data("Fig 5A", c, r, &miss("fig5_fission"))),
        Some(p) => {
            let s = p.series(FISSION, &[]);
            let vals: Vec<(String, Option<(f64, f64)>)> = s
                .iter()
                .map(|pt| (pt.values[FISSION].clone(), late(p, pt)))
                .collect();
            let m = chain_text(&vals);
            let top = s
                .iter()
                .find(|pt| pt.num(FISSION).is_some_and(|k| close(k, 100.0)));
            let v = top.and_then(|pt| late(p, pt));
            let verdict = match v {
                Some((l, _)) => Verdict::of(l <= FRAGMENTED),
                None => Verdict::NoData,
            };
            out.push(claim("Fig 5A", c, r, m, verdict));
        }
    }
    let c = "shape factor falls as fission speeds up";
    let r = "Kendall τ(k_fission, SF at the loaded min S_x) ≤ −0.6";
    match presets.get("fig5_fission") {
        None => out.push(no_data("Fig 5C", c, r, &miss("fig5_fission"))),
        Some(p) => out.push(stat_trend(
            &p.series(FISSION, &[]),
            FISSION,
            |x| x.shape_factor_loaded_mean,
            |x| x.shape_factor_mean,
            -1.0,
            ("Fig 5C", c, r, "SF"),
        )),
    }
    let c = "fission prolongs relief, sigmoidally in log k_fission";
    let r = sigmoid_rule("τ_hi > τ_lo (fission prolongs relief)");
    match presets.get("fig5_fission") {
        None => out.push(no_data("Fig 5G", c, &r, &miss("fig5_fission"))),
        Some(p) => out.push(sigmoid_claim(
            &p.series(FISSION, &[]),
            FISSION,
            1.0,
            ("Fig 5G", c, &r),
        )),
    }
    let c = "fusion elongates chains beyond the initial N_chain = 5";
    let r = "late mean chain length (mean over t ≥ 5 s) > 5 at k_fusion = 100 s⁻¹";
    match presets.get("fig5_fusion") {
        None => out.push(no_data("Fig 5D", c, r, &miss("fig5_fusion"))),
        Some(p) => {
            let s = p.series(FUSION, &[]);
            let vals: Vec<(String, Option<(f64, f64)>)> = s
                .iter()
                .map(|pt| (pt.values[FUSION].clone(), late(p, pt)))
                .collect();
            let m = chain_text(&vals);
            let top = s
                .iter()
                .find(|pt| pt.num(FUSION).is_some_and(|k| close(k, 100.0)));
            let verdict = match top.and_then(|pt| late(p, pt)) {
                Some((l, _)) => Verdict::of(l > 5.0),
                None => Verdict::NoData,
            };
            out.push(claim("Fig 5D", c, r, m, verdict));
        }
    }
    let c = "minimum nematic order insensitive to fusion rate";
    let r = "spread (max − min) of the loaded min S_x over the fusion rates ≤ 0.1";
    match presets.get("fig5_fusion") {
        None => out.push(no_data("Fig 5E", c, r, &miss("fig5_fusion"))),
        Some(p) => {
            let s = p.series(FUSION, &[]);
            let v: Vec<f64> = s.iter().filter_map(|x| x.min_nematic_loaded_mean).collect();
            let m = s
                .iter()
                .map(|x| format!("k={}: {}", x.values[FUSION], order_text(Some(x))))
                .collect::<Vec<_>>()
                .join("; ");
            let verdict = if v.len() < 2 || v.len() != s.len() {
                Verdict::NoData
            } else {
                let spread = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
                    - v.iter().cloned().fold(f64::INFINITY, f64::min);
                Verdict::of(spread <= ORDER_SPREAD)
            };
            out.push(claim("Fig 5E", c, r, m, verdict));
        }
    }
    let c = "shape factor rises with fusion rate";
    let r = "Kendall τ(k_fusion, SF at the loaded min S_x) ≥ 0.6";
    match presets.get("fig5_fusion") {
        None => out.push(no_data("Fig 5F", c, r, &miss("fig5_fusion"))),
        Some(p) => out.push(stat_trend(
            &p.series(FUSION, &[]),
            FUSION,
            |x| x.shape_factor_loaded_mean,
            |x| x.shape_factor_mean,
            1.0,
            ("Fig 5F", c, r, "SF"),
        )),
    }
    let c = "fusion shortens relief, sigmoidally in log k_fusion";
    let r = sigmoid_rule("τ_hi < τ_lo (fusion shortens relief)");
    match presets.get("fig5_fusion") {
        None => out.push(no_data("Fig 5H", c, &r, &miss("fig5_fusion"))),
        Some(p) => out.push(sigmoid_claim(
            &p.series(FUSION, &[]),
            FUSION,
            -1.0,
            ("Fig 5H", c, &r),
        )),
    }
    let c = "phase diagram: fission prolongs jams, fusion shortens them";
    let r = "mean over fusion rates of Kendall τ(k_fission, τ_c) > 0 and mean over fission rates \
             of Kendall τ(k_fusion, τ_c) < 0";
    match presets.get("fig5_grid") {
        None => out.push(no_data("Fig 5I", c, r, &miss("fig5_grid"))),
        Some(p) => out.push(phase_claim(p, ("Fig 5I", c, r))),
    }

    // --- Fig 6 ---
    let c = "deformable axon: chains dilate it ≈ 30 %, granular mitochondria ≈ 60 %";
    let r = "max dilation (mean) of N = 5 without fission in [0.2, 0.4], of N = 1 in [0.4, 0.8], \
             and N = 1 > N = 5";
    let f6 = presets.get("fig6");
    let n5 = f6.and_then(|p| p.find(&[(NCHAIN, 5.0), (FISSION, 0.0)]));
    let n1 = f6.and_then(|p| p.find(&[(NCHAIN, 1.0), (FISSION, 0.0)]));
    match (
        f6,
        n5.and_then(|x| x.max_dilation_mean),
        n1.and_then(|x| x.max_dilation_mean),
    ) {
        (None, _, _) => out.push(no_data("Fig 6B", c, r, &miss("fig6"))),
        (Some(p), a, b) => {
            let mut m = format!("max dilation: N=5 {}, N=1 {}", f2(a), f2(b));
            for k in [0.1, 1.0, 10.0] {
                if let Some(x) = p.find(&[(NCHAIN, 5.0), (FISSION, k)]) {
                    let _ = write!(m, "; N=5 fission {k}: {}", f2(x.max_dilation_mean));
                }
            }
            let verdict = match (a, b) {
                (Some(a), Some(b)) => Verdict::of(
                    (DILATION_N5.0..=DILATION_N5.1).contains(&a)
                        && (DILATION_N1.0..=DILATION_N1.1).contains(&b)
                        && b > a,
                ),
                _ => Verdict::NoData,
            };
            out.push(claim("Fig 6B", c, r, m, verdict));
        }
    }
    let c = "deformable axon: granular mitochondria stay jammed longest";
    let r = "τ_c(N = 1) > τ_c(N = 5, no fission)";
    match (f6, n5, n1) {
        (Some(_), Some(a), Some(b)) => {
            let m = format!("N=5: {}; N=1: {}", a.relief_text(), b.relief_text());
            let verdict = match (a.censored_relief_s(), b.censored_relief_s()) {
                (Some(x), Some(y)) => Verdict::of(y > x),
                _ => Verdict::NoData,
            };
            out.push(claim("Fig 6D", c, r, m, verdict));
        }
        _ => out.push(no_data("Fig 6D", c, r, &miss("fig6"))),
    }
    out
}

/// The rule text of Fig 5G, H.
fn sigmoid_rule(direction: &str) -> String {
    format!(
        "fit τ(x) = τ_lo + (τ_hi − τ_lo)/(1 + exp(−(x − x0)/w)), x = log10 k, to τ_c of the rates \
         k > 0 (k = 0 is off the log axis: printed, not fitted); holds iff R² ≥ {SIGMOID_R2} on \
         the condition means, the midpoint 10^x0 inside the swept rates, the fitted change over \
         them ≥ {SIGMOID_STEP_SE} pooled SE of τ_c, w below its bound (the x range) and \
         {direction}"
    )
}

/// Fig 5G, H: the sigmoid check of τ_c along `key`, with the k = 0 reference, the Kendall τ and
/// the per-rate numbers.
fn sigmoid_claim(
    series: &[&PointStats],
    key: &str,
    sign: f64,
    (fig, c, r): (&str, &str, &str),
) -> Claim {
    let rates: Vec<f64> = series.iter().map(|p| p.num(key).unwrap()).collect();
    let means: Vec<f64> = series
        .iter()
        .map(|p| p.censored_relief_s().unwrap_or(f64::NAN))
        .collect();
    let ses: Vec<Option<f64>> = series.iter().map(|p| p.censored_relief_se_s()).collect();
    let check = sigmoid_check(&rates, &means, &ses, sign);
    let (tau, per_rate) = relief_trend(series, key);
    let mut m = check.text();
    if let Some(z) = series.iter().find(|p| p.num(key) == Some(0.0)) {
        if let Some(t) = z.censored_relief_s() {
            let _ = write!(m, "; k = 0 (not fitted): τ_c {t:.2} s");
        }
    }
    let _ = write!(m, "; Kendall τ(k, τ_c) {}; {per_rate}", f2(tau));
    claim(fig, c, r, m, check.verdict)
}

/// "min S_x loaded 0.951 (whole run 0.000)".
fn order_text(p: Option<&PointStats>) -> String {
    match p {
        None => "—".into(),
        Some(p) => format!(
            "min S_x loaded {} (whole run {})",
            f2(p.min_nematic_loaded_mean),
            f2(p.min_nematic_mean)
        ),
    }
}

fn chain_text(vals: &[(String, Option<(f64, f64)>)]) -> String {
    vals.iter()
        .map(|(k, v)| match v {
            Some((l, m)) => format!("k={k}: L̄ late {l:.2} (max {m:.2})"),
            None => format!("k={k}: —"),
        })
        .collect::<Vec<_>>()
        .join("; ")
}

fn density_trend(p: &Preset, fixed: &[(&str, f64)], fig: &str, c: &str, r: &str) -> Claim {
    let pts: Vec<Option<&PointStats>> = DENS
        .iter()
        .map(|&d| {
            let mut want = fixed.to_vec();
            want.push((DENSITY, d));
            p.find(&want)
        })
        .collect();
    let measured = DENS
        .iter()
        .zip(&pts)
        .map(|(d, x)| {
            format!(
                "φ {d}: {}",
                x.map(|x| x.relief_text()).unwrap_or("—".into())
            )
        })
        .collect::<Vec<_>>()
        .join("; ");
    let tc: Vec<Option<f64>> = pts
        .iter()
        .map(|x| x.and_then(|x| x.censored_relief_s()))
        .collect();
    let verdict = if tc.iter().any(|x| x.is_none()) {
        Verdict::NoData
    } else {
        Verdict::of(strictly_increasing(
            &tc.iter().map(|x| x.unwrap()).collect::<Vec<_>>(),
        ))
    };
    claim(fig, c, r, measured, verdict)
}

fn ratio_claim(
    n1: Option<&PointStats>,
    n5: Option<&PointStats>,
    fig: &str,
    c: &str,
    r: &str,
) -> Claim {
    let (Some(a), Some(b)) = (n1, n5) else {
        return no_data(fig, c, r, "missing N = 1 or N = 5 at 0.9 φmax");
    };
    let (Some(ta), Some(tb)) = (a.censored_relief_s(), b.censored_relief_s()) else {
        return no_data(fig, c, r, "no complete runs");
    };
    let ratio = ta / tb;
    let censored = a.relieved_fraction != Some(1.0) || b.relieved_fraction != Some(1.0);
    let m = format!(
        "N=1: {}; N=5: {}; ratio {ratio:.2}{}",
        a.relief_text(),
        b.relief_text(),
        if censored {
            " (censored: not every replicate relieved)"
        } else {
            ""
        }
    );
    claim(
        fig,
        c,
        r,
        m,
        Verdict::of((RATIO_RANGE.0..=RATIO_RANGE.1).contains(&ratio)),
    )
}

fn tau_claim(
    tau: Option<f64>,
    threshold: f64,
    sign: f64,
    text: String,
    (fig, c, r): (&str, &str, &str),
) -> Claim {
    match tau {
        None => claim(fig, c, r, text, Verdict::NoData),
        Some(t) => claim(
            fig,
            c,
            r,
            format!("Kendall τ {t:.2}; {text}"),
            Verdict::of(sign * t >= threshold),
        ),
    }
}

/// Kendall τ of `stat` along `key`; `whole`: the whole-run counterpart, printed next to it.
fn stat_trend(
    series: &[&PointStats],
    key: &str,
    stat: impl Fn(&PointStats) -> Option<f64>,
    whole: impl Fn(&PointStats) -> Option<f64>,
    sign: f64,
    (fig, c, r, what): (&str, &str, &str, &str),
) -> Claim {
    let xs: Vec<f64> = series.iter().map(|p| p.num(key).unwrap()).collect();
    let ys: Vec<f64> = series.iter().filter_map(|p| stat(p)).collect();
    let text = series
        .iter()
        .map(|p| {
            format!(
                "k={}: {what} {} (whole run {})",
                p.values[key],
                f2(stat(p)),
                f2(whole(p))
            )
        })
        .collect::<Vec<_>>()
        .join("; ");
    let tau = if ys.len() == xs.len() {
        kendall_tau(&xs, &ys)
    } else {
        None
    };
    tau_claim(tau, TREND_TAU, sign, text, (fig, c, r))
}

fn phase_claim(p: &Preset, (fig, c, r): (&str, &str, &str)) -> Claim {
    let mut fis: Vec<f64> = p.points.iter().filter_map(|x| x.num(FISSION)).collect();
    let mut fus: Vec<f64> = p.points.iter().filter_map(|x| x.num(FUSION)).collect();
    for v in [&mut fis, &mut fus] {
        v.sort_by(f64::total_cmp);
        v.dedup_by(|a, b| close(*a, *b));
    }
    let mean_tau = |key: &str, other: &str, others: &[f64]| {
        let taus: Vec<f64> = others
            .iter()
            .filter_map(|&o| relief_trend(&p.series(key, &[(other, o)]), key).0)
            .collect();
        (!taus.is_empty()).then(|| taus.iter().sum::<f64>() / taus.len() as f64)
    };
    let a = mean_tau(FISSION, FUSION, &fus);
    let b = mean_tau(FUSION, FISSION, &fis);
    let mut m = format!(
        "mean Kendall τ along fission {}, along fusion {}; τ_c (s) rows k_fission, columns \
         k_fusion {:?}:",
        f2(a),
        f2(b),
        fus
    );
    for &kf in &fis {
        let row: Vec<String> = fus
            .iter()
            .map(|&ku| {
                p.find(&[(FISSION, kf), (FUSION, ku)])
                    .and_then(|x| x.censored_relief_s())
                    .map(|t| format!("{t:.1}"))
                    .unwrap_or("—".into())
            })
            .collect();
        let _ = write!(m, " [{kf}: {}]", row.join(", "));
    }
    let verdict = match (a, b) {
        (Some(a), Some(b)) => Verdict::of(a > 0.0 && b < 0.0),
        _ => Verdict::NoData,
    };
    claim(fig, c, r, m, verdict)
}

/// One combination of the protocol study with its two trends.
#[derive(Clone, Debug, PartialEq)]
pub struct ProtocolRow {
    pub stop_generation: String,
    pub exit: String,
    pub spacing_s_per_bead: f64,
    /// τ_c text at 0.3, 0.6, 0.9 φmax (N = 5), and N = 1 at 0.9.
    pub cells: Vec<String>,
    /// Relief time rising with density.
    pub density_trend: Verdict,
    /// N = 5 faster than N = 1 at 0.9 φmax.
    pub chain_trend: Verdict,
}

/// The protocol-sensitivity table (`protocol` preset), one row per combination.
pub fn protocol_rows(p: &Preset) -> Vec<ProtocolRow> {
    let mut combos: Vec<(String, String, f64)> = Vec::new();
    for x in &p.points {
        let key = (
            x.text("protocol.stop_generation")
                .unwrap_or("generated")
                .to_string(),
            x.text("protocol.exit").unwrap_or("any").to_string(),
            x.num("protocol.injection_interval_s_per_bead")
                .unwrap_or(0.01),
        );
        if !combos.contains(&key) {
            combos.push(key);
        }
    }
    combos
        .into_iter()
        .map(|(sg, ex, sp)| {
            let pts: Vec<&PointStats> = p
                .points
                .iter()
                .filter(|x| {
                    x.text("protocol.stop_generation").unwrap_or("generated") == sg
                        && x.text("protocol.exit").unwrap_or("any") == ex
                        && close(
                            x.num("protocol.injection_interval_s_per_bead")
                                .unwrap_or(0.01),
                            sp,
                        )
                })
                .collect();
            let find = |d: f64, n: f64| {
                pts.iter()
                    .find(|x| {
                        x.num(DENSITY).is_some_and(|v| close(v, d))
                            && x.num(NCHAIN).is_some_and(|v| close(v, n))
                    })
                    .copied()
            };
            let conds = [(0.3, 5.0), (0.6, 5.0), (0.9, 5.0), (0.9, 1.0)];
            let found: Vec<Option<&PointStats>> = conds.iter().map(|&(d, n)| find(d, n)).collect();
            let tc: Vec<Option<f64>> = found
                .iter()
                .map(|x| x.and_then(|x| x.censored_relief_s()))
                .collect();
            let cells = found
                .iter()
                .map(|x| x.map(|x| x.relief_text()).unwrap_or("—".into()))
                .collect();
            let density_trend = if tc[..3].iter().any(|x| x.is_none()) {
                Verdict::NoData
            } else {
                Verdict::of(strictly_increasing(
                    &tc[..3].iter().map(|x| x.unwrap()).collect::<Vec<_>>(),
                ))
            };
            let chain_trend = match (tc[2], tc[3]) {
                (Some(a), Some(b)) => Verdict::of(a < b),
                _ => Verdict::NoData,
            };
            ProtocolRow {
                stop_generation: sg,
                exit: ex,
                spacing_s_per_bead: sp,
                cells,
                density_trend,
                chain_trend,
            }
        })
        .collect()
}

fn md_escape(s: &str) -> String {
    s.replace('|', "\\|")
}

/// The whole report as Markdown. `header`: lines placed under the title (how it was produced).
pub fn report(root: &Path, header: &str) -> String {
    let claims = evaluate(root);
    let mut s = String::from("# Reproduction of the paper's claims\n\n");
    if !header.is_empty() {
        s.push_str(header.trim_end());
        s.push_str("\n\n");
    }
    let count = |v: Verdict| claims.iter().filter(|c| c.verdict == v).count();
    let _ = writeln!(
        s,
        "{} claims: {} hold, {} differ, {} without data.\n",
        claims.len(),
        count(Verdict::Holds),
        count(Verdict::Differs),
        count(Verdict::NoData)
    );
    s.push_str(
        "How to read the numbers. Means are over the complete replicates of a condition. A \
         relief time is the first time after the minimum of ⟨|v_x|⟩ at which ⟨|v_x|⟩ ≥ 0.95 v0; \
         a replicate that never gets there within t_max is *unrelieved*. \"relieved k/n\" is the \
         relieved fraction; \"τ̄ … over relieved\" is the mean (± sample std) **over the relieved \
         replicates only**; τ_c = f·τ̄ + (1 − f)·t_max counts every unrelieved replicate as t_max \
         (a lower bound of the true mean), and trends and ratios use τ_c. S_x is the nematic \
         order (0 by definition without bonds). \"Loaded min S_x\" is the minimum of S_x over \
         the samples with at least half of the run's configured bead count N in the axon \
         (`min_nematic_order_loaded`), which leaves out the filling start and the draining tail \
         where a few beads remain and S_x is noise; the order rows judge it and print the \
         whole-run minimum next to it. SF is the shape factor at that minimum. Kendall τ is the \
         rank correlation (+1: strictly rising, −1: strictly falling). Fig 5G, H fit a sigmoid \
         in log10 k to τ_c of the rates k > 0 (Levenberg–Marquardt, `axonjam_io::fit`; the \
         plots' fig5g/h_sigmoid.json fit the relieved replicates instead, so their numbers \
         differ); R² is on the condition means, the slope is dτ/dlog10 k at the midpoint, SE \
         the pooled standard error of τ_c over the replicates; with 5 rates and 4 parameters \
         R² alone is a weak test, hence the step and midpoint conditions.\n\n",
    );
    s.push_str(
        "| panel | claim of the paper | rule | measured | verdict |\n|---|---|---|---|---|\n",
    );
    for c in &claims {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | **{}** |",
            md_escape(&c.figure),
            md_escape(&c.claim),
            md_escape(&c.rule),
            md_escape(&c.measured),
            c.verdict.as_str()
        );
    }
    s.push_str("\n## Protocol sensitivity (not in the paper)\n\n");
    match load_preset(&root.join("protocol"), "protocol") {
        Err(_) => s.push_str("No data (no protocol/conditions_summary.csv).\n"),
        Ok(p) => {
            let rows = protocol_rows(&p);
            s.push_str(
                "Fig 2's densities (N_chain = 5) and Fig 4D's N_chain = 1 vs 5 at 0.9 φmax under \
                 every combination of `protocol.stop_generation`, `protocol.exit` and the \
                 injection spacing (`protocol.injection_interval_s_per_bead`: 0.01 s, the \
                 paper's, and 0.5 s, one chain length per chain, run for 90 s). Trends: \
                 **density** = τ_c(0.3) < τ_c(0.6) < τ_c(0.9); **N** = τ_c(N = 5) < τ_c(N = 1) \
                 at 0.9 φmax. The defaults are not tuned.\n\n\
                 | stop_generation | exit | spacing (s/bead) | 0.3 φmax, N=5 | 0.6 φmax, N=5 \
                 | 0.9 φmax, N=5 | 0.9 φmax, N=1 | density trend | N trend |\n\
                 |---|---|---|---|---|---|---|---|---|\n",
            );
            for r in &rows {
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {} | **{}** | **{}** |",
                    r.stop_generation,
                    r.exit,
                    r.spacing_s_per_bead,
                    r.cells.join(" | "),
                    r.density_trend.as_str(),
                    r.chain_trend.as_str()
                );
            }
            let both: Vec<String> = rows
                .iter()
                .filter(|r| r.density_trend == Verdict::Holds && r.chain_trend == Verdict::Holds)
                .map(|r| {
                    format!(
                        "({}, {}, {})",
                        r.stop_generation, r.exit, r.spacing_s_per_bead
                    )
                })
                .collect();
            let _ = writeln!(
                s,
                "\nCombinations reproducing both of the paper's trends: {}.",
                if both.is_empty() {
                    "none".to_string()
                } else {
                    both.join(", ")
                }
            );
        }
    }
    s
}

/// Writes `root/REPRODUCTION.md` (atomically) and returns its path.
pub fn write_report(root: &Path, header: &str) -> io::Result<PathBuf> {
    let path = root.join(REPORT_FILE);
    axonjam_io::run_dir::write_atomic(&path, report(root, header).as_bytes())?;
    Ok(path)
}
