//! What every fuzz target checks on one input, shared by the fuzz targets (`fuzz/fuzz_targets/`,
//! which include this file) and the regression test (`crates/io/tests/fuzz_regressions.rs`, which
//! runs it on the seed inputs and on every input a fuzzer once crashed on).
//!
//! Each function panics only on a real failure: a parser that panics, a rejection that is not one
//! clear line, or an accepted input whose result does not survive its own round trip.

#![allow(dead_code)]

use axonjam_io::config::{resolved_toml, Config};
use axonjam_io::gsd::{read_chunk_bytes_from, read_gsd_index_from};
use axonjam_io::state_json::{report_json, StateJson};
use axonjam_io::sweep::{Plan, SweepSpec};
use std::io::Cursor;

/// The line of a config input that starts its `--set` assignments (one per line after it).
pub const SET_MARKER: &str = "#%set";

/// A rejection is one non-empty line.
pub fn check_message(what: &str, message: &str) {
    assert!(!message.trim().is_empty(), "{what}: empty error message");
    assert!(
        !message.contains(['\n', '\r']),
        "{what}: error message is not one line: {message:?}"
    );
}

/// Config TOML and `--set`: the text up to a line `#%set` is the file, each line after it one
/// `--set` assignment. An accepted config is validated, and its resolved TOML must read back to
/// the same configuration.
pub fn config(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let (toml, sets) = match text.split_once(&format!("\n{SET_MARKER}\n")) {
        Some((toml, sets)) => (toml, sets.lines().collect::<Vec<_>>()),
        None => (text, Vec::new()),
    };
    let config = match Config::from_toml_str_with_overrides(toml, &sets) {
        Ok(c) => c,
        Err(e) => return check_message("config", e.message()),
    };
    let model = match config.to_model() {
        Ok(m) => m,
        Err(e) => return check_message("config.to_model", e.message()),
    };
    let resolved = resolved_toml(&config, &model);
    let back = Config::from_toml_str(&resolved)
        .unwrap_or_else(|e| panic!("the resolved config does not read back: {e}\n{resolved}"));
    assert_eq!(back, config, "the resolved config reads back differently");
}

/// A sweep file: parsed, and when accepted expanded into its plan (which validates every run);
/// the plan's JSON must read back to the same plan.
pub fn sweep(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let spec = match SweepSpec::parse(text) {
        Ok(s) => s,
        Err(e) => return check_message("sweep", e.message()),
    };
    let plan = match spec.expand() {
        Ok(p) => p,
        Err(e) => return check_message("sweep.expand", e.message()),
    };
    let json = plan.to_json();
    let back: Plan =
        serde_json::from_str(&json).unwrap_or_else(|e| panic!("plan.json does not read back: {e}"));
    assert!(
        back.expansion_difference(&plan).is_none(),
        "plan.json reads back to another expansion"
    );
}

/// Beads and nodes may span at most this many force ranges per axis for the force evaluation
/// to run on a fuzzed state (the cell grid of a state spread wider holds up to 512³ cells: slow,
/// not wrong).
const MAX_SPAN_IN_RANGES: f64 = 1e4;

/// The force-check state JSON (`axonjam forces STATE.json`): parsed, checked, and when accepted
/// (and not spread absurdly wide) evaluated and written as the report JSON.
pub fn state_json(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let state = match StateJson::parse(text) {
        Ok(s) => s,
        Err(e) => return check_message("state", &e),
    };
    let check = match state.to_check_state() {
        Ok(c) => c,
        Err(e) => return check_message("state.to_check_state", &e),
    };
    let range = 2.0 * check.params.r_m.max(check.params.wca_cutoff());
    let points = state
        .beads
        .iter()
        .chain(state.membrane.iter().flat_map(|m| m.nodes.iter()));
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in points {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    if (0..3).any(|a| (hi[a] - lo[a]) / range > MAX_SPAN_IN_RANGES) || !range.is_finite() {
        return;
    }
    let report = axonjam_core::check::evaluate(&check);
    let _ = report_json(&report).to_string();
}

/// A GSD file: header, name list and index read and checked, then every chunk's data read.
pub fn gsd(data: &[u8]) {
    let size = data.len() as u64;
    let mut file = Cursor::new(data);
    let index = match read_gsd_index_from(&mut file, size) {
        Ok(i) => i,
        Err(e) => return check_message("gsd", &e.to_string()),
    };
    let _ = index.frames();
    for chunk in &index.chunks {
        let bytes = read_chunk_bytes_from(&mut file, size, chunk)
            .unwrap_or_else(|e| panic!("an indexed chunk cannot be read: {e}"));
        assert!(bytes.len() as u64 <= size);
    }
}
