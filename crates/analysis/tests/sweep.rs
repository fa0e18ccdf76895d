//! Aggregation of sweep directories: conditions.csv, conditions_summary.csv, aggregate/ and
//! sweep_summary.json from synthetic run directories, and the loaded-window minimum.

use axonjam_analysis::sweep::{
    aggregate, dilation_course, late_window, loaded_order, run_target_beads, stalled_time,
    DilationCourse, LateWindow, END_WINDOW_S, PLATEAU_FRACTION,
};
use axonjam_io::results::summary_stat_columns;
use axonjam_io::sweep::{record_failure, Plan, SweepSpec};
use std::fs;
use std::path::Path;

fn plan(text: &str) -> Plan {
    SweepSpec::parse(text)
        .unwrap_or_else(|e| panic!("{}", e.message()))
        .expand()
        .unwrap_or_else(|e| panic!("{}", e.message()))
}

// ---------------------------------------------------------------------------------------------
// Aggregation on synthetic run directories
// ---------------------------------------------------------------------------------------------

fn write_run(dir: &Path, series: &[(f64, f64, f64)], relief: Option<f64>, min_s: f64, wall: f64) {
    fs::create_dir_all(dir).unwrap();
    let mut ts = String::from("t_s,a,b,label\n");
    for (t, a, b) in series {
        ts.push_str(&format!("{t:.6},{a},{b},x\n"));
    }
    fs::write(dir.join("timeseries.csv"), ts).unwrap();
    let summary = serde_json::json!({
        "relief_time_s": relief,
        "min_nematic_order": min_s,
        "t_min_nematic_order_s": 0.1,
        "shape_factor_at_min_nematic": 0.4,
        "max_dilation": 0.0,
        "steps": 100,
        "retried_steps": 2,
        "wall_s": wall,
        "min_mean_abs_vx": 0.5,
        "exits_far_antero": 1,
        "exits_far_retro": 2,
        "exits_back_antero": 3,
        "exits_back_retro": 4,
    });
    fs::write(dir.join("summary.json"), summary.to_string()).unwrap();
}

fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header = r.headers().unwrap().iter().map(str::to_string).collect();
    let rows = r
        .records()
        .map(|rec| rec.unwrap().iter().map(str::to_string).collect())
        .collect();
    (header, rows)
}

fn col(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
}

#[test]
fn aggregation_of_known_series() {
    let p = plan(
        r#"
        replicates = 3
        [axes]
        "mitochondria.density_fraction" = [0.3, 0.6]
        "#,
    );
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    p.write(d).unwrap();
    // Point 0: replicate r has a = r + 1 (1, 2, 3 → mean 2, std 1) and b = 10 (std 0);
    // replicate 2 ended early, after t = 0.05.
    let full = |v: f64| {
        vec![
            (0.0, v, 10.0),
            (0.05, v, 10.0),
            (0.1, v, 10.0),
            (0.15, v, 10.0),
        ]
    };
    write_run(&d.join("runs/p000-r00"), &full(1.0), Some(1.0), 0.5, 1.0);
    write_run(&d.join("runs/p000-r01"), &full(2.0), Some(3.0), 0.7, 1.0);
    write_run(
        &d.join("runs/p000-r02"),
        &[(0.0, 3.0, 10.0), (0.05, 3.0, 10.0), (0.07, 3.0, 10.0)],
        None,
        0.9,
        1.0,
    );
    // Point 1: one complete, one failed, one never run.
    write_run(&d.join("runs/p001-r00"), &full(5.0), None, 0.2, 2.0);
    record_failure(&d.join("runs/p001-r01"), "step 1: boom\nsecond line").unwrap();

    let report = aggregate(d, &p, Some(12.5)).unwrap();
    assert_eq!(report.runs, 6);
    assert_eq!(report.complete, 4);
    assert_eq!(report.failed.len(), 1);
    assert_eq!(report.failed[0].1, "runs/p001-r01");
    assert_eq!(report.failed[0].2, "step 1: boom second line");
    assert_eq!(report.missing, ["runs/p001-r02"]);

    // conditions.csv: complete runs only.
    let (h, rows) = read_csv(&d.join("conditions.csv"));
    let expected_header = [
        "point",
        "mitochondria.density_fraction",
        "replicate",
        "seed",
        "relief_time_s",
        "relieved",
        "jammed",
        "min_nematic_order",
        "t_min_nematic_order_s",
        "shape_factor_at_min_nematic",
        "target_beads",
        "loaded_min_beads",
        "min_nematic_order_loaded",
        "t_min_nematic_order_loaded_s",
        "shape_factor_at_min_nematic_loaded",
        "nematic_order_end_loaded",
        "shape_factor_end_loaded",
        "mean_shape_factor_loaded",
        "mean_shape_factor_tail",
        "stalled_s",
        "max_dilation",
        "t_peak_dilation_s",
        "dilation_end",
        "min_mean_abs_vx",
        "exits_back",
        "exits_far",
        "max_leaked_beads",
        "steps",
        "retried_steps",
        "flux_middle_antero_per_s",
        "flux_middle_retro_per_s",
        "inflow_antero_per_s",
        "inflow_retro_per_s",
        "outflow_antero_per_s",
        "outflow_retro_per_s",
        "central_density_antero_per_um",
        "central_density_retro_per_um",
        "refused_antero",
        "refused_retro",
        "jam_count",
        "jam_mean_lifetime_s",
        "jam_time_fraction",
        "wall_s",
    ];
    assert_eq!(h, expected_header);
    // A burst run has no steady traffic: its steady columns are empty.
    assert_eq!(rows[0][col(&h, "flux_middle_antero_per_s")], "");
    assert_eq!(rows[0][col(&h, "jam_count")], "");
    assert_eq!(rows.len(), 4);
    assert_eq!(
        rows[0][..6],
        ["0", "0.3", "0", &p.runs[0].seed.to_string(), "1.0", "1"]
    );
    assert_eq!(rows[2][col(&h, "relief_time_s")], "");
    assert_eq!(rows[2][col(&h, "relieved")], "0");
    assert_eq!(rows[3][col(&h, "mitochondria.density_fraction")], "0.6");
    assert_eq!(rows[0][col(&h, "exits_back")], "7");
    assert_eq!(rows[0][col(&h, "exits_far")], "3");
    assert_eq!(rows[0][col(&h, "retried_steps")], "2");
    // These series have no n_beads / nematic_order columns: no loaded window, empty cells.
    assert_eq!(rows[0][col(&h, "target_beads")], "");
    assert_eq!(rows[0][col(&h, "min_nematic_order_loaded")], "");

    // conditions_summary.csv: relief statistics over relieved replicates only.
    let (h, rows) = read_csv(&d.join("conditions_summary.csv"));
    assert_eq!(rows.len(), 2);
    let f = |r: &Vec<String>, name: &str| -> Option<f64> {
        let c = &r[col(&h, name)];
        (!c.is_empty()).then(|| c.parse().unwrap())
    };
    let close = |a: Option<f64>, b: f64| assert!((a.unwrap() - b).abs() < 1e-12, "{a:?} vs {b}");
    assert_eq!(f(&rows[0], "n"), Some(3.0));
    close(f(&rows[0], "relieved_fraction"), 2.0 / 3.0);
    close(f(&rows[0], "relief_time_mean_s"), 2.0);
    close(f(&rows[0], "relief_time_std_s"), 2f64.sqrt());
    close(f(&rows[0], "min_nematic_order_mean"), 0.7);
    close(f(&rows[0], "min_nematic_order_std"), 0.2);
    close(f(&rows[0], "shape_factor_at_min_nematic_std"), 0.0);
    assert_eq!(f(&rows[1], "n"), Some(1.0));
    close(f(&rows[1], "relieved_fraction"), 0.0);
    assert_eq!(f(&rows[1], "relief_time_mean_s"), None);
    assert_eq!(f(&rows[1], "relief_time_std_s"), None);
    close(f(&rows[1], "min_nematic_order_mean"), 0.2);
    assert_eq!(f(&rows[1], "min_nematic_order_std"), None);

    // aggregate/p000.csv: union of sample times; n drops after replicate 2 ended.
    let (h, rows) = read_csv(&d.join("aggregate/p000.csv"));
    assert_eq!(h, ["t_s", "n", "a_mean", "a_std", "b_mean", "b_std"]);
    let table: Vec<Vec<f64>> = rows
        .iter()
        .map(|r| r.iter().map(|c| c.parse().unwrap_or(f64::NAN)).collect())
        .collect();
    let times: Vec<f64> = table.iter().map(|r| r[0]).collect();
    assert_eq!(times, [0.0, 0.05, 0.07, 0.1, 0.15]);
    let n: Vec<f64> = table.iter().map(|r| r[1]).collect();
    assert_eq!(n, [3.0, 3.0, 1.0, 2.0, 2.0]);
    for r in &table[..2] {
        assert_eq!(r[2], 2.0); // mean of 1, 2, 3
        assert_eq!(r[3], 1.0); // sample std
        assert_eq!((r[4], r[5]), (10.0, 0.0));
    }
    assert_eq!(table[2][2], 3.0);
    assert!(rows[2][3].is_empty(), "std of one replicate is empty");
    for r in &table[3..] {
        assert_eq!(r[2], 1.5);
        assert!((r[3] - 0.5f64.sqrt()).abs() < 1e-15);
    }
    let (_, rows) = read_csv(&d.join("aggregate/p001.csv"));
    assert_eq!(rows.len(), 4);
    assert!(rows.iter().all(|r| r[1] == "1"));

    // sweep_summary.json.
    let s: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(d.join("sweep_summary.json")).unwrap()).unwrap();
    assert_eq!(s["points"], 2);
    assert_eq!(s["replicates"], 3);
    assert_eq!(s["runs_complete"], 4);
    assert_eq!(s["runs_failed"], 1);
    assert_eq!(s["runs_missing"], 1);
    assert_eq!(s["wall_s"], 12.5);
    assert_eq!(s["axes"][0]["key"], "mitochondria.density_fraction");

    // No temporary files are left behind.
    for dir in [d.to_path_buf(), d.join("aggregate")] {
        for e in fs::read_dir(dir).unwrap() {
            let name = e.unwrap().file_name().to_string_lossy().into_owned();
            assert!(!name.ends_with(".part"), "{name}");
        }
    }
}

#[test]
fn differing_timeseries_columns_are_an_error() {
    let p = plan("replicates = 2\n");
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    write_run(&d.join("runs/p000-r00"), &[(0.0, 1.0, 1.0)], None, 0.5, 1.0);
    write_run(&d.join("runs/p000-r01"), &[(0.0, 1.0, 1.0)], None, 0.5, 1.0);
    fs::write(d.join("runs/p000-r01/timeseries.csv"), "t_s,a\n0.0,1\n").unwrap();
    let e = aggregate(d, &p, None).unwrap_err().to_string();
    assert!(e.contains("runs/p000-r01/timeseries.csv"), "{e}");
}

// ---------------------------------------------------------------------------------------------
// The loaded-window minimum of the nematic order
// ---------------------------------------------------------------------------------------------

const TS_HEADER: &str = "t_s,n_beads,nematic_order,shape_factor";

/// A run of target N = 81 (0.3 φmax): filling, loaded, draining. The whole-run minimum over
/// samples with beads is −0.4 (3 beads left at t = 0.35); the loaded window (n_beads ≥ 40.5)
/// holds t = 0.1 … 0.25, whose minimum is 0.88 at t = 0.2 (n_beads = 41, just in), not the
/// 0.1 at t = 0.3 (n_beads = 40, just out), nor the −0.4 of the tail.
const KNOWN: [(f64, f64, f64, f64); 9] = [
    (0.0, 10.0, 1.0, 0.4),
    (0.05, 30.0, 0.2, 0.3),
    (0.1, 60.0, 0.95, 0.36),
    (0.15, 81.0, 0.92, 0.35),
    (0.2, 41.0, 0.88, 0.33),
    (0.25, 50.0, 0.88, 0.2),
    (0.3, 40.0, 0.1, 0.1),
    (0.35, 3.0, -0.4, 0.05),
    (0.4, 0.0, 0.0, 0.0),
];

fn known_series(scale_s: f64) -> String {
    let mut ts = format!("{TS_HEADER}\n");
    for (t, n, s, sf) in KNOWN {
        let s = if s > 0.5 { s * scale_s } else { s };
        ts.push_str(&format!("{t:.6},{n},{s:.6},{sf:.6}\n"));
    }
    ts
}

fn rows_of(text: &str) -> (Vec<String>, Vec<Vec<Option<f64>>>) {
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|c| c.parse().ok()).collect())
        .collect();
    (header, rows)
}

#[test]
fn loaded_window_minimum_of_a_known_series() {
    let (h, rows) = rows_of(&known_series(1.0));
    let l = loaded_order(&h, &rows, Some(81)).unwrap();
    assert_eq!(l.target_beads, 81);
    assert!(l.target_from_config);
    assert_eq!(l.min_nematic_order, Some(0.88));
    assert_eq!(l.t_min_s, Some(0.2), "the first of two equal minima");
    assert_eq!(l.shape_factor_at_min, Some(0.33));
    // Without a configured N: the largest n_beads of the series (81 here), the same window.
    let f = loaded_order(&h, &rows, None).unwrap();
    assert_eq!((f.target_beads, f.target_from_config), (81, false));
    assert_eq!(f.min_nematic_order, Some(0.88));
    // A larger N moves the threshold: N = 120 needs ≥ 60 beads, leaving t = 0.1 and 0.15.
    let big = loaded_order(&h, &rows, Some(120)).unwrap();
    assert_eq!(big.min_nematic_order, Some(0.92));
    assert_eq!((big.min_beads, big.window_from_peak), (60.0, false));
    // N never half reached (peak 81 < 1000/2): the window is n_beads ≥ half the peak, 40.5.
    let peak = loaded_order(&h, &rows, Some(1000)).unwrap();
    assert_eq!((peak.min_beads, peak.window_from_peak), (40.5, true));
    assert_eq!(peak.target_beads, 1000);
    assert_eq!(peak.min_nematic_order, Some(0.88));
    assert_eq!(peak.shape_factor_at_min, Some(0.33));
    // No beads at all: no loaded sample (threshold 1), no value (an empty cell), not 0.
    let (h0, r0) = rows_of(&format!("{TS_HEADER}\n0.0,0,0.0,0.0\n0.05,0,0.0,0.0\n"));
    let none = loaded_order(&h0, &r0, Some(81)).unwrap();
    assert_eq!(none.min_nematic_order, None);
    assert_eq!(none.shape_factor_at_min, None);
    // Series without the columns: nothing.
    let (h2, r2) = rows_of("t_s,a\n0.0,1\n");
    assert_eq!(loaded_order(&h2, &r2, Some(81)), None);
}

#[test]
fn loaded_minimum_is_aggregated_from_existing_run_directories() {
    let p = plan("replicates = 2\n[base]\n\"mitochondria.density_fraction\" = 0.3\n");
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    p.write(d).unwrap();
    // Replicate 0: a config.toml that resolves to N = 81 (0.3 φmax, Table 1); replicate 1 has
    // none (the fallback: the series' largest n_beads, also 81) and its loaded values scaled.
    for (r, scale) in [(0, 1.0), (1, 0.5)] {
        let run = d.join(format!("runs/p000-r0{r}"));
        fs::create_dir_all(&run).unwrap();
        fs::write(run.join("timeseries.csv"), known_series(scale)).unwrap();
        let summary = serde_json::json!({
            "relief_time_s": 1.0, "min_nematic_order": -0.4, "t_min_nematic_order_s": 0.35,
            "shape_factor_at_min_nematic": 0.05, "max_dilation": 0.0, "steps": 400,
            "wall_s": 0.1, "min_mean_abs_vx": 0.5,
        });
        fs::write(run.join("summary.json"), summary.to_string()).unwrap();
    }
    fs::write(
        d.join("runs/p000-r00/config.toml"),
        "[mitochondria]\ndensity_fraction = 0.3\n",
    )
    .unwrap();
    assert_eq!(run_target_beads(&d.join("runs/p000-r00")), Some(81));
    assert_eq!(run_target_beads(&d.join("runs/p000-r01")), None);
    aggregate(d, &p, None).unwrap();

    let (h, rows) = read_csv(&d.join("conditions.csv"));
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[0][col(&h, "target_beads")], "81");
    assert_eq!(rows[1][col(&h, "target_beads")], "81");
    assert_eq!(rows[0][col(&h, "loaded_min_beads")], "40.5");
    assert_eq!(rows[0][col(&h, "min_nematic_order")], "-0.4");
    assert_eq!(rows[0][col(&h, "min_nematic_order_loaded")], "0.88");
    assert_eq!(rows[0][col(&h, "t_min_nematic_order_loaded_s")], "0.2");
    assert_eq!(
        rows[0][col(&h, "shape_factor_at_min_nematic_loaded")],
        "0.33"
    );
    // Scaled by 0.5, the loaded samples are 0.475, 0.46, 0.44, 0.44: minimum 0.44 at t = 0.2.
    assert_eq!(rows[1][col(&h, "min_nematic_order_loaded")], "0.44");
    // The whole loaded window (0.1 … 0.25 s) lies within END_WINDOW_S of its end: the end S_x
    // is the mean of 0.95, 0.92, 0.88, 0.88; the tail (0.3, 0.35 s) has SF 0.1, 0.05. No
    // mean_abs_vx column: no stalled time.
    let num = |r: usize, name: &str| rows[r][col(&h, name)].parse::<f64>().unwrap();
    assert!((num(0, "nematic_order_end_loaded") - 0.9075).abs() < 1e-12);
    assert!((num(0, "shape_factor_end_loaded") - 0.31).abs() < 1e-12);
    assert!((num(0, "mean_shape_factor_tail") - 0.075).abs() < 1e-12);
    assert_eq!(rows[0][col(&h, "stalled_s")], "");

    let (h, rows) = read_csv(&d.join("conditions_summary.csv"));
    for c in summary_stat_columns() {
        col(&h, &c);
    }
    let f = |name: &str| rows[0][col(&h, name)].parse::<f64>().unwrap();
    assert!((f("min_nematic_order_loaded_mean") - 0.66).abs() < 1e-12);
    assert!((f("min_nematic_order_loaded_std") - 0.44 / 2f64.sqrt()).abs() < 1e-12);
    assert!((f("shape_factor_at_min_nematic_loaded_mean") - 0.33).abs() < 1e-12);
    assert!((f("min_nematic_order_mean") + 0.4).abs() < 1e-12);
}

#[test]
fn ensemble_series_leave_out_end_samples_and_empty_axons() {
    // The speed of an empty axon as written now (an empty cell) and by older versions (0.0).
    for empty in ["", "0.0"] {
        ensemble_series_leave_out_end_samples_and_empty_axons_written_as(empty);
    }
}

fn ensemble_series_leave_out_end_samples_and_empty_axons_written_as(empty: &str) {
    // Two replicates sampled every 0.05 s (the default run.sample_interval_s). Replicate 1 stops
    // at t = 0.084 s when its last bead leaves and writes an extra row there; at t = 0.05 s
    // replicate 0's axon is momentarily empty (n_beads = 0, no speed).
    let p = plan("replicates = 2\n[base]\n\"mitochondria.density_fraction\" = 0.3\n");
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    p.write(d).unwrap();
    let header = "t_s,n_beads,mean_abs_vx,exits_far\n";
    let series = [
        format!("0.000000,10,1.0,0\n0.050000,0,{empty},10\n0.100000,4,0.5,10\n"),
        format!("0.000000,10,0.8,0\n0.050000,6,0.6,4\n0.084000,0,{empty},10\n"),
    ];
    for (r, body) in series.iter().enumerate() {
        let run = d.join(format!("runs/p000-r0{r}"));
        fs::create_dir_all(&run).unwrap();
        fs::write(run.join("timeseries.csv"), format!("{header}{body}")).unwrap();
        fs::write(
            run.join("config.toml"),
            "[mitochondria]\ndensity_fraction = 0.3\n",
        )
        .unwrap();
        let summary = serde_json::json!({
            "relief_time_s": null, "min_nematic_order": 0.0, "t_min_nematic_order_s": 0.0,
            "shape_factor_at_min_nematic": 0.0, "max_dilation": 0.0, "steps": 100,
            "wall_s": 0.1, "min_mean_abs_vx": 0.0,
        });
        fs::write(run.join("summary.json"), summary.to_string()).unwrap();
    }
    aggregate(d, &p, None).unwrap();
    let (h, rows) = read_csv(&d.join("aggregate/p000.csv"));
    let times: Vec<&str> = rows.iter().map(|r| r[col(&h, "t_s")].as_str()).collect();
    assert_eq!(
        times,
        ["0.0", "0.05", "0.1"],
        "the end sample at 0.084 s is not a grid time"
    );
    let at = |i: usize, name: &str| rows[i][col(&h, name)].parse::<f64>().ok();
    // t = 0.05: both replicates count for n and for the bead and exit counts...
    assert_eq!(at(1, "n"), Some(2.0));
    assert_eq!(at(1, "n_beads_mean"), Some(3.0));
    assert_eq!(at(1, "exits_far_mean"), Some(7.0));
    // ...but the empty axon has no speed: the mean is replicate 1's alone, with no std.
    assert_eq!(at(1, "mean_abs_vx_mean"), Some(0.6));
    assert_eq!(at(1, "mean_abs_vx_std"), None);
    // t = 0.1: only replicate 0 is still running.
    assert_eq!(at(2, "n"), Some(1.0));
    assert_eq!(at(2, "mean_abs_vx_mean"), Some(0.5));
}

#[test]
fn the_relieved_fraction_counts_only_runs_that_jammed() {
    // Four replicates: jammed and relieved at 2 s, jammed and never relieved, never jammed
    // (summary.json `jammed: false`, no relief time), and one from an older version without the
    // key whose minimum ⟨|v_x|⟩ 0.993 v0 says it never jammed either.
    let p = plan("replicates = 4\n[base]\n\"mitochondria.density_fraction\" = 0.3\n");
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    p.write(d).unwrap();
    let runs = [
        serde_json::json!({"relief_time_s": 2.0, "jammed": true, "min_mean_abs_vx": 0.2}),
        serde_json::json!({"relief_time_s": null, "jammed": true, "min_mean_abs_vx": 0.1,
                           "max_leaked_beads": 3}),
        serde_json::json!({"relief_time_s": null, "jammed": false, "min_mean_abs_vx": 0.99}),
        // Older versions gave such a run the time of its minimum as relief time.
        serde_json::json!({"relief_time_s": 1.95, "min_mean_abs_vx": 0.993}),
    ];
    for (r, summary) in runs.iter().enumerate() {
        let run = d.join(format!("runs/p000-r0{r}"));
        fs::create_dir_all(&run).unwrap();
        fs::write(run.join("timeseries.csv"), "t_s,n_beads\n0.000000,1\n").unwrap();
        fs::write(run.join("summary.json"), summary.to_string()).unwrap();
    }
    aggregate(d, &p, None).unwrap();
    let (h, rows) = read_csv(&d.join("conditions.csv"));
    let column =
        |name: &str| -> Vec<&str> { rows.iter().map(|r| r[col(&h, name)].as_str()).collect() };
    assert_eq!(column("jammed"), ["1", "1", "0", "0"]);
    assert_eq!(column("relieved"), ["1", "0", "0", "0"]);
    assert_eq!(column("relief_time_s"), ["2.0", "", "", ""]);
    assert_eq!(column("max_leaked_beads"), ["0", "3", "0", "0"]);
    let (h, rows) = read_csv(&d.join("conditions_summary.csv"));
    let cell = |name: &str| rows[0][col(&h, name)].as_str();
    assert_eq!(cell("n"), "4");
    assert_eq!(cell("jammed"), "2");
    // 1 of the 2 jammed runs relieved (not 1 of 4).
    assert_eq!(cell("relieved_fraction"), "0.5");
    assert_eq!(cell("relief_time_mean_s"), "2.0");
}

// ---------------------------------------------------------------------------------------------
// The end of the loaded window, the draining tail and the time stalled
// ---------------------------------------------------------------------------------------------

/// N = 80 (window n_beads ≥ 40), samples every 0.5 s: filling to t = 1, loaded t = 1 … 7, the
/// order lost at t = 3 (0.5) and back to 0.8 from t = 5, the plateau (n_beads ≥ 0.9 × 80 = 72
/// after the minimum) to t = 7, draining from t = 7.5, empty at t = 9
/// (empty cells, and the 0.0 speed an older version wrote there). ⟨|v_x|⟩ (in v0) is below
/// 0.95 at t = 2 … 4.5: 6 intervals of 0.5 s.
const LATE: [(f64, f64, &str, &str, &str); 19] = [
    (0.0, 10.0, "1", "0.4", "1"),
    (0.5, 30.0, "1", "0.4", "1"),
    (1.0, 60.0, "1", "0.4", "1"),
    (1.5, 80.0, "1", "0.4", "0.96"),
    (2.0, 80.0, "0.9", "0.35", "0.9"),
    (2.5, 80.0, "0.7", "0.3", "0.5"),
    (3.0, 80.0, "0.5", "0.3", "0.3"),
    (3.5, 80.0, "0.5", "0.3", "0.3"),
    (4.0, 80.0, "0.6", "0.3", "0.5"),
    (4.5, 80.0, "0.7", "0.3", "0.94"),
    (5.0, 80.0, "0.8", "0.32", "0.96"),
    (5.5, 80.0, "0.8", "0.32", "1"),
    (6.0, 80.0, "0.8", "0.32", "1"),
    (6.5, 80.0, "0.8", "0.32", "1"),
    (7.0, 75.0, "0.8", "0.32", "1"),
    (7.5, 30.0, "0.2", "0.2", "1"),
    (8.0, 20.0, "0.1", "0.1", "1"),
    (8.5, 5.0, "0.0", "0.0", "1"),
    (9.0, 0.0, "", "", "0.0"),
];

fn late_series() -> (Vec<String>, Vec<Vec<Option<f64>>>) {
    let mut text = String::from("t_s,n_beads,nematic_order,shape_factor,mean_abs_vx\n");
    for (t, n, s, sf, v) in LATE {
        text.push_str(&format!("{t},{n},{s},{sf},{v}\n"));
    }
    rows_of(&text)
}

#[test]
fn end_of_the_loaded_window_and_draining_tail_of_a_known_series() {
    assert_eq!(END_WINDOW_S, 2.0);
    let (h, rows) = late_series();
    let l = loaded_order(&h, &rows, Some(80)).unwrap();
    assert_eq!((l.min_beads, l.min_nematic_order), (40.0, Some(0.5)));
    assert_eq!(PLATEAU_FRACTION, 0.9);
    let w = late_window(&h, &rows, l.min_beads, l.t_min_s);
    // End: t = 5 … 7 (the plateau's last sample, 7, minus 2 s), S_x 0.8, SF 0.32 throughout.
    assert!((w.nematic_order_end.unwrap() - 0.8).abs() < 1e-12, "{w:?}");
    assert!((w.shape_factor_end.unwrap() - 0.32).abs() < 1e-12, "{w:?}");
    // Loaded window t = 1 … 7: 13 samples, SF sum 0.4·2 + 0.35 + 0.3·5 + 0.32·5 = 4.25.
    assert!(
        (w.shape_factor_mean.unwrap() - 4.25 / 13.0).abs() < 1e-12,
        "{w:?}"
    );
    // Tail t = 7.5 … 8.5 (t = 9 has no beads): SF 0.2, 0.1, 0.0.
    assert!((w.shape_factor_tail.unwrap() - 0.1).abs() < 1e-12, "{w:?}");
    // Chains begin to leave at t = 6.5 (60 < 72 beads, still loaded): the plateau ends at 6,
    // the end is t = 4 … 6 (S_x 0.6, 0.7, 0.8, 0.8, 0.8; SF 0.3, 0.3, 0.32, 0.32, 0.32), not
    // the cut-short chains of 6.5 and 7; the tail is unchanged.
    let mut early = rows.clone();
    early[13][1] = Some(60.0);
    early[14][1] = Some(50.0);
    let e = late_window(&h, &early, 40.0, Some(3.0));
    assert!((e.nematic_order_end.unwrap() - 0.74).abs() < 1e-12, "{e:?}");
    assert!((e.shape_factor_end.unwrap() - 0.312).abs() < 1e-12, "{e:?}");
    assert_eq!(e.shape_factor_tail, w.shape_factor_tail);
    // Without the time of the minimum the plateau is sought over the whole window: the same.
    assert_eq!(late_window(&h, &early, 40.0, None), e);
    // Never drained: the run ends loaded, no tail.
    let loaded_to_the_end: Vec<_> = rows[..15].to_vec();
    assert_eq!(
        late_window(&h, &loaded_to_the_end, 40.0, Some(3.0)).shape_factor_tail,
        None
    );
    // No loaded sample, or no n_beads column: nothing, not 0.
    assert_eq!(late_window(&h, &rows, 100.0, None), LateWindow::default());
    let (h2, r2) = rows_of("t_s,nematic_order\n0.0,1\n");
    assert_eq!(late_window(&h2, &r2, 1.0, None), LateWindow::default());
}

#[test]
fn time_stalled_of_a_known_series() {
    let (h, rows) = late_series();
    // Below 0.95 at t = 2, 2.5, 3, 3.5, 4, 4.5; the empty axon at t = 9 (speed 0.0) is not a
    // stall, nor is the t = 0 sample.
    assert!((stalled_time(&h, &rows, 0.95).unwrap() - 3.0).abs() < 1e-12);
    // A lower threshold: only t = 3 and 3.5.
    assert!((stalled_time(&h, &rows, 0.4).unwrap() - 1.0).abs() < 1e-12);
    assert_eq!(stalled_time(&h, &rows, 0.0), Some(0.0));
    // Uneven intervals count by their length: (0, 0.3] stalled, (0.3, 1.0] stalled.
    let (h3, r3) = rows_of("t_s,n_beads,mean_abs_vx\n0,5,0.1\n0.3,5,0.5\n1.0,5,0.2\n1.1,5,1\n");
    assert!((stalled_time(&h3, &r3, 0.95).unwrap() - 1.0).abs() < 1e-12);
    let (h2, r2) = rows_of("t_s,n_beads\n0.0,1\n");
    assert_eq!(stalled_time(&h2, &r2, 0.95), None);
}

#[test]
fn dilation_course_of_a_known_series() {
    // Rises to 0.4 at t = 1.0 (held at 1.5: the first sample counts), back to 0.1 at the end.
    let (h, rows) = rows_of("t_s,max_dilation\n0,0\n0.5,0.2\n1.0,0.4\n1.5,0.4\n2.0,0.1\n");
    assert_eq!(
        dilation_course(&h, &rows),
        DilationCourse {
            t_peak_s: Some(1.0),
            end: Some(0.1)
        }
    );
    // Still rising at the end: the peak is the last sample.
    let (h, rows) = rows_of("t_s,max_dilation\n0,0\n1,0.1\n2,0.3\n");
    let c = dilation_course(&h, &rows);
    assert_eq!((c.t_peak_s, c.end), (Some(2.0), Some(0.3)));
    // A fixed axon (always 0) and a series without the column: no course.
    let (h, rows) = rows_of("t_s,max_dilation\n0,0\n1,0\n");
    assert_eq!(dilation_course(&h, &rows), DilationCourse::default());
    let (h, rows) = rows_of("t_s,n_beads\n0,1\n");
    assert_eq!(dilation_course(&h, &rows), DilationCourse::default());
}
