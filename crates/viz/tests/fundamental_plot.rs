//! The fundamental-diagram figure (`fundamental`) from a tiny synthetic steady-traffic sweep in
//! the layout of docs/sweeps.md: N_chain × the two entry rates (× the density of a filled start).

use axonjam_io::results::axis::{ANTERO_RATE, CHAIN, DENSITY, RETRO_RATE};
use axonjam_viz::plot::chart::{Kind, Panel};
use axonjam_viz::plot::data::Sweep;
use axonjam_viz::plot::detect;
use axonjam_viz::plot::fundamental::{fundamental_figure, JAM_ONSET_FRACTION};
use std::fmt::Write as _;
use std::fs;
use std::path::Path;

/// (N, antero rate, retro rate, antero density, retro density, jam fraction); flux = 0.5 ×
/// density below 2 beads/µm per direction, then falling.
fn points() -> Vec<(f64, f64, f64, f64, f64, f64)> {
    let mut pts = Vec::new();
    for n in [1.0, 5.0] {
        for (split, ra) in [(0.5, 1.0), (0.7, 1.4)] {
            for (k, d) in [0.5, 1.0, 2.0, 3.0].into_iter().enumerate() {
                let jam = [0.0, 0.1, 0.6, 0.9][k];
                let rr = ra * (1.0 - split) / split;
                pts.push((n, ra * (k + 1) as f64, rr * (k + 1) as f64, d, d * 0.8, jam));
            }
        }
    }
    pts
}

fn flux(d: f64) -> f64 {
    if d <= 2.0 {
        0.5 * d
    } else {
        1.0 - 0.2 * (d - 2.0)
    }
}

fn write_sweep(dir: &Path) {
    fs::create_dir_all(dir).unwrap();
    let axes = [CHAIN, ANTERO_RATE, RETRO_RATE, DENSITY].join(",");
    let mut summary = format!(
        "point,{axes},n,jammed,flux_middle_antero_per_s_mean,flux_middle_antero_per_s_std,\
         flux_middle_retro_per_s_mean,flux_middle_retro_per_s_std,\
         central_density_antero_per_um_mean,central_density_antero_per_um_std,\
         central_density_retro_per_um_mean,central_density_retro_per_um_std,\
         jam_time_fraction_mean,jam_time_fraction_std\n"
    );
    let mut runs = format!("point,{axes},replicate,seed,relief_time_s,relieved\n");
    // Listed densest first: the figure orders by density, not by file order.
    for (p, (n, ra, rr, da, dr, jam)) in points().into_iter().rev().enumerate() {
        let vals = format!("{n},{ra},{rr},0.9");
        writeln!(
            summary,
            "{p},{vals},2,0,{},0.05,{},0.04,{da},0.1,{dr},0.1,{jam},0.02",
            flux(da),
            flux(dr)
        )
        .unwrap();
        for r in 0..2 {
            writeln!(runs, "{p},{vals},{r},{},,0", 10 * p + r).unwrap();
        }
    }
    fs::write(dir.join("conditions_summary.csv"), summary).unwrap();
    fs::write(dir.join("conditions.csv"), runs).unwrap();
}

#[test]
fn fundamental_figure_draws_flux_against_density_with_the_jam_onset() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("fundamental");
    write_sweep(&dir);
    let sweep = Sweep::load(&dir).unwrap();
    let names: Vec<&str> = detect(&sweep).iter().map(|f| f.name).collect();
    assert_eq!(names, ["fundamental"]);
    let fig = fundamental_figure(&sweep).unwrap();
    assert_eq!(fig.panels.len(), 3, "two chain lengths and the jam panel");
    for (i, n) in [1.0, 5.0].into_iter().enumerate() {
        let Panel::Line(p) = &fig.panels[i] else {
            panic!("panel {i}")
        };
        assert_eq!(p.title, format!("N = {n}: flux against density"));
        let labels: Vec<&str> = p.series.iter().map(|s| s.label.as_str()).collect();
        assert_eq!(
            labels,
            ["50/50 antero", "50/50 retro", "70/30 antero", "70/30 retro"]
        );
        for s in &p.series {
            let scale = if s.label.ends_with("antero") {
                1.0
            } else {
                0.8
            };
            let dens: Vec<f64> = [0.5, 1.0, 2.0, 3.0].iter().map(|d| d * scale).collect();
            assert_eq!(s.x, dens, "{}", s.label);
            let want: Vec<f64> = dens.iter().map(|&d| flux(d)).collect();
            for (a, b) in s.y.iter().zip(&want) {
                assert!((a - b).abs() < 1e-12, "{}: {:?}", s.label, s.y);
            }
            let dashed = s.label.starts_with("70/30");
            assert_eq!(s.kind == Kind::Dashed, dashed, "{}", s.label);
        }
        // The onset: the least dense point with a jam at least half the time, its total density
        // 2.0 + 1.6 (the third point, jam fraction 0.6) for both splits.
        const { assert!(JAM_ONSET_FRACTION > 0.1 && JAM_ONSET_FRACTION <= 0.6) };
        let at: Vec<f64> = p.vlines.iter().map(|v| v.at).collect();
        assert_eq!(at.len(), 2);
        for a in at {
            assert!((a - 3.6).abs() < 1e-12, "{a}");
        }
        assert!(p
            .note
            .as_deref()
            .unwrap()
            .contains("50/50 at 3.60 beads/µm"));
    }
    let Panel::Line(j) = &fig.panels[2] else {
        panic!("jam panel")
    };
    assert_eq!(j.series.len(), 4);
    assert_eq!(j.series[0].y, [0.0, 0.1, 0.6, 0.9]);
    let out = tmp.path().join("figures");
    assert_eq!(fig.save(&out).unwrap().len(), 2);
    let svg = fs::read_to_string(out.join("fundamental.svg")).unwrap();
    for label in [
        "net flux through the middle (beads/s)",
        "70/30 retro",
        "jams against density",
    ] {
        assert!(svg.contains(label), "{label} missing from the SVG");
    }
}
