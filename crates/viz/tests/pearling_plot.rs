//! The pearled-axon figure (`pearling`) from tiny synthetic sweeps in the layout of
//! docs/sweeps.md: burst points over the pearl amplitude, with the default injection disc and a
//! fixed one; and steady points over the amplitude.

use axonjam_io::results::axis::{INJECTION_DISC, PEARL_AMPLITUDE};
use axonjam_viz::plot::chart::{Kind, Panel};
use axonjam_viz::plot::data::Sweep;
use axonjam_viz::plot::detect;
use axonjam_viz::plot::pearling::pearling_figure;
use std::fmt::Write as _;
use std::fs;

/// Relief times of three replicates per (a, disc); `None`: never relieved.
fn reliefs(a: f64, disc: bool) -> [Option<f64>; 3] {
    match (a, disc) {
        (0.0, _) => [Some(20.0), Some(26.0), Some(30.0)],
        (0.2, false) => [Some(40.0), None, Some(60.0)],
        (0.2, true) => [Some(35.0), Some(50.0), Some(45.0)],
        _ => [None, None, Some(90.0)],
    }
}

#[test]
fn pearling_figure_draws_relief_medians_and_replicates_per_disc() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("pearling");
    fs::create_dir_all(&dir).unwrap();
    let axes = format!("{PEARL_AMPLITUDE},{INJECTION_DISC}");
    let mut summary = format!(
        "point,{axes},n,jammed,relieved_fraction,min_nematic_order_loaded_mean,\
         min_nematic_order_loaded_std\n"
    );
    let mut runs = format!("point,{axes},replicate,seed,relief_time_s,relieved\n");
    let mut p = 0;
    for disc in [false, true] {
        for a in [0.0, 0.2, 0.4] {
            let d = if disc { "155" } else { "" };
            let times = reliefs(a, disc);
            let relieved = times.iter().filter(|t| t.is_some()).count();
            writeln!(
                summary,
                "{p},{a},{d},3,3,{},{},0.05",
                relieved as f64 / 3.0,
                0.6 - a
            )
            .unwrap();
            for (r, t) in times.iter().enumerate() {
                let t = t.map_or(String::new(), |t| t.to_string());
                let rel = u8::from(!t.is_empty());
                writeln!(runs, "{p},{a},{d},{r},{},{t},{rel}", 10 * p + r).unwrap();
            }
            p += 1;
        }
    }
    fs::write(dir.join("conditions_summary.csv"), summary).unwrap();
    fs::write(dir.join("conditions.csv"), runs).unwrap();
    let sweep = Sweep::load(&dir).unwrap();
    let names: Vec<&str> = detect(&sweep).iter().map(|f| f.name).collect();
    assert_eq!(names, ["pearling"]);
    let fig = pearling_figure(&sweep).unwrap();
    assert_eq!(fig.name, "pearling");
    let Panel::Line(relief) = &fig.panels[0] else {
        panic!("relief panel")
    };
    let labels: Vec<&str> = relief.series.iter().map(|s| s.label.as_str()).collect();
    assert_eq!(
        labels,
        [
            "default disc: median",
            "default disc: replicates",
            "disc 155 nm: median",
            "disc 155 nm: replicates"
        ]
    );
    // Medians with a never-relieved run at t_max (30 s, the default run): 26, 40, 30; and
    // 26, 45, 30.
    assert_eq!(relief.series[0].x, [0.0, 0.2, 0.4]);
    assert_eq!(relief.series[0].y, [26.0, 40.0, 30.0]);
    assert_eq!(relief.series[2].y, [26.0, 45.0, 30.0]);
    assert_eq!(relief.series[1].kind, Kind::Points);
    assert_eq!(relief.series[1].y.len(), 9);
    assert_eq!(
        relief.series[1].y[4], 30.0,
        "a censored replicate sits at t_max"
    );
    assert!(relief.series[1].x.iter().all(|x| x.is_finite()));
    let Panel::Line(relieved) = &fig.panels[1] else {
        panic!("relieved panel")
    };
    assert_eq!(relieved.series[0].y, [1.0, 2.0 / 3.0, 1.0 / 3.0]);
    let Panel::Line(order) = &fig.panels[2] else {
        panic!("order panel")
    };
    for (a, b) in order.series[1].y.iter().zip([0.6, 0.4, 0.2]) {
        assert!((a - b).abs() < 1e-12);
    }
    let out = tmp.path().join("figures");
    assert_eq!(fig.save(&out).unwrap().len(), 2);
    let svg = fs::read_to_string(out.join("pearling.svg")).unwrap();
    assert!(svg.contains("relief time (s)") && svg.contains("disc 155 nm: median"));
}

#[test]
fn pearling_figure_of_steady_points_draws_flux_and_jams() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("pearling_steady");
    fs::create_dir_all(&dir).unwrap();
    let mut summary = format!(
        "point,{PEARL_AMPLITUDE},n,jammed,flux_middle_antero_per_s_mean,\
         flux_middle_antero_per_s_std,flux_middle_retro_per_s_mean,flux_middle_retro_per_s_std,\
         central_density_antero_per_um_mean,central_density_antero_per_um_std,\
         central_density_retro_per_um_mean,central_density_retro_per_um_std,\
         jam_time_fraction_mean,jam_time_fraction_std\n"
    );
    let mut runs = format!("point,{PEARL_AMPLITUDE},replicate,seed,relief_time_s,relieved\n");
    for (p, a) in [0.4, 0.0, 0.2].into_iter().enumerate() {
        writeln!(
            summary,
            "{p},{a},2,0,{},0.1,{},0.05,1,0.1,0.5,0.1,{},0.02",
            2.0 - 2.0 * a,
            1.0 - a,
            a
        )
        .unwrap();
        writeln!(runs, "{p},{a},0,{p},,0").unwrap();
    }
    fs::write(dir.join("conditions_summary.csv"), summary).unwrap();
    fs::write(dir.join("conditions.csv"), runs).unwrap();
    let sweep = Sweep::load(&dir).unwrap();
    let fig = pearling_figure(&sweep).unwrap();
    assert_eq!(fig.name, "pearling-steady");
    let Panel::Line(flux) = &fig.panels[0] else {
        panic!("flux panel")
    };
    assert_eq!(flux.series[0].x, [0.0, 0.2, 0.4]);
    assert_eq!(flux.series[0].y, [2.0, 1.6, 1.2]);
    assert_eq!(flux.series[1].y, [1.0, 0.8, 0.6]);
    let Panel::Line(density) = &fig.panels[1] else {
        panic!("density panel")
    };
    assert_eq!(density.series[0].y, [1.0, 1.0, 1.0]);
    let Panel::Line(jams) = &fig.panels[2] else {
        panic!("jam panel")
    };
    assert_eq!(jams.series[0].y, [0.0, 0.2, 0.4]);
}
