//! Fuzz target: see `config` in crates/io/tests/fuzz_checks/mod.rs.
#![no_main]

#[path = "../../crates/io/tests/fuzz_checks/mod.rs"]
mod checks;

libfuzzer_sys::fuzz_target!(|data: &[u8]| checks::config(data));
