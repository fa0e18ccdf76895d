//! `axonjam sweep`: replicates × a parameter grid, resumable. See docs/sweeps.md. Also the
//! SLURM side: `--emit slurm DIR` (a job array) and `--task I DIR` (one array task).

use crate::run::{execute_run, Progress};
use anyhow::{anyhow, bail, Context, Result};
use axonjam_analysis::sweep::aggregate;
use axonjam_core::sim::Simulation;
use axonjam_io::config::resolved_toml;
use axonjam_io::lock::DirLock;
use axonjam_io::run_dir::write_atomic;
use axonjam_io::run_dir::CHECKPOINT_FILE;
use axonjam_io::slurm::{
    check_mem, check_time, default_runs_per_task, default_time_s, format_time, sbatch_extra_line,
    sbatch_script, shell_quote, Estimate, SbatchOptions, Tasks, DEFAULT_MEM, LOGS_DIR, SBATCH_FILE,
    TASKS_FILE,
};
use axonjam_io::sweep::{
    default_sweep_dir, record_failure, run_config, run_status, Plan, PlannedRun, RunStatus,
    SweepSpec, PLAN_FILE,
};
use clap::{ArgAction, Args};
use indicatif::{ProgressBar, ProgressStyle};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// `axonjam sweep`: a local sweep, `--emit slurm DIR` or `--task I DIR`.
#[derive(Args)]
pub struct SweepCommand {
    #[command(flatten)]
    pub sweep: SweepArgs,
    /// Run nothing: write a SLURM job array into DIR (`--emit slurm DIR`): plan.json,
    /// tasks.json, job.sbatch.
    #[arg(long, num_args = 2, value_names = ["KIND", "DIR"],
          conflicts_with_all = ["out", "jobs", "aggregate_only", "task"])]
    pub emit: Option<Vec<String>>,
    /// Run array task I of the sweep directory FILE (what job.sbatch runs), on one thread.
    #[arg(long, value_name = "I", conflicts_with_all = ["out", "jobs", "aggregate_only", "trajectory"])]
    pub task: Option<usize>,
    #[command(flatten)]
    pub slurm: SlurmOptions,
}

/// The options of a local sweep (also what `axonjam reproduce` runs).
#[derive(Args)]
pub struct SweepArgs {
    /// Sweep file (TOML): replicates, master_seed, [base], [axes] or points. With --task:
    /// the sweep directory written by --emit.
    pub file: PathBuf,
    /// Sweep directory (default: sweeps/<file stem>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Runs in parallel (each single-threaded). Default: all cores.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Only aggregate the complete runs of an existing sweep directory.
    #[arg(long)]
    pub aggregate_only: bool,
    /// Do not write trajectory.gsd in the run directories.
    #[arg(long = "no-trajectory", action = ArgAction::SetFalse)]
    pub trajectory: bool,
}

/// Runs the sweep command in the mode its flags select.
pub fn main(cmd: SweepCommand) -> Result<()> {
    match (cmd.task, cmd.emit) {
        (Some(task), _) => run_task(&cmd.sweep.file, task),
        (None, Some(emit)) => self::emit(&cmd.sweep, &emit[0], Path::new(&emit[1]), &cmd.slurm),
        (None, None) => sweep(cmd.sweep),
    }
}

pub fn sweep(args: SweepArgs) -> Result<()> {
    sweep_with(args, Progress::Bar)
}

/// [`sweep`] showing its progress (runs done of all) as `progress` says.
pub fn sweep_with(args: SweepArgs, progress: Progress) -> Result<()> {
    let prepared = prepare(&args)?;
    if !args.aggregate_only {
        let pending: Vec<(&Path, &PlannedRun)> = prepared.pending().collect();
        run_all(
            &pending,
            prepared.plan.runs.len(),
            prepared.skipped,
            args.jobs,
            args.trajectory,
            progress,
        )?;
        if crate::run::interrupted() {
            return Err(interrupted(&prepared.out));
        }
    }
    prepared.finish(true)
}

/// A sweep directory made ready to run: locked, its plan written, the runs still to do found.
pub struct Prepared {
    pub out: PathBuf,
    pub plan: Plan,
    /// Indices into `plan.runs` of the runs still to do.
    pending: Vec<usize>,
    skipped: usize,
    resumed: usize,
    aggregate_only: bool,
    start: Instant,
    // One sweep at a time in a directory; held until this is dropped (or the process dies), so a
    // second sweep on `out` refuses before it reads or writes anything there.
    _lock: DirLock,
}

/// Locks the sweep directory of `args`, checks and writes its plan and finds the pending runs.
pub fn prepare(args: &SweepArgs) -> Result<Prepared> {
    prepare_with(args, &BTreeMap::new())
}

/// [`prepare`] with at least `replicates_at[point]` replicates at the listed points
/// ([`Plan::with_replicates_at`]); the extra replicates an existing plan.json already has are
/// kept.
pub fn prepare_with(args: &SweepArgs, replicates_at: &BTreeMap<usize, usize>) -> Result<Prepared> {
    let start = Instant::now();
    let spec = SweepSpec::load(&args.file).map_err(|e| anyhow!("{}", e.message()))?;
    let plan = spec
        .expand()
        .map_err(|e| anyhow!("{}: {}", args.file.display(), e.message()))?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| default_sweep_dir(&args.file));
    if args.aggregate_only && !out.join(PLAN_FILE).exists() {
        bail!(
            "{}: no sweep here (no {PLAN_FILE}); run `axonjam sweep {}` first",
            out.display(),
            args.file.display()
        );
    }
    let lock = DirLock::acquire(&out, "axonjam sweep").map_err(|e| anyhow!("{e}"))?;
    let plan = check_existing_plan(&out, plan, &args.file)?.with_replicates_at(replicates_at);
    let (mut pending, mut skipped, mut resumed) = (Vec::new(), 0, 0);
    if !args.aggregate_only {
        plan.write(&out)
            .with_context(|| format!("cannot write {}", out.join(PLAN_FILE).display()))?;
        if let Ok(text) = std::fs::read(&args.file) {
            write_atomic(&out.join("sweep.toml"), &text)
                .with_context(|| format!("cannot write {}", out.join("sweep.toml").display()))?;
        }
        (pending, skipped) = pending_runs(&out, plan.runs.iter().enumerate())?;
        resumed = pending
            .iter()
            .filter(|&&i| out.join(&plan.runs[i].dir).join(CHECKPOINT_FILE).exists())
            .count();
    }
    Ok(Prepared {
        out,
        plan,
        pending,
        skipped,
        resumed,
        aggregate_only: args.aggregate_only,
        start,
        _lock: lock,
    })
}

impl Prepared {
    /// The runs still to do, each with its sweep directory.
    pub fn pending(&self) -> impl Iterator<Item = (&Path, &PlannedRun)> {
        self.pending
            .iter()
            .map(|&i| (self.out.as_path(), &self.plan.runs[i]))
    }

    /// Aggregates the complete runs, prints the sweep's line, and fails if a run failed.
    /// `timed`: the time since [`prepare`] is this sweep's own wall time (false when its runs
    /// shared a pool with other sweeps', as under `axonjam reproduce`: then no wall time is
    /// recorded or printed for it).
    pub fn finish(self, timed: bool) -> Result<()> {
        let Prepared {
            out,
            plan,
            pending,
            skipped,
            resumed,
            aggregate_only,
            start,
            _lock,
        } = self;
        let wall = timed.then(|| start.elapsed().as_secs_f64());
        let report = aggregate(&out, &plan, wall.filter(|_| !aggregate_only))
            .with_context(|| format!("cannot aggregate {}", out.display()))?;
        let more = if plan.replicates_at.is_empty() {
            String::new()
        } else {
            format!(", more at {} points", plan.replicates_at.len())
        };
        let mut line = format!(
            "{}: {} runs ({} points × {} replicates{more}): {} complete",
            out.display(),
            report.runs,
            plan.points.len(),
            plan.replicates,
            report.complete,
        );
        if !aggregate_only {
            let from = if resumed > 0 {
                format!(", {resumed} from checkpoints")
            } else {
                String::new()
            };
            let ran = pending.len();
            line.push_str(&format!(
                " ({ran} run now, {skipped} already complete{from})"
            ));
        }
        if !report.missing.is_empty() {
            line.push_str(&format!(", {} not run", report.missing.len()));
        }
        line.push_str(&format!(
            ", {} failed; conditions.csv, conditions_summary.csv, aggregate/",
            report.failed.len()
        ));
        if let Some(wall) = wall {
            line.push_str(&format!(" in {wall:.1} s"));
        }
        crate::report::info(&line);
        if let Some((_, dir, msg)) = report.failed.first() {
            bail!(
                "{} of {} runs failed (messages in runs/*/FAILED); first: {}: {msg}",
                report.failed.len(),
                report.runs,
                out.join(dir).display()
            );
        }
        Ok(())
    }
}

/// The error of an interrupted sweep of `out`.
fn interrupted(out: &Path) -> anyhow::Error {
    crate::run::Interrupted(format!(
        "interrupted: the sweep's unfinished runs in {} are checkpointed; the same command \
         again resumes them",
        out.display()
    ))
    .into()
}

/// The runs still to do (wiping the directories of failed ones; incomplete ones continue from
/// their checkpoints) and the number already complete.
/// `runs` are (index in the plan, run); the indices of the pending ones are returned.
fn pending_runs<'a>(
    out: &Path,
    runs: impl IntoIterator<Item = (usize, &'a PlannedRun)>,
) -> Result<(Vec<usize>, usize)> {
    let mut pending = Vec::new();
    let mut complete = 0;
    for (i, run) in runs {
        let dir = out.join(&run.dir);
        match run_status(&dir) {
            RunStatus::Complete => complete += 1,
            // continued from its checkpoint (or started again without a usable one)
            RunStatus::Missing | RunStatus::Incomplete => pending.push(i),
            RunStatus::Failed(_) => {
                std::fs::remove_dir_all(&dir).with_context(|| {
                    format!("cannot remove the incomplete run {}", dir.display())
                })?;
                pending.push(i);
            }
        }
    }
    Ok((pending, complete))
}

/// Refuses a sweep directory whose plan.json (without its extra replicates) expands
/// differently from the sweep file; returns `plan` with the extra replicates plan.json has.
fn check_existing_plan(out: &Path, plan: Plan, file: &Path) -> Result<Plan> {
    if !out.join(PLAN_FILE).exists() {
        return Ok(plan);
    }
    let existing = Plan::load(out)
        .with_context(|| format!("cannot read {}", out.join(PLAN_FILE).display()))?;
    if let Some(diff) = existing.base().expansion_difference(&plan) {
        bail!(
            "{} does not match {}: the sweep file changed since this sweep started (plan.json \
             has {diff}); give a new --out DIR for the changed sweep, or remove {}",
            file.display(),
            out.join(PLAN_FILE).display(),
            out.display()
        );
    }
    Ok(plan.with_replicates_at(&existing.replicates_at))
}

/// Runs `pending` (each with its sweep directory) in parallel over runs (`--jobs` threads), each
/// run single-threaded inside, in the given order, with one progress of the runs for all of
/// them (`progress`: a bar, nothing, or a counter of the runs done out of `total`). A
/// failed run writes `FAILED` and the others go on; an interrupt stops taking new runs (the
/// caller reports it). Returns the number of failed runs.
pub fn run_all(
    pending: &[(&Path, &PlannedRun)],
    total: usize,
    done_before: usize,
    jobs: Option<usize>,
    trajectory: bool,
    progress: Progress,
) -> Result<usize> {
    let bar = match progress {
        Progress::Bar => ProgressBar::new(total as u64),
        _ => ProgressBar::hidden(),
    };
    let counter = match progress {
        Progress::Count(c) => Some(c),
        _ => None,
    };
    let done = AtomicUsize::new(done_before);
    let count = |n: usize| {
        if let Some(c) = counter {
            c.total.store(total as u64, Ordering::Relaxed);
            c.done.store(n as u64, Ordering::Relaxed);
        }
    };
    count(done_before);
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} runs (eta {eta}) {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_position(done_before as u64);
    let failures = AtomicUsize::new(0);
    // Plain worker threads, not a rayon pool: see crates/cli/src/workers.rs.
    crate::workers::map_bounded(pending, jobs, |&(out, run)| {
        if crate::run::interrupted() {
            return;
        }
        let dir = out.join(&run.dir);
        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            run_one(run, &dir, trajectory)
        }))
        .unwrap_or_else(|panic| {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(anyhow!("panicked: {what}"))
        });
        if let Err(e) = result {
            if e.is::<crate::run::Interrupted>() {
                return;
            }
            let message = format!("{e:#}");
            let n = failures.fetch_add(1, Ordering::Relaxed) + 1;
            bar.set_message(format!("{n} failed"));
            bar.suspend(|| crate::report::warn(&format!("{}: failed: {message}", dir.display())));
            if let Err(w) = record_failure(&dir, &message) {
                bar.suspend(|| {
                    crate::report::warn(&format!("{}: cannot write FAILED: {w}", dir.display()))
                });
            }
        }
        bar.inc(1);
        count(done.fetch_add(1, Ordering::Relaxed) + 1);
    });
    bar.finish_and_clear();
    Ok(failures.into_inner())
}

/// One run: its configuration, validated, then the simulation on a one-thread pool.
fn run_one(run: &PlannedRun, dir: &Path, trajectory: bool) -> Result<()> {
    let config = run_config(run).map_err(|e| anyhow!("{}", e.message()))?;
    let model = config.to_model().map_err(|e| anyhow!("{}", e.message()))?;
    let text = resolved_toml(&config, &model);
    let inner = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .context("cannot start the run's thread")?;
    inner.install(|| execute_run(model, &text, dir, trajectory, Progress::Hidden))?;
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// SLURM: --emit slurm DIR and --task I DIR
// ---------------------------------------------------------------------------------------------

/// How `--emit slurm` sizes and writes the job array.
#[derive(Args)]
pub struct SlurmOptions {
    /// With --emit: runs per array task (default: tasks of about a minute or more, at most
    /// 1000 tasks, from a benchmark of one run).
    #[arg(long, value_name = "K", requires = "emit")]
    pub runs_per_task: Option<usize>,
    /// With --emit: the tasks' time limit (default: the estimate × runs per task × 3, at
    /// least 5 minutes).
    #[arg(long, value_name = "HH:MM:SS", requires = "emit")]
    pub time: Option<String>,
    /// With --emit: memory per task, in MB or with a unit (default 1G).
    #[arg(long, value_name = "MB", requires = "emit")]
    pub mem: Option<String>,
    /// With --emit: CPUs per task (default 1).
    #[arg(long, value_name = "C", requires = "emit")]
    pub cpus_per_task: Option<u32>,
    /// With --emit: an extra #SBATCH line for job.sbatch, e.g. --sbatch-extra=--account=lab
    /// (repeatable).
    #[arg(
        long = "sbatch-extra",
        value_name = "LINE",
        requires = "emit",
        allow_hyphen_values = true
    )]
    pub sbatch_extra: Vec<String>,
    /// With --emit: the axonjam binary the tasks run (default: this one).
    #[arg(long, value_name = "PATH", requires = "emit")]
    pub binary: Option<PathBuf>,
}

/// Simulated seconds of the benchmark that estimates one run.
const BENCHMARK_SIM_S: f64 = 0.5;
/// Benchmark further points only while the benchmarks so far took less than this (wall s).
const BENCHMARK_BUDGET_S: f64 = 10.0;

/// Estimates the wall time of one run: the first run of each point (while the budget lasts),
/// simulated for [`BENCHMARK_SIM_S`] on one thread without output, scaled to its `t_max`; the
/// largest estimate wins.
fn benchmark(plan: &Plan) -> Result<Estimate> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .context("cannot start the benchmark's thread")?;
    let mut estimate = Estimate {
        benchmark_sim_s: BENCHMARK_SIM_S,
        points_benchmarked: Vec::new(),
        benchmark_wall_s: Vec::new(),
        run_wall_s: 0.0,
    };
    let mut spent = 0.0;
    let mut last_error = None;
    for point in &plan.points {
        if spent > BENCHMARK_BUDGET_S {
            break;
        }
        let Some(run) = plan.runs_of(point.point).next() else {
            continue;
        };
        let config = run_config(run).map_err(|e| anyhow!("{}", e.message()))?;
        let mut model = config.to_model().map_err(|e| anyhow!("{}", e.message()))?;
        let t_max = model.run.t_max;
        let t_bench = t_max.min(BENCHMARK_SIM_S);
        model.run.t_max = t_bench;
        let start = Instant::now();
        let result = pool.install(|| -> Result<()> {
            let mut sim = Simulation::new(model).map_err(|e| anyhow!("{e}"))?;
            while !sim.finished() {
                sim.step().map_err(|e| anyhow!("{e}"))?;
            }
            Ok(())
        });
        let wall = start.elapsed().as_secs_f64();
        spent += wall;
        if let Err(e) = result {
            last_error = Some(format!("point {}: {e:#}", point.point));
            continue;
        }
        estimate.points_benchmarked.push(point.point);
        estimate.benchmark_wall_s.push(wall);
        let scaled = if t_bench > 0.0 {
            wall * t_max / t_bench
        } else {
            wall
        };
        estimate.run_wall_s = estimate.run_wall_s.max(scaled);
    }
    if estimate.points_benchmarked.is_empty() {
        bail!(
            "cannot estimate the run time (the benchmark failed: {}); give --runs-per-task and \
             --time",
            last_error.unwrap_or_else(|| "no runs".into())
        );
    }
    Ok(estimate)
}

/// A job name for SLURM: the sweep's name, letters, digits, `-`, `_` and `.` only.
fn job_name(name: &str) -> String {
    let clean: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    format!("axonjam-{clean}")
}

/// `axonjam sweep SWEEP.toml --emit slurm DIR`: plan.json (the local sweep's expansion),
/// tasks.json, job.sbatch and logs/ in DIR. Runs nothing but a short benchmark.
/// `--emit KIND DIR`: writes the job array of the sweep file into `dir` (KIND: only `slurm`).
pub fn emit(sweep: &SweepArgs, kind: &str, dir: &Path, slurm: &SlurmOptions) -> Result<()> {
    if kind != "slurm" {
        bail!(
            "--emit {} {}: unknown kind `{}` (the one kind is slurm: --emit slurm DIR)",
            kind,
            dir.display(),
            kind
        );
    }
    if let Some(t) = &slurm.time {
        check_time(t).map_err(|e| anyhow!(e))?;
    }
    if let Some(m) = &slurm.mem {
        check_mem(m).map_err(|e| anyhow!(e))?;
    }
    if slurm.runs_per_task == Some(0) {
        bail!("--runs-per-task 0: expected at least 1");
    }
    if slurm.cpus_per_task == Some(0) {
        bail!("--cpus-per-task 0: expected at least 1");
    }
    let extra = slurm
        .sbatch_extra
        .iter()
        .map(|l| sbatch_extra_line(l).map_err(|e| anyhow!(e)))
        .collect::<Result<Vec<_>>>()?;
    let binary = match &slurm.binary {
        Some(b) => std::path::absolute(b)
            .with_context(|| format!("--binary {}: cannot make it absolute", b.display()))?,
        None => std::env::current_exe()
            .and_then(|p| p.canonicalize())
            .context("cannot find the path of this axonjam binary; give --binary PATH")?,
    };
    if !binary.is_file() {
        eprintln!(
            "warning: --binary {}: no such file here (the compute nodes must have it)",
            binary.display()
        );
    }

    let spec = SweepSpec::load(&sweep.file).map_err(|e| anyhow!("{}", e.message()))?;
    let plan = spec
        .expand()
        .map_err(|e| anyhow!("{}: {}", sweep.file.display(), e.message()))?;
    let plan = check_existing_plan(dir, plan, &sweep.file)?;
    std::fs::create_dir_all(dir.join(LOGS_DIR))
        .with_context(|| format!("cannot create {}", dir.join(LOGS_DIR).display()))?;
    let dir = dir
        .canonicalize()
        .with_context(|| format!("cannot resolve {}", dir.display()))?;

    let estimate = if slurm.runs_per_task.is_none() || slurm.time.is_none() {
        Some(benchmark(&plan)?)
    } else {
        None
    };
    let run_s = estimate.as_ref().map_or(0.0, |e| e.run_wall_s);
    let k = slurm
        .runs_per_task
        .unwrap_or_else(|| default_runs_per_task(plan.runs.len(), run_s));
    let batches = Tasks::batch(plan.runs.len(), k);
    let time = slurm
        .time
        .clone()
        .unwrap_or_else(|| format_time(default_time_s(run_s, k)));
    let tasks = Tasks {
        runs: plan.runs.len(),
        runs_per_task: k,
        tasks: batches,
        trajectory: sweep.trajectory,
        estimate,
        time: time.clone(),
        mem: slurm.mem.clone().unwrap_or_else(|| DEFAULT_MEM.into()),
        cpus_per_task: slurm.cpus_per_task.unwrap_or(1),
    };
    let script = sbatch_script(&SbatchOptions {
        dir: dir.clone(),
        binary,
        job_name: job_name(&plan.name),
        tasks: tasks.tasks.len(),
        time,
        mem: tasks.mem.clone(),
        cpus_per_task: tasks.cpus_per_task,
        extra,
    });

    plan.write(&dir)
        .with_context(|| format!("cannot write {}", dir.join(PLAN_FILE).display()))?;
    if let Ok(text) = std::fs::read(&sweep.file) {
        write_atomic(&dir.join("sweep.toml"), &text)
            .with_context(|| format!("cannot write {}", dir.join("sweep.toml").display()))?;
    }
    tasks
        .write(&dir)
        .with_context(|| format!("cannot write {}", dir.join(TASKS_FILE).display()))?;
    let sbatch = dir.join(SBATCH_FILE);
    write_atomic(&sbatch, script.as_bytes())
        .with_context(|| format!("cannot write {}", sbatch.display()))?;

    let estimate_text = match &tasks.estimate {
        Some(e) => format!(
            "; about {:.2} s per run (a {} s benchmark of {} point{})",
            e.run_wall_s,
            e.benchmark_sim_s,
            e.points_benchmarked.len(),
            if e.points_benchmarked.len() == 1 {
                ""
            } else {
                "s"
            }
        ),
        None => String::new(),
    };
    println!(
        "{}: {} runs ({} points × {} replicates) in {} array tasks of {} runs{estimate_text}; \
         --time {} --mem {} --cpus-per-task {}",
        dir.display(),
        plan.runs.len(),
        plan.points.len(),
        plan.replicates,
        tasks.tasks.len(),
        k,
        tasks.time,
        tasks.mem,
        tasks.cpus_per_task
    );
    println!(
        "edit the site-specific block of {} (account, partition), then: sbatch {}",
        sbatch.display(),
        shell_quote(&sbatch.to_string_lossy())
    );
    println!(
        "when it is done (or to see what is missing): axonjam collect {}",
        shell_quote(&dir.to_string_lossy())
    );
    Ok(())
}

/// `axonjam sweep --task I DIR`: the runs of array task I, one after the other on one thread,
/// with the local sweep's layout (complete runs skipped, incomplete ones wiped and rerun).
/// Fails if a run failed.
pub fn run_task(dir: &Path, task: usize) -> Result<()> {
    let start = Instant::now();
    let plan = Plan::load(dir).with_context(|| {
        format!(
            "{}: not a sweep directory written by `axonjam sweep … --emit slurm` (no readable \
             {PLAN_FILE})",
            dir.display()
        )
    })?;
    let tasks = Tasks::load(dir).with_context(|| {
        format!(
            "{}: no readable {TASKS_FILE} (write it with `axonjam sweep SWEEP.toml --emit slurm \
             {}`)",
            dir.display(),
            dir.display()
        )
    })?;
    if let Some(what) = tasks.mismatch(&plan) {
        bail!(
            "{}: {TASKS_FILE} does not match {PLAN_FILE}: {what}; emit again",
            dir.display()
        );
    }
    let Some(indices) = tasks.tasks.get(task) else {
        bail!(
            "--task {task}: {} has tasks 0 to {}",
            dir.display(),
            tasks.tasks.len().saturating_sub(1)
        );
    };
    let runs: Vec<&PlannedRun> = indices.iter().map(|&i| &plan.runs[i]).collect();
    let (pending, complete) = pending_runs(dir, indices.iter().map(|&i| (i, &plan.runs[i])))?;
    let ran = pending.len();
    let pending: Vec<(&Path, &PlannedRun)> =
        pending.iter().map(|&i| (dir, &plan.runs[i])).collect();
    let failed = run_all(
        &pending,
        runs.len(),
        complete,
        Some(1),
        tasks.trajectory,
        Progress::Bar,
    )?;
    if crate::run::interrupted() {
        return Err(interrupted(dir));
    }
    let names: Vec<&str> = runs.iter().map(|r| r.dir.as_str()).collect();
    println!(
        "{} task {task}: {} runs ({}): {ran} run now, {complete} already complete, {failed} \
         failed in {:.1} s",
        dir.display(),
        runs.len(),
        names.join(", "),
        start.elapsed().as_secs_f64()
    );
    if failed > 0 {
        bail!(
            "task {task}: {failed} of {} runs failed (messages in their FAILED files)",
            runs.len()
        );
    }
    Ok(())
}
