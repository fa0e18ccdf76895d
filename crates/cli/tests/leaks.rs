//! Leaks are never silent and observables mean what they say, through the `axonjam` binary:
//! meshes a bead fits through and propulsion steps longer than the WCA layer are refused before
//! the run; a bead that leaks during a run warns or stops it (`run.leak_policy`); a run that
//! never jams has no relief time; an empty axon writes empty means.

mod common;

use axonjam_io::results::{Summary, Table};
use common::{axonjam, s};
use std::path::Path;

/// Runs `axonjam run` into `dir` with `--no-trajectory` and the given `--set`s.
fn run(dir: &Path, sets: &[&str]) -> std::process::Output {
    let mut args = vec!["run", "--out", s(dir), "--no-trajectory"];
    for kv in sets {
        args.push("--set");
        args.push(kv);
    }
    axonjam(&args, dir.parent().unwrap())
}

fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Refused before the run: non-zero exit, one line containing every one of `want`, and no
/// run directory.
fn refused_up_front(sets: &[&str], want: &[&str]) {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("r");
    let out = run(&dir, sets);
    let err = stderr(&out);
    assert!(!out.status.success(), "accepted: {sets:?}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    for w in want {
        assert!(err.contains(w), "missing `{w}` in: {err}");
    }
    assert!(!dir.exists(), "a run directory was created for {sets:?}");
}

#[test]
fn a_mesh_a_bead_fits_through_is_refused_before_the_run() {
    refused_up_front(
        &["axon.nodes_per_column=6", "axon.columns=5"],
        &[
            "axon.nodes_per_column = 6, axon.columns = 5",
            "holes of radius 510 nm",
            "bead radius mitochondria.bead_radius_nm = 125.0 nm",
        ],
    );
    // A 15.6 mm axon with the paper's 201 columns: columns 78 µm apart.
    refused_up_front(
        &["axon.length_um=15600", "axon.columns=201"],
        &[
            "axon.columns = 201",
            "201 columns 78000 nm apart",
            "axon.columns >= 63509",
        ],
    );
    // At the paper's 19 nm spacing it needs more than 10^7 nodes.
    refused_up_front(
        &["axon.length_um=15600"],
        &["axon.column_spacing_nm = 19", "821054 columns × 48 nodes"],
    );
}

#[test]
fn a_propulsion_step_beyond_the_wca_layer_is_refused_before_the_run() {
    refused_up_front(
        &["mitochondria.anterograde_velocity_um_per_s=500"],
        &[
            "mitochondria.anterograde_velocity_um_per_s = 500.0",
            "propulsion step v·dt = 500 nm",
            "run.dt_s = 0.001 s",
            "15.3 nm",
        ],
    );
}

#[test]
fn a_sample_interval_off_the_step_grid_is_refused() {
    refused_up_front(
        &["run.sample_interval_s=0.0015"],
        &[
            "run.sample_interval_s = 0.0015",
            "whole multiple of run.dt_s = 0.001 s",
        ],
    );
}

/// A mesh that passes the check (12 × 40: holes of 102 nm) with a WCA 5000 times weaker than the
/// paper's: beads squeeze out within 0.3 s of the dense default.
const WEAK_WALL: [&str; 4] = [
    "axon.nodes_per_column=12",
    "axon.columns=40",
    "membrane.wca_energy_j=1e-18",
    "run.t_max_s=1",
];

#[test]
fn a_leak_on_a_fixed_axon_stops_the_run_by_default() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("fixed");
    let out = run(&dir, &WEAK_WALL);
    let err = stderr(&out);
    assert!(
        !out.status.success(),
        "a leaking fixed-axon run succeeded: {err}"
    );
    let line = err.trim().lines().last().unwrap();
    assert!(
        line.contains("is outside the membrane at x = ")
            && line.contains("leaked through the membrane")
            && line.contains("run.leak_policy = \"warn\"")
            && line.contains(": t = 0.")
            && line.contains(": bead "),
        "{err}"
    );
    assert!(
        !dir.join("summary.json").exists(),
        "a stopped run looks complete"
    );
}

#[test]
fn a_leak_under_the_warn_policy_warns_once_and_is_counted() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("warn");
    let mut sets = WEAK_WALL.to_vec();
    sets.push("run.leak_policy=warn");
    let out = run(&dir, &sets);
    let err = stderr(&out);
    assert!(out.status.success(), "{err}");
    let warnings: Vec<&str> = err.lines().filter(|l| l.starts_with("warning:")).collect();
    assert_eq!(warnings.len(), 1, "{err}");
    assert!(warnings[0].contains("is outside the membrane"), "{err}");
    let summary = Summary::read(&dir).unwrap();
    assert!(summary.max_leaked_beads > 0, "{summary:?}");
    let t = summary.first_leak_t_s.expect("first_leak_t_s");
    assert!(warnings[0].contains(&format!("t = {t:.3} s")), "{err}");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("beads outside the membrane"), "{stdout}");
    let ts = Table::read(&dir.join("timeseries.csv")).unwrap();
    let leaked = ts.column("leaked_beads").unwrap();
    assert!(leaked.iter().any(|x| x.unwrap() > 0.0));
}

#[test]
fn a_leak_on_a_deformable_axon_warns_by_default_and_stops_under_error() {
    // The paper's mesh with a WCA 500 times weaker: a bead is outside at t = 1.15 s (1.0 s with
    // the nodes moving every step, run.membrane_interval_steps = 1).
    let weak = [
        "axon.deformable=true",
        "membrane.wca_energy_j=1e-17",
        "run.t_max_s=1.3",
        "run.membrane_frame_interval_s=1",
    ];
    let tmp = tempfile::tempdir().unwrap();
    let warn = tmp.path().join("warn");
    let out = run(&warn, &weak);
    let err = stderr(&out);
    assert!(out.status.success(), "{err}");
    assert_eq!(
        err.lines().filter(|l| l.starts_with("warning:")).count(),
        1,
        "{err}"
    );
    assert!(Summary::read(&warn).unwrap().max_leaked_beads > 0);

    let stop = tmp.path().join("stop");
    let mut sets = weak.to_vec();
    sets.push("run.leak_policy=error");
    let out = run(&stop, &sets);
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("leaked through the membrane"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn a_run_that_never_jams_has_no_relief_time() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("short");
    // 0.1 s: the first chains move freely, ⟨|v_x|⟩ = v0 at every sample.
    let out = run(&dir, &["run.t_max_s=0.1"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let summary = Summary::read(&dir).unwrap();
    assert_eq!(summary.relief_time_s, None, "{summary:?}");
    assert_eq!(summary.jammed, Some(false));
    assert!(summary.min_mean_abs_vx >= 0.95, "{summary:?}");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("relief time none (never jammed)"),
        "{stdout}"
    );
}

#[test]
fn an_empty_axon_writes_empty_means() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("sparse");
    // Sparse: every bead has left by about 9 s, and the run ends there with an empty sample.
    let out = run(
        &dir,
        &["mitochondria.density_fraction=0.3", "run.t_max_s=20"],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let summary = Summary::read(&dir).unwrap();
    assert_eq!(summary.ended_by, "all_beads_left");
    assert_eq!(summary.jammed, Some(true));
    assert!(summary.relief_time_s.is_some());
    let ts = Table::read(&dir.join("timeseries.csv")).unwrap();
    let last = ts.rows.len() - 1;
    assert_eq!(ts.num(last, "n_beads"), Some(0.0));
    for c in axonjam_io::results::PER_BEAD_COLUMNS {
        assert_eq!(ts.cell(last, c), Some(""), "{c} of an empty axon");
        // Where there are beads, the cell holds a number.
        assert!(ts.num(1, c).is_some(), "{c} at the second sample");
    }
}

#[test]
fn an_emptied_run_goes_on_to_t_max_when_asked() {
    let tmp = tempfile::tempdir().unwrap();
    let (stop, go) = (tmp.path().join("stop"), tmp.path().join("go"));
    let sparse = ["mitochondria.density_fraction=0.3", "run.t_max_s=12"];
    let out = run(&stop, &sparse);
    assert!(out.status.success(), "{}", stderr(&out));
    let mut keys = sparse.to_vec();
    keys.push("run.stop_when_empty=false");
    let out = run(&go, &keys);
    assert!(out.status.success(), "{}", stderr(&out));
    let (s, g) = (Summary::read(&stop).unwrap(), Summary::read(&go).unwrap());
    assert_eq!(s.ended_by, "all_beads_left");
    assert!(s.t_end_s < 12.0, "{s:?}");
    assert_eq!(g.ended_by, "t_max");
    assert!((g.t_end_s - 12.0).abs() < 1e-9, "{g:?}");
    // The same trajectory up to the emptying: the same events and observables.
    assert_eq!(g.relief_time_s, s.relief_time_s);
    assert_eq!(g.exits_far_antero, s.exits_far_antero);
    assert_eq!(g.exits_back_retro, s.exits_back_retro);
    assert_eq!(g.min_nematic_order, s.min_nematic_order);
    let (ts, tg) = (
        Table::read(&stop.join("timeseries.csv")).unwrap(),
        Table::read(&go.join("timeseries.csv")).unwrap(),
    );
    // The stopped run's last sample is at its end, off the sampling grid.
    let n = ts.rows.len() - 1;
    assert!(tg.rows.len() > n + 1);
    assert_eq!(tg.rows[..n], ts.rows[..n]);
    for r in n..tg.rows.len() {
        assert_eq!(tg.num(r, "n_beads"), Some(0.0), "row {r}");
    }
}
