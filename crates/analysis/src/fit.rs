//! Least-squares fit of the sigmoid of Fig 5G, H:
//! τ(x) = τ_lo + (τ_hi − τ_lo) / (1 + exp(−(x − x0)/w)), x = log10 k,
//! by Levenberg–Marquardt (analytic Jacobian, 4 × 4 normal equations) from several starts.
//! Used by the claims report ([`crate::claims`], on the condition means) and the plots
//! (`axonjam_viz::plot`, which re-exports this module as `plot::fit`, on the replicates).
//!
//! The parameters are reported with w > 0, so τ_lo is the limit at low rate and τ_hi the limit at
//! high rate (a falling curve has τ_hi < τ_lo); x0 is the midpoint (log10 of the rate) and w the
//! width in decades (the slope at the midpoint is (τ_hi − τ_lo)/(4w)).

use serde::Serialize;

/// Fitted sigmoid parameters and fit quality.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct Sigmoid {
    /// Limit at low rate \[s\].
    pub tau_lo: f64,
    /// Limit at high rate \[s\].
    pub tau_hi: f64,
    /// Midpoint, log10 of the rate.
    pub x0: f64,
    /// Width in decades (> 0).
    pub w: f64,
    /// Sum of squared residuals \[s²\].
    pub sse: f64,
    /// Number of data points fitted.
    pub n: usize,
}

impl Sigmoid {
    pub fn eval(&self, x: f64) -> f64 {
        sigmoid([self.tau_lo, self.tau_hi, self.x0, self.w], x)
    }

    /// The midpoint rate 10^x0 \[1/s\].
    pub fn midpoint_rate(&self) -> f64 {
        10f64.powf(self.x0)
    }

    /// Slope dτ/dx at the midpoint [s per decade].
    pub fn midpoint_slope(&self) -> f64 {
        (self.tau_hi - self.tau_lo) / (4.0 * self.w)
    }

    /// Root-mean-square residual \[s\].
    pub fn rms(&self) -> f64 {
        (self.sse / self.n.max(1) as f64).sqrt()
    }

    /// The coefficient of determination of the curve on the points (x, y):
    /// R² = 1 − Σ(y − τ(x))² / Σ(y − ȳ)². `None` without points or when the y are all equal
    /// (no variance to explain: a flat line is not a sigmoid, and R² would be 0/0).
    pub fn r_squared(&self, x: &[f64], y: &[f64]) -> Option<f64> {
        let n = x.len().min(y.len());
        if n == 0 {
            return None;
        }
        let mean = y[..n].iter().sum::<f64>() / n as f64;
        let sst: f64 = y[..n].iter().map(|v| (v - mean).powi(2)).sum();
        let sse: f64 = x[..n]
            .iter()
            .zip(&y[..n])
            .map(|(&xi, &yi)| (yi - self.eval(xi)).powi(2))
            .sum();
        let scale = y[..n]
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()))
            .max(1e-300);
        if sst.is_nan() || sst <= 1e-24 * scale * scale * n as f64 || !sse.is_finite() {
            return None;
        }
        Some(1.0 - sse / sst)
    }

    /// True if the width sits at the upper bound [`fit_sigmoid`] allows (the x range of the data
    /// fitted, `span`): the data show no plateau and the "sigmoid" is a straight line.
    pub fn w_at_upper_bound(&self, span: f64) -> bool {
        self.w >= 0.999 * span
    }
}

fn sigmoid(p: [f64; 4], x: f64) -> f64 {
    let [lo, hi, x0, w] = p;
    lo + (hi - lo) * logistic((x - x0) / w)
}

fn logistic(z: f64) -> f64 {
    if z >= 0.0 {
        1.0 / (1.0 + (-z).exp())
    } else {
        let e = z.exp();
        e / (1.0 + e)
    }
}

fn sse(p: [f64; 4], x: &[f64], y: &[f64]) -> f64 {
    x.iter()
        .zip(y)
        .map(|(&xi, &yi)| (yi - sigmoid(p, xi)).powi(2))
        .sum()
}

/// Solves the 4 × 4 system `a x = b` (Gaussian elimination with partial pivoting).
fn solve4(mut a: [[f64; 4]; 4], mut b: [f64; 4]) -> Option<[f64; 4]> {
    for c in 0..4 {
        let piv = (c..4).max_by(|&i, &j| a[i][c].abs().partial_cmp(&a[j][c].abs()).unwrap())?;
        if a[piv][c].abs() < 1e-300 {
            return None;
        }
        a.swap(c, piv);
        b.swap(c, piv);
        let pivot = a[c];
        for r in c + 1..4 {
            let f = a[r][c] / pivot[c];
            for (x, p) in a[r][c..].iter_mut().zip(&pivot[c..]) {
                *x -= f * p;
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = [0.0; 4];
    for r in (0..4).rev() {
        let s: f64 = (r + 1..4).map(|k| a[r][k] * x[k]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Levenberg–Marquardt from `p`; returns the parameters and their SSE.
fn lm(mut p: [f64; 4], x: &[f64], y: &[f64], wmin: f64, wmax: f64) -> ([f64; 4], f64) {
    let mut cost = sse(p, x, y);
    let mut lambda = 1e-3;
    for _ in 0..500 {
        let mut jtj = [[0.0; 4]; 4];
        let mut jtr = [0.0; 4];
        for (&xi, &yi) in x.iter().zip(y) {
            let [lo, hi, x0, w] = p;
            let z = (xi - x0) / w;
            let s = logistic(z);
            let ds = s * (1.0 - s);
            // ∂f/∂(lo, hi, x0, w)
            let j = [1.0 - s, s, -(hi - lo) * ds / w, -(hi - lo) * ds * z / w];
            let r = yi - sigmoid(p, xi);
            for a in 0..4 {
                jtr[a] += j[a] * r;
                for b in 0..4 {
                    jtj[a][b] += j[a] * j[b];
                }
            }
        }
        let mut improved = false;
        for _ in 0..30 {
            let mut a = jtj;
            for d in 0..4 {
                a[d][d] += lambda * jtj[d][d].max(1e-12);
            }
            let Some(delta) = solve4(a, jtr) else {
                lambda *= 10.0;
                continue;
            };
            let mut q = p;
            for d in 0..4 {
                q[d] += delta[d];
            }
            q[3] = q[3].abs().clamp(wmin, wmax).copysign(q[3]);
            let c = sse(q, x, y);
            if c.is_finite() && c < cost {
                let rel = (cost - c) / cost.max(1e-300);
                p = q;
                cost = c;
                lambda = (lambda * 0.3).max(1e-12);
                improved = rel > 1e-14;
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    (p, cost)
}

/// Fits the sigmoid to points (x, y); needs at least 4 points with at least 2 distinct x.
/// Starts from every data x (and midpoints between them) as x0, with both orientations, and keeps
/// the best fit. The width is kept between 1e-3 of the x range (a step is then a steep sigmoid)
/// and the x range (data without a visible plateau, e.g. a straight line, then give a sigmoid
/// at its widest rather than plateaus far outside the data; `w` equal to the x range flags it).
pub fn fit_sigmoid(x: &[f64], y: &[f64]) -> Option<Sigmoid> {
    let n = x.len().min(y.len());
    if n < 4 {
        return None;
    }
    let (x, y) = (&x[..n], &y[..n]);
    let xmin = x.iter().copied().fold(f64::INFINITY, f64::min);
    let xmax = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let span = xmax - xmin;
    if span.is_nan() || span <= 0.0 {
        return None;
    }
    let mean_at = |target: f64| {
        let near: Vec<f64> = x
            .iter()
            .zip(y)
            .filter(|(xi, _)| (**xi - target).abs() <= 0.25 * span)
            .map(|(_, yi)| *yi)
            .collect();
        near.iter().sum::<f64>() / near.len().max(1) as f64
    };
    let (y_lo, y_hi) = (mean_at(xmin), mean_at(xmax));
    let mut xs: Vec<f64> = x.to_vec();
    xs.sort_by(|a, b| a.partial_cmp(b).unwrap());
    xs.dedup();
    let mut starts: Vec<f64> = xs.clone();
    starts.extend(xs.windows(2).map(|w| 0.5 * (w[0] + w[1])));
    let wmin = 1e-3 * span;
    let mut best: Option<([f64; 4], f64)> = None;
    for &x0 in &starts {
        for w in [span / 10.0, span / 4.0, span / 40.0] {
            let (p, c) = lm([y_lo, y_hi, x0, w], x, y, wmin, span);
            if best.is_none_or(|(_, bc)| c < bc) {
                best = Some((p, c));
            }
        }
    }
    let (mut p, cost) = best?;
    if p[3] < 0.0 {
        p = [p[1], p[0], p[2], -p[3]];
    }
    Some(Sigmoid {
        tau_lo: p[0],
        tau_hi: p[1],
        x0: p[2],
        w: p[3],
        sse: cost,
        n,
    })
}
