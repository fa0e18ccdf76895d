//! `axonjam sweep --emit slurm`, `sweep --task` and `collect` against a real SLURM: a
//! single-node cluster (munged, slurmctld, slurmd) started by scripts/slurm-test-cluster, as
//! root. Without SLURM installed (or when the cluster cannot start) the test prints a note and
//! passes, unless AXONJAM_REQUIRE_SLURM=1: then it fails. `.ci/run` installs slurm-wlm and munge
//! and sets it, so CI cannot pass without this test having run.
//!
//! The array of a tiny sweep (4 runs of 0.5 s, 2 runs per task) must give the same results as
//! the same sweep run locally; a task whose runs are deleted (as if killed) must be named by
//! `collect`, and the command it prints must fill the gap.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::{axonjam, cannot_run, conditions_without_wall, ok, read, s};
const JOB_TIMEOUT: Duration = Duration::from_secs(60);

fn script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts/slurm-test-cluster")
}

fn installed(name: &str) -> bool {
    let on_path = std::env::var_os("PATH")
        .map(|p| std::env::split_paths(&p).any(|d| d.join(name).is_file()))
        .unwrap_or(false);
    on_path || Path::new("/usr/sbin").join(name).is_file()
}

/// Stops the daemons scripts/slurm-test-cluster started (by the pids it recorded), also when the
/// test fails.
struct Cluster {
    state: PathBuf,
    /// `SLURM_CONF` for the clients (None: the system's default).
    conf: Option<String>,
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let out = Command::new(script())
            .args(["stop", s(&self.state)])
            .stdin(Stdio::null())
            .output();
        if let Ok(out) = out {
            eprint!("{}", String::from_utf8_lossy(&out.stdout));
        }
    }
}

impl Cluster {
    fn command(&self, program: &str) -> Command {
        let mut c = Command::new(program);
        if let Some(conf) = &self.conf {
            c.env("SLURM_CONF", conf);
        }
        c.stdin(Stdio::null());
        c
    }

    /// Submits with sbatch (or runs a printed `sbatch …` line) and returns the job id.
    fn submit(&self, args: &[&str]) -> String {
        let out = self.command("sbatch").args(args).output().unwrap();
        assert!(
            out.status.success(),
            "sbatch {} failed: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8_lossy(&out.stdout);
        text.split_whitespace()
            .last()
            .unwrap_or_else(|| panic!("no job id in {text:?}"))
            .to_string()
    }

    /// Waits until the job has left the queue (all its array tasks ended).
    fn wait(&self, job: &str, sweep: &Path) {
        let start = Instant::now();
        loop {
            let out = self
                .command("squeue")
                .args(["-h", "-j", job, "-o", "%i %T"])
                .output()
                .unwrap();
            let text = String::from_utf8_lossy(&out.stdout).trim().to_string();
            if text.is_empty() {
                return;
            }
            if start.elapsed() > JOB_TIMEOUT {
                let logs = fs::read_dir(sweep.join("logs"))
                    .map(|d| {
                        d.map(|e| {
                            let p = e.unwrap().path();
                            format!("{}:\n{}", p.display(), fs::read_to_string(&p).unwrap())
                        })
                        .collect::<Vec<_>>()
                        .join("\n")
                    })
                    .unwrap_or_default();
                panic!("job {job} still queued after {JOB_TIMEOUT:?}: {text}\n{logs}");
            }
            std::thread::sleep(Duration::from_millis(250));
        }
    }
}

/// Everything of a sweep directory that must not depend on where it ran: conditions.csv
/// (without wall_s), conditions_summary.csv, aggregate/*.csv, every run's timeseries.csv,
/// chain_lengths.csv and summary.json without wall_s.
fn assert_same_results(local: &Path, cluster: &Path) {
    assert_eq!(
        conditions_without_wall(local),
        conditions_without_wall(cluster)
    );
    assert_eq!(
        read(&local.join("conditions_summary.csv")),
        read(&cluster.join("conditions_summary.csv"))
    );
    let mut aggregates = 0;
    for e in fs::read_dir(local.join("aggregate")).unwrap() {
        let name = e.unwrap().file_name();
        assert_eq!(
            read(&local.join("aggregate").join(&name)),
            read(&cluster.join("aggregate").join(&name)),
            "aggregate/{name:?}"
        );
        aggregates += 1;
    }
    assert_eq!(aggregates, 2);
    let mut runs = 0;
    for e in fs::read_dir(local.join("runs")).unwrap() {
        let name = e.unwrap().file_name();
        for file in ["timeseries.csv", "chain_lengths.csv", "config.toml"] {
            assert_eq!(
                read(&local.join("runs").join(&name).join(file)),
                read(&cluster.join("runs").join(&name).join(file)),
                "runs/{name:?}/{file}"
            );
        }
        runs += 1;
    }
    assert_eq!(runs, 4);
}

const SWEEP: &str = r#"# 2 densities × 2 replicates, 0.5 s each: 4 runs, 2 tasks of 2.
name = "slurm-test"
replicates = 2
master_seed = 7

[base]
"run.t_max_s" = 0.5

[axes]
"mitochondria.density_fraction" = [0.3, 0.6]
"#;

#[test]
fn a_job_array_on_a_real_slurm_matches_the_local_sweep_and_collect_fills_gaps() {
    let start = Instant::now();
    if !(installed("sbatch") && installed("slurmctld") && installed("munged")) {
        cannot_run(
            "SLURM",
            "sbatch, slurmctld or munged is not installed (apt-get install slurm-wlm munge): \
             the SLURM test did not run",
        );
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let cwd = tmp.path();
    let mut cluster = Cluster {
        state: cwd.join("slurm-state"),
        conf: None,
    };
    let out = Command::new(script())
        .args(["start", s(&cluster.state)])
        .stdin(Stdio::null())
        .output()
        .expect("cannot run scripts/slurm-test-cluster");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    if !out.status.success() {
        let why = format!(
            "scripts/slurm-test-cluster start failed: {}{}",
            stdout,
            String::from_utf8_lossy(&out.stderr)
        );
        cannot_run("SLURM", &format!("the SLURM test did not run: {why}"));
        return;
    }
    eprint!("{stdout}");
    let conf = stdout
        .lines()
        .rev()
        .find_map(|l| l.strip_prefix("SLURM_CONF="))
        .expect("no SLURM_CONF= line from slurm-test-cluster start");
    cluster.conf = (!conf.is_empty()).then(|| conf.to_string());
    eprintln!("cluster up after {:.1?}", start.elapsed());

    let file = cwd.join("slurm-test.toml");
    fs::write(&file, SWEEP).unwrap();
    let local = cwd.join("local");
    ok(&["sweep", s(&file), "--out", s(&local), "--jobs", "2"], cwd);

    // Emit: same plan as the local sweep, 2 tasks of 2 runs.
    let dir = cwd.join("cluster");
    ok(
        &[
            "sweep",
            s(&file),
            "--emit",
            "slurm",
            s(&dir),
            "--runs-per-task",
            "2",
        ],
        cwd,
    );
    assert_eq!(read(&local.join("plan.json")), read(&dir.join("plan.json")));
    let tasks: serde_json::Value = serde_json::from_slice(&read(&dir.join("tasks.json"))).unwrap();
    assert_eq!(tasks["tasks"], serde_json::json!([[0, 1], [2, 3]]));
    assert!(tasks["estimate"]["run_wall_s"].as_f64().unwrap() > 0.0);
    let sbatch = String::from_utf8(read(&dir.join("job.sbatch"))).unwrap();
    assert!(sbatch.contains("#SBATCH --array=0-1\n"), "{sbatch}");
    assert!(sbatch.contains("#SBATCH --time=00:05:00\n"), "{sbatch}");

    // Nothing ran yet: collect names both tasks, exit status 2.
    let out = axonjam(&["collect", s(&dir)], cwd);
    assert_eq!(out.status.code(), Some(2));

    // Submit the whole array and wait.
    let job = cluster.submit(&["--parsable", s(&dir.join("job.sbatch"))]);
    cluster.wait(&job, &dir);
    eprintln!("array {job} done after {:.1?}", start.elapsed());
    let text = ok(&["collect", s(&dir)], cwd);
    assert!(
        text.contains("tasks: 2 complete, 0 failed, 0 missing"),
        "{text}"
    );
    assert!(!text.contains("sbatch --array"), "{text}");
    assert_same_results(&local, &dir);
    for t in 0..2 {
        let log = String::from_utf8(read(&dir.join(format!("logs/task-{t}.out")))).unwrap();
        assert!(log.contains(&format!("task {t}: 2 runs")), "{log}");
    }

    // Task 1 "killed": one run never written, the other without its summary (killed mid-run).
    fs::remove_dir_all(dir.join("runs/p001-r00")).unwrap();
    fs::remove_file(dir.join("runs/p001-r01/summary.json")).unwrap();
    let out = axonjam(&["collect", s(&dir)], cwd);
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert_eq!(out.status.code(), Some(2), "{text}");
    assert!(
        text.contains("task 1: missing (0 of 2 runs complete)"),
        "{text}"
    );
    assert!(!text.contains("task 0:"), "{text}");
    let resubmit = text
        .lines()
        .find(|l| l.starts_with("sbatch "))
        .unwrap_or_else(|| panic!("no sbatch line in {text}"));
    let script_path = dir.canonicalize().unwrap().join("job.sbatch");
    assert_eq!(
        resubmit,
        format!("sbatch --array=1 {}", script_path.display())
    );
    // The conditions now hold the two complete runs only.
    let partial = conditions_without_wall(&dir);
    assert_eq!(partial.len(), 3, "{partial:?}");

    // Run the printed command as it is.
    let args: Vec<&str> = resubmit.split_whitespace().skip(1).collect();
    let job = cluster.submit(&args);
    cluster.wait(&job, &dir);
    eprintln!("resubmitted task done after {:.1?}", start.elapsed());
    let text = ok(&["collect", s(&dir)], cwd);
    assert!(
        text.contains("tasks: 2 complete, 0 failed, 0 missing"),
        "{text}"
    );
    assert_same_results(&local, &dir);
    // Task 1's log holds both attempts (appended); task 0 ran once.
    let log = String::from_utf8(read(&dir.join("logs/task-1.out"))).unwrap();
    assert_eq!(log.matches("task 1: 2 runs").count(), 2, "{log}");
    assert!(log.contains("2 run now, 0 already complete"), "{log}");

    drop(cluster);
    let took = start.elapsed();
    eprintln!("SLURM test took {took:.1?}");
    assert!(took < Duration::from_secs(120), "took {took:?}");
}
