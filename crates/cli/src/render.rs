//! `axonjam render`: snapshots and movies of a run directory (see `axonjam_viz::render`).

use anyhow::{anyhow, Result};
use axonjam_viz::render::{render_run, RenderOptions, View};
use clap::Args;
use std::path::PathBuf;

/// `axonjam render`.
#[derive(Args)]
pub struct RenderArgs {
    /// Run directory (written by `axonjam run`).
    pub run_dir: PathBuf,
    /// Movie file, .gif (written directly) or .mp4 (needs ffmpeg on the PATH).
    #[arg(long)]
    pub movie: Option<PathBuf>,
    /// Snapshot of the last frame at or before T seconds, as RUN_DIR/render/snapshot_tT.png
    /// (snapshot_tT_VIEW.png for the oblique and section views)
    /// (repeatable).
    #[arg(long, value_name = "T_S")]
    pub snapshot: Vec<f64>,
    /// Camera: side (along -z), oblique (30° above, 25° along the axis), section (down the axis).
    #[arg(long, default_value = "side", value_parser = ["side", "oblique", "section"])]
    pub view: String,
    /// Picture width in pixels (default 960; section 600).
    #[arg(long)]
    pub width: Option<u32>,
    /// Picture height in pixels (default: side 400, oblique 540, section 600).
    #[arg(long)]
    pub height: Option<u32>,
    /// Movie frames per second (one frame per saved trajectory frame).
    #[arg(long, default_value_t = 10)]
    pub fps: u32,
}

pub fn render(args: RenderArgs) -> Result<()> {
    let view = View::parse(&args.view)
        .ok_or_else(|| anyhow!("--view {}: expected side, oblique or section", args.view))?;
    if args.fps == 0 || args.fps > 100 {
        return Err(anyhow!("--fps {}: must be 1 to 100", args.fps));
    }
    let opts = RenderOptions {
        run_dir: args.run_dir,
        movie: args.movie,
        snapshots: args.snapshot,
        view,
        width: args.width,
        height: args.height,
        fps: args.fps,
    };
    let report = render_run(&opts).map_err(|e| anyhow!("{e}"))?;
    for note in &report.notes {
        eprintln!("note: {note}");
    }
    for path in &report.written {
        println!("{}", path.display());
    }
    Ok(())
}
