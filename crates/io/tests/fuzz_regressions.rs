//! The fuzz targets' checks (`fuzz_checks`, shared with `fuzz/fuzz_targets/`) on every seed input
//! (`fuzz/seeds/<target>/`) and on every input a fuzzer once failed on
//! (`tests/data/fuzz/<target>/`), plus the refusals those inputs taught, with their messages.

mod fuzz_checks;

use std::fs;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Runs `check` on every file of `fuzz/seeds/<target>/` and `tests/data/fuzz/<target>/`; at least
/// one seed must exist.
fn run_all(target: &str, check: fn(&[u8])) {
    let mut seeds = 0;
    for dir in [
        root().join("fuzz/seeds").join(target),
        root().join("tests/data/fuzz").join(target),
    ] {
        let Ok(entries) = fs::read_dir(&dir) else {
            continue;
        };
        let mut files: Vec<PathBuf> = entries.map(|e| e.unwrap().path()).collect();
        files.sort();
        for f in files {
            let data = fs::read(&f).unwrap();
            let result = std::panic::catch_unwind(|| check(&data));
            assert!(result.is_ok(), "{target}: {} fails", f.display());
            seeds += 1;
        }
    }
    assert!(seeds > 0, "no inputs for {target}");
}

#[test]
fn config_inputs() {
    run_all("config", fuzz_checks::config);
}

#[test]
fn sweep_inputs() {
    run_all("sweep", fuzz_checks::sweep);
}

#[test]
fn state_json_inputs() {
    run_all("state_json", fuzz_checks::state_json);
}

#[test]
fn gsd_inputs() {
    run_all("gsd", fuzz_checks::gsd);
}

fn gsd_error(data: &[u8]) -> String {
    let mut cursor = std::io::Cursor::new(data);
    axonjam_io::gsd::read_gsd_index_from(&mut cursor, data.len() as u64)
        .unwrap_err()
        .to_string()
}

/// The seed GSD file with 8 bytes at `at` replaced by `value`.
fn patched_gsd(at: usize, value: u64) -> Vec<u8> {
    let mut data = fs::read(root().join("fuzz/seeds/gsd/small.gsd")).unwrap();
    data[at..at + 8].copy_from_slice(&value.to_le_bytes());
    data
}

#[test]
fn a_gsd_header_claiming_huge_blocks_is_refused_without_allocating_them() {
    // index_allocated_entries (bytes 16..24) and namelist_allocated_entries (32..40).
    for (at, what) in [(16, "the index"), (32, "the name list")] {
        for claimed in [1u64 << 60, u64::MAX, 1 << 26] {
            let e = gsd_error(&patched_gsd(at, claimed));
            assert!(
                e.contains(what) && e.contains("past the end of the file"),
                "{e}"
            );
            fuzz_checks::check_message("gsd", &e);
        }
    }
    let e = gsd_error(b"GSD");
    assert!(e.contains("shorter than the 256-byte header"), "{e}");
}

#[test]
fn a_gsd_index_entry_pointing_outside_the_file_is_refused() {
    let data = fs::read(root().join("fuzz/seeds/gsd/small.gsd")).unwrap();
    let index_at = u64::from_le_bytes(data[8..16].try_into().unwrap()) as usize;
    // Entry 0's N (bytes 8..16 of the entry) and location (16..24).
    for (field, value) in [(8, 1u64 << 62), (8, u64::MAX), (16, u64::MAX), (16, 3)] {
        let mut bad = data.clone();
        let at = index_at + field;
        bad[at..at + 8].copy_from_slice(&value.to_le_bytes());
        let e = gsd_error(&bad);
        assert!(
            e.contains("GSD index entry 0") && e.contains("the end of the file"),
            "{e}"
        );
    }
}

#[test]
fn a_sweep_with_a_huge_grid_is_refused_before_expansion() {
    let axis = format!("[{}]", vec!["0.5"; 100].join(", "));
    let text = format!(
        "replicates = 10\n[axes]\n\"mitochondria.density_fraction\" = {axis}\n\
         \"run.t_max_s\" = {axis}\n\"lifecycle.fission_rate_per_s\" = {axis}\n"
    );
    let e = axonjam_io::sweep::SweepSpec::parse(&text).unwrap_err();
    assert!(
        e.message()
            .contains("10000000 runs (a grid of 100 × 100 × 100 points × replicates = 10)")
            && e.message().contains("more than the 100000 allowed"),
        "{}",
        e.message()
    );
    let e = axonjam_io::sweep::SweepSpec::parse("replicates = 9223372036854775807\n").unwrap_err();
    assert!(
        e.message().contains("more than the 100000 allowed"),
        "{}",
        e.message()
    );
}
