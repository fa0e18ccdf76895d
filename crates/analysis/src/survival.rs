//! Time-to-event statistics with right censoring: the Kaplan–Meier estimator (Greenwood's
//! variance), its median with the Brookmeyer–Crowley 95 % interval on the log(−log S) scale,
//! the restricted mean survival time (RMST) up to a horizon with its standard error, and the
//! log-rank test for two or more groups (chi-square on k − 1 degrees of freedom).
//!
//! The claims report uses them on relief times: a jammed replicate that relieved is an event at
//! its relief time, one that never relieved is censored at its run's t_max. With every
//! censoring at t_max, the RMST up to t_max equals the mean of min(T, t_max), i.e. the censored
//! mean τ_c of the report; the median and the log-rank test are what censoring changes.
//!
//! Written here: the maintained survival crates either need a newer Rust than the workspace's
//! 1.89 (`survival` 2.x) or bring a large dependency tree for these few formulas.

use statrs::distribution::{ChiSquared, ContinuousCDF};

/// The two-sided 95 % normal quantile z_{0.975}.
pub const Z95: f64 = 1.959_963_984_540_054;

/// One observation: the time, and whether the event happened then (`false`: censored then).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Obs {
    pub t: f64,
    pub event: bool,
}

impl Obs {
    pub fn event(t: f64) -> Obs {
        Obs { t, event: true }
    }
    pub fn censored(t: f64) -> Obs {
        Obs { t, event: false }
    }
}

/// One distinct time of the Kaplan–Meier curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KmStep {
    pub t: f64,
    /// Observations with time ≥ t.
    pub at_risk: usize,
    pub events: usize,
    pub censored: usize,
    /// S(t) just after t.
    pub survival: f64,
    /// Greenwood's sum Σ_{t_i ≤ t} d_i / (n_i (n_i − d_i)) (∞ once S = 0).
    pub greenwood: f64,
}

/// The median of a Kaplan–Meier curve: a time, or not reached (S stays above 1/2 up to the last
/// observation, e.g. every replicate censored at t_max).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Median {
    At(f64),
    /// S > 1/2 up to this time (the last observation).
    Beyond(f64),
}

impl Median {
    /// "12.30 s" or "> 30.00 s".
    pub fn text(&self) -> String {
        match self {
            Median::At(t) => format!("{t:.2} s"),
            Median::Beyond(t) => format!("> {t:.2} s"),
        }
    }
}

/// A median with its 95 % interval: `lo`/`hi` `None` when the curve does not reach the bound.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MedianCi {
    pub median: Median,
    pub lo: Option<f64>,
    pub hi: Option<f64>,
}

impl MedianCi {
    /// "12.30 s [8.00, 20.00]" with "—" / "> t_last" for an unreached bound.
    pub fn text(&self, t_last: f64) -> String {
        let b = |x: Option<f64>, hi: bool| match x {
            Some(x) => format!("{x:.2}"),
            None if hi => format!("> {t_last:.2}"),
            None => "—".into(),
        };
        format!(
            "{} [{}, {}]",
            self.median.text(),
            b(self.lo, false),
            b(self.hi, true)
        )
    }
}

/// A Kaplan–Meier curve.
#[derive(Clone, Debug, PartialEq)]
pub struct KaplanMeier {
    pub n: usize,
    pub steps: Vec<KmStep>,
}

/// Checks the observations: finite, non-negative times.
fn check(obs: &[Obs]) -> Result<(), String> {
    match obs.iter().find(|o| !(o.t.is_finite() && o.t >= 0.0)) {
        Some(o) => Err(format!(
            "survival time {} is not allowed: times must be finite and ≥ 0",
            o.t
        )),
        None => Ok(()),
    }
}

/// The distinct times of `obs`, ascending, with (events, censored) at each.
fn distinct_times(obs: &[Obs]) -> Vec<(f64, usize, usize)> {
    let mut v: Vec<Obs> = obs.to_vec();
    v.sort_by(|a, b| a.t.total_cmp(&b.t));
    let mut out: Vec<(f64, usize, usize)> = Vec::new();
    for o in v {
        match out.last_mut() {
            Some(last) if last.0 == o.t => {
                if o.event {
                    last.1 += 1
                } else {
                    last.2 += 1
                }
            }
            _ => out.push((o.t, o.event as usize, (!o.event) as usize)),
        }
    }
    out
}

impl KaplanMeier {
    /// The curve of `obs`. Ties: events at a time come before censorings at the same time (the
    /// usual convention: a censored observation was at risk of the events at its time).
    pub fn fit(obs: &[Obs]) -> Result<KaplanMeier, String> {
        check(obs)?;
        let mut at_risk = obs.len();
        let (mut s, mut gw) = (1.0f64, 0.0f64);
        let mut steps = Vec::new();
        for (t, d, c) in distinct_times(obs) {
            if d > 0 {
                s *= 1.0 - d as f64 / at_risk as f64;
                gw += if d < at_risk {
                    d as f64 / (at_risk as f64 * (at_risk - d) as f64)
                } else {
                    f64::INFINITY
                };
            }
            steps.push(KmStep {
                t,
                at_risk,
                events: d,
                censored: c,
                survival: s,
                greenwood: gw,
            });
            at_risk -= d + c;
        }
        Ok(KaplanMeier {
            n: obs.len(),
            steps,
        })
    }

    /// S(t): the survival just after the last step at or before t (1 before the first).
    pub fn survival_at(&self, t: f64) -> f64 {
        self.steps
            .iter()
            .take_while(|s| s.t <= t)
            .last()
            .map_or(1.0, |s| s.survival)
    }

    /// The last observed time (0 without observations).
    pub fn t_last(&self) -> f64 {
        self.steps.last().map_or(0.0, |s| s.t)
    }

    /// The median: the first time with S(t) ≤ 1/2 (relative 1e-12, so 0.5 computed in floating
    /// point counts), else not reached.
    pub fn median(&self) -> Median {
        self.steps
            .iter()
            .find(|s| s.survival <= 0.5 + 1e-12)
            .map_or(Median::Beyond(self.t_last()), |s| Median::At(s.t))
    }

    /// The median with the Brookmeyer–Crowley 95 % interval, log-log transform: the times t
    /// whose curve value is compatible with S = 1/2,
    /// |log(−log S(t)) − log(−log ½)| ≤ z·√(Greenwood(t)) / |log S(t)|,
    /// from the first step time that satisfies it to the first step time after which S lies
    /// below the band (`hi` `None`: the curve never leaves it, "not reached").
    pub fn median_ci(&self) -> MedianCi {
        let g0 = (-(0.5f64).ln()).ln();
        // +1: S(t) below the band (too small), 0 inside, −1 above (too large).
        let side = |s: &KmStep| -> i32 {
            if s.survival <= 0.0 {
                return 1;
            }
            if s.survival >= 1.0 {
                return -1;
            }
            let ls = s.survival.ln();
            let g = (-ls).ln();
            let se = s.greenwood.sqrt() / ls.abs();
            // log(−log S) rises as S falls.
            if !se.is_finite() {
                return 0;
            }
            if g - g0 > Z95 * se {
                1
            } else if g0 - g > Z95 * se {
                -1
            } else {
                0
            }
        };
        let ev: Vec<&KmStep> = self.steps.iter().filter(|s| s.events > 0).collect();
        let lo = ev.iter().find(|s| side(s) >= 0).map(|s| s.t);
        let hi = ev.iter().find(|s| side(s) == 1).map(|s| s.t);
        MedianCi {
            median: self.median(),
            lo,
            hi,
        }
    }

    /// The restricted mean survival time ∫₀^τ S(t) dt and its standard error,
    /// Var = Σ_{t_i ≤ τ} A_i² d_i / (n_i (n_i − d_i)), A_i = ∫_{t_i}^τ S(t) dt (Klein &
    /// Moeschberger §4.5; a term with n_i = d_i has A_i = 0 and adds nothing).
    pub fn rmst(&self, tau: f64) -> (f64, f64) {
        // Knots: 0, the event times ≤ τ, τ; S is constant between them.
        let ev: Vec<&KmStep> = self
            .steps
            .iter()
            .filter(|s| s.events > 0 && s.t <= tau)
            .collect();
        let mut area = 0.0;
        let (mut prev_t, mut prev_s) = (0.0, 1.0);
        for s in &ev {
            area += prev_s * (s.t - prev_t);
            prev_t = s.t;
            prev_s = s.survival;
        }
        area += prev_s * (tau - prev_t).max(0.0);
        let mut var = 0.0;
        let mut tail = 0.0; // ∫_{ev[i].t}^τ S
        for i in (0..ev.len()).rev() {
            let next_t = if i + 1 < ev.len() { ev[i + 1].t } else { tau };
            tail += ev[i].survival * (next_t - ev[i].t).max(0.0);
            let (n, d) = (ev[i].at_risk as f64, ev[i].events as f64);
            if n > d {
                var += tail * tail * d / (n * (n - d));
            }
        }
        (area, var.sqrt())
    }
}

/// The log-rank test of k ≥ 2 groups.
#[derive(Clone, Debug, PartialEq)]
pub struct LogRank {
    /// Observed events per group.
    pub observed: Vec<f64>,
    /// Expected events per group under equal hazards.
    pub expected: Vec<f64>,
    /// The chi-square statistic, k − 1 degrees of freedom.
    pub chi2: f64,
    pub df: usize,
    /// P(χ²_df ≥ chi2); 1 when no group had an event or the variance is singular.
    pub p: f64,
}

impl LogRank {
    /// "log-rank χ² 16.79 (1 df), p 4.2e-5".
    pub fn text(&self) -> String {
        format!(
            "log-rank χ² {:.2} ({} df), p {}",
            self.chi2,
            self.df,
            p_text(self.p)
        )
    }
}

/// A p-value in 2 significant digits.
pub fn p_text(p: f64) -> String {
    if p >= 0.01 {
        format!("{p:.2}")
    } else {
        format!("{p:.1e}")
    }
}

/// The log-rank test of `groups` (k ≥ 2; groups without observations are left out).
/// Statistic (O − E)ᵀ V⁻¹ (O − E) on the first k − 1 groups, V the hypergeometric covariance
/// Σ_t d(n − d)/(n − 1) · (n_j/n)(δ_jl − n_l/n); p from the chi-square distribution.
pub fn log_rank(groups: &[&[Obs]]) -> Result<LogRank, String> {
    for g in groups {
        check(g)?;
    }
    let groups: Vec<&[Obs]> = groups.iter().copied().filter(|g| !g.is_empty()).collect();
    let k = groups.len();
    if k < 2 {
        return Err(format!(
            "the log-rank test needs at least 2 groups with observations, got {k}"
        ));
    }
    let all: Vec<Obs> = groups.iter().flat_map(|g| g.iter().copied()).collect();
    let times: Vec<f64> = distinct_times(&all)
        .into_iter()
        .filter(|x| x.1 > 0)
        .map(|x| x.0)
        .collect();
    let mut o = vec![0.0; k];
    let mut e = vec![0.0; k];
    let mut v = vec![vec![0.0; k]; k];
    for &t in &times {
        let nj: Vec<f64> = groups
            .iter()
            .map(|g| g.iter().filter(|x| x.t >= t).count() as f64)
            .collect();
        let dj: Vec<f64> = groups
            .iter()
            .map(|g| g.iter().filter(|x| x.event && x.t == t).count() as f64)
            .collect();
        let n: f64 = nj.iter().sum();
        let d: f64 = dj.iter().sum();
        let f = if n > 1.0 {
            d * (n - d) / (n - 1.0)
        } else {
            0.0
        };
        for j in 0..k {
            o[j] += dj[j];
            e[j] += d * nj[j] / n;
            for l in 0..k {
                let delta = if j == l { 1.0 } else { 0.0 };
                v[j][l] += f * nj[j] / n * (delta - nj[l] / n);
            }
        }
    }
    let m = k - 1;
    let diff: Vec<f64> = (0..m).map(|j| o[j] - e[j]).collect();
    let a: Vec<Vec<f64>> = (0..m).map(|j| v[j][..m].to_vec()).collect();
    let chi2 = solve(a, diff.clone())
        .map(|x| x.iter().zip(&diff).map(|(a, b)| a * b).sum::<f64>())
        .filter(|c| c.is_finite())
        .unwrap_or(0.0)
        .max(0.0);
    let p = if chi2 > 0.0 {
        ChiSquared::new(m as f64).map(|c| c.sf(chi2)).unwrap_or(1.0)
    } else {
        1.0
    };
    Ok(LogRank {
        observed: o,
        expected: e,
        chi2,
        df: m,
        p,
    })
}

/// Solves A x = b by Gaussian elimination with partial pivoting; `None` when A is singular.
fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    let scale = a
        .iter()
        .flatten()
        .fold(0.0f64, |m, x| m.max(x.abs()))
        .max(f64::MIN_POSITIVE);
    for c in 0..n {
        let p = (c..n).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if a[p][c].abs() <= 1e-12 * scale {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        let (top, rest) = a.split_at_mut(c + 1);
        let pivot = &top[c];
        for (k, row) in rest.iter_mut().enumerate() {
            let f = row[c] / pivot[c];
            for (x, p) in row[c..].iter_mut().zip(&pivot[c..]) {
                *x -= f * p;
            }
            b[c + 1 + k] -= f * b[c];
        }
    }
    let mut x = vec![0.0; n];
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|j| a[r][j] * x[j]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    Some(x)
}
