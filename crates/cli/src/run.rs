//! `axonjam run`.

use anyhow::{bail, Context, Result};
use axonjam_analysis::summary::summarize;
use axonjam_core::sim::{SimError, Simulation};
use axonjam_io::config::{resolved_toml, Config};
use axonjam_io::results::Summary;
use axonjam_io::run_dir::RunWriter;
use axonjam_io::state_json::StateJson;
use clap::{ArgAction, Args};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;

/// `axonjam run`.
#[derive(Args)]
pub struct RunArgs {
    /// Configuration file (TOML, physical units); `axonjam config` prints a complete one.
    pub config: Option<PathBuf>,
    /// Output directory (default: runs/<config name>-seed<seed>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Random seed (overrides the config's `seed`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Override a config key: --set run.t_max_s=5 (dotted TOML path; repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Threads for the membrane forces (results do not depend on it). Default: all cores.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Do not write trajectory.gsd.
    #[arg(long = "no-trajectory", action = ArgAction::SetFalse)]
    pub trajectory: bool,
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
    cfg.map_err(|e| anyhow::anyhow!("{}", e.message()))
}

pub fn run(args: RunArgs) -> Result<()> {
    let config = load_config(args.config.as_ref(), &args.set, args.seed)?;
    let model = config
        .to_model()
        .map_err(|e| anyhow::anyhow!("{}", e.message()))?;
    let out = args.out.unwrap_or_else(|| {
        let stem = args
            .config
            .as_ref()
            .and_then(|p| p.file_stem())
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "default".into());
        PathBuf::from("runs").join(format!("{stem}-seed{}", model.seed))
    });
    let threads = args.jobs.unwrap_or(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("cannot start the thread pool")?;
    let text = resolved_toml(&config, &model);
    let summary = pool.install(|| execute_run(model, &text, &out, args.trajectory, true))?;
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
        "{}: {} steps to t = {:.2} s in {:.1} s ({:.0} steps/s); relief time {relief}; \
         min nematic order {:.3}; exits far/back {}/{}; {} beads left{leaked}",
        out.display(),
        summary.steps,
        summary.t_end_s,
        summary.wall_s,
        summary.steps as f64 / summary.wall_s.max(1e-9),
        summary.min_nematic_order,
        summary.exits_far_antero + summary.exits_far_retro,
        summary.exits_back_antero + summary.exits_back_retro,
        summary.beads_remaining,
    );
    Ok(())
}

/// Runs one simulation into the run directory `out` (`resolved`: the text of its
/// `config.toml`) and returns its summary. `progress`: show a progress bar of the steps (hidden
/// anyway when stderr is not a terminal). A run whose forces blow up dumps its state as
/// `runaway_state.json` in `out` and fails with the step, the term and the bead.
pub fn execute_run(
    model: axonjam_core::model::Model,
    resolved: &str,
    out: &std::path::Path,
    trajectory: bool,
    progress: bool,
) -> Result<Summary> {
    let dt = model.run.dt;
    let sample_every = ((model.run.sample_interval / dt).round() as u64).max(1);
    let frame_every = ((model.run.frame_interval / dt).round() as u64).max(1);
    let membrane_every = ((model.run.membrane_frame_interval / dt).round() as u64).max(1);
    let total_steps = (model.run.t_max / dt).round() as u64;
    let deformable = model.axon.deformable;
    let mut sim = Simulation::new(model).map_err(|e| anyhow::anyhow!("{e}"))?;
    let mut writer = RunWriter::create(out, resolved, deformable, trajectory)
        .with_context(|| format!("cannot create the run directory {}", out.display()))?;
    let start = std::time::Instant::now();
    writer.sample(&sim)?;
    crate::leaks::check(writer.samples(), &sim, out, &ProgressBar::hidden())?;
    writer.frame(&sim)?;
    writer.membrane_frame(&sim)?;
    let bar = if progress {
        ProgressBar::new(total_steps)
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} steps ({per_sec}, eta {eta}) {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    while !sim.finished() {
        if let Err(e) = sim.step() {
            bar.abandon();
            let dump = out.join("runaway_state.json");
            let state = StateJson::from_simulation(&sim, deformable);
            std::fs::write(&dump, serde_json::to_string(&state)?)
                .with_context(|| format!("cannot write {}", dump.display()))?;
            if let SimError::Runaway { .. } = e {
                bail!("{e}: {}", dump.display());
            }
            bail!("{e}");
        }
        let done = sim.finished();
        if sim.step.is_multiple_of(sample_every) || done {
            writer.sample(&sim)?;
            crate::leaks::check(writer.samples(), &sim, out, &bar)?;
        }
        if sim.step.is_multiple_of(frame_every) || done {
            writer.frame(&sim)?;
        }
        if sim.step.is_multiple_of(membrane_every) || done {
            writer.membrane_frame(&sim)?;
        }
        if sim.step.is_multiple_of(200) {
            bar.set_position(sim.step);
            bar.set_message(format!("{} beads", sim.mito.n_beads()));
        }
    }
    bar.finish_and_clear();
    let wall = start.elapsed().as_secs_f64();
    let summary = summarize(writer.samples(), &sim, wall, writer.frames());
    writer.finish(&summary)?;
    Ok(summary)
}
