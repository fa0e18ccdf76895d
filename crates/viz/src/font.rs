//! Text for pictures: DejaVu Sans (embedded, `assets/fonts/DejaVuSans.ttf`, licence beside it)
//! rasterised with `fontdue`, blended into a `tiny_skia::Pixmap`.
//!
//! Horizontal text only, no kerning or shaping (labels such as `t = 5.0 s`, `1 µm`); the
//! result depends only on the text, size and position (deterministic).

use std::sync::OnceLock;
use tiny_skia::Pixmap;

/// The embedded font file.
pub const DEJAVU_SANS: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");

/// The embedded font, parsed once.
pub fn font() -> &'static fontdue::Font {
    static FONT: OnceLock<fontdue::Font> = OnceLock::new();
    FONT.get_or_init(|| {
        fontdue::Font::from_bytes(DEJAVU_SANS, fontdue::FontSettings::default())
            .expect("the embedded DejaVu Sans parses")
    })
}

/// Advance width of `text` at `px` pixels per em.
pub fn text_width(text: &str, px: f32) -> f32 {
    let f = font();
    text.chars().map(|c| f.metrics(c, px).advance_width).sum()
}

/// Height of capitals and digits above the baseline (about 0.73 em for DejaVu Sans).
pub fn cap_height(px: f32) -> f32 {
    let m = font().metrics('0', px);
    (m.height as i32 + m.ymin) as f32
}

/// Draws `text` with its left end at `x` and its baseline at `baseline`, in `rgba` (straight,
/// not premultiplied), blending over what is there. Returns the advance width.
pub fn draw_text(
    pixmap: &mut Pixmap,
    text: &str,
    x: f32,
    baseline: f32,
    px: f32,
    rgba: [u8; 4],
) -> f32 {
    let f = font();
    let mut pen = x;
    for c in text.chars() {
        let (m, cov) = f.rasterize(c, px);
        let left = pen.round() as i32 + m.xmin;
        let top = baseline.round() as i32 - (m.height as i32 + m.ymin);
        blend_coverage(pixmap, left, top, m.width, m.height, &cov, rgba);
        pen += m.advance_width;
    }
    pen - x
}

/// Blends a coverage bitmap (`w × h`, row-major, top row first) with its top-left at
/// `(left, top)`, clipped to the pixmap.
fn blend_coverage(
    pixmap: &mut Pixmap,
    left: i32,
    top: i32,
    w: usize,
    h: usize,
    cov: &[u8],
    rgba: [u8; 4],
) {
    let (pw, ph) = (pixmap.width() as i32, pixmap.height() as i32);
    let data = pixmap.data_mut();
    for row in 0..h as i32 {
        let y = top + row;
        if y < 0 || y >= ph {
            continue;
        }
        for col in 0..w as i32 {
            let x = left + col;
            if x < 0 || x >= pw {
                continue;
            }
            let c = cov[(row * w as i32 + col) as usize] as u32;
            let a = c * rgba[3] as u32 / 255; // source alpha, 0..=255
            if a == 0 {
                continue;
            }
            let i = 4 * (y * pw + x) as usize;
            // premultiplied source-over
            for k in 0..3 {
                let src = rgba[k] as u32 * a / 255;
                let dst = data[i + k] as u32;
                data[i + k] = (src + dst * (255 - a) / 255).min(255) as u8;
            }
            let da = data[i + 3] as u32;
            data[i + 3] = (a + da * (255 - a) / 255).min(255) as u8;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_dark_pixels_and_measures() {
        let mut p = Pixmap::new(80, 30).unwrap();
        p.fill(tiny_skia::Color::WHITE);
        let w = draw_text(&mut p, "t = 5.0 s", 2.0, 22.0, 16.0, [0, 0, 0, 255]);
        assert!((w - text_width("t = 5.0 s", 16.0)).abs() < 1e-3);
        assert!(w > 40.0 && w < 80.0, "{w}");
        let dark = p.data().chunks(4).filter(|c| c[0] < 100).count();
        assert!(dark > 30, "{dark}");
        assert!(font().lookup_glyph_index('µ') != 0);
        assert!(cap_height(16.0) > 9.0);
    }
}
