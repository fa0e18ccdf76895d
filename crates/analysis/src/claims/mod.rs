//! The claims report: `REPRODUCTION.md`, one row per claim of the paper, written from the sweep
//! directories of `axonjam reproduce` (`DIR/<preset>/conditions_summary.csv`, `aggregate/`,
//! `plan.json`, the runs' `config.toml` and `summary.json`). Every rule (threshold) is written
//! into the report so a reader can check the verdict against the numbers.
//!
//! Every verdict is on 95 % intervals over the replicates (`conditions.csv`, one row per
//! complete run): see `effect.rs` for the rules (holds / differs / undecided) and how a judge
//! is written. Relief times are time-to-event data censored at t_max: a jammed replicate that
//! never relieved is censored at its run's t_max; they are judged by the Kaplan–Meier
//! restricted mean up to t_max (RMST, with its standard error; with every censoring at t_max
//! it equals the censored mean τ_c = f·τ̄_relieved + (1 − f)·t_max, printed as a reference) and
//! reported with the Kaplan–Meier median, its interval and the log-rank test
//! ([`crate::survival`]).
//!
//! Layout: `spec.rs` is the table of claims ([`claim_specs`]: figure, claim, rule, presets,
//! judge) and handles a preset without data; `judges.rs` holds the judges, `effect.rs` the
//! effects with intervals and their threshold rules, `stats.rs` the
//! statistical rules they apply ([`kendall_tau`], [`sigmoid_check`]), `rules.rs` the thresholds
//! and the [`Verdict`], `data.rs` loads a preset's data ([`load_preset`]), `report.rs` writes
//! the Markdown ([`report()`]) and `atlas.rs` judges the claims under several readings of the
//! protocol ([`Atlas`]).

mod atlas;
mod data;
mod effect;
mod judges;
mod report;
mod rules;
mod spec;
mod stats;

pub use atlas::{Atlas, Reading, Robustness};
pub use data::{load_all, load_preset, PointStats, Preset, DEFAULT_T_MAX_S, PRESETS};
pub use effect::{
    exact, mean_effect, relief_effect, replicate_values, rmst_difference, rmst_ratio, Effect,
    Method, Rule,
};
pub use judges::{
    order_recovery, recovery_class, relative_spread, sf_decay_ratio, Judge, Judged, Recovery,
};
pub use report::{leaked_runs, protocol_rows, report, write_report, ProtocolRow, REPORT_FILE};
pub use rules::{
    Verdict, DILATION_N1, DILATION_N5, FRAGMENTED, LATE_T_S, MIN_REPLICATES, ORDER_KEPT,
    ORDER_RECOVERED, ORDER_SPREAD, RATIO_RANGE, SF_DECAY, SF_NEAR, SF_SPREAD, SF_STRAIGHT_N5,
    SIGMOID_R2, SIGMOID_STEP_SE, TAU_SIMILAR, TREND_TAU,
};
pub use spec::{claim_specs, evaluate, Claim, ClaimSpec};
pub use stats::{kendall_tau, sigmoid_check, SigmoidCheck};
