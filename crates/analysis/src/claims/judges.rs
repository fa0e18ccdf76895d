//! The judges: each reads the presets of its claim (in the order of the row's `presets`, all
//! present: the table handles a missing one) and gives the measured text and the effects with
//! their 95 % intervals and rules (`effect.rs`), from which the verdict follows. Judges shared by
//! several rows are built from their parameters (`sigmoid_trend(FISSION, 1.0)`).

use super::data::{
    close, log_rank_text, no_summary, PointStats, Preset, CHAIN, DENS, DENSITY, FISSION, FUSION,
    STIFFNESS,
};
use super::effect::{
    exact, mean_effect, relief_effect, replicate_range, rmst_difference, rmst_ratio, tau_of,
    Effect, Method, Rule,
};
use super::rules::{
    Verdict, DILATION_N1, DILATION_N5, LATE_T_S, ORDER_KEPT, ORDER_RECOVERED, ORDER_SPREAD,
    RATIO_RANGE, SF_DECAY, SF_NEAR, SF_SPREAD, SF_STRAIGHT_N5, TAU_SIMILAR, TREND_TAU,
};
use super::stats::{kendall_tau, sigmoid_check, spread};
use crate::bootstrap::Interval;
use crate::fit::fit_sigmoid;
use axonjam_io::column;
use axonjam_io::results::{RunConditions, Stat, TimeseriesRow};
use std::fmt::Write as _;

/// What a judge found: the measured numbers as text, the effects with their intervals, and
/// the verdict.
#[derive(Clone, Debug, PartialEq)]
pub struct Judged {
    pub measured: String,
    pub verdict: Verdict,
    /// The effects the verdict was taken on (empty: a verdict without intervals).
    pub effects: Vec<Effect>,
}

impl Judged {
    /// A verdict given directly, without intervals.
    pub fn new(measured: String, verdict: Verdict) -> Judged {
        Judged {
            measured,
            verdict,
            effects: Vec::new(),
        }
    }
    /// No verdict possible; `why` is the measured text.
    pub fn no_data(why: impl Into<String>) -> Judged {
        Judged::new(why.into(), Verdict::NoData)
    }
    /// The verdict of the effects ([`Verdict::all`] of theirs): no data if one could not be
    /// computed (`None`: a condition or its per-replicate data is missing) or there is none.
    pub fn decided(measured: String, effects: Vec<Option<Effect>>) -> Judged {
        let missing = effects.is_empty() || effects.iter().any(|e| e.is_none());
        let effects: Vec<Effect> = effects.into_iter().flatten().collect();
        let verdict = if missing {
            Verdict::NoData
        } else {
            Verdict::all(effects.iter().map(|e| e.verdict()))
        };
        Judged {
            measured,
            verdict,
            effects,
        }
    }
    /// Also requires `other` (a part of the rule without an interval).
    pub fn and(mut self, other: Verdict) -> Judged {
        self.verdict = Verdict::all([self.verdict, other]);
        self
    }
    /// The replicate counts (min, max) of the conditions the effects use.
    pub fn replicates(&self) -> Option<(usize, usize)> {
        replicate_range(&self.effects)
    }
}

/// A judge: the presets of its row, in the row's order, to what it found.
pub type Judge = Box<dyn Fn(&[&Preset]) -> Judged>;

/// A value in 3 decimals, "—" without one.
fn f2(x: Option<f64>) -> String {
    x.map(|x| format!("{x:.3}")).unwrap_or_else(|| "—".into())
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

/// Relief-time trend over a key: (Kendall τ of τ_c, measured text with the Kaplan–Meier
/// figures).
fn relief_trend(series: &[&PointStats], key: &str) -> (Option<f64>, String) {
    let xs: Vec<f64> = series.iter().map(|p| p.num(key).unwrap()).collect();
    let ys: Vec<f64> = series
        .iter()
        .filter_map(|p| p.censored_relief_s())
        .collect();
    let text = series
        .iter()
        .map(|p| format!("k={}: {}", p.values[key], p.km_text()))
        .collect::<Vec<_>>()
        .join("; ");
    if ys.len() != xs.len() {
        return (None, text);
    }
    (kendall_tau(&xs, &ys), text)
}

/// Table 1 / Fig 2: the resolved bead count N of each density is 81, 162, 243 (exact: a
/// configuration value, no replicate noise).
pub fn bead_counts(ps: &[&Preset]) -> Judged {
    let p = ps[0];
    let got: Vec<(f64, Option<usize>, Option<f64>, usize)> = DENS
        .iter()
        .map(|&d| {
            let pt = p.find(&[(DENSITY, d)]);
            (
                d,
                pt.and_then(|pt| p.target_beads(pt.point)),
                pt.and_then(|pt| p.generated_beads_mean(pt.point)),
                pt.map_or(0, |pt| pt.n),
            )
        })
        .collect();
    let measured = got
        .iter()
        .map(|(d, n, g, _)| {
            format!(
                "φ {d}: N {} (generated {})",
                n.map(|n| n.to_string()).unwrap_or("—".into()),
                g.map(|g| format!("{g:.1}")).unwrap_or("—".into())
            )
        })
        .collect::<Vec<_>>()
        .join("; ");
    let effects = got
        .iter()
        .zip([81.0, 162.0, 243.0])
        .map(|((d, n, _, reps), want)| {
            n.map(|n| {
                exact(
                    format!("N at φ {d}"),
                    n as f64,
                    Rule::Inside(want, want),
                    *reps,
                )
            })
        })
        .collect();
    Judged::decided(measured, effects)
}

/// The points of `p` at each density of [`DENS`] with the keys `fixed`, in density order.
fn at_each_density<'a>(
    p: &'a Preset,
    fixed: &[(&'static str, f64)],
) -> Vec<Option<&'a PointStats>> {
    DENS.iter()
        .map(|&d| {
            let mut want = fixed.to_vec();
            want.push((DENSITY, d));
            p.find(&want)
        })
        .collect()
}

/// RMST(b) − RMST(a) > 0 for each consecutive pair of `pts` (labels from `names`).
fn rising_rmst(pts: &[Option<&PointStats>], names: &[String]) -> Vec<Option<Effect>> {
    pts.windows(2)
        .zip(names.windows(2))
        .map(|(w, n)| match (w[0], w[1]) {
            (Some(a), Some(b)) => rmst_difference(
                format!("RMST({}) − RMST({})", n[1], n[0]),
                a,
                b,
                Rule::Above(0.0),
            ),
            _ => None,
        })
        .collect()
}

/// The per-condition Kaplan–Meier texts "φ 0.3: …" and the log-rank test over them.
fn km_texts(pts: &[Option<&PointStats>], names: &[String]) -> String {
    let mut m = names
        .iter()
        .zip(pts)
        .map(|(d, x)| format!("{d}: {}", x.map(|x| x.km_text()).unwrap_or("—".into())))
        .collect::<Vec<_>>()
        .join("; ");
    let found: Vec<&PointStats> = pts.iter().flatten().copied().collect();
    let lr = log_rank_text(&found);
    if !lr.is_empty() {
        let _ = write!(m, "; {lr}");
    }
    m
}

/// The relief time rising over the densities [`DENS`] at the keys `fixed`: RMST(0.6) −
/// RMST(0.3) > 0 and RMST(0.9) − RMST(0.6) > 0 (Kaplan–Meier RMST up to t_max, normal
/// interval).
pub fn relief_rises_with_density(fixed: &'static [(&'static str, f64)]) -> Judge {
    Box::new(move |ps| {
        let pts = at_each_density(ps[0], fixed);
        let names: Vec<String> = DENS.iter().map(|d| format!("φ {d}")).collect();
        Judged::decided(km_texts(&pts, &names), rising_rmst(&pts, &names))
    })
}

/// Loaded min S_x per replicate.
fn loaded_order(r: &RunConditions) -> Option<f64> {
    r.min_nematic_order_loaded
}

/// SF at the loaded min S_x per replicate.
fn loaded_sf(r: &RunConditions) -> Option<f64> {
    r.shape_factor_at_min_nematic_loaded
}

/// The mean of one condition, bootstrapped, against `rule`.
fn condition_mean(
    label: String,
    p: Option<&PointStats>,
    stat: fn(&RunConditions) -> Option<f64>,
    rule: Rule,
) -> Option<Effect> {
    mean_effect(label, &[p?], stat, |m| Some(m[0]), rule)
}

/// Loaded min S_x (mean) above [`ORDER_KEPT`] at every density [`DENS`], at the keys `fixed`.
pub fn order_kept_at_every_density(fixed: &'static [(&'static str, f64)]) -> Judge {
    Box::new(move |ps| {
        let pts = at_each_density(ps[0], fixed);
        let measured = DENS
            .iter()
            .zip(&pts)
            .map(|(d, x)| format!("φ {d}: {}", order_text(*x)))
            .collect::<Vec<_>>()
            .join("; ");
        let effects = DENS
            .iter()
            .zip(&pts)
            .map(|(d, x)| {
                condition_mean(
                    format!("S_x(φ {d})"),
                    *x,
                    loaded_order,
                    Rule::Above(ORDER_KEPT),
                )
            })
            .collect();
        Judged::decided(measured, effects)
    })
}

/// Fig 3D: loaded min S_x of (k_b 1e-21, 0.9 φmax) below both (1e-21, 0.3) and (1e-19, 0.9):
/// both differences of means > 0.
pub fn flexible_lose_order(ps: &[&Preset]) -> Judged {
    let p = ps[0];
    let pt = |kb: f64, d: f64| p.find(&[(STIFFNESS, kb), (DENSITY, d)]);
    let measured = format!(
        "1e-21 at 0.9: {}; 1e-21 at 0.3: {}; 1e-19 at 0.9: {}",
        order_text(pt(1e-21, 0.9)),
        order_text(pt(1e-21, 0.3)),
        order_text(pt(1e-19, 0.9))
    );
    let diff = |label: &str, hi: Option<&PointStats>| -> Option<Effect> {
        mean_effect(
            label,
            &[hi?, pt(1e-21, 0.9)?],
            loaded_order,
            |m| Some(m[0] - m[1]),
            Rule::Above(0.0),
        )
    };
    Judged::decided(
        measured,
        vec![
            diff("S_x(1e-21, 0.3) − S_x(1e-21, 0.9)", pt(1e-21, 0.3)),
            diff("S_x(1e-19, 0.9) − S_x(1e-21, 0.9)", pt(1e-19, 0.9)),
        ],
    )
}

/// Fig 4B: at every density, loaded min S_x (mean) below [`ORDER_KEPT`] for N = 1, 2, 3 and
/// above it for N = 4, 5.
pub fn order_by_chain_length(ps: &[&Preset]) -> Judged {
    let p = ps[0];
    let mut parts = Vec::new();
    let mut effects = Vec::new();
    for &d in &DENS {
        let pts: Vec<Option<&PointStats>> = (1..=5)
            .map(|n| p.find(&[(CHAIN, n as f64), (DENSITY, d)]))
            .collect();
        for (i, x) in pts.iter().enumerate() {
            let rule = if i < 3 {
                Rule::Below(ORDER_KEPT)
            } else {
                Rule::Above(ORDER_KEPT)
            };
            effects.push(condition_mean(
                format!("S_x(φ {d}, N={})", i + 1),
                *x,
                loaded_order,
                rule,
            ));
        }
        parts.push(format!(
            "φ {d}: N=1..5 loaded {} (whole run {})",
            pts.iter()
                .map(|x| f2(x.and_then(|x| x.min_nematic_loaded_mean)))
                .collect::<Vec<_>>()
                .join(", "),
            pts.iter()
                .map(|x| f2(x.and_then(|x| x.min_nematic_mean)))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    Judged::decided(parts.join("; "), effects)
}

/// Fig 4C: SF at the loaded min S_x rising in N = 1..5 at every density (each step of the
/// means > 0) and, for every N, the spread (max − min) of the means over densities below
/// [`SF_SPREAD`].
pub fn shape_factor_by_chain_length(ps: &[&Preset]) -> Judged {
    let p = ps[0];
    let grid: Vec<Vec<Option<&PointStats>>> = DENS
        .iter()
        .map(|&d| {
            (1..=5)
                .map(|n| p.find(&[(CHAIN, n as f64), (DENSITY, d)]))
                .collect()
        })
        .collect();
    if grid.iter().flatten().any(|x| x.is_none()) {
        return Judged::no_data("missing points in fig4");
    }
    let g: Vec<Vec<&PointStats>> = grid
        .iter()
        .map(|r| r.iter().map(|x| x.unwrap()).collect())
        .collect();
    let mut effects = Vec::new();
    for (d, row) in DENS.iter().zip(&g) {
        for n in 1..5 {
            effects.push(mean_effect(
                format!("SF(φ {d}, N={}) − SF(N={n})", n + 1),
                &[row[n - 1], row[n]],
                loaded_sf,
                |m| Some(m[1] - m[0]),
                Rule::Above(0.0),
            ));
        }
    }
    for n in 0..5 {
        let col: Vec<&PointStats> = g.iter().map(|r| r[n]).collect();
        effects.push(mean_effect(
            format!("SF spread over φ (N={})", n + 1),
            &col,
            loaded_sf,
            |m| Some(spread(m)),
            Rule::Below(SF_SPREAD),
        ));
    }
    let m = DENS
        .iter()
        .zip(&g)
        .map(|(&d, r)| {
            format!(
                "φ {d}: SF N=1..5 {} (at the whole-run min {})",
                r.iter()
                    .map(|x| f2(x.shape_factor_loaded_mean))
                    .collect::<Vec<_>>()
                    .join(", "),
                r.iter()
                    .map(|x| f2(x.shape_factor_mean))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })
        .collect::<Vec<_>>()
        .join("; ");
    Judged::decided(m, effects)
}

/// Fig 4D: RMST(N = 1) / RMST(N = 5) at 0.9 φmax inside [`RATIO_RANGE`] (Kaplan–Meier RMST
/// up to t_max; the interval on the log scale). τ_c and its ratio are printed for reference.
pub fn chain_relief_ratio(ps: &[&Preset]) -> Judged {
    let p = ps[0];
    let (Some(a), Some(b)) = (
        p.find(&[(CHAIN, 1.0), (DENSITY, 0.9)]),
        p.find(&[(CHAIN, 5.0), (DENSITY, 0.9)]),
    ) else {
        return Judged::no_data("missing N = 1 or N = 5 at 0.9 φmax");
    };
    let mut m = format!("N=1: {}; N=5: {}", a.km_text(), b.km_text());
    if let (Some(ta), Some(tb)) = (a.censored_relief_s(), b.censored_relief_s()) {
        let censored = a.relieved_fraction != Some(1.0) || b.relieved_fraction != Some(1.0);
        let _ = write!(
            m,
            "; τ_c ratio {:.2}{}",
            ta / tb,
            if censored {
                " (censored: not every replicate relieved)"
            } else {
                ""
            }
        );
    }
    let lr = log_rank_text(&[a, b]);
    if !lr.is_empty() {
        let _ = write!(m, "; {lr}");
    }
    Judged::decided(
        m,
        vec![rmst_ratio(
            "RMST(N=1)/RMST(N=5)",
            a,
            b,
            Rule::Inside(RATIO_RANGE.0, RATIO_RANGE.1),
        )],
    )
}

/// Fig 5A, D: the late mean chain length (mean over t ≥ [`LATE_T_S`] of the ensemble mean) at
/// `key` = `at` against `rule`, with the conservative interval of
/// [`Preset::late_mean_bound`]; every rate of `key` is printed.
pub fn late_chain_length(key: &'static str, at: f64, rule: Rule) -> Judge {
    Box::new(move |ps| {
        let p = ps[0];
        let col = column!(TimeseriesRow, mean_chain_length);
        let s = p.series(key, &[]);
        let vals: Vec<(String, Option<(f64, f64)>)> = s
            .iter()
            .map(|pt| {
                (
                    pt.values[key].clone(),
                    p.late_mean_and_max(pt.point, col, LATE_T_S),
                )
            })
            .collect();
        let m = chain_text(&vals);
        let top = s
            .iter()
            .find(|pt| pt.num(key).is_some_and(|k| close(k, at)));
        let effect = top.and_then(|pt| {
            let (l, _, se, n) = p.late_mean_bound(pt.point, col, LATE_T_S)?;
            Some(Effect {
                label: format!("L̄ late at k={at}"),
                interval: Interval::normal(l, se),
                rule,
                method: Method::Bound,
                n,
                conditions: vec![(pt.preset.clone(), pt.point)],
            })
        });
        Judged::decided(m, vec![effect])
    })
}

/// sign·Kendall τ of the condition means of `stat` along `key` above [`TREND_TAU`],
/// bootstrapped over the replicates of every condition; `what` names the statistic and `whole`
/// its whole-run counterpart, printed next to it.
pub fn stat_trend(
    key: &'static str,
    sign: f64,
    what: &'static str,
    stat: Stat,
    whole: Stat,
) -> Judge {
    Box::new(move |ps| {
        let series = ps[0].series(key, &[]);
        let xs: Vec<f64> = series.iter().map(|p| p.num(key).unwrap()).collect();
        let mean_of = |p: &PointStats, s: Stat| {
            crate::bootstrap::mean(&super::effect::replicate_values(p, s.of))
        };
        let text = series
            .iter()
            .map(|p| {
                format!(
                    "k={}: {what} {} (whole run {})",
                    p.values[key],
                    f2(mean_of(p, stat)),
                    f2(mean_of(p, whole))
                )
            })
            .collect::<Vec<_>>()
            .join("; ");
        let effect = (xs.len() >= 3)
            .then(|| {
                mean_effect(
                    if sign > 0.0 {
                        "Kendall τ"
                    } else {
                        "−Kendall τ"
                    },
                    &series,
                    stat.of,
                    |m| tau_of(&xs, m).map(|t| sign * t),
                    Rule::Above(TREND_TAU),
                )
            })
            .flatten();
        Judged::decided(text, vec![effect])
    })
}

/// sign·(τ(x_max) − τ(x_min)) of the sigmoid fitted to `rmst` at `x` (`None`: no fit).
fn signed_step(x: &[f64], rmst: &[f64], sign: f64) -> Option<f64> {
    let f = fit_sigmoid(x, rmst)?;
    let v = sign * (f.eval(x[x.len() - 1]) - f.eval(x[0]));
    v.is_finite().then_some(v)
}

/// Fig 5G, H: the sigmoid of the condition RMSTs (= τ_c) along `key` at k > 0: the shape
/// conditions of [`sigmoid_check`] on the fit (R², midpoint inside, w below its bound) and the
/// fitted change over the range in the direction `sign`, its interval bootstrapped over
/// replicates (refitting each resample), > 0. The k = 0 reference, the Kendall τ and the
/// per-rate numbers are printed.
pub fn sigmoid_trend(key: &'static str, sign: f64) -> Judge {
    Box::new(move |ps| {
        let series = ps[0].series(key, &[]);
        let rates: Vec<f64> = series.iter().map(|p| p.num(key).unwrap()).collect();
        let means: Vec<f64> = series
            .iter()
            .map(|p| p.rmst().map(|r| r.0).unwrap_or(f64::NAN))
            .collect();
        let check = sigmoid_check(&rates, &means, &vec![None; rates.len()], sign);
        let (tau, per_rate) = relief_trend(&series, key);
        let mut m = check.text().replace(" (no SE: step not tested)", "");
        if let Some(z) = series.iter().find(|p| p.num(key) == Some(0.0)) {
            if let Some(t) = z.censored_relief_s() {
                let _ = write!(m, "; k = 0 (not fitted): τ_c {t:.2} s");
            }
        }
        let _ = write!(m, "; Kendall τ(k, τ_c) {}; {per_rate}", f2(tau));
        if check.fit.is_none() {
            return Judged::new(m, check.verdict);
        }
        let shape = Verdict::of(
            check
                .failed
                .iter()
                .all(|f| f.starts_with("wrong direction")),
        );
        let fitted: Vec<&PointStats> = series
            .iter()
            .copied()
            .filter(|p| p.num(key).is_some_and(|k| k > 0.0 && k.is_finite()))
            .collect();
        let x: Vec<f64> = fitted.iter().map(|p| p.num(key).unwrap().log10()).collect();
        let effect = relief_effect(
            "fitted change (paper's direction)",
            &fitted,
            |r| signed_step(&x, r, sign),
            Rule::Above(0.0),
        );
        if effect.is_none() {
            let _ = write!(m, "; no interval: the bootstrap fits failed");
            return Judged {
                measured: m,
                verdict: Verdict::all([shape, Verdict::Undecided]),
                effects: Vec::new(),
            };
        }
        Judged::decided(m, vec![effect]).and(shape)
    })
}

/// Spread (max − min) of the condition means of the loaded min S_x over the values of `key`
/// below [`ORDER_SPREAD`].
pub fn order_insensitive_to(key: &'static str) -> Judge {
    Box::new(move |ps| {
        let s = ps[0].series(key, &[]);
        let m = s
            .iter()
            .map(|x| format!("k={}: {}", x.values[key], order_text(Some(x))))
            .collect::<Vec<_>>()
            .join("; ");
        let effect = (s.len() >= 2)
            .then(|| {
                mean_effect(
                    "S_x spread",
                    &s,
                    loaded_order,
                    |m| Some(spread(m)),
                    Rule::Below(ORDER_SPREAD),
                )
            })
            .flatten();
        Judged::decided(m, vec![effect])
    })
}

/// Fig 5I: the mean Kendall τ(k_fission, RMST) over the fusion rates > 0 and the mean
/// τ(k_fusion, RMST) over the fission rates < 0, bootstrapped over the replicates of every
/// cell; the τ_c grid is printed.
pub fn phase_diagram(ps: &[&Preset]) -> Judged {
    let p = ps[0];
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
    // The cells with jammed replicates, as (fission index, fusion index).
    let mut cells: Vec<&PointStats> = Vec::new();
    let mut at: Vec<(usize, usize)> = Vec::new();
    for (i, &kf) in fis.iter().enumerate() {
        for (j, &ku) in fus.iter().enumerate() {
            if let Some(x) = p.find(&[(FISSION, kf), (FUSION, ku)]) {
                if !x.relief_obs().is_empty() {
                    cells.push(x);
                    at.push((i, j));
                }
            }
        }
    }
    // Mean over the lines of the other key of Kendall τ(key, RMST) along `along` (0: fission).
    let line_tau = |r: &[f64], along: usize| -> Option<f64> {
        let no = if along == 0 { fus.len() } else { fis.len() };
        let rates = if along == 0 { &fis } else { &fus };
        let taus: Vec<f64> = (0..no)
            .filter_map(|o| {
                let (mut xs, mut ys) = (Vec::new(), Vec::new());
                for (l, &rate) in rates.iter().enumerate() {
                    let cell = if along == 0 { (l, o) } else { (o, l) };
                    if let Some(c) = at.iter().position(|&x| x == cell) {
                        xs.push(rate);
                        ys.push(r[c]);
                    }
                }
                kendall_tau(&xs, &ys)
            })
            .collect();
        (!taus.is_empty()).then(|| taus.iter().sum::<f64>() / taus.len() as f64)
    };
    let effects = if cells.is_empty() {
        vec![None]
    } else {
        vec![
            relief_effect(
                "mean τ along fission",
                &cells,
                |r| line_tau(r, 0),
                Rule::Above(0.0),
            ),
            relief_effect(
                "mean τ along fusion",
                &cells,
                |r| line_tau(r, 1),
                Rule::Below(0.0),
            ),
        ]
    };
    Judged::decided(m, effects)
}

/// Fig 6: the conditions N = 5 and N = 1 without fission.
fn fig6_pair(p: &Preset) -> (Option<&PointStats>, Option<&PointStats>) {
    (
        p.find(&[(CHAIN, 5.0), (FISSION, 0.0)]),
        p.find(&[(CHAIN, 1.0), (FISSION, 0.0)]),
    )
}

/// Max dilation per replicate.
fn dilation_of(r: &RunConditions) -> Option<f64> {
    r.max_dilation
}

/// Fig 6B: max dilation (mean) of N = 5 (no fission) in [`DILATION_N5`], of N = 1 in
/// [`DILATION_N1`], and N = 1 − N = 5 > 0; the N = 5 fission rates are printed.
pub fn dilation(ps: &[&Preset]) -> Judged {
    let p = ps[0];
    let (n5, n1) = fig6_pair(p);
    let mut m = format!(
        "max dilation: N=5 {}, N=1 {}",
        f2(n5.and_then(|x| x.max_dilation_mean)),
        f2(n1.and_then(|x| x.max_dilation_mean))
    );
    for k in [0.1, 1.0, 10.0] {
        if let Some(x) = p.find(&[(CHAIN, 5.0), (FISSION, k)]) {
            let _ = write!(m, "; N=5 fission {k}: {}", f2(x.max_dilation_mean));
        }
    }
    let diff = match (n5, n1) {
        (Some(a), Some(b)) => mean_effect(
            "dilation(N=1) − dilation(N=5)",
            &[a, b],
            dilation_of,
            |m| Some(m[1] - m[0]),
            Rule::Above(0.0),
        ),
        _ => None,
    };
    Judged::decided(
        m,
        vec![
            condition_mean(
                "dilation(N=5)".into(),
                n5,
                dilation_of,
                Rule::Inside(DILATION_N5.0, DILATION_N5.1),
            ),
            condition_mean(
                "dilation(N=1)".into(),
                n1,
                dilation_of,
                Rule::Inside(DILATION_N1.0, DILATION_N1.1),
            ),
            diff,
        ],
    )
}

/// Fig 6D: RMST(N = 1) − RMST(N = 5, no fission) > 0. A condition whose replicates all ran and
/// none jammed stayed jammed for no time, shorter than any jammed one (decided without an
/// interval). Without either condition the measured text is the missing-preset one.
pub fn deformable_relief(ps: &[&Preset]) -> Judged {
    let p = ps[0];
    let (Some(a), Some(b)) = fig6_pair(p) else {
        return Judged::no_data(no_summary(&p.name));
    };
    let mut m = format!("N=5: {}; N=1: {}", a.km_text(), b.km_text());
    let lr = log_rank_text(&[a, b]);
    if !lr.is_empty() {
        let _ = write!(m, "; {lr}");
    }
    let never = |x: &PointStats| x.n > 0 && x.jammed == 0;
    match (never(a), never(b)) {
        (false, true) if a.jammed > 0 => Judged::new(m, Verdict::Differs),
        (true, false) if b.jammed > 0 => Judged::new(m, Verdict::Holds),
        _ => Judged::decided(
            m,
            vec![rmst_difference(
                "RMST(N=1) − RMST(N=5)",
                a,
                b,
                Rule::Above(0.0),
            )],
        ),
    }
}

// --- Fig 3B, 3E, 3F, 6C, S2, S3: a statistic of the condition means, then its threshold ---

/// The k_b,mito values of Fig 3, rigid last.
const KB: [f64; 3] = [1e-21, 1e-20, 1e-19];

/// Fig 3B, S2: how much order came back after the loaded minimum: end S_x − loaded min S_x.
pub fn order_recovery(end: f64, min: f64) -> f64 {
    end - min
}

/// How far a condition's nematic order came back by the end of its loaded window.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Recovery {
    /// End S_x ≥ [`ORDER_KEPT`]: back to ≈ 1 (or never lost).
    Full,
    /// Below that, but at least [`ORDER_RECOVERED`] above the loaded minimum.
    Partial,
    /// Less than [`ORDER_RECOVERED`] above the minimum: stays low.
    Low,
}

impl Recovery {
    pub fn as_str(self) -> &'static str {
        match self {
            Recovery::Full => "recovers",
            Recovery::Partial => "partly",
            Recovery::Low => "stays low",
        }
    }
}

/// The [`Recovery`] of a condition from its mean end S_x and mean loaded min S_x.
pub fn recovery_class(end: f64, min: f64) -> Recovery {
    if end >= ORDER_KEPT {
        Recovery::Full
    } else if order_recovery(end, min) >= ORDER_RECOVERED {
        Recovery::Partial
    } else {
        Recovery::Low
    }
}

/// Fig 3F: (max − min)/max of positive values (0 for one value; `None` for none or max ≤ 0).
pub fn relative_spread(xs: &[f64]) -> Option<f64> {
    let max = xs.iter().copied().reduce(f64::max)?;
    let min = xs.iter().copied().reduce(f64::min)?;
    (max > 0.0).then(|| (max - min) / max)
}

/// Fig S3: the draining tail's SF over the loaded window's (`None` unless the loaded SF > 0).
pub fn sf_decay_ratio(tail: f64, loaded: f64) -> Option<f64> {
    (loaded > 0.0).then(|| tail / loaded)
}

/// "S_x end 0.950 (loaded min 0.700, +0.250: recovers)".
fn recovery_text(p: &PointStats) -> (String, Option<Recovery>) {
    match (p.nematic_end_loaded_mean, p.min_nematic_loaded_mean) {
        (Some(e), Some(m)) => {
            let c = recovery_class(e, m);
            (
                format!(
                    "S_x end {e:.3} (loaded min {m:.3}, {:+.3}: {})",
                    order_recovery(e, m),
                    c.as_str()
                ),
                Some(c),
            )
        }
        (e, m) => (format!("S_x end {} (loaded min {})", f2(e), f2(m)), None),
    }
}

/// Fig 3B: at 0.9 φmax, k_b = 1e-19 recovers S_x ≈ 1 ([`Recovery::Full`]), 1e-20 partly,
/// 1e-21 stays low.
pub fn order_recovery_by_stiffness(ps: &[&Preset]) -> Judged {
    let p = ps[0];
    let mut parts = Vec::new();
    let mut effects = Vec::new();
    for kb in KB {
        let Some(pt) = p.find(&[(STIFFNESS, kb), (DENSITY, 0.9)]) else {
            parts.push(format!("{kb:e}: —"));
            effects.push(None);
            continue;
        };
        parts.push(format!("{kb:e}: {}", recovery_text(pt).0));
        let end = |rule| mean_effect(format!("S_x end ({kb:e})"), &[pt], end_order, one, rule);
        let back = |rule| mean_effect(format!("recovery ({kb:e})"), &[pt], recovery, one, rule);
        if kb == 1e-19 {
            effects.push(end(Rule::Above(ORDER_KEPT)));
        } else if kb == 1e-20 {
            effects.push(end(Rule::Below(ORDER_KEPT)));
            effects.push(back(Rule::Above(ORDER_RECOVERED)));
        } else {
            effects.push(end(Rule::Below(ORDER_KEPT)));
            effects.push(back(Rule::Below(ORDER_RECOVERED)));
        }
    }
    Judged::decided(parts.join("; "), effects)
}

/// Per replicate: the mean S_x over the end of its loaded plateau.
fn end_order(r: &RunConditions) -> Option<f64> {
    r.nematic_order_end_loaded
}

/// Per replicate: [`order_recovery`] of its end S_x over its loaded minimum.
fn recovery(r: &RunConditions) -> Option<f64> {
    Some(order_recovery(
        r.nematic_order_end_loaded?,
        r.min_nematic_order_loaded?,
    ))
}

/// The one condition mean of an effect over one point.
fn one(m: &[f64]) -> Option<f64> {
    m.first().copied()
}

/// The first condition mean minus the second.
fn first_minus_second(m: &[f64]) -> Option<f64> {
    Some(m[0] - m[1])
}

/// Fig 3E: at every density, SF at the loaded min S_x of k_b = 1e-19 within [`SF_NEAR`] of
/// [`SF_STRAIGHT_N5`], and that of 1e-21 below both the band and the rigid chains'.
pub fn shape_factor_by_stiffness(ps: &[&Preset]) -> Judged {
    let p = ps[0];
    let mut parts = Vec::new();
    let mut effects = Vec::new();
    let sf_at_min = |r: &RunConditions| r.shape_factor_at_min_nematic_loaded;
    for d in DENS {
        let pt = |kb: f64| p.find(&[(STIFFNESS, kb), (DENSITY, d)]);
        let v: Vec<Option<f64>> = KB
            .iter()
            .map(|&kb| pt(kb).and_then(|x| x.shape_factor_loaded_mean))
            .collect();
        parts.push(format!(
            "φ {d}: SF k_b 1e-21, 1e-20, 1e-19 {}",
            v.iter().map(|x| f2(*x)).collect::<Vec<_>>().join(", ")
        ));
        let (Some(flex), Some(rigid)) = (pt(1e-21), pt(1e-19)) else {
            effects.push(None);
            continue;
        };
        effects.push(mean_effect(
            format!("SF(1e-19, φ {d})"),
            &[rigid],
            sf_at_min,
            one,
            Rule::Inside(SF_STRAIGHT_N5 - SF_NEAR, SF_STRAIGHT_N5 + SF_NEAR),
        ));
        effects.push(mean_effect(
            format!("SF(1e-21, φ {d})"),
            &[flex],
            sf_at_min,
            one,
            Rule::Below(SF_STRAIGHT_N5 - SF_NEAR),
        ));
        effects.push(mean_effect(
            format!("SF(1e-21) − SF(1e-19), φ {d}"),
            &[flex, rigid],
            sf_at_min,
            first_minus_second,
            Rule::Below(0.0),
        ));
    }
    Judged::decided(parts.join("; "), effects)
}

/// Fig 3F: the relative spread of τ_c over k_b at 0.3 φmax at most [`TAU_SIMILAR`]; at 0.6 and
/// 0.9 φmax τ_c(1e-19) below (1 − [`TAU_SIMILAR`]) × the smaller τ_c of 1e-20 and 1e-21.
pub fn relief_by_stiffness(ps: &[&Preset]) -> Judged {
    let p = ps[0];
    let mut parts = Vec::new();
    let mut effects = Vec::new();
    for d in DENS {
        let pts: Vec<Option<&PointStats>> = KB
            .iter()
            .map(|&kb| p.find(&[(STIFFNESS, kb), (DENSITY, d)]))
            .collect();
        let tc: Vec<Option<f64>> = pts
            .iter()
            .map(|x| x.and_then(|x| x.censored_relief_s()))
            .collect();
        let per = KB
            .iter()
            .zip(&pts)
            .map(|(kb, x)| {
                format!(
                    "{kb:e} {}",
                    x.map(|x| x.relief_text()).unwrap_or("—".into())
                )
            })
            .collect::<Vec<_>>()
            .join(", ");
        let (true, Some(pts)) = (
            tc.iter().all(|x| x.is_some()),
            pts.into_iter().collect::<Option<Vec<&PointStats>>>(),
        ) else {
            effects.push(None);
            parts.push(format!("φ {d}: {per}"));
            continue;
        };
        let tc: Vec<f64> = tc.into_iter().flatten().collect();
        if d == DENS[0] {
            let sp = relative_spread(&tc);
            parts.push(format!("φ {d}: relative spread {}; {per}", f2(sp)));
            effects.push(relief_effect(
                format!("(max − min)/max of RMST over k_b, φ {d}"),
                &pts,
                relative_spread,
                Rule::Below(TAU_SIMILAR),
            ));
        } else {
            let flex = tc[0].min(tc[1]);
            parts.push(format!(
                "φ {d}: τ_c(1e-19)/min(τ_c(1e-20), τ_c(1e-21)) {}; {per}",
                f2((flex > 0.0).then(|| tc[2] / flex))
            ));
            effects.push(relief_effect(
                format!("RMST(1e-19)/min(RMST(1e-20), RMST(1e-21)), φ {d}"),
                &pts,
                |m| {
                    let flex = m[0].min(m[1]);
                    (flex > 0.0).then(|| m[2] / flex)
                },
                Rule::Below(1.0 - TAU_SIMILAR),
            ));
        }
    }
    Judged::decided(parts.join("; "), effects)
}

/// Fig S2: at 0.3 φmax, k_b = 1e-19 and 1e-20 recover their initial morphology (end S_x ≥
/// [`ORDER_KEPT`] and end SF within [`SF_NEAR`] of [`SF_STRAIGHT_N5`]); 1e-21 only partly (not
/// that, but its order recovery [`Recovery::Partial`] or better).
pub fn morphology_recovery_sparse(ps: &[&Preset]) -> Judged {
    let p = ps[0];
    let mut parts = Vec::new();
    let mut effects = Vec::new();
    let sf_end = |r: &RunConditions| r.shape_factor_end_loaded;
    for kb in KB {
        let Some(pt) = p.find(&[(STIFFNESS, kb), (DENSITY, 0.3)]) else {
            parts.push(format!("{kb:e}: —"));
            effects.push(None);
            continue;
        };
        let (text, _) = recovery_text(pt);
        let sf = pt.shape_factor_end_loaded_mean;
        parts.push(format!("{kb:e}: {text}, SF end {}", f2(sf)));
        let end = |rule| mean_effect(format!("S_x end ({kb:e})"), &[pt], end_order, one, rule);
        if kb == 1e-21 {
            effects.push(end(Rule::Below(ORDER_KEPT)));
            effects.push(mean_effect(
                format!("recovery ({kb:e})"),
                &[pt],
                recovery,
                one,
                Rule::Above(ORDER_RECOVERED),
            ));
        } else {
            effects.push(end(Rule::Above(ORDER_KEPT)));
            effects.push(mean_effect(
                format!("SF end ({kb:e})"),
                &[pt],
                sf_end,
                one,
                Rule::Inside(SF_STRAIGHT_N5 - SF_NEAR, SF_STRAIGHT_N5 + SF_NEAR),
            ));
        }
    }
    Judged::decided(parts.join("; "), effects)
}

/// Fig S3: at every density the loaded window's time-mean SF strictly rising in N = 1..5; and
/// for N ≥ 2, wherever the axon drained (a tail SF exists), the tail SF at most
/// (1 − [`SF_DECAY`]) × the loaded one ([`sf_decay_ratio`]); no tail anywhere is no data.
pub fn shape_factor_course_by_chain_length(ps: &[&Preset]) -> Judged {
    let p = ps[0];
    let mut parts = Vec::new();
    let mut effects = Vec::new();
    let mut tails = 0;
    let loaded = |r: &RunConditions| r.mean_shape_factor_loaded;
    let decay =
        |r: &RunConditions| sf_decay_ratio(r.mean_shape_factor_tail?, r.mean_shape_factor_loaded?);
    for d in DENS {
        let pts: Vec<Option<&PointStats>> = (1..=5)
            .map(|n| p.find(&[(CHAIN, n as f64), (DENSITY, d)]))
            .collect();
        let sf: Vec<Option<f64>> = pts
            .iter()
            .map(|x| x.and_then(|x| x.shape_factor_over_loaded_mean))
            .collect();
        for (n, w) in pts.windows(2).enumerate() {
            effects.push(match (w[0], w[1]) {
                (Some(a), Some(b)) => mean_effect(
                    format!("SF(N={}) − SF(N={}), φ {d}", n + 2, n + 1),
                    &[b, a],
                    loaded,
                    first_minus_second,
                    Rule::Above(0.0),
                ),
                _ => None,
            });
        }
        let mut ratios = Vec::new();
        for (n, x) in pts.iter().enumerate().skip(1) {
            let r = x.and_then(|x| {
                sf_decay_ratio(
                    x.shape_factor_over_tail_mean?,
                    x.shape_factor_over_loaded_mean?,
                )
            });
            if let (Some(_), Some(x)) = (r, x) {
                tails += 1;
                effects.push(mean_effect(
                    format!("tail/loaded SF (N={}), φ {d}", n + 1),
                    &[x],
                    decay,
                    one,
                    Rule::Below(1.0 - SF_DECAY),
                ));
            }
            ratios.push(r.map_or("no tail".into(), |r| format!("{r:.2}")));
        }
        parts.push(format!(
            "φ {d}: loaded SF N=1..5 {}; tail/loaded N=2..5 {}",
            sf.iter().map(|x| f2(*x)).collect::<Vec<_>>().join(", "),
            ratios.join(", ")
        ));
    }
    if tails == 0 {
        effects.push(None);
    }
    Judged::decided(parts.join("; "), effects)
}

/// Fig 6C: N = 5 (no fission) stalls for a shorter time below 0.95 v0 than N = 1; the depth of
/// the stall (min ⟨|v_x|⟩) and the N = 5 fission rates are printed.
pub fn deformable_speed_recovery(ps: &[&Preset]) -> Judged {
    let p = ps[0];
    let (Some(a), Some(b)) = fig6_pair(p) else {
        return Judged::no_data(no_summary(&p.name));
    };
    let text = |x: &PointStats| {
        format!(
            "stalled {} s (min ⟨|v_x|⟩ {} v0)",
            f2(x.stalled_mean_s),
            f2(x.min_speed_mean)
        )
    };
    let mut m = format!("N=5: {}; N=1: {}", text(a), text(b));
    for k in [0.1, 1.0, 10.0] {
        if let Some(x) = p.find(&[(CHAIN, 5.0), (FISSION, k)]) {
            let _ = write!(m, "; N=5 fission {k}: {}", text(x));
        }
    }
    let effect = mean_effect(
        "stalled(N=5) − stalled(N=1) [s]",
        &[a, b],
        |r| r.stalled_s,
        first_minus_second,
        Rule::Below(0.0),
    );
    Judged::decided(m, vec![effect])
}
