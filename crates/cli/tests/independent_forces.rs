//! Drives `tests/python/independent_forces.py`, an implementation of every force term written
//! from docs/design.md alone (numpy, brute force), against `axonjam forces`: on the paper mesh of
//! the program's own example states (fixed and deformed) and of a mesh the script builds, and on
//! small hand-made meshes. The membrane of each paper-mesh state is evaluated by the column path
//! (nodes numbered ring by ring, as in a run) and, shuffled, by the block path; both are asserted.
//!
//! Without numpy the tests print a note and pass, unless `AXONJAM_REQUIRE_PYTHON=1`, in which case
//! they fail.

use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_axonjam");
const SCRIPT: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../tests/python/independent_forces.py"
);

fn require_python() -> bool {
    std::env::var("AXONJAM_REQUIRE_PYTHON").is_ok_and(|v| v == "1")
}

/// True when `python3` can import `module`; otherwise prints a note (or panics when required).
fn python_has(module: &str) -> bool {
    let ok = Command::new("python3")
        .args(["-c", &format!("import {module}")])
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        assert!(
            !require_python(),
            "AXONJAM_REQUIRE_PYTHON=1 but `python3 -c 'import {module}'` fails"
        );
        eprintln!("note: python3 with {module} not available; independent force check skipped");
    }
    ok
}

/// Runs the script on `state` (plus `extra` arguments), asserts it passes and returns its output.
fn check(state: &Path, extra: &[&str]) -> String {
    let out = Command::new("python3")
        .arg(SCRIPT)
        .arg(state)
        .arg(BIN)
        .args(extra)
        .output()
        .expect("cannot run python3");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    println!("{stdout}");
    assert!(
        out.status.success(),
        "independent force check failed on {} ({}):\n{stdout}\n{stderr}",
        state.display(),
        out.status
    );
    assert!(stdout.contains("RESULT: PASS"), "{stdout}");
    stdout.into_owned()
}

/// Asserts that the binary evaluated the membrane of the state file `name` by the column path
/// (the one a run takes) and, when the check shuffled it, the shuffled copy by the block path.
fn assert_paths(output: &str, name: &str) {
    let note = |file: &str, path: &str| format!("binary on {file}: membrane forces: {path} path");
    assert!(output.contains(&note(name, "column")), "{output}");
    if output.contains("binary on shuffled.json") {
        assert!(output.contains(&note("shuffled.json", "block")), "{output}");
    }
}

/// `axonjam forces --example-state [extra]` written to `dir/name`.
fn example_state(dir: &Path, name: &str, extra: &[&str]) -> PathBuf {
    let out = Command::new(BIN)
        .args(["forces", "--example-state"])
        .args(extra)
        .output()
        .expect("cannot run axonjam");
    assert!(
        out.status.success(),
        "`axonjam forces --example-state {}` exits with {}: {}",
        extra.join(" "),
        out.status,
        String::from_utf8_lossy(&out.stderr).trim()
    );
    let path = dir.join(name);
    std::fs::write(&path, &out.stdout).unwrap();
    path
}

fn make_state(dir: &Path, name: &str, extra: &[&str]) -> PathBuf {
    let path = dir.join(name);
    let out = Command::new("python3")
        .arg(SCRIPT)
        .arg("--make-test-state")
        .arg(&path)
        .args(extra)
        .output()
        .expect("cannot run python3");
    assert!(
        out.status.success(),
        "cannot make {name}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    path
}

#[test]
fn example_state_matches_independent_forces() {
    if !python_has("numpy") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let state = example_state(dir.path(), "state.json", &[]);
    assert_paths(&check(&state, &["--shuffle", "1"]), "state.json");
    // The same beads inside the docs/design.md mesh built by the script (the fixed-axon example state
    // carries no membrane, so this is where the bead-node WCA of a real jam is checked).
    let with_mesh = make_state(
        dir.path(),
        "with_mesh.json",
        &["--from", state.to_str().unwrap(), "--seed", "3"],
    );
    assert_paths(&check(&with_mesh, &["--shuffle", "2"]), "with_mesh.json");
}

#[test]
fn hand_made_membrane_state_matches_independent_forces() {
    if !python_has("numpy") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    for seed in ["7", "8"] {
        let state = make_state(dir.path(), &format!("small{seed}.json"), &["--seed", seed]);
        // Hinges listed in random orientation: the block path even unshuffled.
        check(&state, &["--shuffle", seed]);
    }
}

#[test]
fn deformable_example_state_matches_independent_forces() {
    if !python_has("numpy") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let state = example_state(dir.path(), "deformable.json", &["--deformable"]);
    assert_paths(&check(&state, &["--shuffle", "4"]), "deformable.json");
}

/// The faces contact (`"contact": "faces"`): the hand-made membrane states and the deformed
/// example state with the bead–membrane WCA on the distance to the nearest triangle.
#[test]
fn faces_contact_matches_independent_forces() {
    if !python_has("numpy") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let small = make_state(dir.path(), "small_faces.json", &["--seed", "7", "--faces"]);
    let out = check(&small, &["--shuffle", "5"]);
    assert!(out.contains("contact faces"), "{out}");
    let state = example_state(dir.path(), "deformable.json", &["--deformable"]);
    let text = std::fs::read_to_string(&state).unwrap();
    let body = text.trim_end().strip_suffix('}').expect("a JSON object");
    let faces = dir.path().join("deformable_faces.json");
    std::fs::write(&faces, format!("{body},\"contact\":\"faces\"}}")).unwrap();
    let out = check(&faces, &["--shuffle", "6"]);
    assert!(out.contains("contact faces"), "{out}");
    assert_paths(&out, "deformable_faces.json");
}
