//! Kymographs of a run: position along the axon (x, µm, 0 at the anterograde entrance) against
//! time (s, running down as in experimental kymographs), anterograde green, retrograde plum,
//! with scale bars; for a deformable axon a second panel with the dilation ρ/R(x) − 1 of each
//! actin period (`radius_profile.csv`) as a heat map over the same x and t; for a pearled or
//! swollen axon (`axon.shape`) a thin strip above the panels with the axon's outline ±R(x),
//! aligned with their x axis. And the
//! distributions of the tracks' runs and pauses (`tracks.csv`, [`axonjam_analysis::tracks`]).
//!
//! Two styles: *lines*, one polyline per mitochondrion through the mean x of its beads at each
//! trajectory frame (frames thinned to at most [`MAX_LINE_FRAMES`] in the window); and
//! *density*, the mitochondria counted per `bin_um` × `bin_s` cell and averaged over the
//! frames in it, each cell mixing green and plum by the share of each direction and darker the
//! more mitochondria it holds. `auto` draws lines up to [`MAX_LINES`] mitochondria in the
//! window, density above.
//!
//! The data the picture is drawn from ([`Kymograph`]: the lines' points, the density cells,
//! the pixel mapping [`Layout::pixel`]) is built first and drawn second, so that tests check
//! the data.

use super::chart::{Bar, BarGroup, BarPanel, Figure, Panel};
use super::style::{self, ANTEROGRADE, FONT, INK, RETROGRADE};
use super::PlotError;
use crate::render::data::RunData;
use axonjam_analysis::tracks::{all_metrics, read_rows};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Most frames a line is drawn through (the frames of a longer window are thinned evenly).
pub const MAX_LINE_FRAMES: usize = 1500;
/// Most mitochondria drawn as lines by the `auto` style; more are drawn as a density.
pub const MAX_LINES: usize = 400;

/// The mitochondria of one trajectory frame: (chain id, anterograde, mean x of its beads, µm).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrameChains {
    pub t_s: f64,
    pub chains: Vec<(u32, bool, f64)>,
}

/// One mitochondrion's line: (x µm, t s) at each frame it is present in, in time order.
#[derive(Clone, Debug, PartialEq)]
pub struct KymoLine {
    pub id: u32,
    pub anterograde: bool,
    pub points: Vec<(f64, f64)>,
}

/// Mitochondria per cell, averaged over the frames of each time bin.
#[derive(Clone, Debug, PartialEq)]
pub struct Density {
    pub bin_um: f64,
    pub bin_s: f64,
    pub nx: usize,
    pub nt: usize,
    /// `antero[it * nx + ix]`: anterograde mitochondria in the cell.
    pub antero: Vec<f64>,
    pub retro: Vec<f64>,
}

/// The dilation heat map: ρ/R(x) − 1 per actin period (x) and sample (t).
#[derive(Clone, Debug, PartialEq)]
pub struct Dilation {
    /// Centres of the x bins (µm) and their width.
    pub x_um: Vec<f64>,
    pub dx_um: f64,
    /// Sample times (s) and the interval between them.
    pub t_s: Vec<f64>,
    pub dt_s: f64,
    /// `values[it][ix]`.
    pub values: Vec<Vec<f64>>,
}

/// Which picture of the mitochondria.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Style {
    Auto,
    Lines,
    Density,
}

/// Everything a kymograph is drawn from.
#[derive(Clone, Debug, PartialEq)]
pub struct Kymograph {
    pub title: String,
    pub length_um: f64,
    pub t0: f64,
    pub t1: f64,
    /// Drawn when `density` is None.
    pub lines: Vec<KymoLine>,
    pub density: Option<Density>,
    pub dilation: Option<Dilation>,
    /// The radius profile (x µm from the entrance, R(x) µm) of a shaped axon, drawn as a strip
    /// above the panels; `None` for the cylinder.
    pub profile: Option<Vec<(f64, f64)>>,
}

/// Lines through the frames: one per chain id, in order of first appearance.
pub fn lines(frames: &[FrameChains]) -> Vec<KymoLine> {
    let mut order: Vec<u32> = Vec::new();
    let mut by_id: BTreeMap<u32, KymoLine> = BTreeMap::new();
    for f in frames {
        for &(id, antero, x) in &f.chains {
            by_id
                .entry(id)
                .or_insert_with(|| {
                    order.push(id);
                    KymoLine {
                        id,
                        anterograde: antero,
                        points: Vec::new(),
                    }
                })
                .points
                .push((x, f.t_s));
        }
    }
    order
        .into_iter()
        .filter_map(|id| by_id.remove(&id))
        .collect()
}

/// The density of `frames` in cells of `bin_um` × `bin_s` over [0, L] × [t0, t1].
pub fn density(
    frames: &[FrameChains],
    length_um: f64,
    t0: f64,
    t1: f64,
    bin_um: f64,
    bin_s: f64,
) -> Density {
    let nx = ((length_um / bin_um).ceil() as usize).max(1);
    let nt = (((t1 - t0) / bin_s).ceil() as usize).max(1);
    let mut antero = vec![0.0; nx * nt];
    let mut retro = vec![0.0; nx * nt];
    let mut frames_in = vec![0usize; nt];
    let it_of = |t: f64| (((t - t0) / bin_s).floor().max(0.0) as usize).min(nt - 1);
    for f in frames {
        let it = it_of(f.t_s);
        frames_in[it] += 1;
        for &(_, a, x) in &f.chains {
            let ix = ((x / bin_um).floor().max(0.0) as usize).min(nx - 1);
            if a {
                antero[it * nx + ix] += 1.0;
            } else {
                retro[it * nx + ix] += 1.0;
            }
        }
    }
    for it in 0..nt {
        let k = frames_in[it].max(1) as f64;
        for ix in 0..nx {
            antero[it * nx + ix] /= k;
            retro[it * nx + ix] /= k;
        }
    }
    Density {
        bin_um,
        bin_s,
        nx,
        nt,
        antero,
        retro,
    }
}

/// The dilation heat map from `radius_profile.csv` rows (t s, x µm, mean dilation; see
/// [`read_profile`]).
pub fn dilation(rows: &[(f64, f64, f64)], t0: f64, t1: f64) -> Option<Dilation> {
    let mut ts: Vec<f64> = Vec::new();
    let mut xs: Vec<f64> = Vec::new();
    for &(t, x, _) in rows {
        if t < t0 - 1e-9 || t > t1 + 1e-9 {
            continue;
        }
        if !ts.iter().any(|&u| (u - t).abs() < 1e-9) {
            ts.push(t);
        }
        if !xs.iter().any(|&u| (u - x).abs() < 1e-9) {
            xs.push(x);
        }
    }
    if ts.is_empty() || xs.is_empty() {
        return None;
    }
    ts.sort_by(f64::total_cmp);
    xs.sort_by(f64::total_cmp);
    let mut values = vec![vec![f64::NAN; xs.len()]; ts.len()];
    for &(t, x, r) in rows {
        let (Some(it), Some(ix)) = (
            ts.iter().position(|&u| (u - t).abs() < 1e-9),
            xs.iter().position(|&u| (u - x).abs() < 1e-9),
        ) else {
            continue;
        };
        values[it][ix] = r;
    }
    let step = |v: &[f64]| {
        if v.len() > 1 {
            (v[v.len() - 1] - v[0]) / (v.len() - 1) as f64
        } else {
            1.0
        }
    };
    Some(Dilation {
        dx_um: step(&xs),
        dt_s: step(&ts),
        x_um: xs,
        t_s: ts,
        values,
    })
}

/// Options of [`from_run`].
#[derive(Clone, Copy, Debug)]
pub struct Options {
    pub from_s: Option<f64>,
    pub to_s: Option<f64>,
    /// Density cells: x bin (µm); the time bin is the window over 400.
    pub bin_um: Option<f64>,
    pub style: Style,
}

/// The kymograph of a run directory (trajectory.gsd; radius_profile.csv for a deformable axon).
pub fn from_run(dir: &Path, opt: Options) -> Result<Kymograph, PlotError> {
    let data = RunData::open(dir).map_err(|e| PlotError::new(e.to_string()))?;
    let err = |e: std::io::Error| PlotError::new(e.to_string());
    let times = &data.frame_times;
    if times.is_empty() {
        return Err(PlotError::new(format!(
            "{}: the trajectory has no frames",
            dir.display()
        )));
    }
    let t_first = times[0];
    let t_last = *times.last().unwrap_or(&t_first);
    let t0 = opt.from_s.unwrap_or(t_first).max(t_first);
    let t1 = opt.to_s.unwrap_or(t_last).min(t_last);
    if t1 <= t0 {
        return Err(PlotError::new(format!(
            "--from {t0} --to {t1}: an empty window (the trajectory spans {t_first} to {t_last} s)"
        )));
    }
    let idx: Vec<usize> = (0..times.len())
        .filter(|&i| times[i] >= t0 - 1e-9 && times[i] <= t1 + 1e-9)
        .collect();
    let half = 0.5 * data.length_um;
    let mut frames = Vec::with_capacity(idx.len());
    for &i in &idx {
        let f = data.trajectory.frame(i, data.dt_s).map_err(err)?;
        if f.chain_id.len() != f.positions.len() {
            return Err(PlotError::new(format!(
                "{}: frame {i} has no log/particles/chain_id",
                dir.display()
            )));
        }
        let mut sums: BTreeMap<u32, (bool, f64, usize)> = BTreeMap::new();
        for (k, p) in f.positions.iter().enumerate() {
            let e = sums
                .entry(f.chain_id[k])
                .or_insert((f.typeid[k] == 0, 0.0, 0));
            e.1 += p[0] as f64 + half;
            e.2 += 1;
        }
        frames.push(FrameChains {
            t_s: f.time_s,
            chains: sums
                .into_iter()
                .map(|(id, (a, s, n))| (id, a, s / n as f64))
                .collect(),
        });
    }
    let n_lines = {
        let mut ids: Vec<u32> = frames
            .iter()
            .flat_map(|f| f.chains.iter().map(|c| c.0))
            .collect();
        ids.sort_unstable();
        ids.dedup();
        ids.len()
    };
    let use_density = match opt.style {
        Style::Density => true,
        Style::Lines => false,
        Style::Auto => n_lines > MAX_LINES || opt.bin_um.is_some(),
    };
    let name = dir
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    let (lines_, density_, how) = if use_density {
        let bin_um = opt.bin_um.unwrap_or(data.length_um / 120.0);
        let bin_s = (t1 - t0) / 300.0;
        (
            Vec::new(),
            Some(density(&frames, data.length_um, t0, t1, bin_um, bin_s)),
            format!("mitochondria per {} µm × {} s", short(bin_um), short(bin_s)),
        )
    } else {
        let stride = idx.len().div_ceil(MAX_LINE_FRAMES).max(1);
        let kept: Vec<FrameChains> = frames
            .iter()
            .enumerate()
            .filter(|(k, _)| k % stride == 0 || *k + 1 == frames.len())
            .map(|(_, f)| f.clone())
            .collect();
        let every = if stride > 1 {
            format!(", one frame in {stride}")
        } else {
            String::new()
        };
        (
            lines(&kept),
            None,
            format!("a line per mitochondrion through its beads' mean x{every}"),
        )
    };
    let profile = dir.join("radius_profile.csv");
    let dilation_ = if profile.is_file() {
        let rows = read_profile(&profile, data.radius_um)?;
        dilation(&rows, t0, t1)
    } else {
        None
    };
    let profile = (data.shape != axonjam_core::model::AxonShape::Cylinder).then(|| {
        data.outline_points(PROFILE_POINTS)
            .into_iter()
            .map(|[x, r]| (x + half, r))
            .collect()
    });
    Ok(Kymograph {
        title: format!("{name}: {how}"),
        length_um: data.length_um,
        t0,
        t1,
        lines: lines_,
        density: density_,
        dilation: dilation_,
        profile,
    })
}

/// The rows of `radius_profile.csv` as (t s, x µm, mean dilation): its `mean_dilation` column
/// (ρ over each node's rest radius R(x), − 1), or in a file without it the mean radius over
/// `r0_um`, − 1.
pub fn read_profile(path: &Path, r0_um: f64) -> Result<Vec<(f64, f64, f64)>, PlotError> {
    let mut r = csv::Reader::from_path(path)
        .map_err(|e| PlotError::new(format!("{}: {e}", path.display())))?;
    let column = r
        .headers()
        .map_err(|e| PlotError::new(format!("{}: {e}", path.display())))?
        .iter()
        .position(|h| h == "mean_dilation");
    let mut out = Vec::new();
    for rec in r.records() {
        let rec = rec.map_err(|e| PlotError::new(format!("{}: {e}", path.display())))?;
        let num = |i: usize| -> Result<f64, PlotError> {
            rec.get(i).and_then(|s| s.parse().ok()).ok_or_else(|| {
                PlotError::new(format!("{}: a row without column {i}", path.display()))
            })
        };
        let d = match column {
            Some(i) => num(i)?,
            None => num(2)? / r0_um - 1.0,
        };
        out.push((num(0)?, num(1)?, d));
    }
    Ok(out)
}

fn short(x: f64) -> String {
    let s = format!("{x:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// A "nice" step (1, 2 or 5 × 10^k) near `x`.
pub fn nice(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return 1.0;
    }
    let p = 10f64.powf(x.log10().floor());
    let m = x / p;
    let k = if m < 1.5 {
        1.0
    } else if m < 3.5 {
        2.0
    } else if m < 7.5 {
        5.0
    } else {
        10.0
    };
    k * p
}

/// The pixel frame of one panel: x from 0 to L across, t from t0 (top) to t1 (bottom).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Layout {
    pub left: f64,
    pub top: f64,
    pub width: f64,
    pub height: f64,
    pub length_um: f64,
    pub t0: f64,
    pub t1: f64,
}

impl Layout {
    /// Pixel of (x µm, t s).
    pub fn pixel(&self, x_um: f64, t_s: f64) -> (f64, f64) {
        (
            self.left + x_um / self.length_um * self.width,
            self.top + (t_s - self.t0) / (self.t1 - self.t0) * self.height,
        )
    }
}

/// Panel size (pixels).
const PW: f64 = 760.0;
const PH: f64 = 820.0;
const LEFT: f64 = 80.0;
const TOP: f64 = 70.0;
const RIGHT: f64 = 110.0;
const BOTTOM: f64 = 70.0;
/// Height of the radius strip of a shaped axon, and the gap below it.
const STRIP: f64 = 56.0;
const STRIP_GAP: f64 = 12.0;
/// Points of the radius profile along the axon.
const PROFILE_POINTS: usize = 241;

impl Kymograph {
    /// The layouts of the panels (the kymograph, then the dilation if any) and the image size.
    pub fn layouts(&self) -> (Vec<Layout>, (u32, u32)) {
        let n = 1 + usize::from(self.dilation.is_some());
        let cell = LEFT + PW + RIGHT;
        let strip = if self.profile.is_some() {
            STRIP + STRIP_GAP
        } else {
            0.0
        };
        let l = (0..n)
            .map(|k| Layout {
                left: k as f64 * cell + LEFT,
                top: TOP + strip,
                width: PW,
                height: PH,
                length_um: self.length_um,
                t0: self.t0,
                t1: self.t1,
            })
            .collect();
        (
            l,
            ((n as f64 * cell) as u32, (TOP + strip + PH + BOTTOM) as u32),
        )
    }

    /// The radius strip of a shaped axon above the panel `l`: per profile point its pixel x
    /// (that of the panel at the same x) and the pixel y of +R(x) and −R(x), the widest radius
    /// filling the strip; `None` for the cylinder.
    pub fn profile_pixels(&self, l: &Layout) -> Option<Vec<(f64, f64, f64)>> {
        let profile = self.profile.as_ref()?;
        let widest = profile.iter().map(|p| p.1).fold(0.0, f64::max);
        let (mid, half) = (TOP + 0.5 * STRIP, 0.5 * STRIP / widest.max(1e-12));
        Some(
            profile
                .iter()
                .map(|&(x, r)| (l.pixel(x, l.t0).0, mid - r * half, mid + r * half))
                .collect(),
        )
    }

    /// Writes the kymograph to `out` (PNG or SVG by its extension).
    pub fn save(&self, out: &Path) -> Result<(), PlotError> {
        style::register_fonts();
        let (_, (w, h)) = self.layouts();
        let ext = out
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        let bytes = match ext.as_str() {
            "png" => {
                let mut buf = vec![255u8; (w * h * 3) as usize];
                {
                    let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
                    self.draw(&root)?;
                    root.present().map_err(pe)?;
                }
                png_bytes(&buf, w, h)?
            }
            "svg" => {
                let mut text = String::new();
                {
                    let root = SVGBackend::with_string(&mut text, (w, h)).into_drawing_area();
                    self.draw(&root)?;
                    root.present().map_err(pe)?;
                }
                text.into_bytes()
            }
            _ => {
                return Err(PlotError::new(format!(
                    "--out {}: the file must end in .png or .svg",
                    out.display()
                )))
            }
        };
        std::fs::write(out, bytes).map_err(|e| PlotError::new(format!("{}: {e}", out.display())))
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        root.fill(&WHITE).map_err(pe)?;
        let (layouts, _) = self.layouts();
        let l = layouts[0];
        let font = |size: u32| (FONT, size).into_font().color(&INK);
        root.draw(&Text::new(self.title.clone(), (10, 12), font(17)))
            .map_err(pe)?;
        // legend
        for (k, (name, c)) in [("anterograde", ANTEROGRADE), ("retrograde", RETROGRADE)]
            .into_iter()
            .enumerate()
        {
            let x = (l.left + k as f64 * 150.0) as i32;
            let y = (TOP - 26.0) as i32;
            root.draw(&Rectangle::new([(x, y), (x + 22, y + 6)], c.filled()))
                .map_err(pe)?;
            root.draw(&Text::new(name, (x + 28, y - 6), font(15)))
                .map_err(pe)?;
        }
        if let Some(d) = &self.density {
            draw_density(root, &l, d)?;
        } else {
            // thinner strokes once lines crowd (beyond 100 mitochondria)
            let stroke = if self.lines.len() > 100 { 1 } else { 2 };
            for line in &self.lines {
                let c = if line.anterograde {
                    ANTEROGRADE
                } else {
                    RETROGRADE
                };
                let pts: Vec<(i32, i32)> = line
                    .points
                    .iter()
                    .map(|&(x, t)| {
                        let (px, py) = l.pixel(x, t);
                        (px.round() as i32, py.round() as i32)
                    })
                    .collect();
                if pts.len() == 1 {
                    root.draw(&Circle::new(pts[0], 1, c.filled())).map_err(pe)?;
                } else {
                    root.draw(&PathElement::new(pts, c.stroke_width(stroke)))
                        .map_err(pe)?;
                }
            }
        }
        axes(root, &l, "x along the axon (µm)")?;
        scale_bars(root, &l)?;
        if let (Some(d), Some(l2)) = (&self.dilation, layouts.get(1)) {
            draw_dilation(root, l2, d)?;
            axes(root, l2, "x along the axon (µm)")?;
        }
        for panel in &layouts {
            self.draw_profile(root, panel)?;
        }
        Ok(())
    }

    /// The radius strip above panel `l`: the axon's outline ±R(x), filled tan, with the range
    /// of R written beside it.
    fn draw_profile<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        l: &Layout,
    ) -> Result<(), PlotError> {
        let (Some(px), Some(profile)) = (self.profile_pixels(l), &self.profile) else {
            return Ok(());
        };
        let mut outline: Vec<(i32, i32)> = px.iter().map(|&(x, top, _)| ipt((x, top))).collect();
        outline.extend(px.iter().rev().map(|&(x, _, bottom)| ipt((x, bottom))));
        let [r, g, b] = crate::render::scene::MEMBRANE_TAN;
        let tan = RGBColor(r, g, b);
        root.draw(&Polygon::new(outline.clone(), tan.filled()))
            .map_err(pe)?;
        outline.push(outline[0]);
        root.draw(&PathElement::new(outline, INK.stroke_width(1)))
            .map_err(pe)?;
        let (lo, hi) = profile.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), p| {
            (lo.min(p.1), hi.max(p.1))
        });
        let small = (FONT, 13)
            .into_font()
            .color(&INK)
            .pos(Pos::new(HPos::Left, VPos::Center));
        root.draw(&Text::new(
            format!("R(x): {} to {} µm", short(lo), short(hi)),
            ((l.left + l.width + 8.0) as i32, (TOP + 0.5 * STRIP) as i32),
            small,
        ))
        .map_err(pe)?;
        Ok(())
    }
}

fn pe<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::new(format!("drawing: {e}"))
}

fn png_bytes(rgb: &[u8], w: u32, h: u32) -> Result<Vec<u8>, PlotError> {
    let mut pixmap = tiny_skia::Pixmap::new(w, h)
        .ok_or_else(|| PlotError::new(format!("bad figure size {w}×{h}")))?;
    for (px, c) in pixmap
        .data_mut()
        .chunks_exact_mut(4)
        .zip(rgb.chunks_exact(3))
    {
        px.copy_from_slice(&[c[0], c[1], c[2], 255]);
    }
    pixmap
        .encode_png()
        .map_err(|e| PlotError::new(e.to_string()))
}

fn ipt(p: (f64, f64)) -> (i32, i32) {
    (p.0.round() as i32, p.1.round() as i32)
}

/// The pixel rectangle of the data cell [x0, x1] × [t0, t1], widened to whole pixels so that
/// neighbouring cells leave no gap.
fn cell(l: &Layout, x0: f64, x1: f64, t0: f64, t1: f64) -> [(i32, i32); 2] {
    let (a, b) = l.pixel(x0, t0);
    let (c, d) = l.pixel(x1, t1);
    [
        (a.floor() as i32, b.floor() as i32),
        (c.ceil() as i32, d.ceil() as i32),
    ]
}

/// The frame, x ticks at the bottom, t ticks on the left ("t (s)", growing downwards).
fn axes<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    l: &Layout,
    x_label: &str,
) -> Result<(), PlotError> {
    let ink = INK.stroke_width(1);
    let (x0, y0) = (l.left as i32, l.top as i32);
    let (x1, y1) = ((l.left + l.width) as i32, (l.top + l.height) as i32);
    root.draw(&PathElement::new(
        vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)],
        ink,
    ))
    .map_err(pe)?;
    let small = |h: HPos, v: VPos| (FONT, 14).into_font().color(&INK).pos(Pos::new(h, v));
    let dx = nice(l.length_um / 6.0);
    let mut x = 0.0;
    while x <= l.length_um + 1e-9 {
        let (px, _) = l.pixel(x, l.t1);
        let px = px.round() as i32;
        root.draw(&PathElement::new(vec![(px, y1), (px, y1 + 5)], ink))
            .map_err(pe)?;
        root.draw(&Text::new(
            short(x),
            (px, y1 + 8),
            small(HPos::Center, VPos::Top),
        ))
        .map_err(pe)?;
        x += dx;
    }
    root.draw(&Text::new(
        x_label.to_string(),
        ((x0 + x1) / 2, y1 + 30),
        small(HPos::Center, VPos::Top),
    ))
    .map_err(pe)?;
    let dt = nice((l.t1 - l.t0) / 8.0);
    let mut t = (l.t0 / dt).ceil() * dt;
    while t <= l.t1 + 1e-9 {
        let (_, py) = l.pixel(0.0, t);
        let py = py.round() as i32;
        root.draw(&PathElement::new(vec![(x0 - 5, py), (x0, py)], ink))
            .map_err(pe)?;
        root.draw(&Text::new(
            short(t),
            (x0 - 8, py),
            small(HPos::Right, VPos::Center),
        ))
        .map_err(pe)?;
        t += dt;
    }
    root.draw(&Text::new(
        "t (s)",
        (x0 - 8, y0 - 8),
        small(HPos::Right, VPos::Bottom),
    ))
    .map_err(pe)?;
    Ok(())
}

/// The scale bars' lengths: (µm, s), about a fifth of the axon and a sixth of the window.
pub fn scale_bar_lengths(l: &Layout) -> (f64, f64) {
    (nice(l.length_um / 5.0), nice((l.t1 - l.t0) / 6.0))
}

/// A vertical s bar in the margin right of the plot's lower corner and a horizontal µm bar
/// under the plot's right end, clear of the data.
fn scale_bars<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    l: &Layout,
) -> Result<(), PlotError> {
    let (um, s) = scale_bar_lengths(l);
    let w = um / l.length_um * l.width;
    let h = s / (l.t1 - l.t0) * l.height;
    let x = l.left + l.width + 22.0;
    let bottom = l.top + l.height;
    let bar = INK.stroke_width(4);
    root.draw(&PathElement::new(
        vec![ipt((x, bottom)), ipt((x, bottom - h))],
        bar,
    ))
    .map_err(pe)?;
    let right = l.left + l.width;
    root.draw(&PathElement::new(
        vec![ipt((right - w, bottom + 42.0)), ipt((right, bottom + 42.0))],
        bar,
    ))
    .map_err(pe)?;
    let f = |h: HPos, v: VPos| (FONT, 15).into_font().color(&INK).pos(Pos::new(h, v));
    root.draw(&Text::new(
        format!("{} s", short(s)),
        ipt((x + 8.0, bottom - h / 2.0)),
        f(HPos::Left, VPos::Center),
    ))
    .map_err(pe)?;
    root.draw(&Text::new(
        format!("{} µm", short(um)),
        ipt((right + 8.0, bottom + 42.0)),
        f(HPos::Left, VPos::Center),
    ))
    .map_err(pe)?;
    Ok(())
}

/// The colour of a density cell: green/plum by the share of each direction, from white at
/// none to the full colour at `cap` mitochondria (square-root scale).
pub fn density_color(a: f64, r: f64, cap: f64) -> RGBColor {
    let n = a + r;
    if n <= 0.0 {
        return WHITE;
    }
    let f = a / n;
    let mix = |x: u8, y: u8| f * x as f64 + (1.0 - f) * y as f64;
    let k = (n / cap).sqrt().min(1.0);
    let c = |base: f64| (255.0 + (base - 255.0) * k).round().clamp(0.0, 255.0) as u8;
    RGBColor(
        c(mix(ANTEROGRADE.0, RETROGRADE.0)),
        c(mix(ANTEROGRADE.1, RETROGRADE.1)),
        c(mix(ANTEROGRADE.2, RETROGRADE.2)),
    )
}

fn draw_density<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    l: &Layout,
    d: &Density,
) -> Result<(), PlotError> {
    let mut all: Vec<f64> = (0..d.antero.len())
        .map(|i| d.antero[i] + d.retro[i])
        .filter(|&n| n > 0.0)
        .collect();
    all.sort_by(f64::total_cmp);
    let cap = all
        .get(((all.len() as f64) * 0.98) as usize)
        .or(all.last())
        .copied()
        .unwrap_or(1.0);
    for it in 0..d.nt {
        for ix in 0..d.nx {
            let i = it * d.nx + ix;
            if d.antero[i] + d.retro[i] <= 0.0 {
                continue;
            }
            let x0 = ix as f64 * d.bin_um;
            let x1 = ((ix + 1) as f64 * d.bin_um).min(l.length_um);
            let t0 = l.t0 + it as f64 * d.bin_s;
            let t1 = (t0 + d.bin_s).min(l.t1);
            root.draw(&Rectangle::new(
                cell(l, x0, x1, t0, t1),
                density_color(d.antero[i], d.retro[i], cap).filled(),
            ))
            .map_err(pe)?;
        }
    }
    Ok(())
}

fn draw_dilation<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    l: &Layout,
    d: &Dilation,
) -> Result<(), PlotError> {
    let vals = d.values.iter().flatten().copied().filter(|v| v.is_finite());
    let (lo, hi) = vals.fold((0.0f64, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
    let span = if hi > lo { hi - lo } else { 1.0 };
    for (it, row) in d.values.iter().enumerate() {
        for (ix, &v) in row.iter().enumerate() {
            if !v.is_finite() {
                continue;
            }
            let x0 = (d.x_um[ix] - 0.5 * d.dx_um).max(0.0);
            let x1 = (d.x_um[ix] + 0.5 * d.dx_um).min(l.length_um);
            let t0 = (d.t_s[it] - 0.5 * d.dt_s).max(l.t0);
            let t1 = (d.t_s[it] + 0.5 * d.dt_s).min(l.t1);
            root.draw(&Rectangle::new(
                cell(l, x0, x1, t0, t1),
                style::heat((v - lo) / span).filled(),
            ))
            .map_err(pe)?;
        }
    }
    // colour bar above the panel
    let (bx, by, bw) = (l.left + l.width - 260.0, TOP - 30.0, 160.0);
    for k in 0..80 {
        let x = bx + bw * k as f64 / 80.0;
        root.draw(&Rectangle::new(
            [ipt((x, by)), ipt((x + bw / 80.0 + 1.0, by + 10.0))],
            style::heat(k as f64 / 79.0).filled(),
        ))
        .map_err(pe)?;
    }
    let f = |h: HPos| {
        (FONT, 14)
            .into_font()
            .color(&INK)
            .pos(Pos::new(h, VPos::Center))
    };
    root.draw(&Text::new(
        format!("{lo:.3}"),
        ipt((bx - 6.0, by + 5.0)),
        f(HPos::Right),
    ))
    .map_err(pe)?;
    root.draw(&Text::new(
        format!("{hi:.3}  dilation ρ/R0 − 1 per actin period"),
        ipt((bx + bw + 6.0, by + 5.0)),
        f(HPos::Left),
    ))
    .map_err(pe)?;
    Ok(())
}

/// Histogram of `values` in `bins` equal bins from 0 to a nice maximum: (bin labels, counts
/// per group).
fn histogram(groups: &[Vec<f64>], bins: usize) -> (Vec<String>, Vec<Vec<usize>>) {
    let max = groups
        .iter()
        .flatten()
        .copied()
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max);
    let w = nice(max.max(1e-9) / bins as f64);
    let n = ((max / w).floor() as usize + 1).clamp(1, 2 * bins);
    let labels = (0..n)
        .map(|k| format!("{}–{}", short(k as f64 * w), short((k + 1) as f64 * w)))
        .collect();
    let counts = groups
        .iter()
        .map(|g| {
            let mut c = vec![0usize; n];
            for &v in g.iter().filter(|v| v.is_finite()) {
                c[((v / w).floor() as usize).min(n - 1)] += 1;
            }
            c
        })
        .collect();
    (labels, counts)
}

/// The distributions of the runs and pauses of a run's `tracks.csv`: run lengths, run speeds
/// and pause durations, anterograde (runs towards +x; pauses of anterograde mitochondria) and
/// retrograde, as `<out_dir>/<name>.png` and `.svg`.
pub fn metrics_figure(
    tracks_csv: &Path,
    out_dir: &Path,
    name: &str,
) -> Result<Vec<PathBuf>, PlotError> {
    let rows = read_rows(tracks_csv).map_err(PlotError::new)?;
    let antero: std::collections::BTreeSet<u64> = rows
        .iter()
        .filter(|r| r.direction == "anterograde")
        .map(|r| r.id)
        .collect();
    let m = all_metrics(&rows);
    let mut len = [Vec::new(), Vec::new()];
    let mut speed = [Vec::new(), Vec::new()];
    let mut pause = [Vec::new(), Vec::new()];
    for (id, t) in &m {
        for r in &t.runs {
            let k = usize::from(r.sign < 0);
            len[k].push(r.length_um);
            speed[k].push(r.speed_um_per_s());
        }
        let k = usize::from(!antero.contains(id));
        pause[k].extend(t.pauses_s.iter().copied());
    }
    let panel = |title: &str, x: &str, g: &[Vec<f64>; 2]| {
        let (cats, counts) = histogram(g, 10);
        Panel::Bar(BarPanel {
            title: format!("{title} ({} + {})", g[0].len(), g[1].len()),
            x_label: x.to_string(),
            y_label: "count".to_string(),
            categories: cats,
            groups: [("anterograde", ANTEROGRADE), ("retrograde", RETROGRADE)]
                .iter()
                .zip(&counts)
                .map(|(&(label, color), c)| BarGroup {
                    label: label.to_string(),
                    color,
                    bars: c
                        .iter()
                        .map(|&n| {
                            Some(Bar {
                                mean: n as f64,
                                std: 0.0,
                                note: None,
                                color: None,
                            })
                        })
                        .collect(),
                })
                .collect(),
            missing: String::new(),
        })
    };
    let fig = Figure {
        name: name.to_string(),
        cols: 3,
        panels: vec![
            panel("Run lengths", "run length (µm)", &len),
            panel("Run speeds", "run speed (µm/s)", &speed),
            panel("Pause durations", "pause (s)", &pause),
        ],
    };
    fig.save(out_dir)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frames(xs: &[(f64, f64)]) -> Vec<FrameChains> {
        xs.iter()
            .map(|&(t, x)| FrameChains {
                t_s: t,
                chains: vec![(7, true, x)],
            })
            .collect()
    }

    /// One bead at 0.5 µm/s for 2 s, then paused 1 s: its line has slope dx/dt = 0.5 µm/s,
    /// then a vertical segment (x constant while t grows, i.e. straight down on the page).
    #[test]
    fn constant_speed_draws_a_straight_line_and_a_pause_a_vertical_one() {
        let mut pts = Vec::new();
        for k in 0..=30 {
            let t = 0.1 * k as f64;
            let x = 1.0 + 0.5 * t.min(2.0);
            pts.push((t, x));
        }
        let ls = lines(&frames(&pts));
        assert_eq!(ls.len(), 1);
        let p = &ls[0].points;
        assert_eq!(p.len(), 31);
        let layout = Layout {
            left: 80.0,
            top: 70.0,
            width: 760.0,
            height: 820.0,
            length_um: 4.0,
            t0: 0.0,
            t1: 3.0,
        };
        let px: Vec<(f64, f64)> = p.iter().map(|&(x, t)| layout.pixel(x, t)).collect();
        // straight: every point of the moving part on the line through its ends
        let slope_px = (px[20].0 - px[0].0) / (px[20].1 - px[0].1);
        for q in &px[1..20] {
            let s = (q.0 - px[0].0) / (q.1 - px[0].1);
            assert!((s - slope_px).abs() < 1e-9);
        }
        // the slope in data units: 0.5 µm per s (pixels: 760/4 per µm, 820/3 per s)
        let um_per_s = slope_px * (4.0 / 760.0) / (3.0 / 820.0);
        assert!((um_per_s - 0.5).abs() < 1e-9, "{um_per_s}");
        // the pause: x constant, t going down the page
        for w in px[20..].windows(2) {
            assert!((w[1].0 - w[0].0).abs() < 1e-9 && w[1].1 > w[0].1);
        }
        // time runs down: t0 at the top, t1 at the bottom; x = 0 at the left
        assert_eq!(layout.pixel(0.0, 0.0), (80.0, 70.0));
        assert_eq!(layout.pixel(4.0, 3.0), (840.0, 890.0));
    }

    /// Two mitochondria, each its own line in its own direction; ids that appear later start
    /// later lines.
    #[test]
    fn one_line_per_mitochondrion() {
        let f = vec![
            FrameChains {
                t_s: 0.0,
                chains: vec![(1, true, 0.5), (2, false, 3.0)],
            },
            FrameChains {
                t_s: 0.1,
                chains: vec![(2, false, 2.95), (3, true, 0.1)],
            },
        ];
        let ls = lines(&f);
        assert_eq!(ls.iter().map(|l| l.id).collect::<Vec<_>>(), [1, 2, 3]);
        assert!(!ls[1].anterograde);
        assert_eq!(ls[1].points, [(3.0, 0.0), (2.95, 0.1)]);
        assert_eq!(ls[2].points, [(0.1, 0.1)]);
    }

    /// The density counts mitochondria per cell averaged over the frames of the time bin.
    #[test]
    fn density_cells_average_over_frames() {
        let f = frames(&[(0.0, 0.1), (0.1, 0.3), (0.2, 1.5), (0.3, 1.7)]);
        let d = density(&f, 2.0, 0.0, 0.4, 1.0, 0.2);
        assert_eq!((d.nx, d.nt), (2, 2));
        assert_eq!(d.antero, [1.0, 0.0, 0.0, 1.0]);
        assert!(d.retro.iter().all(|&r| r == 0.0));
        assert_eq!(density_color(0.0, 0.0, 1.0), WHITE);
        assert_eq!(density_color(1.0, 0.0, 1.0), ANTEROGRADE);
        assert_eq!(density_color(0.0, 2.0, 1.0), RETROGRADE);
    }

    /// Dilation from radius_profile.csv: its mean_dilation column, or ρ/R0 − 1 in a file
    /// without it, on the (t, x) grid.
    #[test]
    fn dilation_grid_from_the_profile() {
        let dir = std::env::temp_dir().join(format!("axonjam-profile-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (old, new) = (dir.join("old.csv"), dir.join("new.csv"));
        std::fs::write(
            &old,
            "t_s,x_um,mean_radius_um,max_radius_um\n0,0.5,0.5,0.5\n0,1.5,0.55,0.6\n\
             0.5,0.5,0.6,0.6\n0.5,1.5,0.5,0.5\n",
        )
        .unwrap();
        // A pearled axon: the radii differ from R0 where the dilation is 0.
        std::fs::write(
            &new,
            "t_s,x_um,mean_radius_um,max_radius_um,mean_dilation,max_dilation\n\
             0,0.5,0.65,0.65,0,0\n0,1.5,0.4,0.5,0.1,0.2\n0.5,0.5,0.8,0.8,0.2,0.3\n\
             0.5,1.5,0.4,0.4,0,0\n",
        )
        .unwrap();
        let (a, b) = (
            read_profile(&old, 0.5).unwrap(),
            read_profile(&new, 0.5).unwrap(),
        );
        std::fs::remove_dir_all(&dir).unwrap();
        for (x, y) in a.iter().zip(&b) {
            assert!((x.2 - y.2).abs() < 1e-12, "{x:?} {y:?}");
        }
        let rows = b;
        let d = dilation(&rows, 0.0, 1.0).unwrap();
        assert_eq!(d.x_um, [0.5, 1.5]);
        assert_eq!(d.t_s, [0.0, 0.5]);
        assert!((d.values[0][1] - 0.1).abs() < 1e-12 && (d.values[1][0] - 0.2).abs() < 1e-12);
        assert_eq!((d.dx_um, d.dt_s), (1.0, 0.5));
    }

    /// The radius strip of a pearled axon lies above the panel, its points at the panel's
    /// pixel x of the same x, the widest radius filling it and the necks narrowest; none for the
    /// cylinder, whose panel keeps its place.
    #[test]
    fn the_radius_strip_follows_r_of_x_above_the_panel() {
        let shape = axonjam_core::model::AxonShape::Pearled {
            amplitude: 0.3,
            wavelength: 3.8,
        };
        let profile: Vec<(f64, f64)> = (0..=76)
            .map(|k| {
                let x = 0.05 * k as f64;
                (x, 0.5 * shape.factor_at(2.0 * x))
            })
            .collect();
        let mut k = Kymograph {
            title: String::new(),
            length_um: 3.8,
            t0: 0.0,
            t1: 30.0,
            lines: Vec::new(),
            density: None,
            dilation: None,
            profile: None,
        };
        let (plain, (_, h0)) = k.layouts();
        assert!(k.profile_pixels(&plain[0]).is_none());
        k.profile = Some(profile.clone());
        let (ls, (_, h1)) = k.layouts();
        let l = ls[0];
        assert_eq!(l.top, plain[0].top + STRIP + STRIP_GAP);
        assert_eq!(h1 as f64, h0 as f64 + STRIP + STRIP_GAP);
        let px = k.profile_pixels(&l).unwrap();
        let widest = profile.iter().map(|p| p.1).fold(0.0, f64::max);
        assert!(widest > 0.64);
        for (&(x, r), &(p, top, bottom)) in profile.iter().zip(&px) {
            assert!((p - l.pixel(x, 0.0).0).abs() < 1e-9);
            assert!(top >= TOP - 1e-9 && bottom <= TOP + STRIP + 1e-9 && bottom < l.top);
            assert!(((bottom - top) - STRIP * r / widest).abs() < 1e-9, "{x}");
        }
        // A crest at x = 0.475 µm (between points 9 and 10, 0.05 µm apart) is wider than the
        // ends, a neck at 1.425 µm (between 28 and 29) narrower.
        let width = |i: usize| px[i].2 - px[i].1;
        assert!(width(9) > 1.25 * width(0) && width(28) < 0.75 * width(0));
    }

    #[test]
    fn nice_steps_and_scale_bars() {
        assert_eq!(nice(0.76), 1.0);
        assert_eq!(nice(3.0), 2.0);
        assert_eq!(nice(6.0), 5.0);
        assert_eq!(nice(40.0), 50.0);
        let l = Layout {
            left: 0.0,
            top: 0.0,
            width: 1.0,
            height: 1.0,
            length_um: 3.8,
            t0: 0.0,
            t1: 30.0,
        };
        assert_eq!(scale_bar_lengths(&l), (1.0, 5.0));
    }
}
