//! Plots: every figure drawn from tiny synthetic sweep directories (2 replicates) in the layout of
//! docs/sweeps.md. (The sigmoid fit's own tests are in crates/io/tests/fit.rs.)

use axonjam_io::results::axis::{CHAIN, DENSITY, FISSION, FUSION, STIFFNESS};
use axonjam_io::results::{field_names, TimeseriesRow};
use axonjam_viz::plot::data::Sweep;
use axonjam_viz::plot::{detect, plot_dir, plot_sweep};
use std::fmt::Write as _;
use std::fs;
use std::path::Path;

/// The columns of a synthetic aggregate/pNNN.csv: those the run writer writes (after `t_s`).
fn series() -> &'static [&'static str] {
    &field_names::<TimeseriesRow>()[1..]
}

/// Writes a synthetic sweep directory with `points` (each a list of axis values, in `axes`
/// order) and 2 replicates. Relief time grows with the point index; a point whose first value
/// is `unrelieved_at` never relieves (empty relief cells).
fn write_sweep(dir: &Path, axes: &[&str], points: &[Vec<f64>], unrelieved: Option<usize>) {
    let reps = 2;
    fs::create_dir_all(dir.join("aggregate")).unwrap();
    let ax = axes.join(",");
    let mut cond = format!("point,{ax},replicate,seed,relief_time_s,relieved,min_nematic_order,t_min_nematic_order_s,shape_factor_at_min_nematic,max_dilation,min_mean_abs_vx,exits_back,exits_far,steps,wall_s\n");
    let mut summ = format!("point,{ax},n,relieved_fraction,relief_time_mean_s,relief_time_std_s,min_nematic_order_mean,min_nematic_order_std,min_nematic_order_loaded_mean,min_nematic_order_loaded_std,shape_factor_at_min_nematic_mean,shape_factor_at_min_nematic_std,max_dilation_mean,max_dilation_std\n");
    for (p, vals) in points.iter().enumerate() {
        let vs: Vec<String> = vals.iter().map(|v| format!("{v}")).collect();
        let vs = vs.join(",");
        let base = 2.0 + p as f64;
        let mut reliefs = Vec::new();
        for r in 0..reps {
            // Point 1 of a sweep with `unrelieved` = Some(p) is partly relieved (1 of 2).
            let relief = if unrelieved == Some(p) || (unrelieved == Some(p + 1) && r == 1) {
                None
            } else {
                Some(base + 0.5 * r as f64)
            };
            if let Some(t) = relief {
                reliefs.push(t);
            }
            let rt = relief.map(|t| t.to_string()).unwrap_or_default();
            writeln!(
                cond,
                "{p},{vs},{r},{},{rt},{},{},{},{},{},0.4,10,12,1000,0.1",
                1000 + p * 10 + r,
                relief.is_some() as u8,
                0.9 - 0.05 * p as f64 - 0.01 * r as f64,
                1.0 + 0.1 * p as f64,
                0.35 + 0.01 * r as f64,
                0.05 * p as f64,
            )
            .unwrap();
        }
        let (rm, rs) = match reliefs.len() {
            0 => (String::new(), String::new()),
            1 => (reliefs[0].to_string(), String::new()),
            _ => (
                ((reliefs[0] + reliefs[1]) / 2.0).to_string(),
                ((reliefs[0] - reliefs[1]).abs() / 2f64.sqrt()).to_string(),
            ),
        };
        writeln!(
            summ,
            "{p},{vs},{reps},{},{rm},{rs},{},0.007,{},0.01,0.355,0.007,{},0.0",
            reliefs.len() as f64 / reps as f64,
            0.895 - 0.05 * p as f64,
            0.95 - 0.04 * p as f64,
            0.05 * p as f64
        )
        .unwrap();
        let mut agg = String::from("t_s,n");
        for c in series() {
            write!(agg, ",{c}_mean,{c}_std").unwrap();
        }
        agg.push('\n');
        for i in 0..=40 {
            let t = 0.05 * i as f64;
            write!(agg, "{t},{reps}").unwrap();
            for (ci, _) in series().iter().enumerate() {
                let m = 1.0 - 0.3 * (-(t - 1.0).powi(2) * 4.0).exp() * (1.0 + 0.1 * p as f64)
                    + 0.01 * ci as f64;
                write!(agg, ",{m},{}", 0.02 + 0.01 * t).unwrap();
            }
            agg.push('\n');
        }
        fs::write(dir.join(format!("aggregate/p{p:03}.csv")), agg).unwrap();
    }
    fs::write(dir.join("conditions.csv"), cond).unwrap();
    fs::write(dir.join("conditions_summary.csv"), summ).unwrap();
}

fn grid(a: &[f64], b: &[f64]) -> Vec<Vec<f64>> {
    a.iter()
        .flat_map(|&x| b.iter().map(move |&y| vec![x, y]))
        .collect()
}

fn single(a: &[f64]) -> Vec<Vec<f64>> {
    a.iter().map(|&x| vec![x]).collect()
}

const DENS: [f64; 3] = [0.3, 0.6, 0.9];
const RATES: [f64; 6] = [0.0, 0.01, 0.1, 1.0, 10.0, 100.0];

/// The paper's seven sweeps, tiny, under `root`.
fn write_all(root: &Path) {
    write_sweep(&root.join("fig2"), &[DENSITY], &single(&DENS), None);
    write_sweep(
        &root.join("fig3"),
        &[STIFFNESS, DENSITY],
        &grid(&[1e-21, 1e-20, 1e-19], &DENS),
        Some(8),
    );
    write_sweep(
        &root.join("fig4"),
        &[CHAIN, DENSITY],
        &grid(&[1.0, 2.0, 3.0, 4.0, 5.0], &DENS),
        Some(2),
    );
    write_sweep(
        &root.join("fig5-fission"),
        &[FISSION],
        &single(&RATES),
        Some(5),
    );
    write_sweep(&root.join("fig5-fusion"), &[FUSION], &single(&RATES), None);
    write_sweep(
        &root.join("fig5-grid"),
        &[FISSION, FUSION],
        &grid(&RATES, &RATES),
        Some(30),
    );
    write_sweep(
        &root.join("fig6"),
        &[CHAIN, FISSION],
        &[
            vec![5.0, 0.0],
            vec![5.0, 0.1],
            vec![5.0, 1.0],
            vec![5.0, 10.0],
            vec![1.0, 0.0],
        ],
        None,
    );
}

fn check_png(path: &Path, size: (u32, u32)) {
    let bytes = fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let pm = tiny_skia::Pixmap::decode_png(&bytes).unwrap();
    assert_eq!((pm.width(), pm.height()), size, "{}", path.display());
    let inked = pm
        .data()
        .chunks_exact(4)
        .filter(|p| p[0] < 200 || p[1] < 200 || p[2] < 200)
        .count();
    let total = (size.0 * size.1) as usize;
    assert!(
        inked > total / 100,
        "{}: only {inked} of {total} pixels drawn",
        path.display()
    );
}

fn check_svg(path: &Path, labels: &[&str]) {
    let text = fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(text.starts_with("<svg"), "{}", path.display());
    for l in labels {
        assert!(text.contains(l), "{}: no {l:?}", path.display());
    }
}

#[test]
fn every_figure_renders_from_tiny_sweeps() {
    // AXONJAM_PLOT_KEEP=DIR keeps the synthetic sweeps and their figures there, to look at.
    let tmp = tempfile::tempdir().unwrap();
    let keep = std::env::var_os("AXONJAM_PLOT_KEEP").map(std::path::PathBuf::from);
    let root = keep.as_deref().unwrap_or(tmp.path());
    write_all(root);
    let paths = plot_dir(root, None).unwrap();
    let figs = root.join("figures");
    let one = (640, 480);
    let expected: Vec<(&str, (u32, u32), Vec<&str>)> = vec![
        (
            "fig2c",
            (1280, 480),
            vec!["time t (s)", "⟨|vₓ|⟩ / v0", "⟨|v|⟩ / v0", "φ = 0.9 φmax"],
        ),
        ("fig2d", one, vec!["density φ / φmax", "relief time τ (s)"]),
        (
            "fig3b",
            one,
            vec!["time t (s)", "nematic order Sₓ", "k_b = 1e-19 N·m²"],
        ),
        ("fig3c", one, vec!["density φ / φmax", "minimum Sₓ"]),
        ("fig3d", one, vec!["time t (s)", "shape factor SF"]),
        ("fig3e", one, vec!["SF at minimum Sₓ"]),
        ("fig3f", one, vec!["relief time τ (s)", "n.r."]),
        (
            "fig3c_loaded",
            one,
            vec![
                "density φ / φmax",
                "minimum Sₓ, n_beads ≥ N/2",
                "loaded window",
            ],
        ),
        (
            "s2",
            (1280, 960),
            vec!["time t (s)", "nematic order Sₓ", "shape factor SF"],
        ),
        (
            "fig4b",
            one,
            vec!["density φ / φmax", "minimum Sₓ", "N = 5"],
        ),
        ("fig4c", one, vec!["SF at minimum Sₓ"]),
        ("fig4d", one, vec!["relief time τ (s)"]),
        (
            "fig4b_loaded",
            one,
            vec!["minimum Sₓ, n_beads ≥ N/2", "N = 5"],
        ),
        (
            "s3",
            (1920, 960),
            vec!["time t (s)", "nematic order Sₓ", "shape factor SF"],
        ),
        (
            "fig5a",
            one,
            vec!["time t (s)", "mean chain length (beads)", "k_fis = 0.1 s⁻¹"],
        ),
        ("fig5b", one, vec!["nematic order Sₓ"]),
        ("fig5c", one, vec!["shape factor SF"]),
        (
            "fig5g",
            one,
            vec!["log10 k_fission (k in s⁻¹)", "relief time τ (s)"],
        ),
        (
            "fig5d",
            one,
            vec!["mean chain length (beads)", "k_fus = 1 s⁻¹"],
        ),
        ("fig5e", one, vec!["nematic order Sₓ"]),
        ("fig5f", one, vec!["shape factor SF"]),
        (
            "fig5h",
            one,
            vec!["log10 k_fusion (k in s⁻¹)", "relief time τ (s)"],
        ),
        (
            "fig5i",
            one,
            vec![
                "fission rate k_fis (s⁻¹)",
                "fusion rate k_fus (s⁻¹)",
                "n.r.",
            ],
        ),
        (
            "fig6b",
            one,
            vec!["time t (s)", "max dilation ρ/R0 − 1", "N = 1 (granular)"],
        ),
        ("fig6c", one, vec!["⟨|vₓ|⟩ / v0"]),
        (
            "fig6d",
            one,
            vec!["N_chain, k_fis (s⁻¹)", "relief time τ (s)"],
        ),
    ];
    for (name, size, labels) in &expected {
        let png = figs.join(format!("{name}.png"));
        let svg = figs.join(format!("{name}.svg"));
        assert!(
            paths.contains(&png) && paths.contains(&svg),
            "{name} not returned"
        );
        check_png(&png, *size);
        check_svg(&svg, labels);
    }
    // Exactly these figures and the two fit files, nothing else (no stray .part files).
    let mut written: Vec<String> = fs::read_dir(&figs)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    written.sort();
    assert_eq!(written.len(), 2 * expected.len() + 2, "{written:?}");
    for j in ["fig5g_sigmoid.json", "fig5h_sigmoid.json"] {
        let v: serde_json::Value =
            serde_json::from_str(&fs::read_to_string(figs.join(j)).unwrap()).unwrap();
        assert!(v["fit"]["x0_log10_rate"].is_f64(), "{j}: {v}");
        assert!(v["fit"]["w_decades"].as_f64().unwrap() > 0.0, "{j}");
    }
    // Fission point 5 (100 /s) never relieved: listed, not fitted.
    let v: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(figs.join("fig5g_sigmoid.json")).unwrap())
            .unwrap();
    assert_eq!(v["rates_never_relieved"], serde_json::json!([100.0]));
    assert_eq!(v["fit"]["n"], 7); // rates 0.01..10: 2 + 2 + 2 + 1 relieved replicates
}

#[test]
fn figures_are_detected_by_axes_and_can_be_forced() {
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path();
    write_all(root);
    let names = |d: &str| -> Vec<&str> {
        detect(&Sweep::load(&root.join(d)).unwrap())
            .iter()
            .map(|f| f.name)
            .collect()
    };
    assert_eq!(names("fig2"), ["fig2"]);
    assert_eq!(names("fig3"), ["fig3", "s2"]);
    assert_eq!(names("fig4"), ["fig4", "s3"]);
    assert_eq!(names("fig5-fission"), ["fig5-fission"]);
    assert_eq!(names("fig5-grid"), ["fig5-grid"]);
    assert_eq!(names("fig6"), ["fig6"]);
    // The fission-only panels from the grid (fusion held at 0), into another directory.
    let out = root.join("forced");
    let paths = plot_sweep(&root.join("fig5-grid"), &out, Some("fig5-fission")).unwrap();
    assert_eq!(paths.len(), 9, "{paths:?}");
    check_png(&out.join("fig5a.png"), (640, 480));
    // A single sweep directory: its figures only, into DIR/figures.
    let paths = plot_dir(&root.join("fig2"), Some("fig2")).unwrap();
    assert_eq!(paths.len(), 4);
    assert!(root.join("fig2/figures/fig2d.svg").is_file());
    // Errors name the problem.
    let e = plot_dir(root, Some("fig9")).unwrap_err();
    assert!(e.to_string().contains("unknown figure \"fig9\""), "{e}");
    let e = plot_dir(&root.join("fig2"), Some("fig3")).unwrap_err();
    assert!(e.to_string().contains("no figure matches"), "{e}");
    let empty = root.join("empty");
    fs::create_dir_all(&empty).unwrap();
    assert!(plot_dir(&empty, None)
        .unwrap_err()
        .to_string()
        .contains("no sweep directory"));
}
