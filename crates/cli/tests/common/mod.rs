//! Helpers shared by the CLI integration tests that drive the `axonjam` binary.
#![allow(dead_code)] // each test binary uses its own subset

use axonjam_io::column;
use axonjam_io::results::{RunConditions, Table, CONDITIONS_FILE};
use std::fs;
use std::io::Write;
use std::path::Path;
use std::process::{Command, Output, Stdio};

pub const BIN: &str = env!("CARGO_BIN_EXE_axonjam");

pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Runs the binary in `cwd` with no stdin.
pub fn axonjam(args: &[&str], cwd: &Path) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(cwd)
        .stdin(Stdio::null())
        .output()
        .expect("cannot run axonjam")
}

/// Runs the binary, asserts success, returns stdout.
pub fn ok(args: &[&str], cwd: &Path) -> String {
    let out = axonjam(args, cwd);
    assert!(
        out.status.success(),
        "axonjam {} failed: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

pub fn read(p: &Path) -> Vec<u8> {
    fs::read(p).unwrap_or_else(|e| panic!("cannot read {}: {e}", p.display()))
}

/// conditions.csv without its wall_s column (the only one that differs between identical runs),
/// header first.
pub fn conditions_without_wall(sweep: &Path) -> Vec<Vec<String>> {
    let t = Table::read(&sweep.join(CONDITIONS_FILE)).unwrap();
    let wall = t.col(column!(RunConditions, wall_s)).unwrap();
    std::iter::once(&t.header)
        .chain(&t.rows)
        .map(|r| {
            r.iter()
                .enumerate()
                .filter(|(i, _)| *i != wall)
                .map(|(_, c)| c.to_string())
                .collect()
        })
        .collect()
}

/// True when `AXONJAM_REQUIRE_<WHAT>=1`: a check that cannot run what it needs must then fail
/// instead of passing with a note. `.ci/run` sets `AXONJAM_REQUIRE_SLURM` and
/// `AXONJAM_REQUIRE_FFMPEG` after installing SLURM and ffmpeg, and `AXONJAM_REQUIRE_OVITO`
/// (`scripts/test` installs OVITO with pip); `scripts/test` sets `AXONJAM_REQUIRE_PYTHON`.
pub fn required(what: &str) -> bool {
    std::env::var(format!("AXONJAM_REQUIRE_{what}")).is_ok_and(|v| v == "1")
}

/// A check that cannot run (`why`): fails the test when `AXONJAM_REQUIRE_<WHAT>=1`, else writes
/// a note straight to stderr, so it shows in `cargo test`'s output even for a passing test.
pub fn cannot_run(what: &str, why: &str) {
    assert!(
        !required(what),
        "AXONJAM_REQUIRE_{what}=1 but the check cannot run: {why}"
    );
    let _ = writeln!(
        std::io::stderr(),
        "note: skipped ({why}); set AXONJAM_REQUIRE_{what}=1 to make this a failure"
    );
}
