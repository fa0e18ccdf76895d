//! Checkpoints, resume and extend, interrupts, directory policy and write failures of
//! `axonjam run` (and of sweeps): a run killed (SIGKILL) at any point, or stopped by SIGINT,
//! and continued with `--resume` ends with every file of the uninterrupted run
//! (`summary.json` but its `wall_s`; `trajectory.gsd` and a deformable run's membrane frames,
//! `membrane.gsd` included, byte for byte); so does `--extend` against a direct run to the later
//! t_max.

mod common;

use common::{axonjam, ok, read, s, BIN};
use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A fixed axon with fission and fusion (every random stream in use), 20,000 small steps, 41
/// samples and a checkpoint every 100 steps, so that kills land before, between and during
/// checkpoint writes.
const FIXED: [&str; 12] = [
    "--set",
    "run.dt_s=1e-4",
    "--set",
    "run.t_max_s=2",
    "--set",
    "run.checkpoint_interval_s=0.01",
    "--set",
    "run.checkpoint_min_wall_s=0",
    "--set",
    "lifecycle.fission_rate_per_s=1",
    "--set",
    "lifecycle.fusion_rate_per_s=1",
];

/// A small deformable axon: 500 steps, 26 samples, 11 membrane frames, a checkpoint every 20
/// steps.
const DEFORMABLE: [&str; 18] = [
    "--set",
    "axon.deformable=true",
    "--set",
    "axon.columns=61",
    "--set",
    "axon.length_um=1.14",
    "--set",
    "axon.nodes_per_column=24",
    "--set",
    "run.t_max_s=0.5",
    "--set",
    "run.membrane_frame_interval_s=0.05",
    "--set",
    "run.sample_interval_s=0.02",
    "--set",
    "run.checkpoint_interval_s=0.02",
    "--set",
    "run.checkpoint_min_wall_s=0",
];

fn args<'a>(head: &[&'a str], tail: &[&'a str]) -> Vec<&'a str> {
    head.iter().chain(tail).copied().collect()
}

fn spawn(args: &[&str]) -> Child {
    Command::new(BIN)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("cannot start axonjam")
}

/// Every file under `dir` (relative path → bytes); `summary.json` without `wall_s`.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        for e in fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(root, &p, out);
                continue;
            }
            let rel = p.strip_prefix(root).unwrap().to_string_lossy().into_owned();
            let mut bytes = read(&p);
            if p.file_name().unwrap() == "summary.json" {
                let mut v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
                assert!(v.as_object_mut().unwrap().remove("wall_s").is_some());
                bytes = serde_json::to_vec(&v).unwrap();
            }
            out.insert(rel, bytes);
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// `a` and `b` hold the same files with the same bytes (`summary.json` but `wall_s`).
fn assert_same_run(a: &Path, b: &Path) {
    let (fa, fb) = (files(a), files(b));
    let names = |f: &BTreeMap<String, Vec<u8>>| f.keys().cloned().collect::<Vec<_>>();
    assert_eq!(names(&fa), names(&fb), "{} vs {}", a.display(), b.display());
    for (name, bytes) in &fa {
        assert!(
            bytes == &fb[name],
            "{name} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
    assert!(fa.contains_key("summary.json") && fa.contains_key("checkpoint.bin"));
}

/// Rows of `dir/timeseries.csv.part` after its header (0 if none yet).
fn part_rows(dir: &Path) -> usize {
    fs::read_to_string(dir.join("timeseries.csv.part"))
        .map(|t| t.lines().count().saturating_sub(1))
        .unwrap_or(0)
}

/// Starts `first`, then `run --resume dir` again and again, killing each process with SIGKILL
/// once the partial timeseries has the next number of rows of `rows` (0: 20 ms after the
/// start, maybe before the first checkpoint), until one finishes by itself. Returns the number
/// of kills of a process that was still running.
fn run_with_kills(first: &[&str], dir: &Path, rows: &[usize]) -> usize {
    let resume = ["run", "--resume", s(dir)];
    let mut again: Vec<&str> = first.to_vec();
    again.push("--force");
    let mut kills = 0;
    for (k, &target) in rows.iter().enumerate() {
        let started = dir.join("config.toml").exists() || dir.join("checkpoint.bin").exists();
        let mut child = spawn(if k == 0 {
            first
        } else if !started && !first.contains(&"--extend") {
            // killed before it wrote anything to resume from
            &again
        } else {
            &resume
        });
        let start = Instant::now();
        loop {
            std::thread::sleep(Duration::from_millis(1));
            let due = if target == 0 {
                start.elapsed() >= Duration::from_millis(20)
            } else {
                part_rows(dir) >= target
            };
            if due || child.try_wait().unwrap().is_some() {
                break;
            }
            assert!(start.elapsed() < Duration::from_secs(60), "no progress");
        }
        if child.try_wait().unwrap().is_none() {
            child.kill().unwrap();
            kills += 1;
        }
        let out = child.wait_with_output().unwrap();
        if out.status.success() {
            return kills;
        }
        assert!(
            out.status.code().is_none(),
            "axonjam failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(!dir.join("summary.json").exists());
        // nothing of the partial run looks complete
        for name in [
            "timeseries.csv",
            "trajectory.gsd",
            "membrane.pvd",
            "membrane.gsd",
            "membrane",
        ] {
            assert!(!dir.join(name).exists(), "{name} in a partial run");
        }
    }
    ok(&resume, Path::new("."));
    kills
}

/// Runs `config` (its `--set`s) straight through and again killed when its timeseries has each
/// of `rows` rows, resumed after every kill; at least `min_kills` kills must land, and both runs
/// must end with the same files. Returns the uninterrupted run's directory.
fn killed_run_resumes(
    tmp: &Path,
    config: &[&str],
    rows: &[usize],
    min_kills: usize,
) -> std::path::PathBuf {
    let reference = tmp.join("reference");
    ok(&args(&["run", "--out", s(&reference)], config), tmp);
    let killed = tmp.join("killed");
    let first = args(&["run", "--out", s(&killed)], config);
    let kills = run_with_kills(&first, &killed, rows);
    assert!(
        kills >= min_kills,
        "only {kills} kills landed: make the run longer"
    );
    assert_same_run(&reference, &killed);
    reference
}

#[test]
fn killed_runs_resume_to_the_uninterrupted_bytes() {
    let tmp = tempfile::tempdir().unwrap();
    // kills at the start (maybe before the first checkpoint), then at several points
    killed_run_resumes(tmp.path(), &FIXED, &[0, 3, 10, 11, 20, 30, 38], 3);
}

/// Under the cleared-entrance rule chains wait at most checkpoints of this run: the waiting
/// pair and the delayed schedule resume with it.
#[test]
fn killed_run_with_waiting_chains_resumes() {
    let tmp = tempfile::tempdir().unwrap();
    let cleared = args(&FIXED, &["--set", "protocol.cleared_entrance=true"]);
    let reference = killed_run_resumes(tmp.path(), &cleared, &[3, 11, 20, 30], 2);
    let summary = std::fs::read_to_string(reference.join("summary.json")).unwrap();
    assert!(!summary.contains("\"injection_waits\": 0,"), "{summary}");
}

/// Anchored mitochondria and motor switching: the anchors, each chain's motion and the two
/// streams resume with the run.
#[test]
fn killed_run_with_docking_and_switching_resumes() {
    let tmp = tempfile::tempdir().unwrap();
    let motile = args(
        &FIXED,
        &[
            "--set",
            "anchoring.docking_rate_per_s=2",
            "--set",
            "anchoring.undocking_rate_per_s=2",
            "--set",
            "motors.anterograde_to_pause_rate_per_s=2",
            "--set",
            "motors.pause_to_anterograde_rate_per_s=2",
            "--set",
            "motors.pause_to_retrograde_rate_per_s=2",
            "--set",
            "motors.retrograde_to_anterograde_rate_per_s=2",
        ],
    );
    let reference = killed_run_resumes(tmp.path(), &motile, &[3, 11, 20, 30], 2);
    let summary = std::fs::read_to_string(reference.join("summary.json")).unwrap();
    for key in ["dockings", "undockings", "motor_switches"] {
        assert!(
            !summary.contains(&format!("\"{key}\": 0,")),
            "{key}: {summary}"
        );
    }
    let tracks = std::fs::read_to_string(reference.join("tracks.csv")).unwrap();
    assert!(
        tracks.contains(",docked\n") && tracks.contains(",pause\n"),
        "{tracks}"
    );
}

/// Steady traffic: the entrances' streams, the crossings, the density sums and the open jams
/// resume with the run; the steady files are written once it is complete.
#[test]
fn killed_steady_run_resumes() {
    let tmp = tempfile::tempdir().unwrap();
    let steady = args(
        &FIXED,
        &[
            "--set",
            "protocol.mode=\"steady\"",
            "--set",
            "protocol.anterograde_rate_per_s=20",
            "--set",
            "protocol.retrograde_rate_per_s=10",
            "--set",
            "protocol.warmup_s=0.5",
            "--set",
            "protocol.jam_min_duration_s=0.05",
        ],
    );
    let reference = killed_run_resumes(tmp.path(), &steady, &[3, 11, 20, 30], 2);
    let summary = std::fs::read_to_string(reference.join("summary.json")).unwrap();
    assert!(summary.contains("\"steady\": {"), "{summary}");
    let profile = std::fs::read_to_string(reference.join("density_profile.csv")).unwrap();
    // 3.8 µm in bins of 0.2 µm: 19 rows after the header.
    assert_eq!(profile.lines().count(), 20, "{profile}");
    assert!(reference.join("jams.csv").is_file());
}

#[test]
fn killed_deformable_run_resumes_with_its_membrane_frames() {
    let tmp = tempfile::tempdir().unwrap();
    let reference = killed_run_resumes(tmp.path(), &DEFORMABLE, &[2, 6, 12, 20], 2);
    assert!(reference.join("membrane/membrane_00006.vtu").is_file());
    // membrane.gsd (compared byte for byte above) holds the 11 frames
    let gsd = axonjam_io::gsd::read_gsd_index(&reference.join("membrane.gsd")).unwrap();
    assert_eq!(gsd.frames(), 11);
}

/// The same with the membrane clock at k = 7: checkpoints every 20 steps fall inside blocks, so
/// the resumed run must carry the block's WCA impulse to give the same files.
#[test]
fn killed_deformable_run_resumes_within_a_membrane_block() {
    let tmp = tempfile::tempdir().unwrap();
    let clock = args(&DEFORMABLE, &["--set", "run.membrane_interval_steps=7"]);
    killed_run_resumes(tmp.path(), &clock, &[2, 6, 12, 20], 2);
}

/// What a kill during a checkpoint write leaves (the previous checkpoint, a torn temporary
/// file, streams longer than the checkpoint says) resumes to the same bytes.
#[test]
fn torn_checkpoint_write_and_stream_tails_are_survived() {
    let tmp = tempfile::tempdir().unwrap();
    let reference = tmp.path().join("reference");
    ok(
        &args(&["run", "--out", s(&reference)], &DEFORMABLE),
        tmp.path(),
    );
    let dir = tmp.path().join("torn");
    let mut child = spawn(&args(&["run", "--out", s(&dir)], &DEFORMABLE));
    wait_for_part_rows(&dir, 3);
    child.kill().unwrap();
    child.wait().unwrap();
    let ck = read(&dir.join("checkpoint.bin"));
    fs::write(dir.join("checkpoint.bin.part"), &ck[..ck.len() / 2]).unwrap();
    for name in [
        "timeseries.csv.part",
        "chain_lengths.csv.part",
        "trajectory.gsd.part",
        "membrane.gsd.part",
    ] {
        let mut bytes = read(&dir.join(name));
        bytes.extend_from_slice(b"half-written row\n");
        fs::write(dir.join(name), bytes).unwrap();
    }
    fs::write(dir.join("membrane.part/membrane_00099.vtu"), "torn").unwrap();
    ok(&["run", "--resume", s(&dir)], tmp.path());
    assert_same_run(&reference, &dir);

    // A checkpoint that is itself damaged is refused with the file named.
    let dir2 = tmp.path().join("damaged");
    let mut child = spawn(&args(&["run", "--out", s(&dir2)], &DEFORMABLE));
    wait_for_part_rows(&dir2, 3);
    child.kill().unwrap();
    child.wait().unwrap();
    let ck = read(&dir2.join("checkpoint.bin"));
    fs::write(dir2.join("checkpoint.bin"), &ck[..ck.len() - 10]).unwrap();
    let o = axonjam(&["run", "--resume", s(&dir2)], tmp.path());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("checkpoint.bin") && err.lines().count() == 1,
        "{err}"
    );
}

/// Waits until `dir/timeseries.csv.part` has `rows` rows after its header.
fn wait_for_part_rows(dir: &Path, rows: usize) {
    let start = Instant::now();
    loop {
        if let Ok(text) = fs::read_to_string(dir.join("timeseries.csv.part")) {
            if text.lines().count() > rows {
                return;
            }
        }
        assert!(start.elapsed() < Duration::from_secs(60), "no progress");
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn sigint_checkpoints_exits_75_and_resumes() {
    let tmp = tempfile::tempdir().unwrap();
    let reference = tmp.path().join("reference");
    ok(
        &args(&["run", "--out", s(&reference)], &DEFORMABLE),
        tmp.path(),
    );
    let dir = tmp.path().join("interrupted");
    let child = spawn(&args(&["run", "--out", s(&dir)], &DEFORMABLE));
    wait_for_part_rows(&dir, 2);
    let pid = child.id().to_string();
    assert!(Command::new("kill")
        .args(["-INT", &pid])
        .status()
        .unwrap()
        .success());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(75), "{err}");
    assert!(
        err.contains(&format!("axonjam run --resume {}", dir.display())),
        "{err}"
    );
    assert!(!dir.join("summary.json").exists());
    assert!(!dir.join("membrane.pvd").exists() && !dir.join("membrane").exists());
    // the streams were flushed at the checkpoint: their rows are on disk
    let rows = fs::read_to_string(dir.join("timeseries.csv.part")).unwrap();
    assert!(rows.lines().count() > 2, "{rows}");
    ok(&["run", "--resume", s(&dir)], tmp.path());
    assert_same_run(&reference, &dir);
}

#[test]
fn extend_matches_a_direct_run_to_the_later_end() {
    let tmp = tempfile::tempdir().unwrap();
    // 0.23 s is not a multiple of the sample or membrane-frame interval: the short run writes a
    // final row and frame at its end that the longer run does not have.
    for (name, setup) in [("fixed", &FIXED[..8]), ("deformable", &DEFORMABLE[..10])] {
        let with = |t: &str| {
            let mut a: Vec<String> = setup.iter().map(|s| s.to_string()).collect();
            a.extend(["--set".into(), "run.membrane_frame_interval_s=0.05".into()]);
            a.extend(["--set".into(), format!("run.t_max_s={t}")]);
            a
        };
        let direct = tmp.path().join(format!("{name}-direct"));
        let mut a = vec!["run".to_string(), "--out".into(), s(&direct).into()];
        a.extend(with("0.4"));
        ok(
            &a.iter().map(String::as_str).collect::<Vec<_>>(),
            tmp.path(),
        );
        let short = tmp.path().join(format!("{name}-extended"));
        let mut a = vec!["run".to_string(), "--out".into(), s(&short).into()];
        a.extend(with("0.23"));
        ok(
            &a.iter().map(String::as_str).collect::<Vec<_>>(),
            tmp.path(),
        );
        ok(
            &["run", "--extend", s(&short), "--set", "run.t_max_s=0.4"],
            tmp.path(),
        );
        assert_same_run(&direct, &short);
        // the extension cut the short run's last membrane frame from membrane.gsd too
        assert_eq!(short.join("membrane.gsd").is_file(), name == "deformable");
    }
    // only a later t_max, only of a complete run
    let d = tmp.path().join("fixed-direct");
    for (set, msg) in [
        ("run.t_max_s=0.3", "later end"),
        ("run.dt_s=1e-3", "only run.t_max_s"),
    ] {
        let o = axonjam(&["run", "--extend", s(&d), "--set", set], tmp.path());
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(msg), "{err}");
    }
}

/// SIGKILL during an extension, then --resume: still the direct run's bytes.
#[test]
fn killed_extension_resumes() {
    let tmp = tempfile::tempdir().unwrap();
    let direct = tmp.path().join("direct");
    ok(&args(&["run", "--out", s(&direct)], &FIXED), tmp.path());
    let dir = tmp.path().join("extended");
    let mut short = args(&["run", "--out", s(&dir)], &FIXED);
    short.extend(["--set", "run.t_max_s=0.35"]);
    ok(&short, tmp.path());
    let first = ["run", "--extend", s(&dir), "--set", "run.t_max_s=2"];
    let kills = run_with_kills(&first, &dir, &[12, 20, 30]);
    assert!(kills >= 1);
    assert_same_run(&direct, &dir);
}

#[test]
fn checkpoints_change_no_other_file() {
    let tmp = tempfile::tempdir().unwrap();
    let often = tmp.path().join("often");
    ok(&args(&["run", "--out", s(&often)], &DEFORMABLE), tmp.path());
    let never = tmp.path().join("never");
    let mut a = args(&["run", "--out", s(&never)], &DEFORMABLE);
    a.extend(["--set", "run.checkpoint_interval_s=100"]);
    ok(&a, tmp.path());
    let (fa, fb) = (files(&often), files(&never));
    assert_eq!(fa.keys().collect::<Vec<_>>(), fb.keys().collect::<Vec<_>>());
    for (name, bytes) in &fa {
        // config.toml records the interval, and the final checkpoint the config's hash
        if name != "config.toml" && name != "checkpoint.bin" {
            assert!(bytes == &fb[name], "{name} differs");
        }
    }
}

#[test]
fn a_run_directory_is_refused_unless_forced_and_force_leaves_no_stale_file() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    // a deformable run with many membrane frames ...
    ok(&args(&["run", "--out", s(&dir)], &DEFORMABLE), tmp.path());
    let before = read(&dir.join("summary.json"));
    let o = axonjam(
        &["run", "--out", s(&dir), "--set", "run.t_max_s=0.1"],
        tmp.path(),
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.lines().count() == 1 && err.contains("--force") && err.contains("--extend"),
        "{err}"
    );
    assert_eq!(read(&dir.join("summary.json")), before);
    // ... replaced by a short fixed-axon run without trajectory: nothing of the old run is left
    let short = ["--set", "run.t_max_s=0.1", "--no-trajectory"];
    ok(
        &args(&["run", "--force", "--out", s(&dir)], &short),
        tmp.path(),
    );
    let fresh = tmp.path().join("fresh");
    ok(&args(&["run", "--out", s(&fresh)], &short), tmp.path());
    assert_same_run(&fresh, &dir);

    // a partial run: refused, naming --resume and --force
    let partial = tmp.path().join("partial");
    let mut child = spawn(&args(&["run", "--out", s(&partial)], &DEFORMABLE));
    wait_for_part_rows(&partial, 1);
    child.kill().unwrap();
    child.wait().unwrap();
    let o = axonjam(
        &args(&["run", "--out", s(&partial)], &DEFORMABLE),
        tmp.path(),
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("--resume") && err.contains("--force"), "{err}");
    // resume and force do not mix; a complete run has nothing to resume
    let o = axonjam(&["run", "--resume", s(&fresh)], tmp.path());
    assert!(String::from_utf8_lossy(&o.stderr).contains("nothing to resume"));
    // a user's file in the directory survives --force
    fs::write(partial.join("notes.txt"), "mine").unwrap();
    ok(
        &args(&["run", "--force", "--out", s(&partial)], &short),
        tmp.path(),
    );
    assert_eq!(read(&partial.join("notes.txt")), b"mine");
    fs::remove_file(partial.join("notes.txt")).unwrap();
    assert_same_run(&fresh, &partial);
}

#[test]
fn default_directory_names_the_configuration() {
    let tmp = tempfile::tempdir().unwrap();
    ok(&["run", "--set", "run.t_max_s=0.1"], tmp.path());
    ok(&["run", "--set", "run.t_max_s=0.2"], tmp.path());
    let names: Vec<String> = fs::read_dir(tmp.path().join("runs"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
    for n in &names {
        assert!(n.starts_with("default-") && n.ends_with("-seed1"), "{n}");
        assert_eq!(n.len(), "default-".len() + 8 + "-seed1".len(), "{n}");
    }
}

#[test]
fn a_locked_run_directory_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("busy");
    let mut child = spawn(&args(&["run", "--out", s(&dir)], &FIXED));
    wait_for_part_rows(&dir, 1);
    let o = axonjam(&["run", "--force", "--out", s(&dir)], tmp.path());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        child.try_wait().unwrap().is_none(),
        "the run ended too soon"
    );
    assert!(
        !o.status.success()
            && err.contains("is in use by another process (pid")
            && err.contains("axonjam run"),
        "{err}"
    );
    child.kill().unwrap();
    child.wait().unwrap();
}

/// A file size limit (RLIMIT_FSIZE, SIGXFSZ ignored) makes a write fail mid-run as a full
/// disk does: the run stops at once with the file named, leaves nothing complete-looking,
/// and resumes (with room again) to the bytes of an uninterrupted run.
#[test]
fn a_failing_write_stops_the_run_naming_the_file() {
    let tmp = tempfile::tempdir().unwrap();
    let reference = tmp.path().join("reference");
    ok(
        &args(&["run", "--out", s(&reference)], &DEFORMABLE),
        tmp.path(),
    );
    let dir = tmp.path().join("full");
    let run: Vec<String> = args(&["run", "--out", s(&dir)], &DEFORMABLE)
        .iter()
        .map(|a| format!("'{a}'"))
        .collect();
    let script = format!(
        "trap '' XFSZ; ulimit -f 200; exec '{BIN}' {}",
        run.join(" ")
    );
    let start = Instant::now();
    let o = Command::new("bash")
        .args(["-c", &script])
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(start.elapsed() < Duration::from_secs(20));
    assert!(
        err.contains("File too large") && err.contains("cannot write"),
        "{err}"
    );
    assert!(err.contains(s(&dir)), "the message names the file: {err}");
    assert!(!dir.join("summary.json").exists());
    for name in [
        "timeseries.csv",
        "trajectory.gsd",
        "membrane.pvd",
        "membrane.gsd",
        "membrane",
    ] {
        assert!(!dir.join(name).exists(), "{name} after a failed write");
    }
    ok(&["run", "--resume", s(&dir)], tmp.path());
    assert_same_run(&reference, &dir);
}

/// A killed sweep continues its partial run from the run's checkpoint; every run directory
/// ends as in an uninterrupted sweep.
#[test]
fn killed_sweep_continues_partial_runs_from_checkpoints() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("ck.toml");
    fs::write(
        &file,
        "replicates = 2\nmaster_seed = 3\n\n[base]\n\"run.t_max_s\" = 0.4\n\"run.dt_s\" = 1e-4\n\
         \"run.checkpoint_interval_s\" = 0.01\n\"run.checkpoint_min_wall_s\" = 0\n\"lifecycle.fission_rate_per_s\" = 1\n",
    )
    .unwrap();
    let fresh = tmp.path().join("fresh");
    ok(
        &["sweep", s(&file), "--jobs", "1", "--out", s(&fresh)],
        tmp.path(),
    );
    let dir = tmp.path().join("killed");
    let mut child = spawn(&["sweep", s(&file), "--jobs", "1", "--out", s(&dir)]);
    let first: PathBuf = dir.join("runs/p000-r00");
    wait_for_part_rows(&first, 3);
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!first.join("summary.json").exists());
    let out = ok(
        &["sweep", s(&file), "--jobs", "1", "--out", s(&dir)],
        tmp.path(),
    );
    assert!(out.contains("1 from checkpoints"), "{out}");
    for r in ["p000-r00", "p000-r01"] {
        assert_same_run(&fresh.join("runs").join(r), &dir.join("runs").join(r));
    }
    assert_eq!(
        common::conditions_without_wall(&fresh),
        common::conditions_without_wall(&dir)
    );
}
