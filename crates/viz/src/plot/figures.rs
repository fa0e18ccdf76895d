//! The paper's data panels, each drawn from a sweep directory (docs/sweeps.md) into an output
//! directory as `<name>.png` + `<name>.svg` (plus a `.json` of fitted parameters for 5G, H).
//!
//! Each figure finds its conditions by the axis columns of `conditions_summary.csv`:
//!
//! | figure | axes it expects | files |
//! |---|---|---|
//! | [`fig2`] | density | fig2c (⟨\|vₓ\|⟩ and, beside it, ⟨\|v\|⟩ vs t), fig2d (relief time bars) |
//! | [`fig3`] | density × k_b,mito | fig3b, fig3d (Sₓ, SF vs t at the highest density), fig3c, fig3e, fig3f (bars), fig3c_loaded (min Sₓ over n_beads ≥ N/2, if the sweep has it) |
//! | [`s2`] | density × k_b,mito | s2 (Sₓ and SF vs t at each density below the highest) |
//! | [`fig4`] | N_chain × density | fig4b, fig4c, fig4d (bars), fig4b_loaded (as fig3c_loaded) |
//! | [`s3`] | N_chain × density | s3 (Sₓ and SF vs t per N_chain, a column per density) |
//! | [`fig5_fission`] | fission rate | fig5a, fig5b, fig5c (chain length, Sₓ, SF vs t), fig5g + fig5g_sigmoid.json |
//! | [`fig5_fusion`] | fusion rate | fig5d, fig5e, fig5f, fig5h + fig5h_sigmoid.json |
//! | [`fig5_grid`] | fission × fusion | fig5i (heat map of mean relief time) |
//! | [`fig6`] | N_chain × fission rate (points) | fig6b (max dilation), fig6c (⟨\|vₓ\|⟩), fig6d (relief bars) |
//!
//! Axes: density `mitochondria.density_fraction`, N_chain `mitochondria.beads_per_mitochondrion`,
//! k_b,mito `mitochondria.bending_rigidity_n_m2`, fission `lifecycle.fission_rate_per_s`, fusion
//! `lifecycle.fusion_rate_per_s`. A sweep with more varied axes than a figure expects is sliced:
//! every other varied axis is held at its smallest value (so the fission-only panels can be drawn
//! from the fission × fusion grid, at fusion 0).

use super::chart::{
    Bar, BarGroup, BarPanel, Figure, HeatPanel, Kind, LinePanel, Panel, RefLine, Series,
};
use super::data::{close, Point, Sweep};
use super::fit::{fit_sigmoid, Sigmoid};
use super::style::{self, num, GREY, INK};
use super::PlotError;
use axonjam_core::observe::RELIEF_FRACTION;
use axonjam_io::column;
use axonjam_io::results::axis::{CHAIN, DENSITY, FISSION, FUSION, STIFFNESS};
use axonjam_io::results::TimeseriesRow as Ts;
use plotters::style::RGBColor;
use serde_json::json;
use std::path::{Path, PathBuf};

type Out = Result<Vec<PathBuf>, PlotError>;

const T_LABEL: &str = "time t (s)";
const VX_LABEL: &str = "⟨|vₓ|⟩ / v0";
const V_LABEL: &str = "⟨|v|⟩ / v0";
const SX_LABEL: &str = "nematic order Sₓ";
const SF_LABEL: &str = "shape factor SF";
const RELIEF_LABEL: &str = "relief time τ (s)";
const MIN_SX_LABEL: &str = "minimum Sₓ";
const MIN_SX_LOADED_LABEL: &str = "minimum Sₓ, n_beads ≥ N/2";
const SF_MIN_LABEL: &str = "SF at minimum Sₓ";
const DENSITY_LABEL: &str = "density φ / φmax";

/// Label and colour of one value of an axis.
fn label(axis: &str, v: f64) -> String {
    match axis {
        DENSITY => format!("φ = {} φmax", num(v)),
        STIFFNESS => format!("k_b = {} N·m²", num(v)),
        CHAIN => format!("N = {}", num(v)),
        FISSION => format!("k_fis = {} s⁻¹", num(v)),
        FUSION => format!("k_fus = {} s⁻¹", num(v)),
        _ => format!("{axis} = {}", num(v)),
    }
}

fn color(axis: &str, v: f64, i: usize) -> RGBColor {
    match axis {
        DENSITY => style::density_color(v),
        STIFFNESS => style::stiffness_color(v),
        CHAIN => style::chain_color(v),
        FISSION => style::fission_color(v),
        FUSION => style::fusion_color(v),
        _ => style::categorical(i),
    }
}

fn need(sweep: &Sweep, axes: &[&str]) -> Result<(), PlotError> {
    for a in axes {
        if !sweep.has_axis(a) {
            return Err(PlotError::new(format!(
                "{}: this figure needs the axis {a}; the sweep's axes are [{}]",
                sweep.dir.display(),
                sweep.axes.join(", ")
            )));
        }
    }
    if sweep.points.is_empty() {
        return Err(PlotError::new(format!(
            "{}: no complete points in conditions_summary.csv",
            sweep.dir.display()
        )));
    }
    Ok(())
}

/// The sweep restricted to the figure's axes: other varied axes held at their smallest value.
fn slice(sweep: &Sweep, keep: &[&str]) -> Sweep {
    let fixed: Vec<(String, f64)> = sweep
        .varied_axes()
        .into_iter()
        .filter(|a| !keep.contains(&a.as_str()))
        .map(|a| {
            let v = sweep.values(&a)[0];
            (a, v)
        })
        .collect();
    let mut s = sweep.clone();
    s.points
        .retain(|p| fixed.iter().all(|(a, v)| close(p.value(a), *v)));
    s
}

fn series(
    sweep: &Sweep,
    p: &Point,
    column: &str,
    label: String,
    color: RGBColor,
) -> Result<Series, PlotError> {
    let b = sweep.band(p.index, column)?;
    Ok(Series {
        label,
        color,
        x: b.t,
        y: b.mean,
        std: Some(b.std),
        kind: Kind::Line,
    })
}

/// A note for a partly relieved condition: `k/j` (relieved of the jammed replicates).
fn relieved_note(p: &Point) -> Option<String> {
    let f = p.relieved_fraction?;
    if f < 1.0 - 1e-9 && p.jammed > 0 {
        Some(format!(
            "{}/{}",
            (f * p.jammed as f64).round() as usize,
            p.jammed
        ))
    } else {
        None
    }
}

fn relief_bar(p: &Point) -> Option<Bar> {
    p.relief_mean.map(|m| Bar {
        mean: m,
        std: p.relief_std.unwrap_or(0.0),
        note: relieved_note(p),
        color: None,
    })
}

fn stat_bar(mean: Option<f64>, std: Option<f64>) -> Option<Bar> {
    mean.map(|m| Bar {
        mean: m,
        std: std.unwrap_or(0.0),
        note: None,
        color: None,
    })
}

/// Curves of `column` vs t, one per value of `by`, among `points`.
fn time_panel(
    sweep: &Sweep,
    points: &[&Point],
    by: &str,
    column: &str,
    title: &str,
    y_label: &str,
) -> Result<LinePanel, PlotError> {
    let mut panel = LinePanel {
        title: title.into(),
        x_label: T_LABEL.into(),
        y_label: y_label.into(),
        ..Default::default()
    };
    for (i, p) in points.iter().enumerate() {
        let v = p.value(by);
        panel
            .series
            .push(series(sweep, p, column, label(by, v), color(by, v, i))?);
    }
    Ok(panel)
}

fn relief_lines(points: &[&Point], by: &str) -> Vec<RefLine> {
    points
        .iter()
        .enumerate()
        .filter_map(|(i, p)| {
            p.relief_mean.map(|t| RefLine {
                at: t,
                color: color(by, p.value(by), i),
            })
        })
        .collect()
}

/// The relief threshold of ⟨|vₓ|⟩ (in units of v0), drawn dotted.
fn threshold() -> RefLine {
    RefLine {
        at: RELIEF_FRACTION,
        color: GREY,
    }
}

/// Points sorted by the value of `axis`.
fn sorted_by<'a>(mut pts: Vec<&'a Point>, axis: &str) -> Vec<&'a Point> {
    pts.sort_by(|a, b| a.value(axis).partial_cmp(&b.value(axis)).unwrap());
    pts
}

/// Grouped bars: categories = values of `cat`, groups = values of `group`.
fn grouped_bars(
    sweep: &Sweep,
    cat: &str,
    cat_label: &str,
    group: &str,
    title: &str,
    y_label: &str,
    bar: impl Fn(&Point) -> Option<Bar>,
) -> BarPanel {
    let cats = sweep.values(cat);
    let groups = sweep.values(group);
    BarPanel {
        title: title.into(),
        x_label: cat_label.into(),
        y_label: y_label.into(),
        categories: cats.iter().map(|&v| num(v)).collect(),
        groups: groups
            .iter()
            .enumerate()
            .map(|(gi, &g)| BarGroup {
                label: label(group, g),
                color: color(group, g, gi),
                bars: cats
                    .iter()
                    .map(|&c| sweep.find(&[(cat, c), (group, g)]).and_then(&bar))
                    .collect(),
            })
            .collect(),
        missing: "n.r.".into(),
    }
}

fn save_all(figs: Vec<Figure>, out: &Path) -> Out {
    let mut paths = Vec::new();
    for f in figs {
        paths.extend(f.save(out)?);
    }
    Ok(paths)
}

/// Fig 2C, D from a density sweep (axis: density).
pub fn fig2(sweep_dir: &Path, out_dir: &Path) -> Out {
    fig2_of(&Sweep::load(sweep_dir)?, out_dir)
}

pub fn fig2_of(sweep: &Sweep, out: &Path) -> Out {
    need(sweep, &[DENSITY])?;
    let s = slice(sweep, &[DENSITY]);
    let pts = sorted_by(s.points.iter().collect(), DENSITY);
    let mut c = time_panel(
        &s,
        &pts,
        DENSITY,
        column!(Ts, mean_abs_vx),
        "2C  speed along the axon",
        VX_LABEL,
    )?;
    c.vlines = relief_lines(&pts, DENSITY);
    c.hlines = vec![threshold()];
    let mut inset = time_panel(
        &s,
        &pts,
        DENSITY,
        column!(Ts, mean_speed),
        "2C (inset)  full speed",
        V_LABEL,
    )?;
    inset.vlines = relief_lines(&pts, DENSITY);
    let d = BarPanel {
        title: "2D  relief time".into(),
        x_label: DENSITY_LABEL.into(),
        y_label: RELIEF_LABEL.into(),
        categories: pts.iter().map(|p| num(p.value(DENSITY))).collect(),
        groups: vec![BarGroup {
            label: String::new(),
            color: INK,
            bars: pts
                .iter()
                .map(|p| {
                    relief_bar(p).map(|mut b| {
                        b.color = Some(style::density_color(p.value(DENSITY)));
                        b
                    })
                })
                .collect(),
        }],
        missing: "n.r.".into(),
    };
    save_all(
        vec![
            Figure {
                name: "fig2c".into(),
                panels: vec![Panel::Line(c), Panel::Line(inset)],
                cols: 2,
            },
            Figure::single("fig2d", Panel::Bar(d)),
        ],
        out,
    )
}

/// Fig 3B–F from a density × k_b,mito sweep (B, D at the highest density).
pub fn fig3(sweep_dir: &Path, out_dir: &Path) -> Out {
    fig3_of(&Sweep::load(sweep_dir)?, out_dir)
}

pub fn fig3_of(sweep: &Sweep, out: &Path) -> Out {
    need(sweep, &[DENSITY, STIFFNESS])?;
    let s = slice(sweep, &[DENSITY, STIFFNESS]);
    let dmax = *s.values(DENSITY).last().unwrap();
    let pts = sorted_by(s.select(&[(DENSITY, dmax)]), STIFFNESS);
    let mut b = time_panel(
        &s,
        &pts,
        STIFFNESS,
        column!(Ts, nematic_order),
        &format!("3B  nematic order at φ = {} φmax", num(dmax)),
        SX_LABEL,
    )?;
    b.vlines = pts
        .iter()
        .enumerate()
        .filter_map(|(i, p)| {
            p.t_min_nematic_mean().map(|t| RefLine {
                at: t,
                color: color(STIFFNESS, p.value(STIFFNESS), i),
            })
        })
        .collect();
    let d = time_panel(
        &s,
        &pts,
        STIFFNESS,
        column!(Ts, shape_factor),
        &format!("3D  shape factor at φ = {} φmax", num(dmax)),
        SF_LABEL,
    )?;
    let bars = order_bars(
        &s,
        STIFFNESS,
        [
            "3C  minimum nematic order",
            "3E  shape factor at minimum Sₓ",
            "3F  relief time",
            "3C  minimum nematic order, loaded window",
        ],
    );
    let mut figs = vec![
        Figure::single("fig3b", Panel::Line(b)),
        Figure::single("fig3c", Panel::Bar(bars.min_sx)),
        Figure::single("fig3d", Panel::Line(d)),
        Figure::single("fig3e", Panel::Bar(bars.sf_at_min)),
        Figure::single("fig3f", Panel::Bar(bars.relief)),
    ];
    if let Some(loaded) = bars.loaded {
        figs.push(Figure::single("fig3c_loaded", Panel::Bar(loaded)));
    }
    save_all(figs, out)
}

/// True if the sweep has the loaded-window minimum of Sₓ (`min_nematic_order_loaded_mean`).
fn has_loaded(sweep: &Sweep) -> bool {
    sweep
        .points
        .iter()
        .any(|p| p.min_nematic_loaded_mean.is_some())
}

/// The density-grouped bars that Figs 3 and 4 share, with bars per value of `group`.
struct OrderBars {
    min_sx: BarPanel,
    sf_at_min: BarPanel,
    relief: BarPanel,
    /// The loaded-window minimum of Sₓ, if the sweep has it ([`has_loaded`]).
    loaded: Option<BarPanel>,
}

/// [`OrderBars`] with the titles of the minimum Sₓ, SF-at-minimum, relief-time and loaded-minimum
/// panels.
fn order_bars(s: &Sweep, group: &str, titles: [&str; 4]) -> OrderBars {
    let bars = |title: &str, y_label: &str, bar: &dyn Fn(&Point) -> Option<Bar>| {
        grouped_bars(s, DENSITY, DENSITY_LABEL, group, title, y_label, bar)
    };
    OrderBars {
        min_sx: bars(titles[0], MIN_SX_LABEL, &|p| {
            stat_bar(p.min_nematic_mean, p.min_nematic_std)
        }),
        sf_at_min: bars(titles[1], SF_MIN_LABEL, &|p| {
            stat_bar(p.sf_at_min_mean, p.sf_at_min_std)
        }),
        relief: bars(titles[2], RELIEF_LABEL, &relief_bar),
        loaded: has_loaded(s).then(|| {
            bars(titles[3], MIN_SX_LOADED_LABEL, &|p| {
                stat_bar(p.min_nematic_loaded_mean, p.min_nematic_loaded_std)
            })
        }),
    }
}

/// Fig S2 from a density × k_b,mito sweep: Sₓ and SF vs t per k_b at every density below the
/// highest (the paper's 0.3 and 0.6 φmax), one row per density.
pub fn s2(sweep_dir: &Path, out_dir: &Path) -> Out {
    s2_of(&Sweep::load(sweep_dir)?, out_dir)
}

pub fn s2_of(sweep: &Sweep, out: &Path) -> Out {
    need(sweep, &[DENSITY, STIFFNESS])?;
    let s = slice(sweep, &[DENSITY, STIFFNESS]);
    let mut dens = s.values(DENSITY);
    if dens.len() > 1 {
        dens.pop();
    }
    let mut panels = Vec::new();
    let letters = ["A", "B", "C", "D", "E", "F", "G", "H"];
    for (i, &d) in dens.iter().enumerate() {
        let pts = sorted_by(s.select(&[(DENSITY, d)]), STIFFNESS);
        let l = |k: usize| letters.get(k).copied().unwrap_or("");
        panels.push(Panel::Line(time_panel(
            &s,
            &pts,
            STIFFNESS,
            column!(Ts, nematic_order),
            &format!("S2{}  nematic order at φ = {} φmax", l(2 * i), num(d)),
            SX_LABEL,
        )?));
        panels.push(Panel::Line(time_panel(
            &s,
            &pts,
            STIFFNESS,
            column!(Ts, shape_factor),
            &format!("S2{}  shape factor at φ = {} φmax", l(2 * i + 1), num(d)),
            SF_LABEL,
        )?));
    }
    save_all(
        vec![Figure {
            name: "s2".into(),
            panels,
            cols: 2,
        }],
        out,
    )
}

/// Fig 4B–D from an N_chain × density sweep: bars over density, a bar per N_chain.
pub fn fig4(sweep_dir: &Path, out_dir: &Path) -> Out {
    fig4_of(&Sweep::load(sweep_dir)?, out_dir)
}

pub fn fig4_of(sweep: &Sweep, out: &Path) -> Out {
    need(sweep, &[CHAIN, DENSITY])?;
    let s = slice(sweep, &[CHAIN, DENSITY]);
    let bars = order_bars(
        &s,
        CHAIN,
        [
            "4B  minimum nematic order",
            "4C  shape factor at minimum Sₓ",
            "4D  relief time",
            "4B  minimum nematic order, loaded window",
        ],
    );
    let mut figs = vec![
        Figure::single("fig4b", Panel::Bar(bars.min_sx)),
        Figure::single("fig4c", Panel::Bar(bars.sf_at_min)),
        Figure::single("fig4d", Panel::Bar(bars.relief)),
    ];
    if let Some(loaded) = bars.loaded {
        figs.push(Figure::single("fig4b_loaded", Panel::Bar(loaded)));
    }
    save_all(figs, out)
}

/// Fig S3 from an N_chain × density sweep: Sₓ (top row) and SF (bottom row) vs t per N_chain,
/// one column per density.
pub fn s3(sweep_dir: &Path, out_dir: &Path) -> Out {
    s3_of(&Sweep::load(sweep_dir)?, out_dir)
}

pub fn s3_of(sweep: &Sweep, out: &Path) -> Out {
    need(sweep, &[CHAIN, DENSITY])?;
    let s = slice(sweep, &[CHAIN, DENSITY]);
    let dens = s.values(DENSITY);
    let letter = |k: usize| (b'A' + k as u8) as char;
    let mut top = Vec::new();
    let mut bottom = Vec::new();
    for (i, &d) in dens.iter().enumerate() {
        let pts = sorted_by(s.select(&[(DENSITY, d)]), CHAIN);
        top.push(Panel::Line(time_panel(
            &s,
            &pts,
            CHAIN,
            column!(Ts, nematic_order),
            &format!("S3{}  nematic order at φ = {} φmax", letter(i), num(d)),
            SX_LABEL,
        )?));
        bottom.push(Panel::Line(time_panel(
            &s,
            &pts,
            CHAIN,
            column!(Ts, shape_factor),
            &format!(
                "S3{}  shape factor at φ = {} φmax",
                letter(dens.len() + i),
                num(d)
            ),
            SF_LABEL,
        )?));
    }
    top.extend(bottom);
    save_all(
        vec![Figure {
            name: "s3".into(),
            panels: top,
            cols: dens.len(),
        }],
        out,
    )
}

/// The relief-time sigmoid of one rate axis (5G, 5H): fitted on every relieved replicate at
/// x = log10 k for k > 0 (rate 0 is drawn as a dotted reference line, not fitted).
pub fn relief_sigmoid(sweep: &Sweep, axis: &str) -> Option<Sigmoid> {
    let (x, y) = relief_points(sweep, axis);
    fit_sigmoid(&x, &y)
}

fn relief_points(sweep: &Sweep, axis: &str) -> (Vec<f64>, Vec<f64>) {
    let mut x = Vec::new();
    let mut y = Vec::new();
    for p in &sweep.points {
        let k = p.value(axis);
        if k > 0.0 {
            for t in p.relief_times.iter().flatten() {
                x.push(k.log10());
                y.push(*t);
            }
        }
    }
    (x, y)
}

fn sigmoid_figure(s: &Sweep, axis: &str, name: &str, title: &str, out: &Path) -> Out {
    let short = if axis == FISSION { "fission" } else { "fusion" };
    let pts = sorted_by(s.points.iter().collect(), axis);
    let pos: Vec<&&Point> = pts.iter().filter(|p| p.value(axis) > 0.0).collect();
    let mid = color(axis, 1.0, 0);
    let mut panel = LinePanel {
        title: title.into(),
        x_label: format!("log10 k_{short} (k in s⁻¹)"),
        y_label: RELIEF_LABEL.into(),
        ..Default::default()
    };
    let with_relief: Vec<&&&Point> = pos.iter().filter(|p| p.relief_mean.is_some()).collect();
    panel.series.push(Series {
        label: "mean ± std".into(),
        color: mid,
        x: with_relief.iter().map(|p| p.value(axis).log10()).collect(),
        y: with_relief.iter().map(|p| p.relief_mean.unwrap()).collect(),
        std: Some(
            with_relief
                .iter()
                .map(|p| p.relief_std.unwrap_or(0.0))
                .collect(),
        ),
        kind: Kind::Points,
    });
    let fit = relief_sigmoid(s, axis);
    let (x, _) = relief_points(s, axis);
    let (x_lo, x_hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if let Some(f) = fit {
        let n = 120;
        let xs: Vec<f64> = (0..=n)
            .map(|i| x_lo + (x_hi - x_lo) * i as f64 / n as f64)
            .collect();
        panel.series.push(Series {
            label: "sigmoid fit".into(),
            color: INK,
            y: xs.iter().map(|&v| f.eval(v)).collect(),
            x: xs,
            std: None,
            kind: Kind::Line,
        });
        panel.note = Some(format!(
            "τ_lo = {:.2} s, τ_hi = {:.2} s\nmidpoint {} s⁻¹ (x0 = {:.2})\nwidth w = {:.2} decades",
            f.tau_lo,
            f.tau_hi,
            num(f.midpoint_rate()),
            f.x0,
            f.w
        ));
    } else {
        panel.note = Some("sigmoid fit: fewer than 4 relieved runs at k > 0".into());
    }
    let zero = pts.iter().find(|p| p.value(axis) == 0.0);
    if let Some(t0) = zero.and_then(|p| p.relief_mean) {
        panel.hlines.push(RefLine {
            at: t0,
            color: GREY,
        });
        if let Some(n) = &mut panel.note {
            n.push_str(&format!("\ngrey dashes: k = 0, τ = {t0:.2} s"));
        }
    }
    let json_path = out.join(format!("{name}_sigmoid.json"));
    let unrelieved: Vec<f64> = pos
        .iter()
        .filter(|p| p.relief_mean.is_none())
        .map(|p| p.value(axis))
        .collect();
    let doc = json!({
        "figure": name,
        "axis": axis,
        "model": "tau(x) = tau_lo + (tau_hi - tau_lo) / (1 + exp(-(x - x0) / w)), x = log10(k / (1/s))",
        "fitted_on": "relief times of every relieved replicate at k > 0",
        "fit": fit.map(|f| json!({
            "tau_lo_s": f.tau_lo,
            "tau_hi_s": f.tau_hi,
            "x0_log10_rate": f.x0,
            "midpoint_rate_per_s": f.midpoint_rate(),
            "w_decades": f.w,
            "midpoint_slope_s_per_decade": f.midpoint_slope(),
            "w_at_upper_bound": f.w_at_upper_bound(x_hi - x_lo),
            "sse_s2": f.sse,
            "rms_s": f.rms(),
            "n": f.n,
        })),
        "rate0_relief_time_mean_s": zero.and_then(|p| p.relief_mean),
        "rates_never_relieved": unrelieved,
        "points": pts.iter().map(|p| json!({
            "rate_per_s": p.value(axis),
            "n": p.n,
            "relieved_fraction": p.relieved_fraction,
            "relief_time_mean_s": p.relief_mean,
            "relief_time_std_s": p.relief_std,
        })).collect::<Vec<_>>(),
    });
    std::fs::create_dir_all(out).map_err(|e| PlotError::new(format!("{}: {e}", out.display())))?;
    std::fs::write(
        &json_path,
        serde_json::to_string_pretty(&doc).unwrap() + "\n",
    )
    .map_err(|e| PlotError::new(format!("{}: {e}", json_path.display())))?;
    let mut paths = Figure::single(name, Panel::Line(panel)).save(out)?;
    paths.push(json_path);
    Ok(paths)
}

fn lifecycle_of(sweep: &Sweep, axis: &str, letters: [&str; 4], out: &Path) -> Out {
    need(sweep, &[axis])?;
    let s = slice(sweep, &[axis]);
    let pts = sorted_by(s.points.iter().collect(), axis);
    let what = if axis == FISSION {
        "fission only"
    } else {
        "fusion only"
    };
    let a = time_panel(
        &s,
        &pts,
        axis,
        column!(Ts, mean_chain_length),
        &format!("5{}  chain length, {what}", letters[0]),
        "mean chain length (beads)",
    )?;
    let b = time_panel(
        &s,
        &pts,
        axis,
        column!(Ts, nematic_order),
        &format!("5{}  nematic order, {what}", letters[1]),
        SX_LABEL,
    )?;
    let c = time_panel(
        &s,
        &pts,
        axis,
        column!(Ts, shape_factor),
        &format!("5{}  shape factor, {what}", letters[2]),
        SF_LABEL,
    )?;
    let low = |l: &str| l.to_lowercase();
    let mut paths = save_all(
        vec![
            Figure::single(&format!("fig5{}", low(letters[0])), Panel::Line(a)),
            Figure::single(&format!("fig5{}", low(letters[1])), Panel::Line(b)),
            Figure::single(&format!("fig5{}", low(letters[2])), Panel::Line(c)),
        ],
        out,
    )?;
    paths.extend(sigmoid_figure(
        &s,
        axis,
        &format!("fig5{}", low(letters[3])),
        &format!(
            "5{}  relief time vs {} rate",
            letters[3],
            if axis == FISSION { "fission" } else { "fusion" }
        ),
        out,
    )?);
    Ok(paths)
}

/// Fig 5A–C and 5G from a fission-rate sweep (fusion held at its smallest value if it varies).
pub fn fig5_fission(sweep_dir: &Path, out_dir: &Path) -> Out {
    fig5_fission_of(&Sweep::load(sweep_dir)?, out_dir)
}

pub fn fig5_fission_of(sweep: &Sweep, out: &Path) -> Out {
    lifecycle_of(sweep, FISSION, ["A", "B", "C", "G"], out)
}

/// Fig 5D–F and 5H from a fusion-rate sweep (fission held at its smallest value if it varies).
pub fn fig5_fusion(sweep_dir: &Path, out_dir: &Path) -> Out {
    fig5_fusion_of(&Sweep::load(sweep_dir)?, out_dir)
}

pub fn fig5_fusion_of(sweep: &Sweep, out: &Path) -> Out {
    lifecycle_of(sweep, FUSION, ["D", "E", "F", "H"], out)
}

/// Fig 5I from a fission × fusion grid: mean relief time (over relieved replicates) per cell;
/// never-relieved cells grey with a cross and `n.r.`, partly relieved cells note `k/n`.
pub fn fig5_grid(sweep_dir: &Path, out_dir: &Path) -> Out {
    fig5_grid_of(&Sweep::load(sweep_dir)?, out_dir)
}

pub fn fig5_grid_of(sweep: &Sweep, out: &Path) -> Out {
    need(sweep, &[FISSION, FUSION])?;
    let s = slice(sweep, &[FISSION, FUSION]);
    let xs = s.values(FISSION);
    let ys = s.values(FUSION);
    let mut cells = Vec::new();
    let mut notes = Vec::new();
    for &y in &ys {
        let mut row = Vec::new();
        let mut nrow = Vec::new();
        for &x in &xs {
            let p = s.find(&[(FISSION, x), (FUSION, y)]);
            row.push(p.and_then(|p| p.relief_mean));
            nrow.push(p.and_then(relieved_note).unwrap_or_default());
        }
        cells.push(row);
        notes.push(nrow);
    }
    let panel = HeatPanel {
        title: "5I  mean relief time, fission × fusion".into(),
        x_label: "fission rate k_fis (s⁻¹)".into(),
        y_label: "fusion rate k_fus (s⁻¹)".into(),
        x_categories: xs.iter().map(|&v| num(v)).collect(),
        y_categories: ys.iter().map(|&v| num(v)).collect(),
        cells,
        notes,
        missing: "n.r.".into(),
        bar_label: RELIEF_LABEL.into(),
    };
    save_all(vec![Figure::single("fig5i", Panel::Heat(panel))], out)
}

fn fig6_label(p: &Point) -> (String, String, RGBColor) {
    let n = p.value(CHAIN);
    let k = p.value(FISSION);
    let k = if k.is_finite() { k } else { 0.0 };
    if n == 1.0 && k == 0.0 {
        (
            "N = 1 (granular)".into(),
            "N1".into(),
            style::categorical(0),
        )
    } else {
        (
            format!("N = {}, k_fis = {} s⁻¹", num(n), num(k)),
            format!("N{}, {}", num(n), num(k)),
            if n == 1.0 {
                style::categorical(0)
            } else {
                style::fission_color(k)
            },
        )
    }
}

/// Fig 6B–D from the deformable-axon points (axes N_chain and fission rate: N = 5 at fission
/// 0, 0.1, 1, 10 s⁻¹ and N = 1): max dilation vs t, ⟨|vₓ|⟩ vs t, relief time bars.
pub fn fig6(sweep_dir: &Path, out_dir: &Path) -> Out {
    fig6_of(&Sweep::load(sweep_dir)?, out_dir)
}

pub fn fig6_of(sweep: &Sweep, out: &Path) -> Out {
    need(sweep, &[CHAIN, FISSION])?;
    let s = slice(sweep, &[CHAIN, FISSION]);
    // N = 5 conditions first (by fission rate), then the shorter chains.
    let mut pts: Vec<&Point> = s.points.iter().collect();
    pts.sort_by(|a, b| {
        (-a.value(CHAIN), a.value(FISSION))
            .partial_cmp(&(-b.value(CHAIN), b.value(FISSION)))
            .unwrap()
    });
    let mk = |column: &str, title: &str, y: &str| -> Result<LinePanel, PlotError> {
        let mut panel = LinePanel {
            title: title.into(),
            x_label: T_LABEL.into(),
            y_label: y.into(),
            ..Default::default()
        };
        for p in &pts {
            let (l, _, c) = fig6_label(p);
            panel.series.push(series(&s, p, column, l, c)?);
        }
        Ok(panel)
    };
    let b = mk(
        column!(Ts, max_dilation),
        "6B  maximum membrane dilation",
        "max dilation ρ/R0 − 1",
    )?;
    let mut c = mk(
        column!(Ts, mean_abs_vx),
        "6C  speed along the axon, deformable axon",
        VX_LABEL,
    )?;
    c.vlines = pts
        .iter()
        .filter_map(|p| {
            p.relief_mean.map(|t| RefLine {
                at: t,
                color: fig6_label(p).2,
            })
        })
        .collect();
    c.hlines = vec![threshold()];
    let d = BarPanel {
        title: "6D  relief time, deformable axon".into(),
        x_label: "N_chain, k_fis (s⁻¹)".into(),
        y_label: RELIEF_LABEL.into(),
        categories: pts.iter().map(|p| fig6_label(p).1).collect(),
        groups: vec![BarGroup {
            label: String::new(),
            color: INK,
            bars: pts
                .iter()
                .map(|p| {
                    relief_bar(p).map(|mut b| {
                        b.color = Some(fig6_label(p).2);
                        b
                    })
                })
                .collect(),
        }],
        missing: "n.r.".into(),
    };
    save_all(
        vec![
            Figure::single("fig6b", Panel::Line(b)),
            Figure::single("fig6c", Panel::Line(c)),
            Figure::single("fig6d", Panel::Bar(d)),
        ],
        out,
    )
}
