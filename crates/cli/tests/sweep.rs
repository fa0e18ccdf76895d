//! `axonjam sweep`: outputs, resume after a kill, serial vs parallel, incompatible plans, failed
//! runs. Sweep files in tests/data/sweep/.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::{axonjam, conditions_without_wall, ok, read, s, BIN};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data/sweep")
        .join(name)
}

/// The run directories of a sweep directory, sorted.
fn run_dirs(sweep: &Path) -> Vec<PathBuf> {
    let Ok(entries) = fs::read_dir(sweep.join("runs")) else {
        return Vec::new();
    };
    let mut v: Vec<PathBuf> = entries.map(|e| e.unwrap().path()).collect();
    v.sort();
    v
}

#[test]
fn tiny_sweep_serial_and_parallel_agree_and_a_rerun_skips_everything() {
    let tmp = tempfile::tempdir().unwrap();
    let file = data("tiny.toml");
    // Default directory: sweeps/<stem>, relative to the working directory.
    ok(&["sweep", s(&file), "--jobs", "1"], tmp.path());
    let serial = tmp.path().join("sweeps/tiny");
    let parallel = tmp.path().join("par");
    ok(
        &["sweep", s(&file), "--jobs", "2", "--out", s(&parallel)],
        tmp.path(),
    );

    for name in [
        "plan.json",
        "sweep.toml",
        "conditions.csv",
        "conditions_summary.csv",
        "aggregate/p000.csv",
        "aggregate/p001.csv",
        "sweep_summary.json",
    ] {
        assert!(serial.join(name).is_file(), "no {name}");
    }
    let runs = run_dirs(&serial);
    let names: Vec<String> = runs
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, ["p000-r00", "p000-r01", "p001-r00", "p001-r01"]);
    for run in &runs {
        let name = run.file_name().unwrap();
        let other = parallel.join("runs").join(name);
        for f in ["timeseries.csv", "chain_lengths.csv", "config.toml"] {
            assert_eq!(
                read(&run.join(f)),
                read(&other.join(f)),
                "{f} of {name:?} differs between --jobs 1 and --jobs 2"
            );
        }
    }
    // Replicates of one point differ (distinct seeds).
    assert_ne!(
        read(&runs[0].join("timeseries.csv")),
        read(&runs[1].join("timeseries.csv"))
    );
    assert_eq!(
        conditions_without_wall(&serial),
        conditions_without_wall(&parallel)
    );
    assert_eq!(conditions_without_wall(&serial).len(), 5);
    for f in [
        "conditions_summary.csv",
        "aggregate/p000.csv",
        "aggregate/p001.csv",
    ] {
        assert_eq!(read(&serial.join(f)), read(&parallel.join(f)), "{f}");
    }
    // Each run's config carries its derived seed and the sweep's overrides.
    let plan: serde_json::Value = serde_json::from_slice(&read(&serial.join("plan.json"))).unwrap();
    for run in plan["runs"].as_array().unwrap() {
        let cfg = String::from_utf8(read(
            &serial
                .join(run["dir"].as_str().unwrap())
                .join("config.toml"),
        ))
        .unwrap();
        assert!(
            cfg.contains(&format!("seed = {}", run["seed"])),
            "{}",
            run["dir"]
        );
        assert!(cfg.contains("t_max_s = 1.0"));
    }

    // A rerun finds everything complete and recomputes nothing.
    let before = read(&runs[0].join("summary.json"));
    let out = ok(&["sweep", s(&file), "--jobs", "2"], tmp.path());
    assert!(out.contains("0 run now, 4 already complete"), "{out}");
    assert_eq!(read(&runs[0].join("summary.json")), before);

    // --aggregate-only rewrites the aggregates from the run directories.
    let summary = read(&serial.join("conditions_summary.csv"));
    fs::remove_file(serial.join("conditions_summary.csv")).unwrap();
    ok(&["sweep", s(&file), "--aggregate-only"], tmp.path());
    assert_eq!(read(&serial.join("conditions_summary.csv")), summary);

    // A changed sweep file is refused on the old directory.
    let changed = tmp.path().join("tiny.toml");
    let text = String::from_utf8(read(&file)).unwrap();
    fs::write(&changed, text.replace("replicates = 2", "replicates = 3")).unwrap();
    let out = axonjam(&["sweep", s(&changed), "--out", s(&serial)], tmp.path());
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("plan.json") && err.contains("--out"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}

#[test]
fn killed_sweep_resumes_without_recomputing_finished_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let file = data("resume.toml");
    let dir = tmp.path().join("resume");
    let mut child = Command::new(BIN)
        .args(["sweep", s(&file), "--jobs", "1", "--out", s(&dir)])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Kill once one run is complete and another is in flight.
    let start = Instant::now();
    loop {
        let runs = run_dirs(&dir);
        let complete = runs
            .iter()
            .filter(|r| r.join("summary.json").exists())
            .count();
        if complete >= 1 && complete < runs.len() {
            break;
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "the sweep finished before it could be killed: make tests/data/sweep/resume.toml longer"
        );
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no run completed"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();

    let runs = run_dirs(&dir);
    let finished: Vec<(PathBuf, Vec<u8>, std::time::SystemTime)> = runs
        .iter()
        .filter(|r| r.join("summary.json").exists())
        .map(|r| {
            let p = r.join("summary.json");
            (
                r.clone(),
                read(&p),
                fs::metadata(&p).unwrap().modified().unwrap(),
            )
        })
        .collect();
    assert!(!finished.is_empty());
    assert!(finished.len() < 3, "all runs were complete at the kill");
    // The killed run left no complete-looking file.
    for r in &runs {
        if !r.join("summary.json").exists() {
            assert!(!r.join("timeseries.csv").exists(), "{}", r.display());
        }
    }

    let out = ok(
        &["sweep", s(&file), "--jobs", "1", "--out", s(&dir)],
        tmp.path(),
    );
    assert!(
        out.contains(&format!("{} already complete", finished.len())),
        "{out}"
    );
    assert_eq!(run_dirs(&dir).len(), 3);
    for r in run_dirs(&dir) {
        assert!(r.join("summary.json").exists(), "{}", r.display());
        assert!(!r.join("FAILED").exists());
    }
    for (r, bytes, mtime) in &finished {
        let p = r.join("summary.json");
        assert_eq!(&read(&p), bytes, "{} was recomputed", r.display());
        assert_eq!(&fs::metadata(&p).unwrap().modified().unwrap(), mtime);
    }
    let resumed = conditions_without_wall(&dir);
    assert_eq!(resumed.len(), 4, "header + 3 runs");

    // An uninterrupted sweep of the same file gives the same results.
    let fresh = tmp.path().join("fresh");
    ok(
        &["sweep", s(&file), "--jobs", "2", "--out", s(&fresh)],
        tmp.path(),
    );
    assert_eq!(conditions_without_wall(&fresh), resumed);
    for r in run_dirs(&dir) {
        let other = fresh.join("runs").join(r.file_name().unwrap());
        assert_eq!(
            read(&r.join("timeseries.csv")),
            read(&other.join("timeseries.csv"))
        );
    }
    assert_eq!(
        read(&dir.join("aggregate/p000.csv")),
        read(&fresh.join("aggregate/p000.csv"))
    );
}

#[test]
fn a_failed_run_is_recorded_and_the_sweep_goes_on() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("failing");
    let out = axonjam(
        &[
            "sweep",
            s(&data("failing.toml")),
            "--out",
            s(&dir),
            "--no-trajectory",
        ],
        tmp.path(),
    );
    assert!(!out.status.success());
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stdout.contains("1 complete") && stdout.contains("1 failed"),
        "{stdout}"
    );
    let last = stderr.trim().lines().last().unwrap();
    assert!(
        last.contains("1 of 2 runs failed") && last.contains("p001-r00"),
        "{stderr}"
    );
    let failed = String::from_utf8(read(&dir.join("runs/p001-r00/FAILED"))).unwrap();
    assert!(failed.contains("displacement larger than r_m"), "{failed}");
    assert!(
        failed.contains("propulsion term on bead") && failed.contains("sub-step 1 of 256"),
        "{failed}"
    );
    assert!(dir.join("runs/p000-r00/summary.json").exists());
    assert!(!dir.join("runs/p000-r00/trajectory.gsd").exists());
    assert_eq!(conditions_without_wall(&dir).len(), 2);
    let summary: serde_json::Value =
        serde_json::from_slice(&read(&dir.join("sweep_summary.json"))).unwrap();
    assert_eq!(summary["runs_failed"], 1);
    assert_eq!(summary["failed"][0]["dir"], "runs/p001-r00");
}

#[test]
fn a_bad_sweep_file_fails_before_anything_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("bad");
    let out = axonjam(
        &["sweep", s(&data("bad-config-value.toml")), "--out", s(&dir)],
        tmp.path(),
    );
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("mitochondria.density_fraction = 1.5"), "{err}");
    assert!(!dir.exists(), "a directory was created for a bad sweep");
}
