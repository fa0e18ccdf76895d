//! Effects with 95 % intervals and the threshold rules applied to them.
//!
//! A judge is a set of **effects** (a statistic of the per-replicate data of some conditions:
//! a condition mean, a difference, a ratio, a spread, a rank correlation of condition means)
//! each with a **rule** (a threshold: [`Rule::Above`], [`Rule::Below`], [`Rule::Inside`]). An
//! effect holds when its whole 95 % interval lies on the rule's side, differs when the whole
//! interval lies on the other side, and is undecided when the interval straddles the
//! threshold. A claim of several effects holds if every effect holds, differs if one differs,
//! and is undecided otherwise ([`Verdict::all`]).
//!
//! The intervals: order, shape and chain observables by the stratified bootstrap over
//! replicates ([`mean_effect`], [`crate::bootstrap`]); relief times by the survival methods
//! ([`rmst_difference`], [`rmst_ratio`]: Kaplan–Meier RMST up to t_max with its SE, normal
//! interval, the ratio on the log scale), or by the bootstrap of replicates for statistics of
//! many conditions ([`relief_effect`]: a sigmoid fit, rank correlations).
//!
//! Converting a judge of the old form (a condition mean compared with a threshold) is: name the
//! per-replicate statistic (a [`RunConditions`] column), write the effect as a function of the
//! condition means, and give its rule, e.g.
//! `mean_effect("SF(N=5) − SF(N=1)", &[n1, n5], |r| r.shape_factor_at_min_nematic_loaded,
//! |m| Some(m[1] - m[0]), Rule::Above(0.0))`, then `Judged::decided(measured, effects)`.

use super::data::PointStats;
use super::rules::{Verdict, MIN_REPLICATES};
use crate::bootstrap::{self, percentile, Interval, RESAMPLES};
use crate::survival::{KaplanMeier, Obs};
use axonjam_io::results::RunConditions;

/// The threshold rule of an effect.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Rule {
    /// Holds when the interval lies above the value (its lower end > it), differs when it lies
    /// at or below it (upper end ≤ it).
    Above(f64),
    /// Holds when the interval lies below the value (upper end < it), differs when at or above.
    Below(f64),
    /// Holds when the interval lies inside [a, b], differs when it lies outside it entirely.
    Inside(f64, f64),
}

impl Rule {
    pub fn decide(&self, i: &Interval) -> Verdict {
        match *self {
            Rule::Above(t) if i.lo > t => Verdict::Holds,
            Rule::Above(t) if i.hi <= t => Verdict::Differs,
            Rule::Below(t) if i.hi < t => Verdict::Holds,
            Rule::Below(t) if i.lo >= t => Verdict::Differs,
            Rule::Inside(a, b) if i.lo >= a && i.hi <= b => Verdict::Holds,
            Rule::Inside(a, b) if i.hi < a || i.lo > b => Verdict::Differs,
            _ => Verdict::Undecided,
        }
    }
    pub fn text(&self) -> String {
        match self {
            Rule::Above(t) => format!("> {t}"),
            Rule::Below(t) => format!("< {t}"),
            Rule::Inside(a, b) => format!("in [{a}, {b}]"),
        }
    }
}

/// How an interval was made.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Stratified expanded-percentile bootstrap over replicates.
    Bootstrap,
    /// Kaplan–Meier RMST up to t_max, normal interval (difference: SEs in quadrature; ratio:
    /// on the log scale).
    Rmst,
    /// A conservative normal bound: mean ± z·(mean per-sample std)/√n of a time-averaged
    /// ensemble mean (the std of a time average is at most the average std).
    Bound,
    /// A deterministic quantity: no replicate noise.
    Exact,
}

impl Method {
    fn tag(self) -> &'static str {
        match self {
            Method::Bootstrap => "bootstrap",
            Method::Rmst => "KM",
            Method::Bound => "bound",
            Method::Exact => "exact",
        }
    }
}

/// One effect of a claim with its interval and rule.
#[derive(Clone, Debug, PartialEq)]
pub struct Effect {
    pub label: String,
    pub interval: Interval,
    pub rule: Rule,
    pub method: Method,
    /// The smallest number of replicates of the conditions it uses.
    pub n: usize,
    /// The conditions (preset, point) whose replicates it is taken over: where more replicates
    /// can narrow its interval (`axonjam reproduce --adaptive`). Empty for exact effects.
    pub conditions: Vec<(String, usize)>,
}

impl Effect {
    /// The rule on the interval; undecided below [`MIN_REPLICATES`] (but for exact effects).
    pub fn verdict(&self) -> Verdict {
        if self.method != Method::Exact && self.n < MIN_REPLICATES {
            return Verdict::Undecided;
        }
        self.rule.decide(&self.interval)
    }
    /// "N=1/N=5 RMST ratio 3.10 [2.40, 4.00] (KM) in [2.5, 4.5]: undecided".
    pub fn text(&self) -> String {
        let i = self.interval;
        format!(
            "{} {} [{}, {}] ({}) {}: {}",
            self.label,
            num(i.estimate),
            num(i.lo),
            num(i.hi),
            self.method.tag(),
            self.rule.text(),
            self.verdict().as_str()
        )
    }
}

/// The (preset, point) of each of `points`.
fn conditions_of(points: &[&PointStats]) -> Vec<(String, usize)> {
    points.iter().map(|p| (p.preset.clone(), p.point)).collect()
}

/// A number in 3 significant digits (at least 2 decimals below 10).
fn num(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x:.2}");
    }
    let d = (2 - x.abs().log10().floor() as i32).clamp(0, 4) as usize;
    format!("{x:.d$}")
}

/// The per-replicate values of `stat` at a point (complete runs with a finite value).
pub fn replicate_values(p: &PointStats, stat: fn(&RunConditions) -> Option<f64>) -> Vec<f64> {
    p.runs
        .iter()
        .filter_map(stat)
        .filter(|x| x.is_finite())
        .collect()
}

/// `f` of the condition means of `stat` at `points`, bootstrapped over replicates. `None`
/// when a point has no per-replicate value.
pub fn mean_effect(
    label: impl Into<String>,
    points: &[&PointStats],
    stat: fn(&RunConditions) -> Option<f64>,
    f: impl Fn(&[f64]) -> Option<f64>,
    rule: Rule,
) -> Option<Effect> {
    let groups: Vec<Vec<f64>> = points.iter().map(|p| replicate_values(p, stat)).collect();
    let n = groups.iter().map(|g| g.len()).min()?;
    let stat = |gs: &[Vec<f64>]| {
        let means: Option<Vec<f64>> = gs.iter().map(|g| bootstrap::mean(g)).collect();
        f(&means?)
    };
    let interval = percentile(&groups, stat, RESAMPLES, bootstrap::SEED)?;
    Some(Effect {
        label: label.into(),
        interval,
        rule,
        method: Method::Bootstrap,
        n,
        conditions: conditions_of(points),
    })
}

/// The RMST up to `tau` of observations.
fn rmst_of(obs: &[Obs], tau: f64) -> Option<f64> {
    KaplanMeier::fit(obs).ok().map(|k| k.rmst(tau).0)
}

/// `f` of the conditions' RMSTs up to their t_max, bootstrapped over replicates (jammed
/// replicates: relieved ones as events, the others censored at t_max).
pub fn relief_effect(
    label: impl Into<String>,
    points: &[&PointStats],
    f: impl Fn(&[f64]) -> Option<f64>,
    rule: Rule,
) -> Option<Effect> {
    let groups: Vec<Vec<Obs>> = points.iter().map(|p| p.relief_obs()).collect();
    let taus: Vec<f64> = points.iter().map(|p| p.t_max_s).collect();
    let n = groups.iter().map(|g| g.len()).min()?;
    let stat = |gs: &[Vec<Obs>]| {
        let r: Option<Vec<f64>> = gs.iter().zip(&taus).map(|(g, t)| rmst_of(g, *t)).collect();
        f(&r?)
    };
    let interval = percentile(&groups, stat, RESAMPLES, bootstrap::SEED)?;
    Some(Effect {
        label: label.into(),
        interval,
        rule,
        method: Method::Bootstrap,
        n,
        conditions: conditions_of(points),
    })
}

/// RMST(b) − RMST(a) up to each condition's t_max, SEs in quadrature, normal interval.
pub fn rmst_difference(
    label: impl Into<String>,
    a: &PointStats,
    b: &PointStats,
    rule: Rule,
) -> Option<Effect> {
    let ((ra, sa), (rb, sb)) = (a.rmst()?, b.rmst()?);
    Some(Effect {
        label: label.into(),
        interval: Interval::normal(rb - ra, (sa * sa + sb * sb).sqrt()),
        rule,
        method: Method::Rmst,
        n: a.relief_obs().len().min(b.relief_obs().len()),
        conditions: conditions_of(&[a, b]),
    })
}

/// RMST(a) / RMST(b), interval exp(log ratio ± z·√((s_a/r_a)² + (s_b/r_b)²)).
pub fn rmst_ratio(
    label: impl Into<String>,
    a: &PointStats,
    b: &PointStats,
    rule: Rule,
) -> Option<Effect> {
    let ((ra, sa), (rb, sb)) = (a.rmst()?, b.rmst()?);
    if ra <= 0.0 || rb <= 0.0 {
        return None;
    }
    let l = Interval::normal(
        (ra / rb).ln(),
        ((sa / ra).powi(2) + (sb / rb).powi(2)).sqrt(),
    );
    Some(Effect {
        label: label.into(),
        interval: Interval {
            estimate: l.estimate.exp(),
            lo: l.lo.exp(),
            hi: l.hi.exp(),
        },
        rule,
        method: Method::Rmst,
        n: a.relief_obs().len().min(b.relief_obs().len()),
        conditions: conditions_of(&[a, b]),
    })
}

/// An exact (deterministic) effect: its interval is the value.
pub fn exact(label: impl Into<String>, value: f64, rule: Rule, n: usize) -> Effect {
    Effect {
        label: label.into(),
        interval: Interval {
            estimate: value,
            lo: value,
            hi: value,
        },
        rule,
        method: Method::Exact,
        n,
        conditions: Vec::new(),
    }
}

/// Kendall's τ_a of (xs, ys) as an effect function's helper.
pub fn tau_of(xs: &[f64], ys: &[f64]) -> Option<f64> {
    super::stats::kendall_tau(xs, ys)
}

/// The replicate counts of the effects: (min, max) over them.
pub fn replicate_range(effects: &[Effect]) -> Option<(usize, usize)> {
    let n = effects.iter().map(|e| e.n);
    Some((n.clone().min()?, n.max()?))
}
