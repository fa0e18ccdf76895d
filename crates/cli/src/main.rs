//! `axonjam`: mitochondrial traffic in axons. See README.md.
// The doc comments of the argument structs are the `--help` text, printed as written: `<NAME>`
// and `[base]` there are placeholders and TOML tables, not HTML or intra-doc links.
#![allow(rustdoc::invalid_html_tags, rustdoc::broken_intra_doc_links)]

use axonjam_cli::{bench, collect, emit, forces, kymograph, plot, render, reproduce, run, sweep};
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
    Run(run::RunArgs),
    /// Print a complete, commented configuration (the embedded default).
    Config,
    /// Per-term forces and energies of a state (docs/design.md schema), as JSON on stdout.
    Forces(forces::ForcesArgs),
    /// Replicates × a parameter grid (docs/sweeps.md); resumable: a rerun skips complete runs.
    /// On a cluster: `--emit slurm DIR`, `sbatch DIR/job.sbatch`, `axonjam collect DIR`.
    Sweep(sweep::SweepCommand),
    /// Aggregate the finished runs of a sweep directory written by `sweep --emit slurm`, and
    /// print the `sbatch --array=…` that resubmits the missing or failed tasks (exit status 2 if
    /// there are any).
    Collect {
        /// The sweep directory.
        dir: PathBuf,
    },
    /// Pictures of a run: PNG snapshots and a GIF or MP4 movie (default: RUN_DIR/render/movie.gif).
    Render(render::RenderArgs),
    /// Kymograph of a run (x along the axon against time running down, anterograde green,
    /// retrograde plum; for a deformable axon the dilation beside it), default
    /// RUN_DIR/kymograph.png; --metrics adds the distributions of its runs and pauses.
    Kymograph(kymograph::KymographArgs),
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
    Reproduce(reproduce::ReproduceArgs),
    /// Steps per second of the standard systems, one line each.
    Bench(bench::BenchArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if matches!(
        cli.command,
        Command::Run(_) | Command::Sweep(_) | Command::Reproduce(_)
    ) {
        if let Err(e) = run::catch_signals() {
            eprintln!("error: {e:#}");
            return ExitCode::FAILURE;
        }
    }
    let result = match cli.command {
        Command::Run(args) => run::run(args),
        Command::Config => {
            emit(axonjam_io::config::commented_default_toml().trim_end()).map(|_| ())
        }
        Command::Forces(args) => forces::forces(args),
        Command::Sweep(cmd) => sweep::main(cmd),
        Command::Collect { dir } => match collect::collect(&dir) {
            Ok(true) => Ok(()),
            Ok(false) => return ExitCode::from(collect::EXIT_INCOMPLETE),
            Err(e) => Err(e),
        },
        Command::Render(args) => render::render(args),
        Command::Kymograph(args) => kymograph::kymograph(args),
        Command::Plot { dir, figure } => plot::plot(&dir, figure.as_deref()),
        Command::Reproduce(args) => reproduce::reproduce(args),
        Command::Bench(args) => bench::bench(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.is::<run::Interrupted>() => {
            eprintln!("{e}");
            ExitCode::from(run::EXIT_INTERRUPTED)
        }
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
