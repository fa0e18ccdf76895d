//! The statistical rules the judges apply: Kendall's τ, strict monotonicity, the spread of a set
//! of values and the sigmoid check of Fig 5G, H.

use super::rules::{Verdict, SIGMOID_R2, SIGMOID_STEP_SE};
use crate::fit::{fit_sigmoid, Sigmoid};
use std::fmt::Write as _;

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

/// max − min of the values (−∞ for none).
pub(super) fn spread(v: &[f64]) -> f64 {
    v.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        - v.iter().cloned().fold(f64::INFINITY, f64::min)
}

/// The sigmoid check of Fig 5G, H on the condition means τ_c at rates k > 0.
#[derive(Clone, Debug, PartialEq)]
pub struct SigmoidCheck {
    /// The fitted curve τ(x), x = log10 k (None: fewer than 4 rates k > 0, or no fit).
    pub fit: Option<Sigmoid>,
    /// R² of the curve on the condition means (None: no fit, or the means are all equal).
    pub r2: Option<f64>,
    /// |τ(x_max) − τ(x_min)|: the fitted change over the swept range \[s\].
    pub step_s: Option<f64>,
    /// Pooled standard error of the condition means, √(mean SE²) \[s\] (None: no replicate spread).
    pub se_s: Option<f64>,
    /// The positive rates fitted \[1/s\], ascending.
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
    let y_spread = spread(&y);
    out.r2 = fit.r_squared(&x, &y);
    if out.r2.is_none() || y_spread <= 1e-12 * y.iter().fold(1.0f64, |m, v| m.max(v.abs())) {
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
