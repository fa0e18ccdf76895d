//! The thresholds of the claims' rules and the verdict a rule gives. Every threshold is also
//! written into its claim's rule text (`spec.rs`), so the report states what was applied.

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
/// Fig 5G, H: the sigmoid fit of τ_c(log10 k) must explain at least this fraction of the variance
/// of the condition means (R²).
pub const SIGMOID_R2: f64 = 0.8;
/// Fig 5G, H: the fitted curve's change over the swept range must be at least this many pooled
/// standard errors of the condition means (≈ 2 standard errors of a difference of two means),
/// else the "sigmoid" is fitted noise. Used by [`super::sigmoid_check`] on condition means; the
/// report's rows judge the change by its bootstrap interval instead.
pub const SIGMOID_STEP_SE: f64 = 3.0;
/// Fig 3B, S2: the end-of-window S_x at least this above the loaded minimum is a (partial)
/// recovery of order; less is "stays low". The end S_x is the mean over the last 2 s of the
/// plateau after the loaded minimum (`nematic_order_end_loaded`); at least [`ORDER_KEPT`] is
/// "recovers ≈ 1".
pub const ORDER_RECOVERED: f64 = 0.1;
/// Fig 3E, S2: the shape factor of an unperturbed 5-bead chain (the paper: "The initial shape
/// factor of an unperturbed chain of length 5 is 0.4").
pub const SF_STRAIGHT_N5: f64 = 0.4;
/// Fig 3E, S2: "SF ≈ 0.4" is within this of [`SF_STRAIGHT_N5`].
pub const SF_NEAR: f64 = 0.05;
/// Fig 3F: relief times "similar" = relative spread (max − min)/max of τ_c at most this;
/// "shorter" = τ_c below (1 − this) times the other's.
pub const TAU_SIMILAR: f64 = 0.2;
/// Fig S3: SF "decays as beads exit" = the draining tail's mean SF at most (1 − this) times
/// the loaded window's.
pub const SF_DECAY: f64 = 0.2;

/// An effect over a condition with fewer replicates than this is undecided whatever its
/// interval (one replicate has no spread: its bootstrap and Greenwood intervals have zero width).
pub const MIN_REPLICATES: usize = 2;

/// The verdict of one claim: holds or differs when the 95 % intervals of its effects lie on one
/// side of the rule's thresholds, undecided when one straddles a threshold (more replicates can
/// decide it), no data when a condition is missing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    Holds,
    Differs,
    Undecided,
    NoData,
}

impl Verdict {
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Holds => "holds",
            Verdict::Differs => "differs",
            Verdict::Undecided => "undecided",
            Verdict::NoData => "no data",
        }
    }
    /// The verdict of a conjunction: no data if any part has none, else differs if any part
    /// differs, else undecided if any is, else holds (holds for no parts).
    pub fn all(parts: impl IntoIterator<Item = Verdict>) -> Verdict {
        let v: Vec<Verdict> = parts.into_iter().collect();
        [Verdict::NoData, Verdict::Differs, Verdict::Undecided]
            .into_iter()
            .find(|x| v.contains(x))
            .unwrap_or(Verdict::Holds)
    }
    /// Holds if `ok`, else differs.
    pub(super) fn of(ok: bool) -> Verdict {
        if ok {
            Verdict::Holds
        } else {
            Verdict::Differs
        }
    }
}
