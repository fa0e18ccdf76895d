//! The claims as data: one [`ClaimSpec`] row per claim of the paper (figure panel, what the paper
//! says, the rule, the presets it reads, the judge), in report order. A row whose preset has no
//! data gives "no data" here, before its judge runs. Adding a claim is adding a row, and a judge
//! in `judges.rs` when none of the existing ones fits.

use super::data::{load_all, no_summary, Preset, FISSION, FUSION, STIFFNESS};
use super::effect::{Effect, Rule};
use super::judges::{self, Judge, Judged};
use super::rules::{
    Verdict, DILATION_N1, DILATION_N5, FRAGMENTED, LATE_T_S, ORDER_KEPT, ORDER_RECOVERED,
    ORDER_SPREAD, RATIO_RANGE, SF_DECAY, SF_NEAR, SF_SPREAD, SF_STRAIGHT_N5, SIGMOID_R2,
    TAU_SIMILAR, TREND_TAU,
};
use axonjam_io::results::stat;
use std::collections::BTreeMap;
use std::path::Path;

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
    /// The effects with their 95 % intervals the verdict was taken on.
    pub effects: Vec<Effect>,
    /// The replicate counts (min, max) of the conditions the effects use.
    pub replicates: Option<(usize, usize)>,
    pub verdict: Verdict,
}

impl Claim {
    /// The conditions (preset, point) more replicates could decide this claim at: those of its
    /// undecided effects when the claim is undecided (a claim that holds, differs or has no
    /// data has none), in first-use order without repeats.
    pub fn undecided_conditions(&self) -> Vec<(String, usize)> {
        let mut out: Vec<(String, usize)> = Vec::new();
        if self.verdict != Verdict::Undecided {
            return out;
        }
        for e in self
            .effects
            .iter()
            .filter(|e| e.verdict() == Verdict::Undecided)
        {
            for c in &e.conditions {
                if !out.contains(c) {
                    out.push(c.clone());
                }
            }
        }
        out
    }
}

/// One claim of the paper and how it is judged.
pub struct ClaimSpec {
    /// Figure panel, e.g. "Fig 2D".
    pub figure: &'static str,
    /// What the paper says.
    pub claim: &'static str,
    /// The rule the verdict applies, with its thresholds.
    pub rule: String,
    /// The presets (sweep directories) the judge reads, in the order it gets them.
    pub presets: &'static [&'static str],
    pub judge: Judge,
}

impl ClaimSpec {
    /// The claim judged on `presets` (by name); "no data" naming the first missing preset.
    pub fn evaluate(&self, presets: &BTreeMap<String, Preset>) -> Claim {
        let found: Result<Vec<&Preset>, &str> = self
            .presets
            .iter()
            .map(|name| presets.get(*name).ok_or(*name))
            .collect();
        let judged = match found {
            Ok(found) => (self.judge)(&found),
            Err(missing) => Judged::no_data(no_summary(missing)),
        };
        Claim {
            figure: self.figure.into(),
            claim: self.claim.into(),
            rule: self.rule.clone(),
            replicates: judged.replicates(),
            measured: judged.measured,
            effects: judged.effects,
            verdict: judged.verdict,
        }
    }
}

fn row(
    figure: &'static str,
    claim: &'static str,
    rule: impl Into<String>,
    presets: &'static [&'static str],
    judge: Judge,
) -> ClaimSpec {
    ClaimSpec {
        figure,
        claim,
        rule: rule.into(),
        presets,
        judge,
    }
}

/// The rule text of Fig 5G, H.
fn sigmoid_rule(direction: &str) -> String {
    format!(
        "fit τ(x) = τ_lo + (τ_hi − τ_lo)/(1 + exp(−(x − x0)/w)), x = log10 k, to the RMST (= τ_c) \
         of the rates k > 0 (k = 0 is off the log axis: printed, not fitted); shape: R² ≥ \
         {SIGMOID_R2} on the condition RMSTs, the midpoint 10^x0 inside the swept rates, w below \
         its bound (the x range); and the fitted change over the rates in the paper's direction \
         ({direction}), bootstrapped over replicates (refitted), > 0 (straddling 0: undecided)"
    )
}

/// Every claim of the report, in report order.
pub fn claim_specs() -> Vec<ClaimSpec> {
    vec![
        // --- Fig 2 ---
        row(
            "Table 1 / Fig 2",
            "N = 81, 162, 243 beads at φ = 0.3, 0.6, 0.9 φmax",
            "N (the runs' resolved `n_beads`) equals 81, 162, 243 exactly (a configuration value: \
             exact)",
            &["fig2"],
            Box::new(judges::bead_counts),
        ),
        row(
            "Fig 2D",
            "relief time rises with density",
            "RMST(0.6) − RMST(0.3) > 0 and RMST(0.9) − RMST(0.6) > 0 (N_chain = 5; Kaplan–Meier \
             RMST up to t_max, 95 % normal interval of each difference)",
            &["fig2"],
            judges::relief_rises_with_density(&[]),
        ),
        // --- Fig 3 ---
        row(
            "Fig 3B",
            "at 0.9 φmax S_x recovers ≈ 1 for k_b = 1e-19 N·m², partly for 1e-20, stays low for \
             1e-21",
            format!(
                "S_x end = mean S_x over the last 2 s of the plateau after the loaded minimum \
                 (before the axon drains or the run ends), recovery = S_x end − \
                 loaded min S_x (per replicate; condition means, 95 % bootstrap intervals): \
                 1e-19 S_x end > {ORDER_KEPT}; 1e-20 S_x end < {ORDER_KEPT} and recovery > \
                 {ORDER_RECOVERED}; 1e-21 S_x end < {ORDER_KEPT} and recovery < \
                 {ORDER_RECOVERED}"
            ),
            &["fig3"],
            Box::new(judges::order_recovery_by_stiffness),
        ),
        row(
            "Fig 3C",
            "stiff chains (k_b = 1e-19 N·m²) keep S_x ≈ 1",
            format!(
                "loaded min S_x (mean, bootstrap 95 % interval) > {ORDER_KEPT} at every density"
            ),
            &["fig3"],
            judges::order_kept_at_every_density(&[(STIFFNESS, 1e-19)]),
        ),
        row(
            "Fig 3D / S2",
            "flexible chains (k_b = 1e-21) lose more order at high density",
            "loaded min S_x (means): (1e-21, 0.3 φmax) − (1e-21, 0.9 φmax) > 0 and (1e-19, 0.9 \
             φmax) − (1e-21, 0.9 φmax) > 0 (bootstrap intervals of the differences)",
            &["fig3"],
            Box::new(judges::flexible_lose_order),
        ),
        row(
            "Fig 3E",
            "SF at min S_x stays ≈ 0.4 for rigid chains, drops for flexible ones",
            format!(
                "SF at the loaded min S_x (condition means, 95 % bootstrap intervals) at every \
                 density: k_b = 1e-19 within {SF_NEAR} of {SF_STRAIGHT_N5} (the unperturbed \
                 5-bead chain), 1e-21 below {:.2} and SF(1e-21) − SF(1e-19) < 0",
                SF_STRAIGHT_N5 - SF_NEAR
            ),
            &["fig3"],
            Box::new(judges::shape_factor_by_stiffness),
        ),
        row(
            "Fig 3F",
            "relief time similar across k_b at 0.3 φmax, shorter for rigid chains at 0.6 and 0.9",
            format!(
                "on the Kaplan–Meier RMST up to t_max (bootstrap over replicates, 95 % \
                 intervals; τ_c printed): 0.3 φmax: (max − min)/max over k_b < {TAU_SIMILAR}; \
                 0.6 and 0.9 φmax: RMST(1e-19) / min(RMST(1e-20), RMST(1e-21)) < {:.2}",
                1.0 - TAU_SIMILAR
            ),
            &["fig3"],
            Box::new(judges::relief_by_stiffness),
        ),
        row(
            "Fig S2",
            "at 0.3 φmax k_b = 1e-19 and 1e-20 recover their initial morphology, 1e-21 partly",
            format!(
                "at 0.3 φmax, end = the last 2 s of the plateau after the loaded minimum \
                 (condition means, 95 % bootstrap intervals): 1e-19 and 1e-20 S_x end > \
                 {ORDER_KEPT} and SF end within {SF_NEAR} of {SF_STRAIGHT_N5}; 1e-21 partly: S_x \
                 end < {ORDER_KEPT} and S_x end − loaded min S_x > {ORDER_RECOVERED}"
            ),
            &["fig3"],
            Box::new(judges::morphology_recovery_sparse),
        ),
        // --- Fig 4 ---
        row(
            "Fig 4B / S3",
            "N_chain ≤ 3 loses nematic order, N_chain > 3 retains it",
            format!(
                "at every density: loaded min S_x (mean, bootstrap interval) < {ORDER_KEPT} for \
                 N = 1, 2, 3 (N = 1 has no bonds: S_x ≡ 0) and > {ORDER_KEPT} for N = 4, 5"
            ),
            &["fig4"],
            Box::new(judges::order_by_chain_length),
        ),
        row(
            "Fig 4C",
            "shape factor at min S_x scales with N_chain and is insensitive to density",
            format!(
                "SF at the loaded min S_x (means): at every density each step N → N + 1 > 0, and \
                 for every N the spread (max − min) over densities < {SF_SPREAD} (bootstrap \
                 intervals)"
            ),
            &["fig4"],
            Box::new(judges::shape_factor_by_chain_length),
        ),
        row(
            "Fig 4D",
            "N_chain = 5 relieves 3–4× faster than N_chain = 1 (0.9 φmax)",
            format!(
                "RMST(N = 1) / RMST(N = 5) in [{}, {}] (Kaplan–Meier RMST up to t_max = τ_c; the \
                 95 % interval on the log scale)",
                RATIO_RANGE.0, RATIO_RANGE.1
            ),
            &["fig4"],
            Box::new(judges::chain_relief_ratio),
        ),
        row(
            "Fig S3",
            "SF grows with N_chain and decays as beads exit",
            format!(
                "condition means, 95 % bootstrap intervals: time-mean SF over the loaded window \
                 rising in N = 1..5 at every density (each SF(N+1) − SF(N) > 0), and for N ≥ 2 \
                 wherever the axon drained within the run: mean SF over the draining tail (after \
                 the loaded window) / the loaded one (per replicate) < {:.2}",
                1.0 - SF_DECAY
            ),
            &["fig4"],
            Box::new(judges::shape_factor_course_by_chain_length),
        ),
        // --- Fig 5 ---
        row(
            "Fig 5A",
            "fission fragments chains (mean chain length → 1 at high rate)",
            format!(
                "late mean chain length (mean over t ≥ {LATE_T_S} s of the ensemble mean) < \
                 {FRAGMENTED} at k_fission = 100 s⁻¹ (conservative interval: ± 1.96 × the mean \
                 per-sample std/√n)"
            ),
            &["fig5_fission"],
            judges::late_chain_length(FISSION, 100.0, Rule::Below(FRAGMENTED)),
        ),
        row(
            "Fig 5C",
            "shape factor falls as fission speeds up",
            format!(
                "−Kendall τ(k_fission, SF at the loaded min S_x, condition means) > {TREND_TAU} \
                 (bootstrap interval)"
            ),
            &["fig5_fission"],
            judges::stat_trend(
                FISSION,
                -1.0,
                "SF",
                stat::SHAPE_FACTOR_AT_MIN_NEMATIC_LOADED,
                stat::SHAPE_FACTOR_AT_MIN_NEMATIC,
            ),
        ),
        row(
            "Fig 5G",
            "fission prolongs relief, sigmoidally in log k_fission",
            sigmoid_rule("τ_hi > τ_lo (fission prolongs relief)"),
            &["fig5_fission"],
            judges::sigmoid_trend(FISSION, 1.0),
        ),
        row(
            "Fig 5D",
            "fusion elongates chains beyond the initial N_chain = 5",
            format!(
                "late mean chain length (mean over t ≥ {LATE_T_S} s) > 5 at k_fusion = 100 s⁻¹ \
                 (conservative interval as in 5A)"
            ),
            &["fig5_fusion"],
            judges::late_chain_length(FUSION, 100.0, Rule::Above(5.0)),
        ),
        row(
            "Fig 5E",
            "minimum nematic order insensitive to fusion rate",
            format!(
                "spread (max − min) of the loaded min S_x means over the fusion rates < \
                 {ORDER_SPREAD} (bootstrap interval)"
            ),
            &["fig5_fusion"],
            judges::order_insensitive_to(FUSION),
        ),
        row(
            "Fig 5F",
            "shape factor rises with fusion rate",
            format!(
                "Kendall τ(k_fusion, SF at the loaded min S_x, condition means) > {TREND_TAU} \
                 (bootstrap interval)"
            ),
            &["fig5_fusion"],
            judges::stat_trend(
                FUSION,
                1.0,
                "SF",
                stat::SHAPE_FACTOR_AT_MIN_NEMATIC_LOADED,
                stat::SHAPE_FACTOR_AT_MIN_NEMATIC,
            ),
        ),
        row(
            "Fig 5H",
            "fusion shortens relief, sigmoidally in log k_fusion",
            sigmoid_rule("τ_hi < τ_lo (fusion shortens relief)"),
            &["fig5_fusion"],
            judges::sigmoid_trend(FUSION, -1.0),
        ),
        row(
            "Fig 5I",
            "phase diagram: fission prolongs jams, fusion shortens them",
            "mean over fusion rates of Kendall τ(k_fission, RMST) > 0 and mean over fission rates \
             of Kendall τ(k_fusion, RMST) < 0 (bootstrap intervals over the replicates of every \
             cell)",
            &["fig5_grid"],
            Box::new(judges::phase_diagram),
        ),
        // --- Fig 6 ---
        row(
            "Fig 6B",
            "deformable axon: chains dilate it ≈ 30 %, granular mitochondria ≈ 60 %",
            format!(
                "max dilation (mean) of N = 5 without fission in [{}, {}], of N = 1 in [{}, {}], \
                 and N = 1 − N = 5 > 0 (bootstrap intervals)",
                DILATION_N5.0, DILATION_N5.1, DILATION_N1.0, DILATION_N1.1
            ),
            &["fig6"],
            Box::new(judges::dilation),
        ),
        row(
            "Fig 6C",
            "deformable axon: elongated mitochondria recover their speed faster than granular ones",
            "time stalled (⟨|v_x|⟩ < 0.95 v0 after t = 0, summed; never censored): stalled(N = 5, \
             no fission) − stalled(N = 1) < 0 (condition means, 95 % bootstrap interval; the \
             stall depth min ⟨|v_x|⟩ is printed)",
            &["fig6"],
            Box::new(judges::deformable_speed_recovery),
        ),
        row(
            "Fig 6D",
            "deformable axon: granular mitochondria stay jammed longest",
            "RMST(N = 1) − RMST(N = 5, no fission) > 0 (Kaplan–Meier RMST up to t_max, 95 % \
             normal interval)",
            &["fig6"],
            Box::new(judges::deformable_relief),
        ),
    ]
}

/// Evaluates every claim from the presets under `root`.
pub fn evaluate(root: &Path) -> Vec<Claim> {
    let presets = load_all(root);
    claim_specs()
        .iter()
        .map(|spec| spec.evaluate(&presets))
        .collect()
}
