//! Integration tests of the `axonjam` command line: run directories, determinism, bad input,
//! `config` round trip, killed runs, GSD read-back (Python `gsd`, see AXONJAM_REQUIRE_PYTHON).

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::Duration;

const BIN: &str = env!("CARGO_BIN_EXE_axonjam");

const TIMESERIES_COLUMNS: [&str; 13] = [
    "t_s",
    "n_beads",
    "n_mitochondria",
    "mean_abs_vx",
    "mean_speed",
    "nematic_order",
    "shape_factor",
    "mean_chain_length",
    "fissions",
    "fusions",
    "exits_far",
    "exits_back",
    "max_dilation",
];

const SUMMARY_KEYS: [&str; 7] = [
    "relief_time_s",
    "min_nematic_order",
    "t_min_nematic_order_s",
    "shape_factor_at_min_nematic",
    "max_dilation",
    "steps",
    "wall_s",
];

fn axonjam(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("cannot run axonjam")
}

fn run_ok(args: &[&str]) {
    let out = axonjam(args);
    assert!(
        out.status.success(),
        "axonjam {} failed: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
}

fn read(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()))
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Every file name in `dir`.
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn run_writes_a_complete_directory_that_reruns_identically() {
    let tmp = tempfile::tempdir().unwrap();
    let a = tmp.path().join("a");
    run_ok(&["run", "--out", s(&a), "--set", "run.t_max_s=3"]);
    let files = names(&a);
    for f in [
        "config.toml",
        "timeseries.csv",
        "chain_lengths.csv",
        "summary.json",
        "trajectory.gsd",
    ] {
        assert!(files.iter().any(|n| n == f), "{f} missing: {files:?}");
    }
    assert!(
        !files.iter().any(|n| n.ends_with(".part")),
        "leftover .part files: {files:?}"
    );

    let ts = String::from_utf8(read(&a.join("timeseries.csv"))).unwrap();
    let header: Vec<&str> = ts.lines().next().unwrap().split(',').collect();
    assert_eq!(
        &header[..TIMESERIES_COLUMNS.len()],
        &TIMESERIES_COLUMNS,
        "timeseries.csv header"
    );
    let rows: Vec<Vec<f64>> = ts
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap()).collect())
        .collect();
    assert!(rows.iter().all(|r| r.len() == header.len()));
    // samples every 0.05 s from 0 to 3 s
    assert_eq!(rows.len(), 61, "rows of timeseries.csv");
    assert_eq!(rows[0][0], 0.0);
    assert!((rows.last().unwrap()[0] - 3.0).abs() < 1e-9);
    assert!(rows.iter().all(|r| r.iter().all(|x| x.is_finite())));

    let cl = String::from_utf8(read(&a.join("chain_lengths.csv"))).unwrap();
    assert!(cl.lines().count() > 1, "chain_lengths.csv is empty");

    let summary = String::from_utf8(read(&a.join("summary.json"))).unwrap();
    let summary: serde_json::Value = serde_json::from_str(&summary).unwrap();
    for k in SUMMARY_KEYS {
        assert!(
            summary.get(k).is_some(),
            "summary.json lacks {k}: {summary}"
        );
    }
    assert_eq!(summary["steps"].as_u64(), Some(3000));
    assert_eq!(summary["max_dilation"].as_f64(), Some(0.0));
    let min_s = summary["min_nematic_order"].as_f64().unwrap();
    let col_s = rows.iter().map(|r| r[5]).fold(f64::INFINITY, f64::min);
    assert!(
        (min_s - col_s).abs() < 1e-5,
        "min_nematic_order {min_s} vs the time series' minimum {col_s}"
    );

    // The resolved config reproduces the run byte for byte.
    let b = tmp.path().join("b");
    run_ok(&["run", s(&a.join("config.toml")), "--out", s(&b)]);
    assert!(
        read(&a.join("timeseries.csv")) == read(&b.join("timeseries.csv")),
        "the resolved config.toml does not reproduce timeseries.csv"
    );
    assert!(read(&a.join("trajectory.gsd")) == read(&b.join("trajectory.gsd")));
    assert!(read(&a.join("config.toml")) == read(&b.join("config.toml")));
}

#[test]
fn same_seed_same_bytes_other_seed_differs() {
    let tmp = tempfile::tempdir().unwrap();
    let dirs: Vec<_> = ["a", "b", "c"].iter().map(|n| tmp.path().join(n)).collect();
    for (d, seed) in dirs.iter().zip(["1", "1", "2"]) {
        run_ok(&[
            "run",
            "--out",
            s(d),
            "--seed",
            seed,
            "--set",
            "run.t_max_s=1",
        ]);
    }
    for f in ["timeseries.csv", "trajectory.gsd", "chain_lengths.csv"] {
        assert!(
            read(&dirs[0].join(f)) == read(&dirs[1].join(f)),
            "{f} differs between two runs with the same seed"
        );
    }
    assert!(read(&dirs[0].join("timeseries.csv")) != read(&dirs[2].join("timeseries.csv")));
    assert!(read(&dirs[0].join("trajectory.gsd")) != read(&dirs[2].join("trajectory.gsd")));
}

/// Runs `args`, expects failure with one stderr line containing every `needle`, no panic, and no
/// finished run directory.
fn bad(args: &[&str], needles: &[&str], out: &Path) {
    let o = axonjam(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success(),
        "axonjam {} succeeded, should fail",
        args.join(" ")
    );
    assert!(!err.contains("panicked"), "panic: {err}");
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(
        lines.len(),
        1,
        "axonjam {}: expected one stderr line, got {err:?}",
        args.join(" ")
    );
    for n in needles {
        assert!(
            lines[0].contains(n),
            "stderr {:?} does not name {n}",
            lines[0]
        );
    }
    assert!(
        !out.join("summary.json").exists(),
        "a refused run left summary.json"
    );
}

#[test]
fn bad_input_fails_with_one_line_naming_key_and_value() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let o = s(&out);
    bad(
        &[
            "run",
            "--out",
            o,
            "--set",
            "mitochondria.density_fraction=1.5",
        ],
        &["mitochondria.density_fraction", "1.5"],
        &out,
    );
    // Unknown key: the key is named (DESIGN: unknown keys are rejected).
    bad(
        &["run", "--out", o, "--set", "run.dtt=1"],
        &["run.dtt"],
        &out,
    );
    bad(
        &["run", "--out", o, "--set", "run.dt_s=0.1"],
        &["run.dt_s", "0.1"],
        &out,
    );
    bad(
        &["run", "--out", o, "--set", "run.t_max_s=abc"],
        &["run.t_max_s", "abc"],
        &out,
    );
    bad(
        &["run", "--out", o, "--set", "run.t_max_s=-1"],
        &["run.t_max_s", "-1"],
        &out,
    );
    let cfg = tmp.path().join("wrong_type.toml");
    std::fs::write(&cfg, "seed = 1\n[run]\nt_max_s = \"long\"\n").unwrap();
    bad(
        &["run", s(&cfg), "--out", o],
        &["run.t_max_s", "long"],
        &out,
    );
    let cfg = tmp.path().join("wrong_type2.toml");
    std::fs::write(&cfg, "[mitochondria]\nbeads_per_mitochondrion = 2.5\n").unwrap();
    bad(
        &["run", s(&cfg), "--out", o],
        &["mitochondria.beads_per_mitochondrion", "2.5"],
        &out,
    );
    let cfg = tmp.path().join("broken.toml");
    std::fs::write(&cfg, "[run\nt_max_s = 1\n").unwrap();
    let e = axonjam(&["run", s(&cfg), "--out", o]);
    assert!(!e.status.success());
    assert!(!String::from_utf8_lossy(&e.stderr).contains("panicked"));
    let missing = tmp.path().join("missing.toml");
    let e = axonjam(&["run", s(&missing), "--out", o]);
    assert!(!e.status.success());
    assert!(!String::from_utf8_lossy(&e.stderr).contains("panicked"));
    let e = axonjam(&["forces", s(&missing)]);
    assert!(!e.status.success());
    assert!(!String::from_utf8_lossy(&e.stderr).contains("panicked"));
}

#[test]
fn config_output_parses_back() {
    let tmp = tempfile::tempdir().unwrap();
    let o = axonjam(&["config"]);
    assert!(o.status.success());
    let cfg = tmp.path().join("default.toml");
    std::fs::write(&cfg, &o.stdout).unwrap();
    let out = tmp.path().join("run");
    run_ok(&["run", s(&cfg), "--out", s(&out), "--set", "run.t_max_s=0.2"]);
    assert!(out.join("summary.json").exists());
    // the commented default is the embedded default: same result as no config at all
    let out2 = tmp.path().join("run2");
    run_ok(&["run", "--out", s(&out2), "--set", "run.t_max_s=0.2"]);
    assert!(read(&out.join("timeseries.csv")) == read(&out2.join("timeseries.csv")));
}

#[test]
fn killed_run_leaves_no_finished_outputs() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("killed");
    let mut child = Command::new(BIN)
        // A deformable axon: far slower a step than the 0.5 s wait, where a fixed axon's whole
        // run (it ends when every bead has left) can fit in it.
        .args(["run", "--out", s(&out), "--set", "axon.deformable=true"])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(500));
    let still_running = child.try_wait().unwrap().is_none();
    child.kill().ok();
    child.wait().unwrap();
    assert!(
        still_running,
        "a deformable 30 s run finished within 0.5 s; the kill test needs a longer run"
    );
    let files = names(&out);
    assert!(
        !out.join("summary.json").exists(),
        "summary.json after a kill: {files:?}"
    );
    for f in ["timeseries.csv", "trajectory.gsd", "chain_lengths.csv"] {
        assert!(
            !out.join(f).exists(),
            "{f} under its final name after a kill: {files:?}"
        );
    }
    assert!(
        files.iter().any(|n| n == "timeseries.csv.part"),
        "no timeseries.csv.part: {files:?}"
    );
}

const GSD_CHECK: &str = r#"
import json, sys
import numpy as np
import gsd.hoomd
path, nframes = sys.argv[1], int(sys.argv[2])
ns = []
with gsd.hoomd.open(path, "r") as t:
    assert len(t) == nframes, (len(t), nframes)
    last_step = -1
    for f in t:
        n = int(f.particles.N)
        ns.append(n)
        assert f.configuration.step > last_step
        last_step = f.configuration.step
        assert f.particles.position.shape == (n, 3)
        assert np.all(np.isfinite(f.particles.position))
        cid = f.log["particles/chain_id"]
        assert len(cid) == n, (len(cid), n)
        if f.bonds.N:
            g = np.asarray(f.bonds.group)
            assert g.max() < n
            assert np.all(cid[g[:, 0]] == cid[g[:, 1]]), "bond between chains"
print(json.dumps(ns))
assert len(set(ns)) > 1, "particle count never changes"
"#;

#[test]
fn gsd_reads_back_in_python() {
    let have = Command::new("python3")
        .args(["-c", "import gsd.hoomd, numpy"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !have {
        assert!(
            std::env::var("AXONJAM_REQUIRE_PYTHON").map_or(true, |v| v != "1"),
            "AXONJAM_REQUIRE_PYTHON=1 but python3 cannot import gsd.hoomd and numpy"
        );
        eprintln!("note: python3 with gsd not available (pip install gsd); GSD read-back skipped");
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    run_ok(&["run", "--out", s(&out), "--set", "run.t_max_s=1.5"]);
    let summary: serde_json::Value =
        serde_json::from_slice(&read(&out.join("summary.json"))).unwrap();
    // 0.1 s frames from 0 to 1.5 s
    let frames = summary
        .get("frames")
        .and_then(|f| f.as_u64())
        .unwrap_or(16)
        .to_string();
    let o = Command::new("python3")
        .args(["-c", GSD_CHECK, s(&out.join("trajectory.gsd")), &frames])
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "GSD read-back failed:\n{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// `bench --repeat` reports a median and a best per system, on the asked thread count; a zero
/// repeat is refused with the allowed range.
#[test]
fn bench_repeats_and_reports_median_and_best() {
    let out = axonjam(&[
        "bench",
        "--only",
        "dense-fixed",
        "--seconds",
        "0.02",
        "--repeat",
        "3",
        "--threads",
        "1",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    // dense-fixed and dense-fixed-granular match "dense-fixed": a rate line and a per-step line
    // each.
    assert_eq!(lines.len(), 4, "{text}");
    for pair in lines.chunks(2) {
        let (rate, spread) = (pair[0], pair[1]);
        assert!(rate.contains("steps/s median"), "{rate}");
        assert!(rate.contains("best of 3"), "{rate}");
        assert!(rate.contains("(20 steps"), "{rate}");
        assert!(rate.contains("1 thread(s)"), "{rate}");
        // Three runs of 20 steps; the percentiles in ascending order.
        assert!(
            spread.contains("per step:") && spread.contains("(60 steps)"),
            "{spread}"
        );
        let numbers: Vec<f64> = spread
            .split(|c: char| !(c.is_ascii_digit() || c == '.'))
            .filter_map(|w| w.parse().ok())
            .collect();
        // "p10 µs at the 10th percentile, p50 median, p90 at the 90th, longest L (60 steps)"
        let [p10, 10.0, p50, p90, 90.0, longest, 60.0] = numbers[..] else {
            panic!("{spread}: {numbers:?}")
        };
        assert!(p10 <= p50 && p50 <= p90 && p90 <= longest, "{spread}");
    }
    let out = axonjam(&["bench", "--repeat", "0"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--repeat") && err.contains("1.."), "{err}");
}
