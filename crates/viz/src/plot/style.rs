//! The look of every plot: colours (the paper's anterograde green and retrograde plum, one
//! consistent palette per swept parameter), sizes, the embedded font.
//!
//! Palettes are keyed by the parameter's *value*, not by its position in a figure, so that the
//! same density (or stiffness, chain length, rate) has the same colour in every figure:
//! densities 0.3 / 0.6 / 0.9 φmax light to dark blue, k_b,mito 10⁻²¹ / 10⁻²⁰ / 10⁻¹⁹ N·m² light
//! to dark orange, N_chain 1…5 a five-step viridis, fission rates reds and fusion rates blues
//! (log scale 0.01…100 s⁻¹, rate 0 black).

use plotters::style::{FontStyle, RGBColor};
use std::sync::Once;

/// Anterograde mitochondria (green), the same as the snapshots'.
pub const ANTEROGRADE: RGBColor = RGBColor(0x3a, 0x9a, 0x4a);
/// Retrograde mitochondria (plum), the same as the snapshots'.
pub const RETROGRADE: RGBColor = RGBColor(0x8e, 0x45, 0x85);
/// Text, axes.
pub const INK: RGBColor = RGBColor(0x22, 0x22, 0x22);
/// Reference lines (v0, rate 0), unrelieved cells.
pub const GREY: RGBColor = RGBColor(0x88, 0x88, 0x88);

/// Size of one panel in pixels (PNG); a figure of r × c panels is c·W × r·H.
pub const PANEL_W: u32 = 640;
/// Height of one panel in pixels.
pub const PANEL_H: u32 = 480;
/// Opacity of the ±1 std bands.
pub const BAND_ALPHA: f64 = 0.22;
/// The font family every text uses (DejaVu Sans, embedded).
pub const FONT: &str = "sans-serif";

/// Registers the embedded DejaVu Sans with plotters (once; every plot calls this).
pub fn register_fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        for style in [FontStyle::Normal, FontStyle::Bold, FontStyle::Italic] {
            plotters::style::register_font(FONT, style, crate::font::DEJAVU_SANS)
                .unwrap_or_else(|_| panic!("the embedded DejaVu Sans parses"));
        }
    });
}

fn lerp(a: RGBColor, b: RGBColor, t: f64) -> RGBColor {
    let t = t.clamp(0.0, 1.0);
    let m = |x: u8, y: u8| (x as f64 + (y as f64 - x as f64) * t).round() as u8;
    RGBColor(m(a.0, b.0), m(a.1, b.1), m(a.2, b.2))
}

/// Piecewise-linear colour map through `stops` at `t` ∈ [0, 1].
pub fn ramp(stops: &[RGBColor], t: f64) -> RGBColor {
    let t = t.clamp(0.0, 1.0) * (stops.len() - 1) as f64;
    let i = (t.floor() as usize).min(stops.len() - 2);
    lerp(stops[i], stops[i + 1], t - i as f64)
}

const VIRIDIS: [RGBColor; 5] = [
    RGBColor(0x44, 0x01, 0x54),
    RGBColor(0x3b, 0x52, 0x8b),
    RGBColor(0x21, 0x91, 0x8c),
    RGBColor(0x5e, 0xc9, 0x62),
    RGBColor(0xfd, 0xe7, 0x25),
];

/// The heat-map colour map (viridis) at `t` ∈ [0, 1].
pub fn heat(t: f64) -> RGBColor {
    ramp(&VIRIDIS, t)
}

/// Density φ/φmax: 0.3 light blue, 0.6 mid blue, 0.9 dark navy (linear between).
pub fn density_color(phi: f64) -> RGBColor {
    let stops = [
        RGBColor(0x6b, 0xae, 0xd6),
        RGBColor(0x21, 0x71, 0xb5),
        RGBColor(0x08, 0x25, 0x5c),
    ];
    ramp(&stops, (phi - 0.3) / 0.6)
}

/// Bending rigidity k_b,mito [N·m²]: 10⁻²¹ light orange … 10⁻¹⁹ dark brown-red (log scale).
pub fn stiffness_color(kb: f64) -> RGBColor {
    let stops = [
        RGBColor(0xfd, 0xae, 0x6b),
        RGBColor(0xe6, 0x55, 0x0d),
        RGBColor(0x7f, 0x27, 0x04),
    ];
    ramp(&stops, (kb.max(1e-30).log10() + 21.0) / 2.0)
}

/// Chain length N_chain 1…5: viridis (1 dark purple, 5 yellow-green; 5 not the palest yellow).
pub fn chain_color(n: f64) -> RGBColor {
    ramp(&VIRIDIS[..4], (n - 1.0) / 4.0)
}

fn rate_t(k: f64) -> f64 {
    (k.log10() + 2.0) / 4.0
}

/// Fission rate [1/s]: 0 black, 0.01 … 100 light to dark red (log scale).
pub fn fission_color(k: f64) -> RGBColor {
    if k <= 0.0 {
        return INK;
    }
    let stops = [
        RGBColor(0xfc, 0xae, 0x91),
        RGBColor(0xef, 0x3b, 0x2c),
        RGBColor(0x67, 0x00, 0x0d),
    ];
    ramp(&stops, rate_t(k))
}

/// Fusion rate [1/s]: 0 black, 0.01 … 100 light to dark blue-green (log scale).
pub fn fusion_color(k: f64) -> RGBColor {
    if k <= 0.0 {
        return INK;
    }
    let stops = [
        RGBColor(0x99, 0xd8, 0xc9),
        RGBColor(0x2c, 0xa2, 0x5f),
        RGBColor(0x00, 0x44, 0x1b),
    ];
    ramp(&stops, rate_t(k))
}

/// A categorical colour for anything else (the i-th of a list).
pub fn categorical(i: usize) -> RGBColor {
    const C: [RGBColor; 8] = [
        RGBColor(0x1f, 0x77, 0xb4),
        RGBColor(0xff, 0x7f, 0x0e),
        RGBColor(0x2c, 0xa0, 0x2c),
        RGBColor(0xd6, 0x27, 0x28),
        RGBColor(0x94, 0x67, 0xbd),
        RGBColor(0x8c, 0x56, 0x4b),
        RGBColor(0xe3, 0x77, 0xc2),
        RGBColor(0x7f, 0x7f, 0x7f),
    ];
    C[i % C.len()]
}

/// A number in its shortest readable form for labels (`0.3`, `1e-19`, `10`).
/// Ink that reads on `fill`: white on dark colours, [`INK`] on light ones (relative luminance).
pub fn ink_on(fill: RGBColor) -> RGBColor {
    let RGBColor(r, g, b) = fill;
    let lum = 0.2126 * r as f64 + 0.7152 * g as f64 + 0.0722 * b as f64;
    if lum < 140.0 {
        RGBColor(0xff, 0xff, 0xff)
    } else {
        INK
    }
}

pub fn num(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    let a = x.abs();
    if !(1e-3..1e4).contains(&a) {
        let e = a.log10().floor() as i32;
        let m = x / 10f64.powi(e);
        if (m - m.round()).abs() < 1e-9 && m.round().abs() == 1.0 {
            return format!("{}1e{e}", if x < 0.0 { "-" } else { "" });
        }
        return format!("{m:.2}e{e}");
    }
    let s = format!("{x:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}
