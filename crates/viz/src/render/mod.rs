//! `axonjam render`: snapshots (PNG) and movies (GIF, MP4) of a run directory.
//!
//! Frames come from `trajectory.gsd` (time = step × `run.dt_s` of the run's `config.toml`);
//! the membrane from `membrane.pvd` + `membrane/*.vtu` when the run has them (deformable axon),
//! interpolated linearly between saved membrane frames for trajectory frames in between. All
//! pictures of one call share one framing (fitted to every frame of the run), so snapshots of
//! a run can be compared side by side. Same input, same bytes.

pub mod data;
pub mod movie;
pub mod scene;

pub use data::{BeadFrame, MembraneMesh, RunData};
pub use scene::{Bounds, Overlay, Scene, View};
/// The picture type (re-exported for callers and tests: `Pixmap::decode_png`, `data()`).
pub use tiny_skia::Pixmap;

use std::io;
use std::path::{Path, PathBuf};

/// What to render.
#[derive(Clone, Debug)]
pub struct RenderOptions {
    pub run_dir: PathBuf,
    /// `.gif` or `.mp4`; `None` and no snapshots: `RUN_DIR/render/movie.gif`.
    pub movie: Option<PathBuf>,
    /// Times (s): `RUN_DIR/render/snapshot_t{T}.png` of the last frame at or before each.
    pub snapshots: Vec<f64>,
    pub view: View,
    /// Picture size; `None`: the view's default.
    pub width: Option<u32>,
    pub height: Option<u32>,
    /// Movie frame rate (frames are every `run.frame_interval_s` of simulated time).
    pub fps: u32,
}

impl RenderOptions {
    pub fn new(run_dir: impl Into<PathBuf>) -> Self {
        Self {
            run_dir: run_dir.into(),
            movie: None,
            snapshots: Vec::new(),
            view: View::Side,
            width: None,
            height: None,
            fps: 10,
        }
    }
}

/// What was written, and notes for the user.
#[derive(Clone, Debug, Default)]
pub struct RenderReport {
    pub written: Vec<PathBuf>,
    /// Movie frames written (0 without a movie).
    pub movie_frames: usize,
    pub notes: Vec<String>,
}

fn invalid(msg: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, msg)
}

/// `T` for a file name: one decimal when that is exact (`5.0`), else as short as exact.
pub fn time_tag(t: f64) -> String {
    let one = format!("{t:.1}");
    if one.parse::<f64>().ok() == Some(t) {
        one
    } else {
        format!("{t}")
    }
}

/// Points of the axon outline along its length (the pearls of `axon.shape` get about 50 per
/// wavelength at the default 1.9 µm).
const OUTLINE_POINTS: usize = 97;

/// The region every frame of the run fits in: the axon's length (plus a bead radius) and the
/// largest of the axon's widest radius, the membrane's radius and the beads' outer radius
/// (capped at 3 R0).
pub fn run_bounds(run: &RunData) -> io::Result<Bounds> {
    let half = 0.5 * run.length_um;
    let mut radius = run
        .outline_points(OUTLINE_POINTS)
        .iter()
        .map(|p| p[1])
        .fold(run.radius_um, f64::max);
    let mut bead_r: f64 = 0.0;
    for i in 0..run.trajectory.len() {
        let f = run.frame(i)?;
        for (p, d) in f.positions.iter().zip(&f.diameter) {
            let r = 0.5 * *d as f64;
            bead_r = bead_r.max(r);
            let rho = ((p[1] as f64).powi(2) + (p[2] as f64).powi(2)).sqrt() + r;
            if rho.is_finite() {
                radius = radius.max(rho);
            }
        }
    }
    for (t, _) in &run.membrane_files {
        if let Some(m) = run.membrane_at(*t)? {
            for p in &m.points {
                let rho = (p[1] * p[1] + p[2] * p[2]).sqrt();
                if rho.is_finite() {
                    radius = radius.max(rho);
                }
            }
        }
    }
    let radius = radius.min(3.0 * run.radius_um);
    let pad = bead_r.min(run.radius_um);
    Ok(Bounds {
        x_min: -half - pad,
        x_max: half + pad,
        radius,
    })
}

/// Decimals of the time stamp: 1 for frames 0.1 s apart or more, else enough for the spacing.
fn time_decimals(times: &[f64]) -> usize {
    let dt = times
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| *d > 1e-12)
        .fold(f64::INFINITY, f64::min);
    if !dt.is_finite() || dt >= 0.1 - 1e-9 {
        1
    } else if dt >= 0.01 - 1e-12 {
        2
    } else {
        3
    }
}

/// Renders pictures of one run directory.
pub struct Renderer {
    pub run: RunData,
    pub scene: Scene,
    decimals: usize,
}

impl Renderer {
    pub fn new(
        run: RunData,
        view: View,
        width: Option<u32>,
        height: Option<u32>,
    ) -> io::Result<Self> {
        let (dw, dh) = view.default_size();
        let (w, h) = (width.unwrap_or(dw), height.unwrap_or(dh));
        if !(16..=8192).contains(&w) || !(16..=8192).contains(&h) {
            return Err(invalid(format!(
                "picture size {w} × {h}: width and height must be 16 to 8192 pixels"
            )));
        }
        let bounds = run_bounds(&run)?;
        let scene = Scene::fit(view, w, h, bounds);
        let decimals = time_decimals(&run.frame_times);
        Ok(Self {
            run,
            scene,
            decimals,
        })
    }

    /// Picture of trajectory frame `i`.
    pub fn frame(&self, i: usize) -> io::Result<tiny_skia::Pixmap> {
        let beads = self.run.frame(i)?;
        let t = beads.time_s;
        let membrane = self.run.membrane_at(t)?;
        let overlay = Overlay {
            time_label: format!("t = {:.*} s", self.decimals, t),
            outline: membrane
                .is_none()
                .then(|| self.run.outline_points(OUTLINE_POINTS)),
        };
        Ok(self.scene.draw(&beads, membrane.as_ref(), &overlay))
    }
}

/// Renders what `opts` asks for.
pub fn render_run(opts: &RenderOptions) -> io::Result<RenderReport> {
    let run = RunData::open(&opts.run_dir)?;
    let mut report = RenderReport {
        notes: run.notes.clone(),
        ..RenderReport::default()
    };
    if run.trajectory.is_empty() {
        return Err(invalid(format!(
            "{}: the trajectory has no frames",
            opts.run_dir.display()
        )));
    }
    if !run.has_membrane() {
        report.notes.push(format!(
            "{} has no membrane frames (fixed axon): the membrane was not drawn, only the axon \
             outline ({})",
            opts.run_dir.display(),
            run.shape_note()
        ));
    }
    for &t in &opts.snapshots {
        if !t.is_finite() || t < 0.0 {
            return Err(invalid(format!("--snapshot {t}: must be a time ≥ 0 s")));
        }
    }
    let movie = match (&opts.movie, opts.snapshots.is_empty()) {
        (Some(m), _) => Some(m.clone()),
        (None, true) => Some(opts.run_dir.join("render").join("movie.gif")),
        (None, false) => None,
    };
    if let Some(m) = &movie {
        if movie::MovieFormat::of(m)? == movie::MovieFormat::Mp4 && movie::find_ffmpeg().is_none() {
            return Err(movie::no_ffmpeg_error(m));
        }
    }
    let renderer = Renderer::new(run, opts.view, opts.width, opts.height)?;
    let run = &renderer.run;

    if !opts.snapshots.is_empty() {
        let dir = opts.run_dir.join("render");
        std::fs::create_dir_all(&dir)?;
        let last = *run.frame_times.last().unwrap();
        for &t in &opts.snapshots {
            let i = run.frame_at_or_before(t).ok_or_else(|| {
                invalid(format!(
                    "--snapshot {t}: before the first frame (t = {} s)",
                    run.frame_times[0]
                ))
            })?;
            if t > last + 1e-9 {
                report.notes.push(format!(
                    "--snapshot {t}: the run ends at t = {last} s; drawing its last frame"
                ));
            }
            let path = snapshot_path_in_view(&opts.run_dir, t, opts.view);
            movie::write_png(&renderer.frame(i)?, &path)?;
            report.written.push(path);
        }
    }

    if let Some(path) = movie {
        if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent)?;
        }
        let s = &renderer.scene;
        let mut w = movie::MovieWriter::create(&path, s.width, s.height, opts.fps)?;
        for i in 0..run.trajectory.len() {
            w.push(&renderer.frame(i)?)?;
        }
        report.movie_frames = w.finish()?;
        report.written.push(path);
    }
    Ok(report)
}

/// `RUN_DIR/render/snapshot_t{T}.png` (the side view).
pub fn snapshot_path(run_dir: &Path, t: f64) -> PathBuf {
    snapshot_path_in_view(run_dir, t, View::Side)
}

/// `RUN_DIR/render/snapshot_t{T}.png` for the side view, `snapshot_t{T}_{view}.png` for the
/// others, so snapshots of one time in several views do not overwrite each other.
pub fn snapshot_path_in_view(run_dir: &Path, t: f64, view: View) -> PathBuf {
    let suffix = match view {
        View::Side => String::new(),
        other => format!("_{}", other.name()),
    };
    run_dir
        .join("render")
        .join(format!("snapshot_t{}{suffix}.png", time_tag(t)))
}
