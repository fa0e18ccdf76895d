//! The claims report: `REPRODUCTION.md`, one row per claim of the paper, written from the sweep
//! directories of `axonjam reproduce` (`DIR/<preset>/conditions_summary.csv`, `aggregate/`,
//! `plan.json`, the runs' `config.toml` and `summary.json`). Every rule (threshold) is written
//! into the report so a reader can check the verdict against the numbers.
//!
//! Relief times: `conditions_summary.csv` holds the mean over the **relieved** replicates only
//! and the relieved fraction f. Trends are judged on the censored mean
//! τ_c = f·τ̄_relieved + (1 − f)·t_max, i.e. an unrelieved replicate counts as t_max (a lower
//! bound of its relief time), so a condition that rarely relieves is not ranked as fast.
//!
//! Layout: `spec.rs` is the table of claims ([`claim_specs`]: figure, claim, rule, presets,
//! judge) and handles a preset without data; `judges.rs` holds the judges, `stats.rs` the
//! statistical rules they apply ([`kendall_tau`], [`sigmoid_check`]), `rules.rs` the thresholds
//! and the [`Verdict`], `data.rs` loads a preset's data ([`load_preset`]) and `report.rs` writes
//! the Markdown ([`report()`]).

mod data;
mod judges;
mod report;
mod rules;
mod spec;
mod stats;

pub use data::{load_all, load_preset, PointStats, Preset, DEFAULT_T_MAX_S, PRESETS};
pub use judges::{
    order_recovery, recovery_class, relative_spread, sf_decay_ratio, Judge, Judged, Recovery,
};
pub use report::{leaked_runs, protocol_rows, report, write_report, ProtocolRow, REPORT_FILE};
pub use rules::{
    Verdict, DILATION_N1, DILATION_N5, FRAGMENTED, LATE_T_S, ORDER_KEPT, ORDER_RECOVERED,
    ORDER_SPREAD, RATIO_RANGE, SF_DECAY, SF_NEAR, SF_SPREAD, SF_STRAIGHT_N5, SIGMOID_R2,
    SIGMOID_STEP_SE, TAU_SIMILAR, TREND_TAU,
};
pub use spec::{claim_specs, evaluate, Claim, ClaimSpec};
pub use stats::{kendall_tau, sigmoid_check, SigmoidCheck};
