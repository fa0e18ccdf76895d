//! Kaplan–Meier, RMST and log-rank on published and closed-form cases; the bootstrap's
//! determinism and its coverage on synthetic data with a known answer.

use axonjam_analysis::bootstrap::{self, mean, percentile, Interval};
use axonjam_analysis::survival::{log_rank, KaplanMeier, Median, Obs};

/// Freireich et al. (1963) remission times in weeks, as tabulated in Kleinbaum & Klein,
/// *Survival Analysis* (3rd ed., ch. 2): 6-MP (21 patients, 9 relapses, 12 censored) and
/// placebo (21 patients, all relapsed).
fn six_mp() -> Vec<Obs> {
    let ev = [6.0, 6.0, 6.0, 7.0, 10.0, 13.0, 16.0, 22.0, 23.0];
    let ce = [
        6.0, 9.0, 10.0, 11.0, 17.0, 19.0, 20.0, 25.0, 32.0, 32.0, 34.0, 35.0,
    ];
    ev.iter()
        .map(|&t| Obs::event(t))
        .chain(ce.iter().map(|&t| Obs::censored(t)))
        .collect()
}

fn placebo() -> Vec<Obs> {
    [
        1, 1, 2, 2, 3, 4, 4, 5, 5, 8, 8, 8, 8, 11, 11, 12, 12, 15, 17, 22, 23,
    ]
    .iter()
    .map(|&t| Obs::event(t as f64))
    .collect()
}

#[test]
fn kaplan_meier_of_the_6mp_group_matches_the_published_table() {
    // Kleinbaum & Klein's KM table of the 6-MP group: S(t) after each relapse time.
    let km = KaplanMeier::fit(&six_mp()).unwrap();
    for (t, s) in [
        (6.0, 0.8571),
        (7.0, 0.8067),
        (10.0, 0.7529),
        (13.0, 0.6902),
        (16.0, 0.6275),
        (22.0, 0.5378),
        (23.0, 0.4482),
    ] {
        assert!(
            (km.survival_at(t) - s).abs() < 5e-5,
            "S({t}) = {}",
            km.survival_at(t)
        );
    }
    // Ties: the censoring at 6 is at risk of the three relapses at 6 (21 at risk).
    assert_eq!(km.steps[0].at_risk, 21);
    assert_eq!((km.steps[0].events, km.steps[0].censored), (3, 1));
    assert_eq!(km.median(), Median::At(23.0));
    assert_eq!(
        KaplanMeier::fit(&placebo()).unwrap().median(),
        Median::At(8.0)
    );
}

#[test]
fn log_rank_of_the_freireich_data_is_16_79() {
    // Kleinbaum & Klein: O − E = −10.26 for 6-MP (O 9, E 19.25), log-rank χ² = 16.79 (1 df).
    let lr = log_rank(&[&six_mp(), &placebo()]).unwrap();
    assert_eq!(lr.observed, [9.0, 21.0]);
    assert!((lr.expected[0] - 19.25).abs() < 0.01, "{:?}", lr.expected);
    assert!((lr.expected[1] - 10.75).abs() < 0.01, "{:?}", lr.expected);
    assert!((lr.chi2 - 16.79).abs() < 0.005, "{}", lr.chi2);
    assert_eq!(lr.df, 1);
    // P(χ²₁ ≥ 16.79) = erfc(√(16.79/2)) ≈ 4.17e-5.
    assert!((lr.p - 4.17e-5).abs() < 0.05e-5, "{}", lr.p);
    // Symmetric in the group order; identical groups give χ² 0, p 1.
    let back = log_rank(&[&placebo(), &six_mp()]).unwrap();
    assert!((back.chi2 - lr.chi2).abs() < 1e-9);
    let same = log_rank(&[&placebo(), &placebo()]).unwrap();
    assert!(same.chi2.abs() < 1e-12 && (same.p - 1.0).abs() < 1e-12);
}

#[test]
fn k_sample_log_rank() {
    // Three groups: 2 df. Splitting a group in two halves of identical data adds nothing: the
    // 3-group statistic of (6-MP, placebo, placebo) equals the 2-group one of (6-MP, placebo ×
    // 2), since the pooled placebo rows are exchangeable.
    let p2: Vec<Obs> = placebo().into_iter().chain(placebo()).collect();
    let two = log_rank(&[&six_mp(), &p2]).unwrap();
    let three = log_rank(&[&six_mp(), &placebo(), &placebo()]).unwrap();
    assert_eq!(three.df, 2);
    assert!(
        (three.chi2 - two.chi2).abs() < 1e-9,
        "{} vs {}",
        three.chi2,
        two.chi2
    );
    // P(χ²₂ ≥ x) = exp(−x/2).
    assert!((three.p - (-three.chi2 / 2.0).exp()).abs() < 1e-12);
    // Fewer than 2 non-empty groups, bad times: one-line errors.
    assert!(log_rank(&[&placebo(), &[]])
        .unwrap_err()
        .contains("at least 2 groups"));
    let bad = [Obs::event(f64::NAN)];
    assert!(log_rank(&[&placebo(), &bad]).unwrap_err().contains("NaN"));
}

#[test]
fn without_censoring_km_is_the_empirical_distribution() {
    let t = [3.0, 1.0, 4.0, 1.0, 5.0, 9.0, 2.0, 6.0];
    let obs: Vec<Obs> = t.iter().map(|&t| Obs::event(t)).collect();
    let km = KaplanMeier::fit(&obs).unwrap();
    for x in [0.0, 1.0, 1.5, 2.0, 4.5, 6.0, 8.9, 9.0, 20.0] {
        let ecdf = t.iter().filter(|&&v| v <= x).count() as f64 / t.len() as f64;
        assert!((km.survival_at(x) - (1.0 - ecdf)).abs() < 1e-12, "S({x})");
    }
    // RMST up to τ = mean of min(t, τ), for τ inside and beyond the data.
    for tau in [2.5, 5.0, 30.0] {
        let want = t.iter().map(|&v: &f64| v.min(tau)).sum::<f64>() / t.len() as f64;
        let (rmst, se) = km.rmst(tau);
        assert!((rmst - want).abs() < 1e-12, "τ {tau}: {rmst} vs {want}");
        // Without censoring the Greenwood-type variance is the plug-in variance of
        // min(T, τ) over n (population form, 1/n): checked in closed form.
        let m = want;
        let var_n = t
            .iter()
            .map(|&v: &f64| (v.min(tau) - m).powi(2))
            .sum::<f64>()
            / t.len() as f64;
        assert!(
            (se - (var_n / t.len() as f64).sqrt()).abs() < 1e-9,
            "τ {tau}: se {se}"
        );
    }
    // Median of 8 values: the first time with S ≤ 1/2 is the 4th order statistic, 3.
    assert_eq!(km.median(), Median::At(3.0));
}

#[test]
fn all_censored_has_no_median_and_rmst_is_the_horizon() {
    let obs = vec![Obs::censored(30.0); 5];
    let km = KaplanMeier::fit(&obs).unwrap();
    assert_eq!(km.median(), Median::Beyond(30.0));
    assert_eq!(km.median().text(), "> 30.00 s");
    let ci = km.median_ci();
    assert_eq!((ci.lo, ci.hi), (None, None));
    assert!(!ci.text(30.0).to_lowercase().contains("nan"));
    assert_eq!(km.rmst(30.0), (30.0, 0.0));
    // One event among censorings: S = 0.8, still no median.
    let mut obs = obs;
    obs[0] = Obs::event(10.0);
    let km = KaplanMeier::fit(&obs).unwrap();
    assert!(matches!(km.median(), Median::Beyond(_)));
    let (r, se) = km.rmst(30.0);
    assert!((r - (10.0 + 0.8 * 20.0)).abs() < 1e-12);
    // A = 16 s from the event to τ; Var = A²·1/(5·4).
    assert!((se - (16.0f64 * 16.0 / 20.0).sqrt()).abs() < 1e-12);
    assert!(KaplanMeier::fit(&[Obs::event(-1.0)])
        .unwrap_err()
        .contains("-1 is not allowed"));
}

#[test]
fn brookmeyer_crowley_interval_by_hand() {
    // Placebo group, no censoring: with g(S) = log(−log S) and se_g = √Greenwood / |log S|,
    // the interval is the event times with |g(S) − g(½)| ≤ 1.96·se_g. Computed here by hand
    // from the curve, step by step: S(3) = 16/21 is still above the band, S(4) = 14/21 inside,
    // S(11) = 6/21 the first below it.
    let km = KaplanMeier::fit(&placebo()).unwrap();
    let g0 = (-(0.5f64).ln()).ln();
    let side = |t: f64| {
        let s = km.steps.iter().find(|s| s.t == t).unwrap();
        let l = s.survival.ln();
        ((-l).ln() - g0) / (s.greenwood.sqrt() / l.abs())
    };
    assert!(side(3.0) < -1.96 && side(4.0) >= -1.96);
    assert!(side(8.0) <= 1.96 && side(11.0) > 1.96);
    let ci = km.median_ci();
    assert_eq!(
        (ci.median, ci.lo, ci.hi),
        (Median::At(8.0), Some(4.0), Some(11.0))
    );
    // 6-MP: the curve never falls below the band (S ≥ 0.448): upper bound not reached.
    let ci = KaplanMeier::fit(&six_mp()).unwrap().median_ci();
    assert_eq!(ci.median, Median::At(23.0));
    assert!(ci.lo.is_some_and(|l| l < 23.0) && ci.hi.is_none(), "{ci:?}");
    assert_eq!(
        ci.text(35.0),
        format!("23.00 s [{:.2}, > 35.00]", ci.lo.unwrap())
    );
}

#[test]
fn bootstrap_is_deterministic_and_exact_on_constant_data() {
    let g = vec![vec![1.0, 2.0, 3.0, 4.0, 10.0], vec![2.0, 2.5, 3.0]];
    let stat = |gs: &[Vec<f64>]| Some(mean(&gs[0])? - mean(&gs[1])?);
    let a = percentile(&g, stat, 500, 7).unwrap();
    let b = percentile(&g, stat, 500, 7).unwrap();
    assert_eq!(a, b);
    assert!((a.estimate - 1.5).abs() < 1e-12 && a.lo < a.estimate && a.hi > a.estimate);
    let c = vec![vec![0.7; 4]];
    let i = percentile(&c, |gs: &[Vec<f64>]| mean(&gs[0]), 100, 1).unwrap();
    assert_eq!(
        i,
        Interval {
            estimate: 0.7,
            lo: 0.7,
            hi: 0.7
        }
    );
    assert_eq!(percentile(&[Vec::<f64>::new()], |_| Some(1.0), 10, 1), None);
    assert_eq!(bootstrap::quantile(&[1.0, 2.0, 3.0, 4.0], 0.5), 2.5);
}

/// Exponential(1) draws.
fn exp_draws(rng: &mut axonjam_core::rng::Stream, n: usize) -> Vec<f64> {
    (0..n).map(|_| -(1.0 - rng.uniform()).ln()).collect()
}

#[test]
fn bootstrap_interval_covers_the_true_difference_at_about_95_percent() {
    // 400 synthetic experiments (seeded) at n = 10 and at n = 20 replicates per condition: two
    // conditions of exponential values (skewed, like relief times), means 1 and 2; the
    // expanded percentile interval of the difference of means must cover the true 1 in
    // 95 % ± 4 % of them (the binomial SE of 400 trials is 1.1 %).
    for n in [10, 20] {
        let mut rng = bootstrap::stream(2024 + n as u64);
        let trials = 400;
        let mut covered = 0;
        for t in 0..trials {
            let a = exp_draws(&mut rng, n);
            let b: Vec<f64> = exp_draws(&mut rng, n).iter().map(|x| 2.0 * x).collect();
            let stat = |gs: &[Vec<f64>]| Some(mean(&gs[1])? - mean(&gs[0])?);
            let i = percentile(&[a, b], stat, 999, t).unwrap();
            covered += (i.lo <= 1.0 && 1.0 <= i.hi) as usize;
        }
        let c = covered as f64 / trials as f64;
        eprintln!("n = {n}: coverage {c}");
        assert!((0.91..=0.99).contains(&c), "n = {n}: coverage {c}");
    }
}

#[test]
fn rmst_interval_covers_the_truth_under_censoring_at_t_max() {
    // Exponential(rate 1/10 s) relief times censored at t_max = 15 s (about 22 % censored),
    // n = 20: the true RMST is 10·(1 − e^{−1.5}) = 7.769 s; the normal interval with the
    // Greenwood-type SE covers it in 95 % ± 4 % of 400 seeded experiments.
    let mut rng = bootstrap::stream(99);
    let truth = 10.0 * (1.0 - (-1.5f64).exp());
    let mut covered = 0;
    for _ in 0..400 {
        let obs: Vec<Obs> = exp_draws(&mut rng, 20)
            .iter()
            .map(|x| {
                let t = 10.0 * x;
                if t < 15.0 {
                    Obs::event(t)
                } else {
                    Obs::censored(15.0)
                }
            })
            .collect();
        let (r, se) = KaplanMeier::fit(&obs).unwrap().rmst(15.0);
        let i = Interval::normal(r, se);
        covered += (i.lo <= truth && truth <= i.hi) as usize;
    }
    let c = covered as f64 / 400.0;
    eprintln!("RMST coverage {c}");
    assert!((0.91..=0.99).contains(&c), "coverage {c}");
}
