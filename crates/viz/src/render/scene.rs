//! One picture of a run: orthographic camera, membrane layers, depth-sorted shaded beads and
//! bonds, time stamp, 1 µm scale bar and legend. Everything is drawn with tiny-skia on the CPU.
//!
//! Drawing order: the membrane's back half (triangles whose centroid lies behind the axis as
//! seen by the camera) into a layer of opaque, flat-shaded tan triangles composited
//! translucently, then the back actin rings (dark tan), then beads and bonds sorted far to near,
//! then the front half: omitted in the side view (clipped, so the beads stay visible), a faint
//! translucent layer in the oblique view; the front actin rings translucent. In the section view
//! the whole membrane is behind the beads. Without a membrane the axon outline (its radius R(x):
//! R0 on the cylinder, the pearls or the swelling of `axon.shape`) is drawn as thin lines.
//!
//! Deterministic: the output depends only on the inputs (sorts are total, ties broken by index).

use super::data::{BeadFrame, MembraneMesh};
use crate::font;
use tiny_skia::{
    Color, FillRule, GradientStop, LineCap, Paint, PathBuilder, Pixmap, PixmapPaint, Point,
    RadialGradient, Rect, SpreadMode, Stroke, Transform,
};

/// Anterograde beads (green).
pub const ANTEROGRADE: [u8; 3] = [0x3a, 0x9a, 0x4a];
/// Retrograde beads (plum).
pub const RETROGRADE: [u8; 3] = [0x8e, 0x45, 0x85];
/// Membrane (tan).
pub const MEMBRANE_TAN: [u8; 3] = [0xd2, 0xb4, 0x8c];
/// Actin rings (dark tan).
pub const ACTIN_TAN: [u8; 3] = [0x8b, 0x6b, 0x3d];
const TEXT: [u8; 4] = [0x22, 0x22, 0x22, 0xff];

type V3 = [f64; 3];

fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn normalize(a: V3) -> V3 {
    let n = dot(a, a).sqrt();
    if n > 0.0 {
        [a[0] / n, a[1] / n, a[2] / n]
    } else {
        a
    }
}

/// Camera direction.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    /// Looking along −z: x to the right, y up.
    Side,
    /// Seen from 30° above and 25° towards +x (orthographic).
    Oblique,
    /// Looking down the axis (x into the screen): z to the right, y up.
    Section,
}

impl View {
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "side" => Some(View::Side),
            "oblique" => Some(View::Oblique),
            "section" => Some(View::Section),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            View::Side => "side",
            View::Oblique => "oblique",
            View::Section => "section",
        }
    }

    /// Default picture size (pixels).
    pub fn default_size(self) -> (u32, u32) {
        match self {
            View::Side => (960, 400),
            View::Oblique => (960, 540),
            View::Section => (600, 600),
        }
    }

    /// Unit vectors `(right, up, toward)` (toward the viewer), right-handed.
    fn basis(self) -> (V3, V3, V3) {
        let toward = match self {
            View::Side => [0.0, 0.0, 1.0],
            View::Oblique => {
                let (el, az) = (30f64.to_radians(), 25f64.to_radians());
                [az.sin() * el.cos(), el.sin(), az.cos() * el.cos()]
            }
            View::Section => [-1.0, 0.0, 0.0],
        };
        let right = normalize(cross([0.0, 1.0, 0.0], toward));
        let up = cross(toward, right);
        (right, up, toward)
    }
}

/// The region to frame: a cylinder about the x axis (µm).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    pub x_min: f64,
    pub x_max: f64,
    pub radius: f64,
}

/// What to draw besides beads and membrane.
#[derive(Clone, Debug, PartialEq)]
pub struct Overlay {
    /// e.g. `t = 5.0 s`.
    pub time_label: String,
    /// Draw the axon outline through these points (x, R(x)) along the axon, in µm, ascending
    /// in x (runs without membrane frames).
    pub outline: Option<Vec<[f64; 2]>>,
}

/// A camera fitted to a picture size and a region.
#[derive(Clone, Debug)]
pub struct Scene {
    pub view: View,
    pub width: u32,
    pub height: u32,
    /// Pixels per µm.
    pub scale: f64,
    right: V3,
    up: V3,
    toward: V3,
    /// Pixel of the world origin.
    origin: (f64, f64),
    font_px: f32,
}

impl Scene {
    /// Fits `bounds` into the picture, leaving bands for the time stamp (top) and the scale bar
    /// and legend (bottom).
    pub fn fit(view: View, width: u32, height: u32, bounds: Bounds) -> Scene {
        let (right, up, toward) = view.basis();
        let font_px = (height.min(width) as f32 / 20.0).clamp(11.0, 40.0);
        let mut umin = f64::INFINITY;
        let mut umax = f64::NEG_INFINITY;
        let mut vmin = f64::INFINITY;
        let mut vmax = f64::NEG_INFINITY;
        for x in [bounds.x_min, bounds.x_max] {
            for k in 0..72 {
                let th = k as f64 * std::f64::consts::TAU / 72.0;
                let p = [x, bounds.radius * th.cos(), bounds.radius * th.sin()];
                let (u, v) = (dot(p, right), dot(p, up));
                umin = umin.min(u);
                umax = umax.max(u);
                vmin = vmin.min(v);
                vmax = vmax.max(v);
            }
        }
        let margin = font_px as f64;
        let top = 2.0 * font_px as f64;
        let bottom = 2.6 * font_px as f64;
        let aw = (width as f64 - 2.0 * margin).max(1.0);
        let ah = (height as f64 - top - bottom).max(1.0);
        let scale = (aw / (umax - umin).max(1e-6)).min(ah / (vmax - vmin).max(1e-6));
        let cx = margin + 0.5 * aw - scale * 0.5 * (umin + umax);
        let cy = top + 0.5 * ah + scale * 0.5 * (vmin + vmax);
        Scene {
            view,
            width,
            height,
            scale,
            right,
            up,
            toward,
            origin: (cx, cy),
            font_px,
        }
    }

    /// Pixel position and depth (larger = nearer the viewer) of a point (µm).
    pub fn project(&self, p: V3) -> (f32, f32, f64) {
        let u = dot(p, self.right);
        let v = dot(p, self.up);
        (
            (self.origin.0 + self.scale * u) as f32,
            (self.origin.1 - self.scale * v) as f32,
            dot(p, self.toward),
        )
    }

    /// Whether a point on the membrane lies on the half nearer the viewer (by its radial
    /// direction from the axis). Always false in the section view.
    fn is_front(&self, p: V3) -> bool {
        self.view != View::Section && dot([0.0, p[1], p[2]], self.toward) > 0.0
    }

    /// Draws one picture.
    pub fn draw(
        &self,
        beads: &BeadFrame,
        membrane: Option<&MembraneMesh>,
        overlay: &Overlay,
    ) -> Pixmap {
        let mut pm = Pixmap::new(self.width, self.height).expect("nonzero picture size");
        pm.fill(Color::WHITE);
        let line_px = (0.012 * self.scale).clamp(1.0, 3.5) as f32;

        let mut front_tris = Vec::new();
        let mut front_lines = Vec::new();
        if let Some(m) = membrane {
            let (mut back_tris, mut back_lines) = (Vec::new(), Vec::new());
            for (k, t) in m.triangles.iter().enumerate() {
                let c = centroid(&m.points, t);
                if self.is_front(c) {
                    front_tris.push(k);
                } else {
                    back_tris.push(k);
                }
            }
            for (k, l) in m.lines.iter().enumerate() {
                let (a, b) = (m.points[l[0] as usize], m.points[l[1] as usize]);
                let mid = [
                    0.5 * (a[0] + b[0]),
                    0.5 * (a[1] + b[1]),
                    0.5 * (a[2] + b[2]),
                ];
                if self.is_front(mid) {
                    front_lines.push(k);
                } else {
                    back_lines.push(k);
                }
            }
            let back_opacity = if self.view == View::Section {
                0.45
            } else {
                0.6
            };
            self.membrane_layer(&mut pm, m, &back_tris, back_opacity);
            self.actin(&mut pm, m, &back_lines, 255, line_px);
        } else if let Some(profile) = &overlay.outline {
            self.outline(&mut pm, profile, line_px);
        }

        self.beads(&mut pm, beads);

        if let Some(m) = membrane {
            match self.view {
                View::Side => self.actin(&mut pm, m, &front_lines, 110, line_px),
                View::Oblique => {
                    self.membrane_layer(&mut pm, m, &front_tris, 0.12);
                    self.actin(&mut pm, m, &front_lines, 140, line_px);
                }
                View::Section => {}
            }
        }
        self.overlays(&mut pm, &overlay.time_label);
        pm
    }

    /// Flat-shaded tan triangles, far to near, into an opaque layer composited at `opacity`
    /// (a layer, so that the seams between translucent triangles do not show).
    fn membrane_layer(&self, pm: &mut Pixmap, m: &MembraneMesh, tris: &[usize], opacity: f32) {
        if tris.is_empty() {
            return;
        }
        let mut layer = Pixmap::new(self.width, self.height).expect("nonzero picture size");
        let light = normalize([
            0.8 * self.toward[0] + 0.5 * self.up[0] - 0.3 * self.right[0],
            0.8 * self.toward[1] + 0.5 * self.up[1] - 0.3 * self.right[1],
            0.8 * self.toward[2] + 0.5 * self.up[2] - 0.3 * self.right[2],
        ]);
        let mut order: Vec<(f64, usize)> = tris
            .iter()
            .map(|&k| (dot(centroid(&m.points, &m.triangles[k]), self.toward), k))
            .collect();
        order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let mut paint = Paint {
            anti_alias: false,
            ..Paint::default()
        };
        for (_, k) in order {
            let t = m.triangles[k];
            let [p0, p1, p2] = t.map(|i| m.points[i as usize]);
            let mut n = normalize(cross(sub(p1, p0), sub(p2, p0)));
            if dot(n, self.toward) < 0.0 {
                n = [-n[0], -n[1], -n[2]];
            }
            let shade = 0.68 + 0.32 * dot(n, light).max(0.0);
            let c = MEMBRANE_TAN.map(|v| (v as f64 * shade).round().min(255.0) as u8);
            paint.set_color_rgba8(c[0], c[1], c[2], 255);
            let mut pb = PathBuilder::new();
            for (j, p) in [p0, p1, p2].into_iter().enumerate() {
                let (x, y, _) = self.project(p);
                if j == 0 {
                    pb.move_to(x, y);
                } else {
                    pb.line_to(x, y);
                }
            }
            pb.close();
            if let Some(path) = pb.finish() {
                layer.fill_path(
                    &path,
                    &paint,
                    FillRule::Winding,
                    Transform::identity(),
                    None,
                );
            }
        }
        pm.draw_pixmap(
            0,
            0,
            layer.as_ref(),
            &PixmapPaint {
                opacity,
                ..PixmapPaint::default()
            },
            Transform::identity(),
            None,
        );
    }

    fn actin(&self, pm: &mut Pixmap, m: &MembraneMesh, lines: &[usize], alpha: u8, w: f32) {
        if lines.is_empty() {
            return;
        }
        let mut pb = PathBuilder::new();
        for &k in lines {
            let l = m.lines[k];
            let (x0, y0, _) = self.project(m.points[l[0] as usize]);
            let (x1, y1, _) = self.project(m.points[l[1] as usize]);
            pb.move_to(x0, y0);
            pb.line_to(x1, y1);
        }
        if let Some(path) = pb.finish() {
            let mut paint = Paint::default();
            paint.set_color_rgba8(ACTIN_TAN[0], ACTIN_TAN[1], ACTIN_TAN[2], alpha);
            paint.anti_alias = true;
            let stroke = Stroke {
                width: w,
                line_cap: LineCap::Round,
                ..Stroke::default()
            };
            pm.stroke_path(&path, &paint, &stroke, Transform::identity(), None);
        }
    }

    /// The rest axon through the points (x, R(x)) of `profile`: its two silhouette lines, plus
    /// the end rings except in the side view (where they would be vertical bars), and in the
    /// section view the rings of the narrowest and widest radius too.
    fn outline(&self, pm: &mut Pixmap, profile: &[[f64; 2]], w: f32) {
        let mut pb = PathBuilder::new();
        let (ty, tz) = (self.toward[1], self.toward[2]);
        if ty.abs() + tz.abs() > 1e-9 {
            let th = (-ty).atan2(tz);
            for th in [th, th + std::f64::consts::PI] {
                for (k, &[x, r]) in profile.iter().enumerate() {
                    let (px, py, _) = self.project([x, r * th.cos(), r * th.sin()]);
                    if k == 0 {
                        pb.move_to(px, py);
                    } else {
                        pb.line_to(px, py);
                    }
                }
            }
        }
        if self.view != View::Side && !profile.is_empty() {
            let mut rings = vec![profile[0], profile[profile.len() - 1]];
            if self.view == View::Section {
                let by_r = |a: &&[f64; 2], b: &&[f64; 2]| a[1].total_cmp(&b[1]);
                rings.extend(profile.iter().min_by(by_r).copied());
                rings.extend(profile.iter().max_by(by_r).copied());
            }
            for [x, r0] in rings {
                for k in 0..=96 {
                    let th = k as f64 * std::f64::consts::TAU / 96.0;
                    let (px, py, _) = self.project([x, r0 * th.cos(), r0 * th.sin()]);
                    if k == 0 {
                        pb.move_to(px, py);
                    } else {
                        pb.line_to(px, py);
                    }
                }
            }
        }
        if let Some(path) = pb.finish() {
            let mut paint = Paint::default();
            paint.set_color_rgba8(ACTIN_TAN[0], ACTIN_TAN[1], ACTIN_TAN[2], 200);
            paint.anti_alias = true;
            let stroke = Stroke {
                width: w,
                ..Stroke::default()
            };
            pm.stroke_path(&path, &paint, &stroke, Transform::identity(), None);
        }
    }

    /// Beads as radially shaded discs and bonds as sticks, sorted far to near; a bond is drawn
    /// right after the nearer of its two beads.
    fn beads(&self, pm: &mut Pixmap, f: &BeadFrame) {
        let proj: Vec<(f32, f32, f64)> = f
            .positions
            .iter()
            .map(|p| self.project([p[0] as f64, p[1] as f64, p[2] as f64]))
            .collect();
        // (depth, kind: 0 bead / 1 bond, index)
        let mut items: Vec<(f64, u8, usize)> = Vec::with_capacity(proj.len() + f.bonds.len());
        items.extend(proj.iter().enumerate().map(|(i, p)| (p.2, 0u8, i)));
        items.extend(
            f.bonds
                .iter()
                .enumerate()
                .map(|(k, b)| (proj[b[0] as usize].2.max(proj[b[1] as usize].2), 1u8, k)),
        );
        items.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
        let colour = |i: usize| {
            if f.typeid.get(i).copied().unwrap_or(0) == 1 {
                RETROGRADE
            } else {
                ANTEROGRADE
            }
        };
        for (_, kind, k) in items {
            if kind == 0 {
                let (x, y, _) = proj[k];
                let r = 0.5 * f.diameter.get(k).copied().unwrap_or(0.25) * self.scale as f32;
                self.bead(pm, x, y, r.max(0.5), colour(k));
            } else {
                let [a, b] = f.bonds[k];
                let (pa, pb_) = (proj[a as usize], proj[b as usize]);
                let r =
                    0.5 * f.diameter.get(a as usize).copied().unwrap_or(0.25) * self.scale as f32;
                let c = mix(colour(a as usize), [0, 0, 0], 0.5);
                let mut pb = PathBuilder::new();
                pb.move_to(pa.0, pa.1);
                pb.line_to(pb_.0, pb_.1);
                if let Some(path) = pb.finish() {
                    let mut paint = Paint::default();
                    paint.set_color_rgba8(c[0], c[1], c[2], 235);
                    paint.anti_alias = true;
                    let stroke = Stroke {
                        width: (0.28 * r).max(1.0),
                        line_cap: LineCap::Round,
                        ..Stroke::default()
                    };
                    pm.stroke_path(&path, &paint, &stroke, Transform::identity(), None);
                }
            }
        }
    }

    fn bead(&self, pm: &mut Pixmap, x: f32, y: f32, r: f32, base: [u8; 3]) {
        let Some(path) = PathBuilder::from_circle(x, y, r) else {
            return;
        };
        let c = |v: [u8; 3]| Color::from_rgba8(v[0], v[1], v[2], 255);
        let stops = vec![
            GradientStop::new(0.0, c(mix(base, [255, 255, 255], 0.55))),
            GradientStop::new(0.3, c(base)),
            GradientStop::new(0.65, c(base)),
            GradientStop::new(1.0, c(mix(base, [0, 0, 0], 0.45))),
        ];
        let focal = Point::from_xy(x - 0.35 * r, y - 0.35 * r);
        let shader = RadialGradient::new(
            focal,
            0.0,
            Point::from_xy(x, y),
            r,
            stops,
            SpreadMode::Pad,
            Transform::identity(),
        );
        let mut paint = Paint::default();
        match shader {
            Some(s) => paint.shader = s,
            None => paint.set_color(c(base)),
        }
        paint.anti_alias = true;
        pm.fill_path(
            &path,
            &paint,
            FillRule::Winding,
            Transform::identity(),
            None,
        );
    }

    /// Time stamp (top left), 1 µm scale bar (bottom left), legend (bottom right).
    fn overlays(&self, pm: &mut Pixmap, time_label: &str) {
        let px = self.font_px;
        let margin = px;
        let cap = font::cap_height(px);
        font::draw_text(pm, time_label, margin, margin + cap, px, TEXT);

        let bar = self.scale as f32; // 1 µm
        let bar_h = (0.28 * px).max(2.0);
        let base = self.height as f32 - margin;
        if let Some(rect) = Rect::from_xywh(margin, base - bar_h, bar, bar_h) {
            let mut paint = Paint::default();
            paint.set_color_rgba8(TEXT[0], TEXT[1], TEXT[2], 255);
            pm.fill_rect(rect, &paint, Transform::identity(), None);
        }
        font::draw_text(pm, "1 µm", margin + bar + 0.5 * px, base, px, TEXT);

        // legend, right-aligned
        let small = 0.85 * px;
        let r = 0.36 * px;
        let gap = 0.4 * px;
        let entries = [("anterograde", ANTEROGRADE), ("retrograde", RETROGRADE)];
        let total: f32 = entries
            .iter()
            .map(|(s, _)| 2.0 * r + 0.3 * px + font::text_width(s, small) + gap)
            .sum::<f32>()
            - gap;
        let bar_end = margin + bar + 0.5 * px + font::text_width("1 µm", px);
        let mut x = self.width as f32 - margin - total;
        let mut base = base;
        if x < bar_end + px {
            // no room beside the scale bar (narrow picture): top right, beside the time stamp
            base = margin + cap;
        }
        let cy = base - 0.5 * font::cap_height(small);
        for (label, col) in entries {
            self.bead(pm, x + r, cy, r, col);
            x += 2.0 * r + 0.3 * px;
            x += font::draw_text(pm, label, x, base, small, TEXT);
            x += gap;
        }
    }
}

fn centroid(points: &[V3], t: &[u32; 3]) -> V3 {
    let [a, b, c] = t.map(|i| points[i as usize]);
    [
        (a[0] + b[0] + c[0]) / 3.0,
        (a[1] + b[1] + c[1]) / 3.0,
        (a[2] + b[2] + c[2]) / 3.0,
    ]
}

/// `a` moved a fraction `w` towards `b`.
fn mix(a: [u8; 3], b: [u8; 3], w: f64) -> [u8; 3] {
    [0, 1, 2].map(|k| (a[k] as f64 + w * (b[k] as f64 - a[k] as f64)).round() as u8)
}
