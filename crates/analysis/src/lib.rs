//! axonjam analysis: what the results say, above the file formats of `axonjam-io`: a run's
//! `summary.json` from its samples, the sweep aggregates (`conditions.csv`,
//! `conditions_summary.csv`, `aggregate/`), the claims report `REPRODUCTION.md` and the
//! relief-time sigmoid fit it and the plots use, and the statistics of its verdicts
//! (`survival`: Kaplan–Meier, RMST, log-rank; `bootstrap`: intervals over replicates), and
//! the kymograph metrics of a run's tracks (`tracks`: runs, pauses, reversals).
pub mod bootstrap;
pub mod claims;
pub mod fit;
pub mod summary;
pub mod survival;
pub mod sweep;
pub mod tracks;
