//! `axonjam`: mitochondrial traffic in axons. See README.md.

mod bench;
mod collect;
mod forces;
mod movies;
mod plot;
mod render;
mod reproduce;
mod run;
mod sweep;
mod workers;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "axonjam",
    version,
    about = "Mitochondrial jamming in axons (Noerr et al.)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run one simulation (no CONFIG: the embedded default, the paper's dense fixed axon).
    Run {
        /// Configuration file (TOML, physical units); `axonjam config` prints a complete one.
        config: Option<PathBuf>,
        /// Output directory (default: runs/<config name>-seed<seed>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Random seed (overrides the config's `seed`).
        #[arg(long)]
        seed: Option<u64>,
        /// Override a config key: --set run.t_max_s=5 (dotted TOML path; repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Threads for the membrane forces (results do not depend on it). Default: all cores.
        #[arg(long)]
        jobs: Option<usize>,
        /// Do not write trajectory.gsd.
        #[arg(long)]
        no_trajectory: bool,
    },
    /// Print a complete, commented configuration (the embedded default).
    Config,
    /// Per-term forces and energies of a state (DESIGN.md schema), as JSON on stdout.
    Forces {
        /// State file (JSON, reduced units).
        state: Option<PathBuf>,
        /// Instead, write a state built by the program's own mesh and injection code.
        #[arg(long)]
        example_state: bool,
        /// With --example-state: include a deformed membrane.
        #[arg(long)]
        deformable: bool,
    },
    /// Replicates × a parameter grid (docs/sweeps.md); resumable: a rerun skips complete runs.
    /// On a cluster: `--emit slurm DIR`, `sbatch DIR/job.sbatch`, `axonjam collect DIR`.
    Sweep {
        /// Sweep file (TOML): replicates, master_seed, [base], [axes] or points. With --task:
        /// the sweep directory written by --emit.
        file: PathBuf,
        /// Sweep directory (default: sweeps/<file stem>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Runs in parallel (each single-threaded). Default: all cores.
        #[arg(long)]
        jobs: Option<usize>,
        /// Only aggregate the complete runs of an existing sweep directory.
        #[arg(long)]
        aggregate_only: bool,
        /// Do not write trajectory.gsd in the run directories.
        #[arg(long)]
        no_trajectory: bool,
        /// Run nothing: write a SLURM job array into DIR (`--emit slurm DIR`): plan.json,
        /// tasks.json, job.sbatch.
        #[arg(long, num_args = 2, value_names = ["KIND", "DIR"],
              conflicts_with_all = ["out", "jobs", "aggregate_only", "task"])]
        emit: Option<Vec<String>>,
        /// Run array task I of the sweep directory FILE (what job.sbatch runs), on one thread.
        #[arg(long, value_name = "I", conflicts_with_all = ["out", "jobs", "aggregate_only", "no_trajectory"])]
        task: Option<usize>,
        /// With --emit: runs per array task (default: tasks of about a minute or more, at most
        /// 1000 tasks, from a benchmark of one run).
        #[arg(long, value_name = "K", requires = "emit")]
        runs_per_task: Option<usize>,
        /// With --emit: the tasks' time limit (default: the estimate × runs per task × 3, at
        /// least 5 minutes).
        #[arg(long, value_name = "HH:MM:SS", requires = "emit")]
        time: Option<String>,
        /// With --emit: memory per task, in MB or with a unit (default 1G).
        #[arg(long, value_name = "MB", requires = "emit")]
        mem: Option<String>,
        /// With --emit: CPUs per task (default 1).
        #[arg(long, value_name = "C", requires = "emit")]
        cpus_per_task: Option<u32>,
        /// With --emit: an extra #SBATCH line for job.sbatch, e.g. --sbatch-extra=--account=lab
        /// (repeatable).
        #[arg(
            long = "sbatch-extra",
            value_name = "LINE",
            requires = "emit",
            allow_hyphen_values = true
        )]
        sbatch_extra: Vec<String>,
        /// With --emit: the axonjam binary the tasks run (default: this one).
        #[arg(long, value_name = "PATH", requires = "emit")]
        binary: Option<PathBuf>,
    },
    /// Aggregate the finished runs of a sweep directory written by `sweep --emit slurm`, and
    /// print the `sbatch --array=…` that resubmits the missing or failed tasks (exit status 2 if
    /// there are any).
    Collect {
        /// The sweep directory.
        dir: PathBuf,
    },
    /// Pictures of a run: PNG snapshots and a GIF or MP4 movie (default: RUN_DIR/render/movie.gif).
    Render {
        /// Run directory (written by `axonjam run`).
        run_dir: PathBuf,
        /// Movie file, .gif (written directly) or .mp4 (needs ffmpeg on the PATH).
        #[arg(long)]
        movie: Option<PathBuf>,
        /// Snapshot of the last frame at or before T seconds, as RUN_DIR/render/snapshot_tT.png
        /// (snapshot_tT_VIEW.png for the oblique and section views)
        /// (repeatable).
        #[arg(long, value_name = "T_S")]
        snapshot: Vec<f64>,
        /// Camera: side (along -z), oblique (30° above, 25° along the axis), section (down the axis).
        #[arg(long, default_value = "side", value_parser = ["side", "oblique", "section"])]
        view: String,
        /// Picture width in pixels (default 960; section 600).
        #[arg(long)]
        width: Option<u32>,
        /// Picture height in pixels (default: side 400, oblique 540, section 600).
        #[arg(long)]
        height: Option<u32>,
        /// Movie frames per second (one frame per saved trajectory frame).
        #[arg(long, default_value_t = 10)]
        fps: u32,
    },
    /// Redraw the paper's figures (PNG + SVG) from the saved data of a sweep directory, or of a
    /// directory of sweep directories, into DIR/figures/: every figure whose axes match.
    Plot {
        /// Sweep directory (or a directory holding sweep directories).
        dir: PathBuf,
        /// Only this figure: fig2, fig3, fig4, fig5-fission, fig5-fusion, fig5-grid, fig6, s2,
        /// s3 (a prefix selects several: fig5).
        #[arg(long)]
        figure: Option<String>,
    },
    /// Rerun the paper: the presets of configs/paper/ as sweeps under DIR/<preset>/ (resumable),
    /// then DIR/REPRODUCTION.md, one row per claim with the measured numbers (docs/reproduction.md).
    Reproduce {
        /// What to reproduce: fig2, fig3, fig4, fig5, fig6, s2, s3, protocol, all (default all;
        /// several allowed), or movies (Movies 1–8 and the snapshot panels of Figs 2B, 3G, 6A).
        #[arg(value_parser = reproduce::TARGETS)]
        targets: Vec<String>,
        /// Replicates per condition instead of the presets' 10 (for quick looks).
        #[arg(long)]
        replicates: Option<usize>,
        /// Output directory.
        #[arg(long, default_value = "reproduction")]
        out: PathBuf,
        /// Runs in parallel (each single-threaded). Default: all cores.
        #[arg(long)]
        jobs: Option<usize>,
        /// Read the presets <NAME>.toml from this directory instead of the embedded ones (tests).
        #[arg(long, hide = true)]
        preset_dir: Option<PathBuf>,
        /// `movies` only: simulated seconds per run instead of 30 (tests).
        #[arg(long, hide = true)]
        movie_t_max_s: Option<f64>,
    },
    /// Steps per second of the standard systems, one line each.
    Bench {
        /// Simulated seconds per system.
        #[arg(long, default_value_t = 5.0)]
        seconds: f64,
        /// Only systems whose name contains this.
        #[arg(long)]
        only: Option<String>,
        /// Runs per system; with more than one, each line gives the median and the best (wall
        /// time on a shared machine varies from run to run).
        #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
        repeat: u32,
        /// Threads of the rayon pool the systems step in (0: all cores). The membrane of a
        /// deformable axon uses them; runs of a sweep get 1.
        #[arg(long, default_value_t = 0)]
        threads: usize,
    },
}

/// Prints a line to stdout; a closed pipe (`axonjam bench | head -1`) ends the output quietly
/// instead of panicking. Returns whether the reader is still there.
pub fn emit(line: &str) -> anyhow::Result<bool> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match writeln!(out, "{line}").and_then(|_| out.flush()) {
        Ok(()) => Ok(true),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(false),
        Err(e) => Err(e.into()),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run {
            config,
            out,
            seed,
            set,
            jobs,
            no_trajectory,
        } => run::run(run::RunArgs {
            config,
            out,
            seed,
            set,
            jobs,
            trajectory: !no_trajectory,
        }),
        Command::Config => {
            emit(axonjam_io::config::commented_default_toml().trim_end()).map(|_| ())
        }
        Command::Forces {
            state,
            example_state,
            deformable,
        } => forces::forces(state, example_state, deformable),
        Command::Sweep {
            file,
            out,
            jobs,
            aggregate_only,
            no_trajectory,
            emit,
            task,
            runs_per_task,
            time,
            mem,
            cpus_per_task,
            sbatch_extra,
            binary,
        } => match (task, emit) {
            (Some(task), _) => sweep::run_task(&file, task),
            (None, Some(emit)) => sweep::emit(sweep::EmitArgs {
                file,
                kind: emit[0].clone(),
                dir: PathBuf::from(&emit[1]),
                runs_per_task,
                time,
                mem,
                cpus_per_task,
                sbatch_extra,
                binary,
                trajectory: !no_trajectory,
            }),
            (None, None) => sweep::sweep(sweep::SweepArgs {
                file,
                out,
                jobs,
                aggregate_only,
                trajectory: !no_trajectory,
            }),
        },
        Command::Collect { dir } => match collect::collect(&dir) {
            Ok(true) => Ok(()),
            Ok(false) => return ExitCode::from(collect::EXIT_INCOMPLETE),
            Err(e) => Err(e),
        },
        Command::Render {
            run_dir,
            movie,
            snapshot,
            view,
            width,
            height,
            fps,
        } => render::render(render::RenderArgs {
            run_dir,
            movie,
            snapshot,
            view,
            width,
            height,
            fps,
        }),
        Command::Plot { dir, figure } => plot::plot(&dir, figure.as_deref()),
        Command::Reproduce {
            targets,
            replicates,
            out,
            jobs,
            preset_dir,
            movie_t_max_s,
        } => reproduce::reproduce(reproduce::ReproduceArgs {
            targets,
            replicates,
            out,
            jobs,
            preset_dir,
            movie_t_max_s,
        }),
        Command::Bench {
            seconds,
            only,
            repeat,
            threads,
        } => bench::bench(seconds, only.as_deref(), repeat as usize, threads),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
