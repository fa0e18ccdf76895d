//! `axonjam collect DIR`: aggregates the finished runs of a sweep directory written by
//! `axonjam sweep … --emit slurm DIR` (the local sweep's conditions.csv, conditions_summary.csv,
//! aggregate/ and sweep_summary.json) and names the array tasks still to do, with the `sbatch`
//! command that resubmits exactly those.

use anyhow::{bail, Context, Result};
use axonjam_analysis::sweep::aggregate;
use axonjam_io::slurm::{compress_ranges, shell_quote, task_states, TaskState, Tasks, SBATCH_FILE};
use axonjam_io::sweep::{Plan, PLAN_FILE};
use std::path::Path;

/// At most this many tasks are listed one per line.
const LISTED: usize = 20;

/// Exit status of `axonjam collect` when tasks are missing or failed.
pub const EXIT_INCOMPLETE: u8 = 2;

/// Aggregates and reports; `Ok(true)` if every task is complete.
pub fn collect(dir: &Path) -> Result<bool> {
    if !dir.join(PLAN_FILE).is_file() {
        bail!(
            "{}: no {PLAN_FILE} here: not a sweep directory (write one with `axonjam sweep \
             SWEEP.toml --emit slurm {}`)",
            dir.display(),
            dir.display()
        );
    }
    let plan = Plan::load(dir).with_context(|| format!("cannot read {}", dir.display()))?;
    let tasks = Tasks::load(dir).with_context(|| {
        format!(
            "{}: not emitted for SLURM (for a local sweep: axonjam sweep SWEEP.toml --out {} \
             --aggregate-only)",
            dir.display(),
            dir.display()
        )
    })?;
    if let Some(what) = tasks.mismatch(&plan) {
        bail!(
            "{}: tasks.json does not match {PLAN_FILE}: {what}",
            dir.display()
        );
    }
    let report = aggregate(dir, &plan, None)
        .with_context(|| format!("cannot aggregate {}", dir.display()))?;
    let states = task_states(dir, &plan, &tasks);
    let todo: Vec<usize> = states
        .iter()
        .enumerate()
        .filter(|(_, s)| **s != TaskState::Complete)
        .map(|(i, _)| i)
        .collect();
    let failed_tasks = states
        .iter()
        .filter(|s| matches!(s, TaskState::Failed { .. }))
        .count();
    println!(
        "{}: {} runs in {} tasks: {} runs complete, {} failed, {} not done; tasks: {} complete, \
         {} failed, {} missing; conditions.csv, conditions_summary.csv, aggregate/ written",
        dir.display(),
        report.runs,
        tasks.tasks.len(),
        report.complete,
        report.failed.len(),
        report.missing.len(),
        tasks.tasks.len() - todo.len(),
        failed_tasks,
        todo.len() - failed_tasks,
    );
    if todo.is_empty() {
        return Ok(true);
    }
    for &t in todo.iter().take(LISTED) {
        match &states[t] {
            TaskState::Failed { dir, message } => {
                println!("  task {t}: failed: {dir}: {message}")
            }
            TaskState::Missing { done, of } => {
                println!("  task {t}: missing ({done} of {of} runs complete)")
            }
            TaskState::Complete => {}
        }
    }
    if todo.len() > LISTED {
        println!("  … and {} more", todo.len() - LISTED);
    }
    let script = dir
        .canonicalize()
        .unwrap_or_else(|_| dir.to_path_buf())
        .join(SBATCH_FILE);
    println!(
        "resubmit only these (tasks still queued or running also show as missing; check squeue \
         first):"
    );
    println!(
        "sbatch --array={} {}",
        compress_ranges(&todo),
        shell_quote(&script.to_string_lossy())
    );
    Ok(false)
}
