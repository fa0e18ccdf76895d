//! `axonjam run`: one run into its directory, with checkpoints to resume or extend it.

use anyhow::{anyhow, bail, Context, Result};
use axonjam_analysis::summary::summarize;
use axonjam_core::model::Model;
use axonjam_core::sim::{SimError, Simulation};
use axonjam_io::checkpoint::{self, sha256_hex};
use axonjam_io::config::{resolved_toml, Config};
use axonjam_io::lock::DirLock;
use axonjam_io::results::{Summary, CONFIG_FILE};
use axonjam_io::run_dir::{
    clear_run, dir_state, write_config, DirState, RunWriter, CHECKPOINT_FILE, RUNAWAY_FILE,
};
use axonjam_io::state_json::StateJson;
use clap::{ArgAction, Args};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::{Duration, Instant};

/// `axonjam run`.
#[derive(Args)]
pub struct RunArgs {
    /// Configuration file (TOML, physical units); `axonjam config` prints a complete one.
    pub config: Option<PathBuf>,
    /// Output directory (default: runs/<config name>-<hash of the resolved config>-seed<seed>).
    /// A directory that holds a run is refused unless --force or --resume is given.
    #[arg(long, conflicts_with_all = ["resume", "extend"])]
    pub out: Option<PathBuf>,
    /// Random seed (overrides the config's `seed`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Override a config key: --set run.t_max_s=5 (dotted TOML path; repeatable). With --extend:
    /// only run.t_max_s.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Threads for the membrane forces (results do not depend on it). Default: all cores.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Do not write trajectory.gsd.
    #[arg(long = "no-trajectory", action = ArgAction::SetFalse)]
    pub trajectory: bool,
    /// Replace the run in the output directory: every file of it is removed first.
    #[arg(long, conflicts_with_all = ["resume", "extend"])]
    pub force: bool,
    /// Continue the stopped, killed or failed run in DIR from its checkpoint (same
    /// configuration; the finished directory is the one an uninterrupted run writes).
    #[arg(long, value_name = "DIR", conflicts_with_all = ["config", "seed", "set", "extend", "trajectory"])]
    pub resume: Option<PathBuf>,
    /// Continue the complete run in DIR to a later t_max, given with --set run.t_max_s=T (the
    /// result is the run a direct run to T writes).
    #[arg(long, value_name = "DIR", conflicts_with_all = ["config", "seed", "trajectory"])]
    pub extend: Option<PathBuf>,
}

/// Exit status of a run or sweep stopped by SIGINT or SIGTERM after writing its checkpoints
/// (EX_TEMPFAIL: try again, i.e. resume).
pub const EXIT_INTERRUPTED: u8 = 75;

/// Wall-clock time between checkpoints when `run.checkpoint_interval_s` takes longer.
pub const CHECKPOINT_WALL: Duration = Duration::from_secs(60);

/// A run or sweep stopped by a signal, its state checkpointed; the message says how to resume.
#[derive(Debug)]
pub struct Interrupted(pub String);

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Interrupted {}

fn flag() -> &'static Arc<AtomicBool> {
    static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();
    FLAG.get_or_init(|| Arc::new(AtomicBool::new(false)))
}

/// Whether SIGINT or SIGTERM arrived (after [`catch_signals`]), or [`request_stop`] was called:
/// running loops then checkpoint and stop.
pub fn interrupted() -> bool {
    flag().load(Ordering::Relaxed)
}

/// SIGINT sets the flag that running loops poll, and the signal's earlier handler (an
/// embedding interpreter's, such as Python's) still runs; for hosts that handle signals
/// themselves, so that runs on any of their threads stop at Ctrl-C. The flag stays set until
/// [`clear_stop`].
pub fn flag_on_sigint() -> Result<()> {
    signal_hook::flag::register(signal_hook::consts::SIGINT, Arc::clone(flag()))
        .context("cannot install the SIGINT handler")?;
    Ok(())
}

/// Asks every run and sweep of this process to checkpoint and stop, as SIGINT does (the Python
/// package calls it on `KeyboardInterrupt`).
pub fn request_stop() {
    flag().store(true, Ordering::Relaxed);
}

/// Clears [`request_stop`], so that later runs of this process go on.
pub fn clear_stop() {
    flag().store(false, Ordering::Relaxed);
}

/// How a run (or a sweep) shows its progress.
#[derive(Clone, Copy)]
pub enum Progress<'a> {
    /// Nothing.
    Hidden,
    /// A progress bar on stderr (hidden anyway when stderr is not a terminal).
    Bar,
    /// The work done and its total, stored for another thread to show.
    Count(&'a Counter),
}

/// Work done out of a total, for [`Progress::Count`]: a run's steps, or a sweep's runs.
#[derive(Default)]
pub struct Counter {
    pub done: AtomicU64,
    pub total: AtomicU64,
}

/// SIGINT and SIGTERM set the flag that running loops poll; a second signal exits at once
/// (status 130).
pub fn catch_signals() -> Result<()> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    for sig in [SIGINT, SIGTERM] {
        signal_hook::flag::register_conditional_shutdown(sig, 130, Arc::clone(flag()))
            .context("cannot install the signal handlers")?;
        signal_hook::flag::register(sig, Arc::clone(flag()))
            .context("cannot install the signal handlers")?;
    }
    Ok(())
}

/// Loads the configuration (file or embedded default) with `--set` and `--seed` applied.
pub fn load_config(config: Option<&PathBuf>, set: &[String], seed: Option<u64>) -> Result<Config> {
    let mut overrides = set.to_vec();
    if let Some(s) = seed {
        overrides.push(format!("seed={s}"));
    }
    let cfg = match config {
        Some(path) => Config::load(path, &overrides),
        None => Config::from_toml_str_with_overrides("", &overrides),
    };
    cfg.map_err(|e| anyhow!("{}", e.message()))
}

/// The default run directory: runs/<config stem>-<first 8 hex digits of the SHA-256 of the
/// resolved config>-seed<seed>, so that two configurations never share one.
pub fn default_run_dir(config: Option<&PathBuf>, resolved: &str, seed: u64) -> PathBuf {
    let stem = config
        .and_then(|p| p.file_stem())
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "default".into());
    let hash = sha256_hex(resolved);
    PathBuf::from("runs").join(format!("{stem}-{}-seed{seed}", &hash[..8]))
}

/// What to do with a directory that already holds a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Existing {
    /// Refuse it (a complete or partial run).
    Refuse,
    /// Remove every file of it and start again.
    Replace,
    /// Continue a partial run of the same configuration from its checkpoint; any other
    /// partial run is replaced, a complete one refused.
    Continue,
}

/// How a run starts.
pub enum Start {
    /// From t = 0 (`resolved`: the text of its `config.toml`).
    New {
        model: Box<Model>,
        resolved: String,
        existing: Existing,
    },
    /// From the checkpoint of the partial run in the directory.
    Resume,
    /// The complete run in the directory, continued with these `--set` (only run.t_max_s).
    Extend { set: Vec<String> },
}

/// What a run did.
pub struct Outcome {
    pub summary: Summary,
    /// Steps simulated by this process.
    pub steps_run: u64,
    /// Wall-clock time of this process's part of the run (s).
    pub wall_s: f64,
}

pub fn run(args: RunArgs) -> Result<()> {
    let threads = args.jobs.unwrap_or(0);
    let (out, start) = if let Some(dir) = args.resume {
        (dir, Start::Resume)
    } else if let Some(dir) = args.extend {
        (dir, Start::Extend { set: args.set })
    } else {
        let config = load_config(args.config.as_ref(), &args.set, args.seed)?;
        let model = config.to_model().map_err(|e| anyhow!("{}", e.message()))?;
        let resolved = resolved_toml(&config, &model);
        let out = args
            .out
            .unwrap_or_else(|| default_run_dir(args.config.as_ref(), &resolved, model.seed));
        let existing = if args.force {
            Existing::Replace
        } else {
            Existing::Refuse
        };
        (
            out,
            Start::New {
                model: Box::new(model),
                resolved,
                existing,
            },
        )
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("cannot start the thread pool")?;
    let o = pool.install(|| execute(start, &out, args.trajectory, Progress::Bar))?;
    let summary = &o.summary;
    let relief = match (summary.relief_time_s, summary.jammed) {
        (Some(t), _) => format!("{t:.2} s"),
        (None, Some(false)) => "none (never jammed)".to_string(),
        (None, _) => "never".to_string(),
    };
    let leaked = if summary.max_leaked_beads > 0 {
        format!(
            "; up to {} beads outside the membrane",
            summary.max_leaked_beads
        )
    } else {
        String::new()
    };
    println!(
        "{}: {} steps to t = {:.2} s ({} now in {:.1} s, {:.0} steps/s); relief time {relief}; \
         min nematic order {:.3}; exits far/back {}/{}; {} beads left{leaked}",
        out.display(),
        summary.steps,
        summary.t_end_s,
        o.steps_run,
        o.wall_s,
        o.steps_run as f64 / o.wall_s.max(1e-9),
        summary.min_nematic_order,
        summary.exits_far_antero + summary.exits_far_retro,
        summary.exits_back_antero + summary.exits_back_retro,
        summary.beads_remaining,
    );
    Ok(())
}

/// Runs one simulation into the run directory `out` (`resolved`: the text of its
/// `config.toml`) and returns its summary; a partial run of the same configuration there is
/// continued from its checkpoint (sweeps, movies). A run whose forces blow up dumps its state as
/// `runaway_state.json` in `out` and fails with the step, the term and the bead.
pub fn execute_run(
    model: Model,
    resolved: &str,
    out: &Path,
    trajectory: bool,
    progress: Progress,
) -> Result<Summary> {
    let start = Start::New {
        model: Box::new(model),
        resolved: resolved.to_string(),
        existing: Existing::Continue,
    };
    Ok(execute(start, out, trajectory, progress)?.summary)
}

fn refusal(out: &Path, state: DirState) -> anyhow::Error {
    let d = out.display();
    match state {
        DirState::Complete => anyhow!(
            "{d} holds a complete run: --force replaces it (every file of it is removed), \
             `axonjam run --extend {d} --set run.t_max_s=T` continues it, or give another --out"
        ),
        _ => anyhow!(
            "{d} holds a partial run (no summary.json): `axonjam run --resume {d}` continues it, \
             --force replaces it (every file of it is removed), or give another --out"
        ),
    }
}

/// Reads the checkpoint of `out` and checks that it belongs to the `config.toml` there.
fn read_checkpoint(out: &Path) -> Result<checkpoint::Checkpoint> {
    let ck =
        checkpoint::read(out).map_err(|e| anyhow!("cannot continue {}: {e}", out.display()))?;
    let path = out.join(CONFIG_FILE);
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("cannot read {}", path.display()))?;
    if sha256_hex(&text) != ck.config_sha256 {
        bail!(
            "{} changed since the checkpoint was written; a run continues only with its own \
             configuration (--force with the changed config starts it again)",
            path.display()
        );
    }
    Ok(ck)
}

/// Starts, resumes or extends the run in `out` and runs it to its end.
pub fn execute(start: Start, out: &Path, trajectory: bool, progress: Progress) -> Result<Outcome> {
    let lock = DirLock::acquire(out, "axonjam run").map_err(|e| anyhow!("{e}"))?;
    let state = dir_state(out);
    let d = out.display();
    let (sim, writer, hash) = match start {
        Start::New {
            model,
            resolved,
            existing,
        } => {
            let hash = sha256_hex(&resolved);
            let resumable = || {
                checkpoint::read(out).ok().filter(|ck| {
                    ck.config_sha256 == hash
                        && std::fs::read_to_string(out.join(CONFIG_FILE)).ok()
                            == Some(resolved.clone())
                })
            };
            match (state, existing) {
                (DirState::NoRun, _) => new_run(*model, &resolved, out, trajectory, hash)?,
                (_, Existing::Refuse) | (DirState::Complete, Existing::Continue) => {
                    return Err(refusal(out, state))
                }
                // a checkpoint that cannot be used (another config, streams missing or cut
                // short): the run starts again
                (DirState::Partial, Existing::Continue) => match resumable().and_then(|ck| {
                    let writer = RunWriter::resume(out, ck.writer).ok()?;
                    Some((ck.sim, writer))
                }) {
                    Some((sim, writer)) => (sim, writer, hash),
                    None => {
                        clear_run(out)?;
                        new_run(*model, &resolved, out, trajectory, hash)?
                    }
                },
                (_, Existing::Replace) => {
                    clear_run(out)?;
                    new_run(*model, &resolved, out, trajectory, hash)?
                }
            }
        }
        Start::Resume => {
            match state {
                DirState::Partial => {}
                DirState::Complete => bail!(
                    "{d} holds a complete run: nothing to resume (`axonjam run --extend {d} \
                     --set run.t_max_s=T` continues it to a later time)"
                ),
                DirState::NoRun => bail!("{d} holds no run to resume"),
            }
            if !out.join(CHECKPOINT_FILE).exists() {
                // killed before its first checkpoint: start again from its config.toml
                let path = out.join(CONFIG_FILE);
                if !path.exists() {
                    bail!(
                        "{d} has neither a checkpoint nor {CONFIG_FILE} (killed while starting): \
                         start it again with --force"
                    );
                }
                let config = Config::load(&path, &[] as &[&str])
                    .map_err(|e| anyhow!("cannot resume {d} (no checkpoint): {}", e.message()))?;
                let model = config.to_model().map_err(|e| anyhow!("{}", e.message()))?;
                let resolved = resolved_toml(&config, &model);
                let trajectory = out.join("trajectory.gsd.part").exists();
                clear_run(out)?;
                let hash = sha256_hex(&resolved);
                new_run(model, &resolved, out, trajectory, hash)?
            } else {
                let ck = read_checkpoint(out)?;
                let writer = RunWriter::resume(out, ck.writer)
                    .map_err(|e| anyhow!("cannot continue {d}: {e} (--force starts it again)"))?;
                (ck.sim, writer, ck.config_sha256)
            }
        }
        Start::Extend { set } => {
            if state != DirState::Complete {
                bail!(
                    "{d} holds no complete run to extend{}",
                    if state == DirState::Partial {
                        format!(" (`axonjam run --resume {d}` continues a partial one)")
                    } else {
                        String::new()
                    }
                );
            }
            if set.is_empty() {
                bail!("--extend {d} needs the new end time: --set run.t_max_s=T");
            }
            for s in &set {
                let key = s.split('=').next().unwrap_or("").trim();
                if key != "run.t_max_s" {
                    bail!("--extend changes only run.t_max_s, not --set {s}");
                }
            }
            let mut ck = read_checkpoint(out)?;
            let config = Config::load(&out.join(CONFIG_FILE), &set)
                .map_err(|e| anyhow!("{}", e.message()))?;
            let model = config.to_model().map_err(|e| anyhow!("{}", e.message()))?;
            let old = &ck.sim.model;
            if model.run.t_max <= old.run.t_max {
                bail!(
                    "run.t_max_s = {} s: --extend needs a later end than the run's {} s",
                    axonjam_core::units::time_to_s(model.run.t_max),
                    axonjam_core::units::time_to_s(old.run.t_max)
                );
            }
            let mut same = old.clone();
            same.run.t_max = model.run.t_max;
            if same != model {
                bail!(
                    "{} does not give the model of the run's checkpoint (edited?); cannot extend",
                    out.join(CONFIG_FILE).display()
                );
            }
            let resolved = resolved_toml(&config, &model);
            RunWriter::reopen(out).map_err(|e| anyhow!("cannot extend {d}: {e}"))?;
            write_config(out, &resolved)?;
            ck.sim.model = model;
            let hash = sha256_hex(&resolved);
            let mut writer =
                RunWriter::resume(out, ck.writer).map_err(|e| anyhow!("cannot extend {d}: {e}"))?;
            let state = writer.checkpoint_state()?;
            checkpoint::write(out, &hash, &ck.sim, &state)?;
            (ck.sim, writer, hash)
        }
    };
    let outcome = drive(sim, writer, out, &hash, progress)?;
    drop(lock);
    Ok(outcome)
}

/// A new run at t = 0 in `out` (holding no run), with its first checkpoint.
fn new_run(
    model: Model,
    resolved: &str,
    out: &Path,
    trajectory: bool,
    hash: String,
) -> Result<(Simulation, RunWriter, String)> {
    let deformable = model.axon.deformable;
    // config.toml first: a run killed before its first checkpoint restarts from it
    let mut writer = RunWriter::create(out, resolved, deformable, trajectory)
        .with_context(|| format!("cannot start the run in {}", out.display()))?;
    let sim = Simulation::new(model).map_err(|e| anyhow!("{e}"))?;
    let state = writer.checkpoint_state()?;
    checkpoint::write(out, &hash, &sim, &state)?;
    Ok((sim, writer, hash))
}

/// The step loop from a checkpoint position: `sim` has done its step and `writer` has written
/// everything before that step's samples and frames. Checkpoints every
/// `run.checkpoint_interval_s` of simulated time (if `run.checkpoint_min_wall_s` have passed
/// since the last one), after [`CHECKPOINT_WALL`], at the last step (kept: `--extend` starts
/// from it) and on SIGINT/SIGTERM (then fails with [`Interrupted`]).
fn drive(
    mut sim: Simulation,
    mut writer: RunWriter,
    out: &Path,
    hash: &str,
    progress: Progress,
) -> Result<Outcome> {
    let run = sim.model.run.clone();
    let dt = run.dt;
    let every = |interval: f64| ((interval / dt).round() as u64).max(1);
    let sample_every = every(run.sample_interval);
    let frame_every = every(run.frame_interval);
    let membrane_every = every(run.membrane_frame_interval);
    let checkpoint_every = every(run.checkpoint_interval);
    let min_wall = Duration::from_secs_f64(run.checkpoint_min_wall_s);
    let total_steps = (run.t_max / dt).round() as u64;
    let deformable = sim.model.axon.deformable;
    let start = Instant::now();
    let mut last_checkpoint = start;
    let first_step = sim.step;
    let bar = match progress {
        Progress::Bar => ProgressBar::new(total_steps),
        _ => ProgressBar::hidden(),
    };
    let counter = match progress {
        Progress::Count(c) => Some(c),
        _ => None,
    };
    if let Some(c) = counter {
        c.total.store(total_steps, Ordering::Relaxed);
        c.done.store(first_step, Ordering::Relaxed);
    }
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} steps ({per_sec}, eta {eta}) {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_position(first_step);
    loop {
        let done = sim.finished();
        if sim.step.is_multiple_of(sample_every) || done {
            writer.sample(&sim)?;
            crate::leaks::check(writer.samples(), &sim, out, &bar)?;
        }
        if sim.step.is_multiple_of(frame_every) || done {
            writer.frame(&mut sim)?;
        }
        if sim.step.is_multiple_of(membrane_every) || done {
            writer.membrane_frame(&sim)?;
        }
        if done {
            break;
        }
        if let Err(e) = sim.step() {
            bar.abandon();
            let dump = out.join(RUNAWAY_FILE);
            let state = StateJson::from_simulation(&sim, deformable);
            std::fs::write(&dump, serde_json::to_string(&state)?)
                .with_context(|| format!("cannot write {}", dump.display()))?;
            if let SimError::Runaway { .. } = e {
                bail!("{e}: {}", dump.display());
            }
            bail!("{e}");
        }
        if sim.step.is_multiple_of(200) {
            bar.set_position(sim.step);
            bar.set_message(format!("{} beads", sim.mito.n_beads()));
            if let Some(c) = counter {
                c.done.store(sim.step, Ordering::Relaxed);
            }
        }
        let stop = interrupted();
        let since = last_checkpoint.elapsed();
        if stop
            || sim.finished()
            || (sim.step.is_multiple_of(checkpoint_every) && since >= min_wall)
            || since >= CHECKPOINT_WALL
        {
            let state = writer.checkpoint_state()?;
            checkpoint::write(out, hash, &sim, &state)?;
            last_checkpoint = Instant::now();
        }
        if stop {
            bar.abandon();
            return Err(Interrupted(format!(
                "interrupted at t = {:.3} s (step {}), checkpoint written; resume with: \
                 axonjam run --resume {}",
                axonjam_core::units::time_to_s(sim.time),
                sim.step,
                out.display()
            ))
            .into());
        }
    }
    bar.finish_and_clear();
    if let Some(c) = counter {
        c.done.store(sim.step, Ordering::Relaxed);
    }
    let wall = start.elapsed().as_secs_f64();
    let mut summary = summarize(writer.samples(), &sim, wall, writer.frames());
    let tracks = writer.flush_tracks()?;
    summary.tracks =
        axonjam_analysis::tracks::summarize_file(&tracks, sim.model.run.pause_speed_um_per_s)
            .map_err(|e| anyhow!("cannot summarize the tracks: {e}"))?;
    if sim.traffic.is_some() {
        use axonjam_analysis::summary::{density_rows, jam_rows};
        use axonjam_io::results::{write_csv, DensityRow, JamRow, DENSITY_PROFILE_FILE, JAMS_FILE};
        let path = out.join(DENSITY_PROFILE_FILE);
        write_csv(&path, &DensityRow::columns(), &density_rows(&sim))
            .with_context(|| format!("cannot write {}", path.display()))?;
        let path = out.join(JAMS_FILE);
        write_csv(&path, &JamRow::columns(), &jam_rows(&sim))
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    writer.finish(&summary)?;
    Ok(Outcome {
        summary,
        steps_run: sim.step - first_step,
        wall_s: wall,
    })
}
