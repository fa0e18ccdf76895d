//! `axonjam kymograph`: the kymograph of a run directory, and the distributions of its tracks'
//! runs and pauses (see `axonjam_viz::plot::kymograph`).

use anyhow::{anyhow, Result};
use axonjam_io::results::TRACKS_FILE;
use axonjam_viz::plot::kymograph::{from_run, metrics_figure, Options, Style};
use clap::Args;
use std::path::PathBuf;

/// `axonjam kymograph`.
#[derive(Args)]
pub struct KymographArgs {
    /// Run directory (written by `axonjam run`, with its trajectory.gsd).
    pub run_dir: PathBuf,
    /// Output file, .png or .svg (default RUN_DIR/kymograph.png).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Start of the time window (s) (default: the first frame).
    #[arg(long, value_name = "T_S")]
    pub from: Option<f64>,
    /// End of the time window (s) (default: the last frame).
    #[arg(long, value_name = "T_S")]
    pub to: Option<f64>,
    /// Draw a density image with x bins of this width (µm) (time bins: the window / 300).
    #[arg(long, value_name = "X_UM")]
    pub bin_um: Option<f64>,
    /// lines (one per mitochondrion), density, or auto (lines up to 400 mitochondria in the
    /// window, density above, or when --bin-um is given).
    #[arg(long, default_value = "auto", value_parser = ["auto", "lines", "density"])]
    pub style: String,
    /// Also draw the distributions of run lengths, run speeds and pause durations of
    /// RUN_DIR/tracks.csv, as <OUT stem>_metrics.png and .svg beside the kymograph.
    #[arg(long)]
    pub metrics: bool,
}

pub fn kymograph(args: KymographArgs) -> Result<()> {
    for (name, v) in [("--from", args.from), ("--to", args.to)] {
        if let Some(t) = v {
            if !(t.is_finite() && t >= 0.0) {
                return Err(anyhow!("{name} {t}: must be a finite time ≥ 0 s"));
            }
        }
    }
    if let Some(b) = args.bin_um {
        if !(b.is_finite() && b > 0.0) {
            return Err(anyhow!("--bin-um {b}: must be a finite width > 0 µm"));
        }
    }
    let style = match args.style.as_str() {
        "lines" => Style::Lines,
        "density" => Style::Density,
        _ => Style::Auto,
    };
    let out = args
        .out
        .unwrap_or_else(|| args.run_dir.join("kymograph.png"));
    let k = from_run(
        &args.run_dir,
        Options {
            from_s: args.from,
            to_s: args.to,
            bin_um: args.bin_um,
            style,
        },
    )
    .map_err(|e| anyhow!("{e}"))?;
    k.save(&out).map_err(|e| anyhow!("{e}"))?;
    println!("{}", out.display());
    if args.metrics {
        let tracks = args.run_dir.join(TRACKS_FILE);
        if !tracks.is_file() {
            return Err(anyhow!(
                "{}: no {TRACKS_FILE} (a complete run of this version writes one)",
                args.run_dir.display()
            ));
        }
        let dir = out
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .map(PathBuf::from)
            .unwrap_or_else(|| PathBuf::from("."));
        let stem = out
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_else(|| "kymograph".into());
        for p in
            metrics_figure(&tracks, &dir, &format!("{stem}_metrics")).map_err(|e| anyhow!("{e}"))?
        {
            println!("{}", p.display());
        }
    }
    Ok(())
}
