//! Helpers shared by the CLI integration tests that drive the `axonjam` binary.
#![allow(dead_code)] // each test binary uses its own subset

use axonjam_io::column;
use axonjam_io::results::{RunConditions, Table, CONDITIONS_FILE};
use std::fs;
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
