//! axonjam analysis: what the sweep results say, above the file formats of `axonjam-io` (the
//! claims report `REPRODUCTION.md` and the relief-time sigmoid fit it and the plots use).
pub mod claims;
pub mod fit;
