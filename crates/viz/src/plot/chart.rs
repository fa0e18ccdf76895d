//! Figures as data (panels of curves with ±1 std bands, grouped bars with error bars, heat maps)
//! and one renderer that draws them on any plotters backend: PNG (bitmap, encoded by tiny-skia)
//! and SVG from the same description.

use super::style::{self, FONT, GREY, INK, PANEL_H, PANEL_W};
use super::PlotError;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    /// A line; with a std, a shaded ±1 std band under it.
    Line,
    /// Markers with ±1 std error bars.
    Points,
    /// A dashed line (no band).
    Dashed,
}

/// One curve.
#[derive(Clone, Debug)]
pub struct Series {
    pub label: String,
    pub color: RGBColor,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub std: Option<Vec<f64>>,
    pub kind: Kind,
}

/// A vertical or horizontal dashed reference line.
#[derive(Clone, Debug)]
pub struct RefLine {
    pub at: f64,
    pub color: RGBColor,
}

/// Curves against a continuous x.
#[derive(Clone, Debug, Default)]
pub struct LinePanel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    /// Dashed vertical lines (relief times, times of minimum order), in their curve's colour.
    pub vlines: Vec<RefLine>,
    /// Dotted horizontal lines (thresholds, the rate-0 reference).
    pub hlines: Vec<RefLine>,
    /// Fixed y range (else from the data, bands included).
    pub y_range: Option<(f64, f64)>,
    /// A note written in the lower left corner of the plot (e.g. the fitted parameters).
    pub note: Option<String>,
}

/// One bar: mean ± std, with an optional note above it (e.g. `7/10` relieved).
#[derive(Clone, Debug)]
pub struct Bar {
    pub mean: f64,
    pub std: f64,
    pub note: Option<String>,
    /// Colour of this bar (else its group's).
    pub color: Option<RGBColor>,
}

/// One series of bars (one colour), a value per category (None: no bar, marked `n.r.`).
#[derive(Clone, Debug)]
pub struct BarGroup {
    pub label: String,
    pub color: RGBColor,
    pub bars: Vec<Option<Bar>>,
}

/// Grouped bars over categories.
#[derive(Clone, Debug, Default)]
pub struct BarPanel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub categories: Vec<String>,
    pub groups: Vec<BarGroup>,
    /// What a missing bar means (written in its place), e.g. `n.r.` (never relieved).
    pub missing: String,
}

/// A heat map over two categorical axes with a colour bar.
#[derive(Clone, Debug, Default)]
pub struct HeatPanel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub x_categories: Vec<String>,
    pub y_categories: Vec<String>,
    /// `cells[iy][ix]`; None: no value (drawn grey and marked `missing`).
    pub cells: Vec<Vec<Option<f64>>>,
    /// Text in each cell under the value (e.g. `7/10` relieved); empty for none.
    pub notes: Vec<Vec<String>>,
    pub missing: String,
    pub bar_label: String,
}

/// A table of categorical cells (e.g. verdicts): each cell a short label on its category's
/// colour, rows labelled on the left, columns on top, a legend of the categories below. Its
/// figure is sized to the table ([`GridPanel::size`]), not to the panel grid.
#[derive(Clone, Debug, Default)]
pub struct GridPanel {
    pub title: String,
    pub columns: Vec<String>,
    pub rows: Vec<String>,
    /// `cells[row][column]`: an index into `legend`.
    pub cells: Vec<Vec<usize>>,
    /// The categories: (label, colour).
    pub legend: Vec<(String, RGBColor)>,
}

impl GridPanel {
    const LABEL_W: u32 = 340;
    const CELL_W: u32 = 104;
    const CELL_H: u32 = 26;
    const TOP: u32 = 96;
    const BOTTOM: u32 = 64;

    /// Pixels: the row labels and one cell per column across; the title, column labels, rows
    /// and legend down.
    pub fn size(&self) -> (u32, u32) {
        (
            Self::LABEL_W + Self::CELL_W * self.columns.len().max(1) as u32 + 20,
            Self::TOP + Self::CELL_H * self.rows.len().max(1) as u32 + Self::BOTTOM,
        )
    }
}

#[derive(Clone, Debug)]
pub enum Panel {
    Line(LinePanel),
    Bar(BarPanel),
    Heat(HeatPanel),
    Grid(GridPanel),
}

/// A figure: panels on a grid of `cols` columns, saved as `<name>.png` and `<name>.svg`.
#[derive(Clone, Debug)]
pub struct Figure {
    pub name: String,
    pub panels: Vec<Panel>,
    pub cols: usize,
}

impl Figure {
    pub fn single(name: &str, panel: Panel) -> Figure {
        Figure {
            name: name.into(),
            panels: vec![panel],
            cols: 1,
        }
    }

    pub fn rows(&self) -> usize {
        self.panels.len().div_ceil(self.cols.max(1))
    }

    /// Size in pixels: cols·640 × rows·480 (a figure of one grid panel: the grid's own size).
    pub fn size(&self) -> (u32, u32) {
        if let [Panel::Grid(g)] = &self.panels[..] {
            return g.size();
        }
        (
            self.cols.max(1) as u32 * PANEL_W,
            self.rows().max(1) as u32 * PANEL_H,
        )
    }

    /// Writes `<out_dir>/<name>.png` and `.svg`; returns both paths.
    pub fn save(&self, out_dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
        style::register_fonts();
        std::fs::create_dir_all(out_dir)
            .map_err(|e| PlotError::new(format!("{}: {e}", out_dir.display())))?;
        let (w, h) = self.size();
        let png = out_dir.join(format!("{}.png", self.name));
        let svg = out_dir.join(format!("{}.svg", self.name));
        let mut buf = vec![255u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            draw_figure(&root, self)?;
            root.present().map_err(pe)?;
        }
        let mut pixmap = tiny_skia::Pixmap::new(w, h)
            .ok_or_else(|| PlotError::new(format!("bad figure size {w}×{h}")))?;
        for (px, rgb) in pixmap
            .data_mut()
            .chunks_exact_mut(4)
            .zip(buf.chunks_exact(3))
        {
            px.copy_from_slice(&[rgb[0], rgb[1], rgb[2], 255]);
        }
        let bytes = pixmap
            .encode_png()
            .map_err(|e| PlotError::new(e.to_string()))?;
        write_atomic(&png, &bytes)?;
        let mut text = String::new();
        {
            let root = SVGBackend::with_string(&mut text, (w, h)).into_drawing_area();
            draw_figure(&root, self)?;
            root.present().map_err(pe)?;
        }
        write_atomic(&svg, text.as_bytes())?;
        Ok(vec![png, svg])
    }
}

fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), PlotError> {
    let part = path.with_extension(format!(
        "{}.part",
        path.extension().and_then(|e| e.to_str()).unwrap_or("")
    ));
    std::fs::write(&part, bytes)
        .and_then(|_| std::fs::rename(&part, path))
        .map_err(|e| PlotError::new(format!("{}: {e}", path.display())))
}

fn pe<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::new(format!("drawing: {e}"))
}

fn draw_figure<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &Figure,
) -> Result<(), PlotError> {
    root.fill(&WHITE).map_err(pe)?;
    let areas = root.split_evenly((fig.rows().max(1), fig.cols.max(1)));
    for (panel, area) in fig.panels.iter().zip(areas.iter()) {
        match panel {
            Panel::Line(p) => draw_line(area, p)?,
            Panel::Bar(p) => draw_bars(area, p)?,
            Panel::Heat(p) => draw_heat(area, p)?,
            Panel::Grid(p) => draw_grid(area, p)?,
        }
    }
    Ok(())
}

fn padded(lo: f64, hi: f64, frac: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 {
        let d = if lo.abs() > 1e-12 {
            0.1 * lo.abs()
        } else {
            0.5
        };
        return (lo - d, hi + d);
    }
    let d = (hi - lo) * frac;
    (lo - d, hi + d)
}

fn title_style<'a>() -> TextStyle<'a> {
    (FONT, 19).into_font().color(&INK)
}

/// The corners of the plot, fewest data points first (the legend takes the first, the note the
/// second): (position, x range, y range) in fractions of the axes.
fn corners_by_emptiness(p: &LinePanel, xr: (f64, f64), yr: (f64, f64)) -> Vec<(usize, f64, f64)> {
    let corners = [
        ((), 0.55, 1.0, 0.6, 1.0),
        ((), 0.55, 1.0, 0.0, 0.4),
        ((), 0.0, 0.45, 0.6, 1.0),
        ((), 0.0, 0.45, 0.0, 0.4),
    ];
    let mut ranked: Vec<(usize, usize)> = Vec::new();
    for (ci, &(_, x0, x1, y0, y1)) in corners.iter().enumerate() {
        let mut count = 0;
        for s in &p.series {
            for (i, (&x, &y)) in s.x.iter().zip(&s.y).enumerate() {
                let u = (x - xr.0) / (xr.1 - xr.0);
                let sd = s.std.as_ref().map_or(0.0, |v| v[i]);
                for yy in [y - sd, y, y + sd] {
                    let v = (yy - yr.0) / (yr.1 - yr.0);
                    if (x0..=x1).contains(&u) && (y0..=y1).contains(&v) {
                        count += 1;
                    }
                }
            }
        }
        for h in &p.hlines {
            let v = (h.at - yr.0) / (yr.1 - yr.0);
            if (y0..=y1).contains(&v) {
                count += 1;
            }
        }
        ranked.push((count, ci));
    }
    ranked.sort();
    ranked
        .into_iter()
        .map(|(_, ci)| {
            let (_, x0, _, y0, _) = &corners[ci];
            (ci, *x0, *y0)
        })
        .collect()
}

fn draw_line<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &LinePanel,
) -> Result<(), PlotError> {
    let xs = p.series.iter().flat_map(|s| s.x.iter().copied());
    let (xmin, xmax) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    let points = p.series.iter().any(|s| s.kind == Kind::Points);
    let (xmin, xmax) = if xmax > xmin && !points {
        (xmin, xmax)
    } else {
        padded(xmin, xmax, 0.05)
    };
    let xr = (xmin, xmax);
    let yr = p.y_range.unwrap_or_else(|| {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for s in &p.series {
            for (i, &y) in s.y.iter().enumerate() {
                let sd = s.std.as_ref().map_or(0.0, |v| v[i]);
                lo = lo.min(y - sd);
                hi = hi.max(y + sd);
            }
        }
        for h in &p.hlines {
            lo = lo.min(h.at);
            hi = hi.max(h.at);
        }
        padded(lo, hi, 0.06)
    });
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, title_style())
        .margin(14)
        .x_label_area_size(48)
        .y_label_area_size(70)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .map_err(pe)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(&p.x_label)
        .y_desc(&p.y_label)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .x_labels(7)
        .y_labels(7)
        .draw()
        .map_err(pe)?;
    // Bands first, under every line.
    for s in &p.series {
        if let (Kind::Line, Some(sd)) = (s.kind, &s.std) {
            if s.x.len() >= 2 {
                let mut poly: Vec<(f64, f64)> =
                    s.x.iter()
                        .zip(&s.y)
                        .zip(sd)
                        .map(|((&x, &y), &d)| (x, y + d))
                        .collect();
                poly.extend(
                    s.x.iter()
                        .zip(&s.y)
                        .zip(sd)
                        .rev()
                        .map(|((&x, &y), &d)| (x, y - d)),
                );
                chart
                    .draw_series(std::iter::once(Polygon::new(
                        poly,
                        s.color.mix(style::BAND_ALPHA).filled(),
                    )))
                    .map_err(pe)?;
            }
        }
    }
    for h in &p.hlines {
        chart
            .draw_series(DashedLineSeries::new(
                vec![(xr.0, h.at), (xr.1, h.at)],
                3,
                4,
                h.color.stroke_width(1),
            ))
            .map_err(pe)?;
    }
    for v in &p.vlines {
        if v.at.is_finite() && v.at >= xr.0 && v.at <= xr.1 {
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(v.at, yr.0), (v.at, yr.1)],
                    8,
                    5,
                    v.color.stroke_width(2),
                ))
                .map_err(pe)?;
        }
    }
    for s in &p.series {
        let color = s.color;
        let pts: Vec<(f64, f64)> = s.x.iter().copied().zip(s.y.iter().copied()).collect();
        let legend_line = move |(x, y): (i32, i32)| {
            PathElement::new(vec![(x, y), (x + 22, y)], color.stroke_width(3))
        };
        match s.kind {
            Kind::Line => {
                chart
                    .draw_series(LineSeries::new(pts, color.stroke_width(2)))
                    .map_err(pe)?
                    .label(&s.label)
                    .legend(legend_line);
            }
            Kind::Dashed => {
                chart
                    .draw_series(DashedLineSeries::new(pts, 8, 5, color.stroke_width(2)))
                    .map_err(pe)?
                    .label(&s.label)
                    .legend(legend_line);
            }
            Kind::Points => {
                if let Some(sd) = &s.std {
                    let cap = 0.012 * (xr.1 - xr.0);
                    for (&(x, y), &d) in pts.iter().zip(sd) {
                        if d > 0.0 {
                            let st = color.stroke_width(1);
                            chart
                                .draw_series([
                                    PathElement::new(vec![(x, y - d), (x, y + d)], st),
                                    PathElement::new(vec![(x - cap, y - d), (x + cap, y - d)], st),
                                    PathElement::new(vec![(x - cap, y + d), (x + cap, y + d)], st),
                                ])
                                .map_err(pe)?;
                        }
                    }
                }
                chart
                    .draw_series(pts.iter().map(|&xy| Circle::new(xy, 4, color.filled())))
                    .map_err(pe)?
                    .label(&s.label)
                    .legend(move |(x, y)| Circle::new((x + 11, y), 4, color.filled()));
            }
        }
    }
    let corners = corners_by_emptiness(p, xr, yr);
    if let Some(note) = &p.note {
        let (_, fx, fy) = corners[1];
        let lines: Vec<&str> = note.lines().collect();
        let dy = (yr.1 - yr.0) * 0.055;
        // Lower corners: lines upwards from 4 % above the axis; upper corners: downwards.
        let x = xr.0 + if fx < 0.5 { 0.03 } else { 0.4 } * (xr.1 - xr.0);
        let ys: Vec<f64> = if fy < 0.5 {
            let y = yr.0 + 0.04 * (yr.1 - yr.0);
            (0..lines.len())
                .map(|i| y + (lines.len() - 1 - i) as f64 * dy)
                .collect()
        } else {
            let y = yr.1 - 0.04 * (yr.1 - yr.0) - dy;
            (0..lines.len()).map(|i| y - i as f64 * dy).collect()
        };
        chart
            .draw_series(lines.iter().zip(ys).map(|(l, y)| {
                Text::new(
                    l.to_string(),
                    (x, y),
                    (FONT, 13)
                        .into_font()
                        .color(&INK)
                        .pos(Pos::new(HPos::Left, VPos::Bottom)),
                )
            }))
            .map_err(pe)?;
    }
    if p.series.iter().any(|s| !s.label.is_empty()) {
        chart
            .configure_series_labels()
            .position(match corners[0].0 {
                0 => SeriesLabelPosition::UpperRight,
                1 => SeriesLabelPosition::LowerRight,
                2 => SeriesLabelPosition::UpperLeft,
                _ => SeriesLabelPosition::LowerLeft,
            })
            .background_style(WHITE.mix(0.85))
            .border_style(GREY)
            .label_font((FONT, 14))
            .draw()
            .map_err(pe)?;
    }
    Ok(())
}

fn category_formatter(cats: &[String]) -> impl Fn(&f64) -> String + '_ {
    move |x: &f64| {
        let i = x.round();
        if (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < cats.len() {
            cats[i as usize].clone()
        } else {
            String::new()
        }
    }
}

fn draw_bars<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &BarPanel,
) -> Result<(), PlotError> {
    let ncat = p.categories.len().max(1);
    let ng = p.groups.len().max(1);
    let mut lo: f64 = 0.0;
    let mut hi: f64 = 0.0;
    for g in &p.groups {
        for b in g.bars.iter().flatten() {
            lo = lo.min(b.mean - b.std);
            hi = hi.max(b.mean + b.std);
        }
    }
    if hi <= lo {
        hi = lo + 1.0;
    }
    let top = hi + 0.18 * (hi - lo); // room for notes and the legend
    let bottom = if lo < 0.0 { lo - 0.05 * (hi - lo) } else { 0.0 };
    let xr = (-0.5, ncat as f64 - 0.5);
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, title_style())
        .margin(14)
        .x_label_area_size(48)
        .y_label_area_size(70)
        .build_cartesian_2d(xr.0..xr.1, bottom..top)
        .map_err(pe)?;
    let fmt = category_formatter(&p.categories);
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(&p.x_label)
        .y_desc(&p.y_label)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .x_labels(ncat)
        .x_label_formatter(&fmt)
        .y_labels(7)
        .draw()
        .map_err(pe)?;
    let slot = 0.8 / ng as f64;
    let small = (FONT, 12)
        .into_font()
        .color(&INK)
        .pos(Pos::new(HPos::Center, VPos::Bottom));
    for (gi, g) in p.groups.iter().enumerate() {
        let color = g.color;
        let left = |ci: usize| ci as f64 - 0.4 + gi as f64 * slot;
        let rects: Vec<Rectangle<(f64, f64)>> = g
            .bars
            .iter()
            .enumerate()
            .filter_map(|(ci, b)| {
                b.as_ref().map(|b| {
                    Rectangle::new(
                        [
                            (left(ci) + 0.05 * slot, 0.0),
                            (left(ci) + 0.95 * slot, b.mean),
                        ],
                        b.color.unwrap_or(color).filled(),
                    )
                })
            })
            .collect();
        chart
            .draw_series(rects)
            .map_err(pe)?
            .label(&g.label)
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 16, y + 6)], color.filled()));
        for (ci, b) in g.bars.iter().enumerate() {
            let c = left(ci) + 0.5 * slot;
            match b {
                Some(b) => {
                    let cap = 0.2 * slot;
                    if b.std > 0.0 {
                        let st = INK.stroke_width(1);
                        let (y0, y1) = (b.mean - b.std, b.mean + b.std);
                        chart
                            .draw_series([
                                PathElement::new(vec![(c, y0), (c, y1)], st),
                                PathElement::new(vec![(c - cap, y0), (c + cap, y0)], st),
                                PathElement::new(vec![(c - cap, y1), (c + cap, y1)], st),
                            ])
                            .map_err(pe)?;
                    }
                    if let Some(note) = &b.note {
                        let y = b.mean.max(b.mean + b.std) + 0.02 * (top - bottom);
                        chart
                            .draw_series([Text::new(note.clone(), (c, y), small.clone())])
                            .map_err(pe)?;
                    }
                }
                None => {
                    chart
                        .draw_series([Text::new(
                            p.missing.clone(),
                            (c, 0.02 * (top - bottom)),
                            small.clone(),
                        )])
                        .map_err(pe)?;
                }
            }
        }
    }
    if p.groups.iter().any(|g| !g.label.is_empty()) {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(GREY)
            .label_font((FONT, 14))
            .draw()
            .map_err(pe)?;
    }
    Ok(())
}

fn draw_grid<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &GridPanel,
) -> Result<(), PlotError> {
    let (lw, cw, ch, top) = (
        GridPanel::LABEL_W as i32,
        GridPanel::CELL_W as i32,
        GridPanel::CELL_H as i32,
        GridPanel::TOP as i32,
    );
    let at = |h: HPos| Pos::new(h, VPos::Center);
    area.draw(&Text::new(
        p.title.clone(),
        (lw, 24),
        title_style().pos(at(HPos::Left)),
    ))
    .map_err(pe)?;
    let label = (FONT, 13).into_font().color(&INK);
    for (i, c) in p.columns.iter().enumerate() {
        let x = lw + i as i32 * cw + cw / 2;
        // Two lines when the name has a '=': the key above its value.
        let (a, b) = c.split_once('=').unwrap_or((c.as_str(), ""));
        let (y1, y2) = if b.is_empty() {
            (top - 14, 0)
        } else {
            (top - 30, top - 13)
        };
        area.draw(&Text::new(
            a.to_string(),
            (x, y1),
            label.pos(at(HPos::Center)),
        ))
        .map_err(pe)?;
        if !b.is_empty() {
            area.draw(&Text::new(
                format!("={b}"),
                (x, y2),
                label.pos(at(HPos::Center)),
            ))
            .map_err(pe)?;
        }
    }
    for (j, r) in p.rows.iter().enumerate() {
        let y = top + j as i32 * ch;
        area.draw(&Text::new(
            r.clone(),
            (lw - 8, y + ch / 2),
            label.pos(at(HPos::Right)),
        ))
        .map_err(pe)?;
        for (i, &k) in p.cells.get(j).into_iter().flatten().enumerate() {
            let x = lw + i as i32 * cw;
            let (name, colour) = p
                .legend
                .get(k)
                .cloned()
                .unwrap_or_else(|| ("?".into(), GREY));
            area.draw(&Rectangle::new(
                [(x + 1, y + 1), (x + cw - 1, y + ch - 1)],
                colour.filled(),
            ))
            .map_err(pe)?;
            area.draw(&Text::new(
                name,
                (x + cw / 2, y + ch / 2),
                (FONT, 12)
                    .into_font()
                    .color(&style::ink_on(colour))
                    .pos(at(HPos::Center)),
            ))
            .map_err(pe)?;
        }
    }
    let y = top + p.rows.len() as i32 * ch + 30;
    for (i, (name, colour)) in p.legend.iter().enumerate() {
        let x = lw + i as i32 * (cw + 20);
        area.draw(&Rectangle::new(
            [(x, y - 9), (x + 18, y + 9)],
            colour.filled(),
        ))
        .map_err(pe)?;
        area.draw(&Text::new(
            name.clone(),
            (x + 24, y),
            label.pos(at(HPos::Left)),
        ))
        .map_err(pe)?;
    }
    Ok(())
}

fn draw_heat<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &HeatPanel,
) -> Result<(), PlotError> {
    let (w, _) = area.dim_in_pixel();
    let (main, bar) = area.split_horizontally(w.saturating_sub(130));
    let nx = p.x_categories.len().max(1);
    let ny = p.y_categories.len().max(1);
    let vals: Vec<f64> = p.cells.iter().flatten().flatten().copied().collect();
    let vmin = vals.iter().copied().fold(f64::INFINITY, f64::min);
    let vmax = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (vmin, vmax) = if vals.is_empty() {
        (0.0, 1.0)
    } else if vmax - vmin < 1e-12 {
        padded(vmin, vmax, 0.0)
    } else {
        (vmin, vmax)
    };
    let t_of = |v: f64| (v - vmin) / (vmax - vmin);
    let mut chart = ChartBuilder::on(&main)
        .caption(&p.title, title_style())
        .margin(14)
        .x_label_area_size(48)
        .y_label_area_size(70)
        .build_cartesian_2d(-0.5..nx as f64 - 0.5, -0.5..ny as f64 - 0.5)
        .map_err(pe)?;
    let fx = category_formatter(&p.x_categories);
    let fy = category_formatter(&p.y_categories);
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(&p.x_label)
        .y_desc(&p.y_label)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .x_labels(nx)
        .y_labels(ny)
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .draw()
        .map_err(pe)?;
    for iy in 0..ny {
        for ix in 0..nx {
            let cell = p.cells.get(iy).and_then(|r| r.get(ix)).copied().flatten();
            let (x, y) = (ix as f64, iy as f64);
            let fill = match cell {
                Some(v) => style::heat(t_of(v)),
                None => RGBColor(0xdd, 0xdd, 0xdd),
            };
            chart
                .draw_series([Rectangle::new(
                    [(x - 0.5, y - 0.5), (x + 0.5, y + 0.5)],
                    fill.filled(),
                )])
                .map_err(pe)?;
            let ink = match cell {
                Some(v) if t_of(v) > 0.6 => INK,
                Some(_) => WHITE,
                None => INK,
            };
            let text = match cell {
                Some(v) => style::num((v * 10.0).round() / 10.0),
                None => p.missing.clone(),
            };
            let centre = (FONT, 14)
                .into_font()
                .color(&ink)
                .pos(Pos::new(HPos::Center, VPos::Center));
            let note = p
                .notes
                .get(iy)
                .and_then(|r| r.get(ix))
                .cloned()
                .unwrap_or_default();
            if cell.is_none() {
                // Unrelieved: a cross through the cell as well as the label.
                let st = GREY.stroke_width(1);
                chart
                    .draw_series([
                        PathElement::new(vec![(x - 0.45, y - 0.45), (x + 0.45, y + 0.45)], st),
                        PathElement::new(vec![(x - 0.45, y + 0.45), (x + 0.45, y - 0.45)], st),
                    ])
                    .map_err(pe)?;
            }
            chart
                .draw_series([Text::new(text, (x, y + 0.1), centre.clone())])
                .map_err(pe)?;
            if !note.is_empty() {
                let small = (FONT, 11)
                    .into_font()
                    .color(&ink)
                    .pos(Pos::new(HPos::Center, VPos::Center));
                chart
                    .draw_series([Text::new(note, (x, y - 0.22), small)])
                    .map_err(pe)?;
            }
        }
    }
    // Colour bar.
    let mut cb = ChartBuilder::on(&bar)
        .margin_top(50)
        .margin_bottom(62)
        .margin_right(10)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..1.0, vmin..vmax)
        .map_err(pe)?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(&p.bar_label)
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 15))
        .y_labels(6)
        .draw()
        .map_err(pe)?;
    let steps = 64;
    cb.draw_series((0..steps).map(|i| {
        let a = vmin + (vmax - vmin) * i as f64 / steps as f64;
        let b = vmin + (vmax - vmin) * (i + 1) as f64 / steps as f64;
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            style::heat((i as f64 + 0.5) / steps as f64).filled(),
        )
    }))
    .map_err(pe)?;
    Ok(())
}
