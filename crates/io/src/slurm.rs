//! Sweeps on a SLURM cluster: a sweep directory's runs batched into the tasks of a job array
//! (`tasks.json`), the `sbatch` script that runs them (`job.sbatch`), and the status of the
//! tasks for `axonjam collect`. See docs/sweeps.md and README.md ("On a cluster").
//!
//! ```text
//! DIR/plan.json     the expansion, exactly as a local sweep writes it (same run dirs and seeds)
//! DIR/tasks.json    task i → its run indices (contiguous, runs_per_task each, the last maybe fewer)
//! DIR/job.sbatch    #SBATCH --array=0-(T-1) …; exec axonjam sweep --task "$SLURM_ARRAY_TASK_ID" DIR
//! DIR/logs/         task-<i>.out, one per array task (appended to on resubmission)
//! ```

use crate::run_dir::{read_json, write_atomic};
use crate::sweep::{run_status, Plan, RunStatus};
use serde::{Deserialize, Serialize};
use std::fs;
use std::io;
use std::path::{Path, PathBuf};

/// The task list of a sweep directory.
pub const TASKS_FILE: &str = "tasks.json";
/// The job-array script of a sweep directory.
pub const SBATCH_FILE: &str = "job.sbatch";
/// The directory of the tasks' SLURM output files.
pub const LOGS_DIR: &str = "logs";
/// At most this many tasks by default (SLURM's default MaxArraySize is 1001).
pub const MAX_DEFAULT_TASKS: usize = 1000;
/// A task should take at least this long by default, so that short runs do not flood the
/// scheduler.
pub const MIN_TASK_S: f64 = 60.0;
/// `--time` = estimate × runs per task × this.
pub const TIME_SAFETY_FACTOR: f64 = 3.0;
/// `--time` is at least this long (seconds).
pub const MIN_TIME_S: u64 = 300;
/// The default `--mem`.
pub const DEFAULT_MEM: &str = "1G";
/// The marker line of the block where sites add their own `#SBATCH` lines.
pub const SITE_BLOCK: &str = "# site-specific: add #SBATCH lines for account/partition here";

/// The one-run estimate that sized the tasks: a short benchmark extrapolated to `t_max`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// Simulated seconds of each benchmark.
    pub benchmark_sim_s: f64,
    /// The points benchmarked (the first run of each, in order; maybe not all of them).
    pub points_benchmarked: Vec<usize>,
    /// Wall seconds of each benchmark, in the order of `points_benchmarked`.
    pub benchmark_wall_s: Vec<f64>,
    /// The estimated wall seconds of one run: the largest benchmark, scaled by t_max / simulated.
    pub run_wall_s: f64,
}

/// `tasks.json`: which runs each array task runs, and how the job was sized.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tasks {
    /// Runs in the plan.
    pub runs: usize,
    pub runs_per_task: usize,
    /// Task i → its run indices (plan.json `runs[].index`).
    pub tasks: Vec<Vec<usize>>,
    /// Whether the runs write trajectory.gsd.
    pub trajectory: bool,
    /// The benchmark, when one was needed (null when --runs-per-task and --time were given).
    pub estimate: Option<Estimate>,
    /// `--time`, `--mem`, `--cpus-per-task` of job.sbatch.
    pub time: String,
    pub mem: String,
    pub cpus_per_task: u32,
}

impl Tasks {
    /// Batches `runs` runs into tasks of `runs_per_task` (≥ 1) consecutive runs.
    pub fn batch(runs: usize, runs_per_task: usize) -> Vec<Vec<usize>> {
        let k = runs_per_task.max(1);
        (0..runs)
            .step_by(k)
            .map(|start| (start..(start + k).min(runs)).collect())
            .collect()
    }

    /// `tasks.json` text.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default() + "\n"
    }

    /// Reads `tasks.json` of a sweep directory.
    pub fn load(sweep_dir: &Path) -> io::Result<Tasks> {
        read_json(&sweep_dir.join(TASKS_FILE))
    }

    /// Writes `tasks.json` atomically.
    pub fn write(&self, sweep_dir: &Path) -> io::Result<()> {
        fs::create_dir_all(sweep_dir)?;
        write_atomic(&sweep_dir.join(TASKS_FILE), self.to_json().as_bytes())
    }

    /// `None` if every task names runs of `plan` and every run is in exactly one task; otherwise
    /// what is wrong, in words.
    pub fn mismatch(&self, plan: &Plan) -> Option<String> {
        let n = plan.runs.len();
        if self.runs != n {
            return Some(format!(
                "{TASKS_FILE} is for {} runs, plan.json has {n}",
                self.runs
            ));
        }
        let mut seen = vec![false; n];
        for (t, runs) in self.tasks.iter().enumerate() {
            for &r in runs {
                if r >= n {
                    return Some(format!("task {t} names run {r}; plan.json has runs 0..{n}"));
                }
                if std::mem::replace(&mut seen[r], true) {
                    return Some(format!("run {r} is in two tasks"));
                }
            }
        }
        seen.iter()
            .position(|s| !s)
            .map(|r| format!("run {r} is in no task"))
    }
}

/// The default runs per task: enough that each task takes ≳ [`MIN_TASK_S`] (by the one-run
/// estimate) and that there are at most [`MAX_DEFAULT_TASKS`] tasks; between 1 and `runs`.
pub fn default_runs_per_task(runs: usize, run_wall_s: f64) -> usize {
    let by_time = if run_wall_s > 0.0 && run_wall_s.is_finite() {
        (MIN_TASK_S / run_wall_s)
            .ceil()
            .min(usize::MAX as f64 / 2.0) as usize
    } else {
        1
    };
    let by_count = runs.div_ceil(MAX_DEFAULT_TASKS);
    by_time.max(by_count).clamp(1, runs.max(1))
}

/// The default `--time` in seconds: estimate × runs per task × [`TIME_SAFETY_FACTOR`], at least
/// [`MIN_TIME_S`], rounded up to whole minutes.
pub fn default_time_s(run_wall_s: f64, runs_per_task: usize) -> u64 {
    let s = run_wall_s.max(0.0) * runs_per_task as f64 * TIME_SAFETY_FACTOR;
    let s = if s.is_finite() {
        s.ceil() as u64
    } else {
        u64::MAX / 2
    };
    s.max(MIN_TIME_S).div_ceil(60) * 60
}

/// Seconds as a SLURM time: `HH:MM:SS`, or `D-HH:MM:SS` from one day on.
pub fn format_time(seconds: u64) -> String {
    let (d, rest) = (seconds / 86_400, seconds % 86_400);
    let (h, m, s) = (rest / 3600, rest % 3600 / 60, rest % 60);
    if d > 0 {
        format!("{d}-{h:02}:{m:02}:{s:02}")
    } else {
        format!("{h:02}:{m:02}:{s:02}")
    }
}

/// Checks a `--time` value: one of SLURM's forms `M`, `M:S`, `H:M:S`, `D-H`, `D-H:M`, `D-H:M:S`.
pub fn check_time(value: &str) -> Result<(), String> {
    let bad = || {
        format!(
            "--time {value:?}: expected a SLURM time limit such as 00:30:00 (HH:MM:SS), 90 \
             (minutes) or 1-12:00:00 (D-HH:MM:SS)"
        )
    };
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    let (days, clock) = match value.split_once('-') {
        Some((d, rest)) => (Some(d), rest),
        None => (None, value),
    };
    if days.is_some_and(|d| !digits(d)) {
        return Err(bad());
    }
    let parts: Vec<&str> = clock.split(':').collect();
    if parts.len() > 3 || !parts.iter().all(|p| digits(p)) {
        return Err(bad());
    }
    Ok(())
}

/// Checks a `--mem` value: megabytes, or a number with a K, M, G or T suffix.
pub fn check_mem(value: &str) -> Result<(), String> {
    let number = value.trim_end_matches(['K', 'M', 'G', 'T', 'k', 'm', 'g', 't']);
    let suffix_len = value.len() - number.len();
    if number.is_empty() || suffix_len > 1 || !number.bytes().all(|b| b.is_ascii_digit()) {
        return Err(format!(
            "--mem {value:?}: expected megabytes (e.g. 2000) or a size with a unit (e.g. 2G)"
        ));
    }
    Ok(())
}

/// An `--sbatch-extra` value as a script line: `--account=x` becomes `#SBATCH --account=x`; a
/// line that already starts with `#SBATCH` is kept. One line only.
pub fn sbatch_extra_line(value: &str) -> Result<String, String> {
    let v = value.trim();
    if v.is_empty() || v.contains(['\n', '\r']) {
        return Err(format!(
            "--sbatch-extra {value:?}: expected one #SBATCH option, e.g. --sbatch-extra \
             --account=myproject"
        ));
    }
    Ok(if v.starts_with("#SBATCH") {
        v.to_string()
    } else {
        format!("#SBATCH {v}")
    })
}

/// What goes into `job.sbatch`.
#[derive(Clone, Debug, PartialEq)]
pub struct SbatchOptions {
    /// The sweep directory, absolute.
    pub dir: PathBuf,
    /// The axonjam binary the tasks run, absolute.
    pub binary: PathBuf,
    /// `--job-name`.
    pub job_name: String,
    pub tasks: usize,
    pub time: String,
    pub mem: String,
    pub cpus_per_task: u32,
    /// Extra `#SBATCH` lines (already in `#SBATCH …` form) for the site-specific block.
    pub extra: Vec<String>,
}

/// A word for bash, single-quoted unless it is plainly safe.
pub fn shell_quote(s: &str) -> String {
    if !s.is_empty()
        && s.bytes()
            .all(|b| b.is_ascii_alphanumeric() || b"/._-+=:,@%".contains(&b))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

/// A value of an `#SBATCH` line: double-quoted if it holds a space (sbatch reads quotes there).
fn sbatch_value(s: &str) -> String {
    if s.contains(char::is_whitespace) {
        format!("\"{s}\"")
    } else {
        s.to_string()
    }
}

/// The text of `job.sbatch`.
pub fn sbatch_script(o: &SbatchOptions) -> String {
    let dir = o.dir.to_string_lossy();
    let logs = o.dir.join(LOGS_DIR).join("task-%a.out");
    let mut s = String::new();
    s.push_str("#!/bin/bash\n");
    s.push_str(&format!(
        "# axonjam sweep {dir}: {} array tasks (tasks.json lists the runs of each).\n",
        o.tasks
    ));
    s.push_str(&format!(
        "# Submit: sbatch {}\n",
        shell_quote(&format!("{dir}/{SBATCH_FILE}"))
    ));
    s.push_str(&format!(
        "# Then:   {} collect {}   (aggregates; prints the sbatch --array=… that fills any gap)\n",
        shell_quote(&o.binary.to_string_lossy()),
        shell_quote(&dir)
    ));
    s.push_str(&format!(
        "#SBATCH --job-name={}\n",
        sbatch_value(&o.job_name)
    ));
    s.push_str(&format!(
        "#SBATCH --array=0-{}\n",
        o.tasks.saturating_sub(1)
    ));
    s.push_str(&format!("#SBATCH --time={}\n", o.time));
    s.push_str(&format!("#SBATCH --mem={}\n", o.mem));
    s.push_str("#SBATCH --ntasks=1\n");
    s.push_str(&format!("#SBATCH --cpus-per-task={}\n", o.cpus_per_task));
    s.push_str(&format!(
        "#SBATCH --output={}\n",
        sbatch_value(&logs.to_string_lossy())
    ));
    s.push_str("#SBATCH --open-mode=append\n");
    s.push_str(SITE_BLOCK);
    s.push('\n');
    s.push_str("# e.g. #SBATCH --account=myproject\n#      #SBATCH --partition=standard\n");
    for line in &o.extra {
        s.push_str(line);
        s.push('\n');
    }
    s.push_str("# end of the site-specific block\n\n");
    s.push_str(&format!(
        "exec {} sweep --task \"$SLURM_ARRAY_TASK_ID\" {}\n",
        shell_quote(&o.binary.to_string_lossy()),
        shell_quote(&dir)
    ));
    s
}

/// Task indices as an `sbatch --array` list, consecutive ones as ranges: `[3, 7, 8, 9]` →
/// `3,7-9` (input in any order; duplicates ignored).
pub fn compress_ranges(indices: &[usize]) -> String {
    let mut v = indices.to_vec();
    v.sort_unstable();
    v.dedup();
    let mut parts = Vec::new();
    let mut i = 0;
    while i < v.len() {
        let start = v[i];
        let mut end = start;
        while i + 1 < v.len() && v[i + 1] == end + 1 {
            i += 1;
            end = v[i];
        }
        parts.push(if end == start {
            start.to_string()
        } else {
            format!("{start}-{end}")
        });
        i += 1;
    }
    parts.join(",")
}

/// The state of an array task, from its run directories.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum TaskState {
    /// Every run complete.
    Complete,
    /// Some run has `FAILED` (run dir and message of the first).
    Failed { dir: String, message: String },
    /// Some run has no result yet (never ran, killed, or still running); `done` of `of` complete.
    Missing { done: usize, of: usize },
}

/// The state of every task of a sweep directory.
pub fn task_states(sweep_dir: &Path, plan: &Plan, tasks: &Tasks) -> Vec<TaskState> {
    tasks
        .tasks
        .iter()
        .map(|runs| {
            let mut done = 0;
            let mut failed = None;
            for &r in runs {
                let Some(run) = plan.runs.get(r) else {
                    continue;
                };
                match run_status(&sweep_dir.join(&run.dir)) {
                    RunStatus::Complete => done += 1,
                    RunStatus::Failed(message) => {
                        failed.get_or_insert((run.dir.clone(), message));
                    }
                    RunStatus::Incomplete | RunStatus::Missing => {}
                }
            }
            match failed {
                Some((dir, message)) => TaskState::Failed { dir, message },
                None if done == runs.len() => TaskState::Complete,
                None => TaskState::Missing {
                    done,
                    of: runs.len(),
                },
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn batching_covers_every_run_once_in_order() {
        assert_eq!(Tasks::batch(5, 2), vec![vec![0, 1], vec![2, 3], vec![4]]);
        assert_eq!(Tasks::batch(4, 1), vec![vec![0], vec![1], vec![2], vec![3]]);
        assert_eq!(Tasks::batch(3, 10), vec![vec![0, 1, 2]]);
        assert_eq!(Tasks::batch(3, 0), vec![vec![0], vec![1], vec![2]]);
        assert!(Tasks::batch(0, 3).is_empty());
        for n in 0..40 {
            for k in 1..12 {
                let t = Tasks::batch(n, k);
                assert_eq!(t.len(), n.div_ceil(k));
                let flat: Vec<usize> = t.iter().flatten().copied().collect();
                assert_eq!(flat, (0..n).collect::<Vec<_>>());
                assert!(t.iter().all(|x| !x.is_empty() && x.len() <= k));
            }
        }
    }

    #[test]
    fn default_runs_per_task_fills_a_minute_and_caps_the_task_count() {
        // 1 s runs: 60 per task.
        assert_eq!(default_runs_per_task(1000, 1.0), 60);
        // Few runs: never more than there are.
        assert_eq!(default_runs_per_task(4, 0.01), 4);
        // 10-minute runs: one per task…
        assert_eq!(default_runs_per_task(500, 600.0), 1);
        // …unless there would be more than 1000 tasks.
        assert_eq!(default_runs_per_task(5000, 600.0), 5);
        assert_eq!(default_runs_per_task(1001, 600.0), 2);
        assert!(Tasks::batch(5000, default_runs_per_task(5000, 600.0)).len() <= 1000);
        // No estimate: one per task (within the cap).
        assert_eq!(default_runs_per_task(10, 0.0), 1);
        assert_eq!(default_runs_per_task(10, f64::NAN), 1);
        assert_eq!(default_runs_per_task(0, 1.0), 1);
    }

    #[test]
    fn default_time_has_a_safety_factor_a_minimum_and_whole_minutes() {
        assert_eq!(default_time_s(1.0, 10), 300); // 30 s → the 5-minute floor
        assert_eq!(default_time_s(100.0, 2), 600); // 600 s
        assert_eq!(default_time_s(100.0, 3), 900);
        assert_eq!(default_time_s(101.0, 1), 360); // 303 s → 6 min
        assert_eq!(format_time(300), "00:05:00");
        assert_eq!(format_time(3 * 3600 + 61), "03:01:01");
        assert_eq!(format_time(86_400 + 7200), "1-02:00:00");
    }

    #[test]
    fn time_mem_and_extra_lines_are_checked() {
        for ok in ["00:30:00", "90", "5:00", "1-12:00:00", "2-12", "1-0:30"] {
            assert!(check_time(ok).is_ok(), "{ok}");
        }
        for bad in ["", "1h", "1:2:3:4", "a-01:00:00", "01:00:xx", "--array"] {
            assert!(check_time(bad).is_err(), "{bad}");
        }
        for ok in ["2000", "1G", "512M", "2g"] {
            assert!(check_mem(ok).is_ok(), "{ok}");
        }
        for bad in ["", "G", "1GB", "1.5G", "-1"] {
            assert!(check_mem(bad).is_err(), "{bad}");
        }
        assert_eq!(
            sbatch_extra_line("--account=abc").unwrap(),
            "#SBATCH --account=abc"
        );
        assert_eq!(
            sbatch_extra_line("#SBATCH --partition=short").unwrap(),
            "#SBATCH --partition=short"
        );
        assert!(sbatch_extra_line("--a\n--b").is_err());
        assert!(sbatch_extra_line(" ").is_err());
    }

    #[test]
    fn array_ranges_are_compressed() {
        assert_eq!(compress_ranges(&[3, 7, 8, 9]), "3,7-9");
        assert_eq!(compress_ranges(&[9, 8, 7, 3, 3]), "3,7-9");
        assert_eq!(compress_ranges(&[0]), "0");
        assert_eq!(compress_ranges(&[0, 1]), "0-1");
        assert_eq!(compress_ranges(&[0, 2, 4, 5, 6, 10, 11]), "0,2,4-6,10-11");
        assert_eq!(compress_ranges(&[]), "");
    }

    fn options() -> SbatchOptions {
        SbatchOptions {
            dir: PathBuf::from("/scratch/me/sweeps/density"),
            binary: PathBuf::from("/opt/axonjam/bin/axonjam"),
            job_name: "axonjam-density".into(),
            tasks: 12,
            time: "00:05:00".into(),
            mem: DEFAULT_MEM.into(),
            cpus_per_task: 1,
            extra: Vec::new(),
        }
    }

    #[test]
    fn the_sbatch_script_has_the_array_the_limits_the_site_block_and_the_task_command() {
        let s = sbatch_script(&options());
        let lines: Vec<&str> = s.lines().collect();
        assert_eq!(lines[0], "#!/bin/bash");
        for want in [
            "#SBATCH --array=0-11",
            "#SBATCH --time=00:05:00",
            "#SBATCH --mem=1G",
            "#SBATCH --cpus-per-task=1",
            "#SBATCH --output=/scratch/me/sweeps/density/logs/task-%a.out",
            "#SBATCH --job-name=axonjam-density",
            SITE_BLOCK,
        ] {
            assert!(lines.contains(&want), "no line {want:?} in\n{s}");
        }
        assert_eq!(
            *lines.last().unwrap(),
            "exec /opt/axonjam/bin/axonjam sweep --task \"$SLURM_ARRAY_TASK_ID\" \
             /scratch/me/sweeps/density"
        );
        // All #SBATCH lines come before the first command (sbatch stops reading them there).
        let first_cmd = lines
            .iter()
            .position(|l| !l.is_empty() && !l.starts_with('#'))
            .unwrap();
        assert!(lines[first_cmd..].iter().all(|l| !l.starts_with("#SBATCH")));
    }

    #[test]
    fn the_sbatch_script_takes_the_overrides_and_quotes_paths() {
        let mut o = options();
        o.tasks = 1;
        o.time = "1-00:00:00".into();
        o.mem = "4000".into();
        o.cpus_per_task = 4;
        o.extra = vec![
            sbatch_extra_line("--account=lab").unwrap(),
            sbatch_extra_line("#SBATCH --partition=long").unwrap(),
        ];
        o.dir = PathBuf::from("/scratch/my sweeps/it's");
        let s = sbatch_script(&o);
        let lines: Vec<&str> = s.lines().collect();
        for want in [
            "#SBATCH --array=0-0",
            "#SBATCH --time=1-00:00:00",
            "#SBATCH --mem=4000",
            "#SBATCH --cpus-per-task=4",
            "#SBATCH --output=\"/scratch/my sweeps/it's/logs/task-%a.out\"",
        ] {
            assert!(lines.contains(&want), "no line {want:?} in\n{s}");
        }
        // The extra lines sit inside the site-specific block.
        let block = lines.iter().position(|l| *l == SITE_BLOCK).unwrap();
        let end = lines
            .iter()
            .position(|l| *l == "# end of the site-specific block")
            .unwrap();
        let inside = &lines[block..end];
        assert!(inside.contains(&"#SBATCH --account=lab"));
        assert!(inside.contains(&"#SBATCH --partition=long"));
        assert!(lines
            .last()
            .unwrap()
            .ends_with(r"'/scratch/my sweeps/it'\''s'"));
    }

    #[test]
    fn task_states_follow_their_run_directories() {
        let spec = crate::sweep::SweepSpec::parse(
            "replicates = 3\n[base]\n\"run.t_max_s\" = 0.5\n[axes]\n\"mitochondria.density_fraction\" = [0.3, 0.6]\n",
        )
        .unwrap();
        let plan = spec.expand().unwrap();
        let tasks = Tasks {
            runs: 6,
            runs_per_task: 2,
            tasks: Tasks::batch(6, 2),
            trajectory: true,
            estimate: None,
            time: "00:05:00".into(),
            mem: "1G".into(),
            cpus_per_task: 1,
        };
        assert_eq!(tasks.mismatch(&plan), None);
        let tmp = tempfile::tempdir().unwrap();
        let dir = |i: usize| tmp.path().join(&plan.runs[i].dir);
        for i in [0, 1, 2] {
            fs::create_dir_all(dir(i)).unwrap();
            fs::write(dir(i).join("summary.json"), "{}").unwrap();
        }
        fs::create_dir_all(dir(3)).unwrap(); // killed mid-run
        crate::sweep::record_failure(&dir(5), "runaway").unwrap();
        let states = task_states(tmp.path(), &plan, &tasks);
        assert_eq!(states[0], TaskState::Complete);
        assert_eq!(states[1], TaskState::Missing { done: 1, of: 2 });
        assert_eq!(
            states[2],
            TaskState::Failed {
                dir: plan.runs[5].dir.clone(),
                message: "runaway".into()
            }
        );

        let mut bad = tasks.clone();
        bad.tasks[2] = vec![4];
        assert_eq!(bad.mismatch(&plan).unwrap(), "run 5 is in no task");
        bad.tasks[2] = vec![4, 6];
        assert!(bad.mismatch(&plan).unwrap().contains("names run 6"));
        bad.tasks[2] = vec![4, 3];
        assert_eq!(bad.mismatch(&plan).unwrap(), "run 3 is in two tasks");
        bad.runs = 7;
        assert!(bad.mismatch(&plan).unwrap().contains("7 runs"));
    }

    #[test]
    fn tasks_json_round_trips() {
        let tmp = tempfile::tempdir().unwrap();
        let tasks = Tasks {
            runs: 5,
            runs_per_task: 2,
            tasks: Tasks::batch(5, 2),
            trajectory: false,
            estimate: Some(Estimate {
                benchmark_sim_s: 0.5,
                points_benchmarked: vec![0, 1],
                benchmark_wall_s: vec![0.012, 0.031],
                run_wall_s: 1.86,
            }),
            time: "00:05:00".into(),
            mem: "1G".into(),
            cpus_per_task: 1,
        };
        tasks.write(tmp.path()).unwrap();
        assert_eq!(Tasks::load(tmp.path()).unwrap(), tasks);
        let none = Tasks {
            estimate: None,
            ..tasks
        };
        none.write(tmp.path()).unwrap();
        assert_eq!(Tasks::load(tmp.path()).unwrap(), none);
        fs::write(tmp.path().join(TASKS_FILE), "{").unwrap();
        let e = Tasks::load(tmp.path()).unwrap_err();
        assert!(e.to_string().contains(TASKS_FILE), "{e}");
    }
}
