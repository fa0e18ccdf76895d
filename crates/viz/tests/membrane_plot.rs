//! The membrane-constants figure (`fig6_membrane`) from a tiny synthetic sweep in the layout of
//! docs/sweeps.md: N_chain and the five membrane constants, one at a time.

use axonjam_io::results::axis::{CHAIN, MEMBRANE_CONSTANTS};
use axonjam_viz::plot::chart::Panel;
use axonjam_viz::plot::data::Sweep;
use axonjam_viz::plot::detect;
use axonjam_viz::plot::membrane::{membrane_figure, table_value};
use std::fmt::Write as _;
use std::fs;
use std::path::Path;

const TABLE: [f64; 5] = [5e-19, 1e-15, 2.06e-4, 0.26, 1.0];
const FACTORS: [f64; 2] = [0.01, 100.0];

/// Max dilation of a synthetic point: grows with N's inverse and with the key's log factor.
fn dilation(n: f64, key: usize, log_factor: f64) -> f64 {
    0.5 / n + 0.01 * (key as f64 + 1.0) * log_factor + 0.1
}

/// Every point: per N (5, then 1) Table 1, then each key × each factor. Returns
/// (N, key or None, log10 factor).
fn points() -> Vec<(f64, Option<usize>, f64)> {
    let mut pts = Vec::new();
    for n in [5.0, 1.0] {
        pts.push((n, None, 0.0));
        for k in 0..5 {
            for f in FACTORS {
                pts.push((n, Some(k), f64::log10(f)));
            }
        }
    }
    pts
}

fn write_sweep(dir: &Path) {
    fs::create_dir_all(dir).unwrap();
    // A numerics key varied per point does not hide the figure from detection.
    let axes = std::iter::once(CHAIN)
        .chain(MEMBRANE_CONSTANTS)
        .chain(["run.membrane_interval_steps"])
        .collect::<Vec<_>>()
        .join(",");
    let mut summary = format!(
        "point,{axes},n,jammed,relieved_fraction,relief_time_mean_s,relief_time_std_s,\
         max_dilation_mean,max_dilation_std,t_peak_dilation_s_mean,t_peak_dilation_s_std,\
         dilation_end_mean,dilation_end_std\n"
    );
    let mut runs = format!("point,{axes},replicate,seed,relief_time_s,relieved,max_dilation\n");
    for (p, (n, key, lf)) in points().into_iter().enumerate() {
        let mut values: Vec<String> = vec![format!("{n}")];
        for (k, t) in TABLE.iter().enumerate() {
            let v = if key == Some(k) {
                t * 10f64.powf(lf)
            } else {
                *t
            };
            values.push(format!("{v:e}"));
        }
        values.push(if p % 3 == 0 { "1" } else { "5" }.to_string());
        let values = values.join(",");
        let d = dilation(n, key.unwrap_or(0), if key.is_some() { lf } else { 0.0 });
        writeln!(
            summary,
            "{p},{values},2,2,1,10,1,{d},0.01,{},0.5,{},0.02",
            8.0 + lf,
            0.5 * d
        )
        .unwrap();
        for r in 0..2 {
            writeln!(runs, "{p},{values},{r},{},10,1,{d}", 100 + 2 * p + r).unwrap();
        }
    }
    fs::write(dir.join("conditions_summary.csv"), summary).unwrap();
    fs::write(dir.join("conditions.csv"), runs).unwrap();
}

#[test]
fn the_table_values_are_the_config_defaults() {
    for (key, t) in MEMBRANE_CONSTANTS.iter().zip(TABLE) {
        assert_eq!(table_value(key).unwrap(), t, "{key}");
    }
}

#[test]
fn membrane_figure_draws_one_line_per_constant_through_table_1() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("fig6_membrane");
    write_sweep(&dir);
    let sweep = Sweep::load(&dir).unwrap();
    let names: Vec<&str> = detect(&sweep).iter().map(|f| f.name).collect();
    assert_eq!(names, ["fig6_membrane"]);
    let fig = membrane_figure(&sweep).unwrap();
    assert_eq!(fig.panels.len(), 6);
    for (i, panel) in fig.panels.iter().enumerate() {
        let Panel::Line(p) = panel else {
            panic!("panel {i} is not a line panel")
        };
        let n = if i < 3 { 5.0 } else { 1.0 };
        assert!(p.title.starts_with(&format!("N = {n}:")), "{}", p.title);
        assert_eq!(p.series.len(), 5, "{}", p.title);
        // The dilation panels carry the paper's range, the time panel none.
        assert_eq!(p.hlines.len(), if i % 3 < 2 { 2 } else { 0 }, "{}", p.title);
        for (k, s) in p.series.iter().enumerate() {
            assert_eq!(s.x, [-2.0, 0.0, 2.0], "{} {}", p.title, s.label);
            let want: Vec<f64> =
                s.x.iter()
                    .map(|&lf| {
                        let d = dilation(n, if lf == 0.0 { 0 } else { k }, lf);
                        match i % 3 {
                            0 => d,
                            1 => 0.5 * d,
                            _ => 8.0 + lf,
                        }
                    })
                    .collect();
            for (a, b) in s.y.iter().zip(&want) {
                assert!(
                    (a - b).abs() < 1e-12,
                    "{} {}: {:?} vs {want:?}",
                    p.title,
                    s.label,
                    s.y
                );
            }
        }
    }
    let out = tmp.path().join("figures");
    let paths = fig.save(&out).unwrap();
    assert_eq!(paths.len(), 2);
    let svg = fs::read_to_string(out.join("fig6_membrane.svg")).unwrap();
    for label in [
        "spectrin k_S",
        "drag γ_a",
        "N = 1: largest dilation",
        "log10(value / Table 1)",
    ] {
        assert!(svg.contains(label), "{label} missing from the SVG");
    }
}
