//! The relief-time sigmoid of Fig 5G, H: the Levenberg–Marquardt fit lives in
//! [`axonjam_analysis::fit`] (the claims report uses it too); re-exported here for the plots.

pub use axonjam_analysis::fit::*;
