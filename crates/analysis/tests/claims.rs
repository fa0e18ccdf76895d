//! The claims report on synthetic sweep directories whose verdicts are known.

use axonjam_analysis::claims::{
    claim_specs, evaluate, kendall_tau, load_all, load_preset, order_recovery, protocol_rows,
    recovery_class, relative_spread, report, sf_decay_ratio, sigmoid_check, write_report, Claim,
    ClaimSpec, Judged, Recovery, Verdict, PRESETS, SIGMOID_R2,
};
use std::fs;
use std::path::Path;

const STATS: &str = "n,relieved_fraction,relief_time_mean_s,relief_time_std_s,\
min_nematic_order_mean,min_nematic_order_std,min_nematic_order_loaded_mean,\
min_nematic_order_loaded_std,shape_factor_at_min_nematic_mean,shape_factor_at_min_nematic_std,\
shape_factor_at_min_nematic_loaded_mean,shape_factor_at_min_nematic_loaded_std,\
max_dilation_mean,max_dilation_std";

/// One row: varied values, then (n, f, τ̄, loaded min S_x, SF at it, dilation).
type Stats = (usize, f64, Option<f64>, f64, f64, f64);
type Row<'a> = (&'a [&'a str], Stats);

/// The whole-run min S_x and SF written next to the loaded ones: the draining-tail artefact
/// (0: a few unbonded beads left), so a verdict that holds proves the loaded column was judged.
const WHOLE_RUN: f64 = 0.0;

/// Writes `conditions_summary.csv` and its `conditions.csv`: n replicates per point, all
/// jammed, round(f·n) of them relieved at τ̄, the others unrelieved, every replicate at the
/// point's S_x, SF and dilation (no replicate spread: every interval is its point value).
fn write_summary(dir: &Path, keys: &[&str], rows: &[Row]) {
    fs::create_dir_all(dir).unwrap();
    let mut s = format!("point,{},{STATS}\n", keys.join(","));
    let mut c = format!(
        "point,{},replicate,seed,relief_time_s,relieved,jammed,min_nematic_order,\
         shape_factor_at_min_nematic,min_nematic_order_loaded,\
         shape_factor_at_min_nematic_loaded,max_dilation\n",
        keys.join(",")
    );
    for (p, (vals, (n, f, tau, sx, sf, dil))) in rows.iter().enumerate() {
        let t = tau.map(|t| t.to_string()).unwrap_or_default();
        s.push_str(&format!(
            "{p},{},{n},{f},{t},,{WHOLE_RUN},,{sx},,{WHOLE_RUN},,{sf},,{dil},\n",
            vals.join(",")
        ));
        let k = (f * *n as f64).round() as usize;
        for r in 0..*n {
            let (rt, rel) = if r < k { (t.as_str(), 1) } else { ("", 0) };
            c.push_str(&format!(
                "{p},{},{r},{r},{rt},{rel},1,{WHOLE_RUN},{WHOLE_RUN},{sx},{sf},{dil}\n",
                vals.join(",")
            ));
        }
    }
    fs::write(dir.join("conditions_summary.csv"), s).unwrap();
    fs::write(dir.join("conditions.csv"), c).unwrap();
}

fn find<'a>(claims: &'a [Claim], fig: &str) -> &'a Claim {
    claims
        .iter()
        .find(|c| c.figure == fig)
        .unwrap_or_else(|| panic!("no claim {fig}"))
}

const D: &str = "mitochondria.density_fraction";
const N: &str = "mitochondria.beads_per_mitochondrion";

fn fig2(root: &Path, taus: [(f64, Option<f64>); 3]) {
    let dir = root.join("fig2");
    write_summary(
        &dir,
        &[D],
        &[
            (&["0.3"], (10, taus[0].0, taus[0].1, 0.99, 0.36, 0.0)),
            (&["0.6"], (10, taus[1].0, taus[1].1, 0.98, 0.36, 0.0)),
            (&["0.9"], (10, taus[2].0, taus[2].1, 0.7, 0.3, 0.0)),
        ],
    );
    for (p, n) in [81, 162, 243].iter().enumerate() {
        let run = dir.join(format!("runs/p{p:03}-r00"));
        fs::create_dir_all(&run).unwrap();
        fs::write(
            run.join("config.toml"),
            format!("seed = 1\n# n_beads = {n}   # N = floor(...)\n"),
        )
        .unwrap();
        fs::write(run.join("summary.json"), r#"{"generated_beads": 245}"#).unwrap();
    }
}

#[test]
fn kendall_tau_known_values() {
    assert_eq!(kendall_tau(&[1.0, 2.0, 3.0], &[1.0, 5.0, 9.0]), Some(1.0));
    assert_eq!(kendall_tau(&[1.0, 2.0, 3.0], &[9.0, 5.0, 1.0]), Some(-1.0));
    assert_eq!(
        kendall_tau(&[1.0, 2.0, 3.0, 4.0], &[1.0, 3.0, 2.0, 4.0]),
        Some(4.0 / 6.0)
    );
    assert_eq!(kendall_tau(&[1.0, 2.0], &[1.0, 2.0]), None);
}

#[test]
fn nothing_there_is_no_data() {
    let tmp = tempfile::tempdir().unwrap();
    let claims = evaluate(tmp.path());
    assert!(claims.len() >= 15);
    assert!(claims.iter().all(|c| c.verdict == Verdict::NoData));
    let text = report(tmp.path(), "");
    assert!(text.contains("No data (no protocol/conditions_summary.csv)"));
}

#[test]
fn claim_table_rows_and_missing_presets() {
    let specs = claim_specs();
    let tmp = tempfile::tempdir().unwrap();
    let claims = evaluate(tmp.path());
    assert_eq!(claims.len(), specs.len());
    let mut figures: Vec<&str> = specs.iter().map(|s| s.figure).collect();
    figures.sort();
    figures.dedup();
    assert_eq!(figures.len(), specs.len(), "one row per figure panel");
    for (s, c) in specs.iter().zip(&claims) {
        assert!(!s.presets.is_empty(), "{}", s.figure);
        assert!(
            s.presets.iter().all(|p| PRESETS.contains(p)),
            "{}",
            s.figure
        );
        assert_eq!(
            (c.figure.as_str(), c.claim.as_str(), c.rule.as_str()),
            (s.figure, s.claim, s.rule.as_str())
        );
        // Missing data is the table's: the judge never runs, the text names the first preset.
        assert_eq!(
            c.measured,
            format!("no {}/conditions_summary.csv", s.presets[0])
        );
    }
}

#[test]
fn a_row_gets_its_presets_in_order() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = ClaimSpec {
        figure: "Fig X",
        claim: "two presets",
        rule: "both there".into(),
        presets: &["fig4", "fig2"],
        judge: Box::new(|ps| {
            let names: Vec<&str> = ps.iter().map(|p| p.name.as_str()).collect();
            Judged::new(names.join(","), Verdict::Holds)
        }),
    };
    fig2(tmp.path(), [(1.0, Some(3.0)); 3]);
    let c = spec.evaluate(&load_all(tmp.path()));
    assert_eq!(
        (c.measured.as_str(), c.verdict),
        ("no fig4/conditions_summary.csv", Verdict::NoData)
    );
    write_summary(
        &tmp.path().join("fig4"),
        &[N],
        &[(&["5"], (10, 1.0, Some(6.0), 0.95, 0.4, 0.0))],
    );
    let c = spec.evaluate(&load_all(tmp.path()));
    assert_eq!(
        (c.measured.as_str(), c.verdict),
        ("fig4,fig2", Verdict::Holds)
    );
    assert_eq!(
        (c.figure.as_str(), c.rule.as_str()),
        ("Fig X", "both there")
    );
}

#[test]
fn fig2_bead_counts_and_density_trend() {
    let tmp = tempfile::tempdir().unwrap();
    fig2(
        tmp.path(),
        [(1.0, Some(3.0)), (1.0, Some(8.0)), (0.5, Some(12.0))],
    );
    let c = evaluate(tmp.path());
    assert_eq!(find(&c, "Table 1 / Fig 2").verdict, Verdict::Holds);
    assert!(find(&c, "Table 1 / Fig 2")
        .measured
        .contains("generated 245.0"));
    let d = find(&c, "Fig 2D");
    assert_eq!(d.verdict, Verdict::Holds, "{}", d.measured);
    // τ_c at 0.9: 0.5·12 + 0.5·30 = 21 s; the relieved-only mean is labelled as such.
    assert!(
        d.measured.contains("τ_c 21.00 s (relieved 5/10"),
        "{}",
        d.measured
    );
    assert!(d.measured.contains("τ̄ 12.00 s over relieved"));

    // Falling with density: differs. Relieved-only means alone would rise (3 < 8 < 12) but
    // 0.6 relieved rarely: τ_c(0.6) = 0.1·8 + 0.9·30 = 27.8 > τ_c(0.9) = 12.
    fig2(
        tmp.path(),
        [(1.0, Some(3.0)), (0.1, Some(8.0)), (1.0, Some(12.0))],
    );
    assert_eq!(
        find(&evaluate(tmp.path()), "Fig 2D").verdict,
        Verdict::Differs
    );
}

#[test]
fn fig4_order_shape_factor_and_ratio() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("fig4");
    let mut rows: Vec<(Vec<String>, Stats)> = Vec::new();
    for n in 1..=5 {
        for d in ["0.3", "0.6", "0.9"] {
            let sx = if n <= 3 { 0.5 } else { 0.95 };
            let sf = 0.08 * n as f64 + if d == "0.9" { 0.01 } else { 0.0 };
            let tau = match (n, d) {
                (1, "0.9") => 21.0,
                (5, "0.9") => 6.0,
                _ => 4.0,
            };
            rows.push((
                vec![n.to_string(), d.to_string()],
                (10, 1.0, Some(tau), sx, sf, 0.0),
            ));
        }
    }
    let vals: Vec<Vec<&str>> = rows
        .iter()
        .map(|r| r.0.iter().map(|s| s.as_str()).collect())
        .collect();
    let rows2: Vec<Row> = vals
        .iter()
        .zip(&rows)
        .map(|(v, r)| (v.as_slice(), r.1))
        .collect();
    write_summary(&dir, &[N, D], &rows2);
    let c = evaluate(tmp.path());
    assert_eq!(find(&c, "Fig 4B / S3").verdict, Verdict::Holds);
    assert_eq!(find(&c, "Fig 4C").verdict, Verdict::Holds);
    let r = find(&c, "Fig 4D");
    assert_eq!(r.verdict, Verdict::Holds, "{}", r.measured);
    assert!(r.measured.contains("ratio 3.50"));
    assert!(!r.measured.contains("censored"));
}

fn rate_sweep(root: &Path, name: &str, key: &str, taus: &[f64], chain: &[f64], sf: &[f64]) {
    let dir = root.join(name);
    let rates = ["0.0", "0.01", "0.1", "1.0", "10.0", "100.0"];
    let rows: Vec<Row> = rates
        .iter()
        .enumerate()
        .map(|(i, r)| {
            (
                std::slice::from_ref(r),
                (10, 1.0, Some(taus[i]), 0.8, sf[i], 0.0),
            )
        })
        .collect();
    write_summary(&dir, &[key], &rows);
    fs::create_dir_all(dir.join("aggregate")).unwrap();
    for (p, l) in chain.iter().enumerate() {
        // Starts at 5, settles at l from t = 2 s; the window t ≥ 5 s sees only l.
        let mut s = String::from("t_s,n,mean_chain_length_mean,mean_chain_length_std\n");
        for k in 0..=30 {
            let t = k as f64;
            let v = if t < 2.0 { 5.0 } else { *l };
            s.push_str(&format!("{t},10,{v},0.1\n"));
        }
        s.push_str("31,0,,\n");
        fs::write(dir.join(format!("aggregate/p{p:03}.csv")), s).unwrap();
    }
}

#[test]
fn fig5_fission_fusion_and_trends() {
    let tmp = tempfile::tempdir().unwrap();
    let up = [5.0, 5.5, 8.0, 20.0, 25.0, 26.0];
    let down = [20.0, 19.0, 15.0, 6.0, 5.0, 4.5];
    rate_sweep(
        tmp.path(),
        "fig5_fission",
        "lifecycle.fission_rate_per_s",
        &up,
        &[5.0, 4.8, 3.0, 1.2, 1.0, 1.0],
        &[0.36, 0.35, 0.3, 0.1, 0.02, 0.0],
    );
    rate_sweep(
        tmp.path(),
        "fig5_fusion",
        "lifecycle.fusion_rate_per_s",
        &down,
        &[5.0, 5.2, 6.0, 8.0, 11.0, 13.0],
        &[0.3, 0.31, 0.33, 0.35, 0.37, 0.38],
    );
    let c = evaluate(tmp.path());
    for fig in [
        "Fig 5A", "Fig 5C", "Fig 5G", "Fig 5D", "Fig 5E", "Fig 5F", "Fig 5H",
    ] {
        let x = find(&c, fig);
        assert_eq!(x.verdict, Verdict::Holds, "{fig}: {}", x.measured);
    }
    assert!(find(&c, "Fig 5A")
        .measured
        .contains("k=100.0: L̄ late 1.00 (max 5.00)"));
    let g = &find(&c, "Fig 5G").measured;
    assert!(g.starts_with("sigmoid on τ_c at k > 0 (5 rates)"), "{g}");
    assert!(g.contains("; k = 0 (not fitted): τ_c 5.00 s"), "{g}");
    assert!(g.contains("Kendall τ(k, τ_c) 1.000"), "{g}");
    assert!(!g.contains("fails"), "{g}");
    // Rising between 0.1 and 1 s⁻¹: the midpoint lies there.
    let k0: f64 = g
        .split("midpoint k0 = ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .unwrap()
        .parse()
        .unwrap();
    assert!((0.1..=1.0).contains(&k0), "{g}");
    assert!(find(&c, "Fig 5E").measured.contains("(whole run 0.000)"));

    // Swapped: fission shortening, fusion fragmenting -> differs.
    rate_sweep(
        tmp.path(),
        "fig5_fission",
        "lifecycle.fission_rate_per_s",
        &down,
        &[5.0, 5.2, 6.0, 8.0, 11.0, 13.0],
        &[0.3, 0.31, 0.33, 0.35, 0.37, 0.38],
    );
    let c = evaluate(tmp.path());
    for fig in ["Fig 5A", "Fig 5C", "Fig 5G"] {
        assert_eq!(find(&c, fig).verdict, Verdict::Differs, "{fig}");
    }
    assert!(find(&c, "Fig 5G").measured.contains("wrong direction"));

    // Flat relief times: a clear "no sigmoid", no NaN.
    let flat = [20.0; 6];
    rate_sweep(
        tmp.path(),
        "fig5_fission",
        "lifecycle.fission_rate_per_s",
        &flat,
        &[5.0, 4.8, 3.0, 1.2, 1.0, 1.0],
        &[0.36, 0.35, 0.3, 0.1, 0.02, 0.0],
    );
    let g = find(&evaluate(tmp.path()), "Fig 5G").clone();
    assert_eq!(g.verdict, Verdict::Differs);
    assert!(g.measured.contains("no sigmoid"), "{}", g.measured);
    assert!(!g.measured.contains("NaN") && !g.measured.contains("nan"));
}

#[test]
fn sigmoid_check_rules() {
    let rates = [0.0, 0.01, 0.1, 1.0, 10.0, 100.0];
    let curve = |lo: f64, hi: f64, x0: f64, w: f64| -> Vec<f64> {
        rates
            .iter()
            .map(|&k: &f64| {
                let x = if k > 0.0 { k.log10() } else { -9.0 };
                lo + (hi - lo) / (1.0 + (-(x - x0) / w).exp())
            })
            .collect()
    };
    let se = [Some(0.5); 6];
    // A clean rise, midpoint 10^-0.5 s⁻¹: holds; rate 0 is not fitted.
    let up = curve(10.0, 25.0, -0.5, 0.3);
    let c = sigmoid_check(&rates, &up, &se, 1.0);
    assert_eq!(c.verdict, Verdict::Holds, "{}", c.text());
    assert_eq!(c.rates, [0.01, 0.1, 1.0, 10.0, 100.0]);
    let f = c.fit.unwrap();
    assert!(
        (f.x0 + 0.5).abs() < 1e-3 && (f.w - 0.3).abs() < 1e-3,
        "{f:?}"
    );
    assert!(c.r2.unwrap() > 0.999 && c.r2.unwrap() >= SIGMOID_R2);
    // The same curve judged as fusion (must fall): wrong direction.
    let c = sigmoid_check(&rates, &up, &se, -1.0);
    assert_eq!(c.verdict, Verdict::Differs);
    assert!(c.failed.iter().any(|f| f.contains("wrong direction")));
    // A step within the noise: SE 3 s, the change 1 s < 3·SE.
    let small = curve(20.0, 21.0, -0.5, 0.3);
    let c = sigmoid_check(&rates, &small, &[Some(3.0); 6], 1.0);
    assert_eq!(c.verdict, Verdict::Differs);
    assert!(
        c.failed[0].starts_with("no sigmoid: fitted change"),
        "{:?}",
        c.failed
    );
    // Midpoint beyond the swept rates (10^3 s⁻¹): the data only show the start of a rise.
    let late = curve(10.0, 25.0, 3.0, 0.5);
    let c = sigmoid_check(&rates, &late, &se, 1.0);
    assert!(
        c.failed.iter().any(|f| f.contains("outside the swept")),
        "{}",
        c.text()
    );
    // A straight line in log k: no plateau, w at its bound.
    let line: Vec<f64> = rates
        .iter()
        .map(|&k: &f64| 20.0 + 2.0 * k.max(1e-9).log10())
        .collect();
    let c = sigmoid_check(&rates, &line, &se, 1.0);
    assert_eq!(c.verdict, Verdict::Differs);
    assert!(
        c.failed.iter().any(|f| f.contains("upper bound")),
        "{}",
        c.text()
    );
    // Flat: no sigmoid, no R², no NaN anywhere in the text.
    let c = sigmoid_check(&rates, &[7.0; 6], &se, 1.0);
    assert_eq!(c.verdict, Verdict::Differs);
    assert_eq!(c.r2, None);
    assert!(c
        .text()
        .contains("no sigmoid: the condition means are all equal"));
    assert!(!c.text().to_lowercase().contains("nan"));
    // Too few positive rates: no data.
    let c = sigmoid_check(&rates[..4], &up[..4], &se, 1.0);
    assert_eq!(c.verdict, Verdict::NoData);
    // Unknown SE (one replicate): the step is not tested.
    let c = sigmoid_check(&rates, &up, &[None; 6], 1.0);
    assert_eq!(c.verdict, Verdict::Holds);
    assert!(c.text().contains("no SE: step not tested"));
}

#[test]
fn fig5_grid_signs() {
    let tmp = tempfile::tempdir().unwrap();
    let rates = ["0.0", "0.1", "10.0"];
    let mut vals = Vec::new();
    for (i, a) in rates.iter().enumerate() {
        for (j, b) in rates.iter().enumerate() {
            vals.push(([*a, *b], 10.0 + 5.0 * i as f64 - 3.0 * j as f64));
        }
    }
    let rows: Vec<Row> = vals
        .iter()
        .map(|(v, t)| (v.as_slice(), (10, 1.0, Some(*t), 0.8, 0.3, 0.0)))
        .collect();
    write_summary(
        &tmp.path().join("fig5_grid"),
        &[
            "lifecycle.fission_rate_per_s",
            "lifecycle.fusion_rate_per_s",
        ],
        &rows,
    );
    let x = find(&evaluate(tmp.path()), "Fig 5I").clone();
    assert_eq!(x.verdict, Verdict::Holds, "{}", x.measured);
    assert!(x
        .measured
        .contains("along fission 1.000, along fusion -1.000"));
}

#[test]
fn fig6_dilation_and_relief() {
    let tmp = tempfile::tempdir().unwrap();
    let keys = [N, "lifecycle.fission_rate_per_s"];
    let write = |d5: f64, d1: f64| {
        let rows: Vec<Row> = vec![
            (&["5", "0.0"], (10, 1.0, Some(8.0), 0.8, 0.3, d5)),
            (&["5", "0.1"], (10, 1.0, Some(9.0), 0.8, 0.3, 0.35)),
            (&["1", "0.0"], (10, 0.5, Some(20.0), 0.0, 0.0, d1)),
        ];
        write_summary(&tmp.path().join("fig6"), &keys, &rows);
    };
    write(0.3, 0.6);
    let c = evaluate(tmp.path());
    assert_eq!(find(&c, "Fig 6B").verdict, Verdict::Holds);
    assert_eq!(find(&c, "Fig 6D").verdict, Verdict::Holds);
    write(0.75, 0.44); // the order the single runs of docs/deformable-axon.md found
    assert_eq!(
        find(&evaluate(tmp.path()), "Fig 6B").verdict,
        Verdict::Differs
    );
}

#[test]
fn protocol_table_and_report_file() {
    let tmp = tempfile::tempdir().unwrap();
    let keys = [
        "protocol.stop_generation",
        "protocol.exit",
        "protocol.injection_interval_s_per_bead",
        D,
        N,
    ];
    let mut vals: Vec<(Vec<&str>, f64)> = Vec::new();
    for (exit, good) in [("any", true), ("far", false)] {
        for (d, n, t) in [
            ("0.3", "5", 3.0),
            ("0.6", "5", 6.0),
            ("0.9", "5", 9.0),
            ("0.9", "1", 20.0),
        ] {
            let t = if good { t } else { 30.0 - t };
            vals.push((vec!["generated", exit, "0.01", d, n], t));
        }
    }
    let rows: Vec<Row> = vals
        .iter()
        .map(|(v, t)| (v.as_slice(), (2, 1.0, Some(*t), 0.8, 0.3, 0.0)))
        .collect();
    write_summary(&tmp.path().join("protocol"), &keys, &rows);
    let p = load_preset(&tmp.path().join("protocol"), "protocol").unwrap();
    let r = protocol_rows(&p);
    assert_eq!(r.len(), 2);
    assert_eq!(
        (r[0].exit.as_str(), r[0].density_trend, r[0].chain_trend),
        ("any", Verdict::Holds, Verdict::Holds)
    );
    assert_eq!(
        (r[1].exit.as_str(), r[1].density_trend, r[1].chain_trend),
        ("far", Verdict::Differs, Verdict::Differs)
    );
    let path = write_report(tmp.path(), "header line").unwrap();
    let text = fs::read_to_string(path).unwrap();
    assert!(text.starts_with("# Reproduction of the paper's claims\n\nheader line"));
    assert!(text.contains("both of the paper's trends: (generated, any, 0.01)."));
    assert!(
        text.contains("over the relieved \nreplicates only") || text.contains("over the relieved")
    );
    assert!(text.contains("| Fig 4D |"));
}

#[test]
fn fig3_order_rows_judge_the_loaded_minimum() {
    let tmp = tempfile::tempdir().unwrap();
    let kb = "mitochondria.bending_rigidity_n_m2";
    let mut vals: Vec<([&str; 2], f64)> = Vec::new();
    for k in ["1e-21", "1e-20", "1e-19"] {
        for d in ["0.3", "0.6", "0.9"] {
            let sx = match (k, d) {
                ("1e-19", _) => 0.95,
                ("1e-21", "0.9") => 0.4,
                _ => 0.8,
            };
            vals.push(([k, d], sx));
        }
    }
    let rows: Vec<Row> = vals
        .iter()
        .map(|(v, sx)| (v.as_slice(), (10, 1.0, Some(5.0), *sx, 0.3, 0.0)))
        .collect();
    write_summary(&tmp.path().join("fig3"), &[kb, D], &rows);
    let c = evaluate(tmp.path());
    // The whole-run minima are all 0 (WHOLE_RUN): judged on them, 3C would differ.
    let x = find(&c, "Fig 3C");
    assert_eq!(x.verdict, Verdict::Holds, "{}", x.measured);
    assert!(
        x.measured
            .contains("φ 0.3: min S_x loaded 0.950 (whole run 0.000)"),
        "{}",
        x.measured
    );
    let x = find(&c, "Fig 3D / S2");
    assert_eq!(x.verdict, Verdict::Holds, "{}", x.measured);
}

#[test]
fn censored_standard_error_known_value() {
    use axonjam_analysis::claims::PointStats;
    // 4 replicates, 2 relieved at 10 ± 2 s (sample std), 2 unrelieved at t_max = 30 s: the
    // censored values have mean 20 s and sample variance
    // ((k−1)s² + k·m² + (n−k)·T² − n·τ_c²)/(n − 1) = (4 + 200 + 1800 − 1600)/3 = 404/3.
    let p = PointStats {
        preset: "fig4".into(),
        point: 0,
        values: Default::default(),
        n: 4,
        jammed: 4,
        relieved_fraction: Some(0.5),
        relief_mean_s: Some(10.0),
        relief_std_s: Some(2.0),
        min_nematic_mean: None,
        min_nematic_loaded_mean: None,
        shape_factor_mean: None,
        shape_factor_loaded_mean: None,
        max_dilation_mean: None,
        nematic_end_loaded_mean: None,
        shape_factor_end_loaded_mean: None,
        shape_factor_over_loaded_mean: None,
        shape_factor_over_tail_mean: None,
        stalled_mean_s: None,
        min_speed_mean: None,
        t_max_s: 30.0,
        runs: Vec::new(),
    };
    assert_eq!(p.censored_relief_s(), Some(20.0));
    let se = p.censored_relief_se_s().unwrap();
    assert!((se - (404.0f64 / 3.0 / 4.0).sqrt()).abs() < 1e-12, "{se}");
    // All unrelieved: every value is t_max, no spread.
    let q = PointStats {
        relieved_fraction: Some(0.0),
        relief_mean_s: None,
        relief_std_s: None,
        ..p.clone()
    };
    assert_eq!(q.censored_relief_se_s(), Some(0.0));
    // One replicate: unknown.
    let r = PointStats {
        n: 1,
        jammed: 1,
        ..p.clone()
    };
    assert_eq!(r.censored_relief_se_s(), None);
    // A fifth replicate that never jammed changes nothing: τ_c and its error are over the
    // jammed replicates, and the text says how many there were.
    let s = PointStats { n: 5, ..p.clone() };
    assert_eq!(s.censored_relief_s(), Some(20.0));
    assert_eq!(s.censored_relief_se_s(), p.censored_relief_se_s());
    assert!(
        s.relief_text().contains("relieved 2/4 jammed of 5"),
        "{}",
        s.relief_text()
    );
    assert!(
        p.relief_text().contains("relieved 2/4,"),
        "{}",
        p.relief_text()
    );
    // None jammed: no relief time at all (not t_max, not 0).
    let calm = PointStats {
        n: 3,
        jammed: 0,
        relieved_fraction: None,
        relief_mean_s: None,
        relief_std_s: None,
        ..p
    };
    assert_eq!(calm.censored_relief_s(), None);
    assert_eq!(calm.relief_text(), "never jammed (0/3 replicates)");
}

#[test]
fn the_report_names_the_runs_that_leaked() {
    use axonjam_analysis::claims::leaked_runs;
    let tmp = tempfile::tempdir().unwrap();
    let fig6 = tmp.path().join("fig6");
    fs::create_dir_all(&fig6).unwrap();
    fs::write(
        fig6.join("conditions.csv"),
        format!("point,{N},replicate,seed,max_leaked_beads\n0,5,0,1,0\n0,5,1,2,0\n1,1,0,3,17\n"),
    )
    .unwrap();
    let (complete, leaked) = leaked_runs(tmp.path());
    assert_eq!(complete, 3);
    assert_eq!(leaked, [("fig6".into(), "runs/p001-r00".into(), 17)]);
    let text = report(tmp.path(), "");
    assert!(
        text.contains("## Runs with leaked beads\n\n1 of the 3 complete runs had beads outside")
            && text.contains("`fig6/runs/p001-r00` (17)"),
        "{text}"
    );
    fs::write(
        fig6.join("conditions.csv"),
        format!("point,{N},replicate,seed,max_leaked_beads\n0,5,0,1,0\n"),
    )
    .unwrap();
    assert!(report(tmp.path(), "")
        .contains("No bead was outside the membrane at any sample of the 1 complete runs."));
}

#[test]
fn fig6_a_condition_that_never_jammed_stayed_jammed_for_no_time() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("fig6");
    fs::create_dir_all(&dir).unwrap();
    let write = |n1_jammed: usize, n1_f: &str, n1_tau: &str| {
        fs::write(
            dir.join("conditions_summary.csv"),
            format!(
                "point,{N},lifecycle.fission_rate_per_s,n,jammed,relieved_fraction,\
                 relief_time_mean_s,relief_time_std_s\n\
                 0,5,0.0,2,2,1.0,8.0,1.0\n1,1,0.0,2,{n1_jammed},{n1_f},{n1_tau},\n"
            ),
        )
        .unwrap();
        // The replicates: N = 5 relieved at 7 and 9 s; N = 1 as the summary says.
        let (j, r) = if n1_jammed > 0 { (1, 1) } else { (0, 0) };
        fs::write(
            dir.join("conditions.csv"),
            format!(
                "point,{N},lifecycle.fission_rate_per_s,replicate,seed,relief_time_s,relieved,\
                 jammed\n0,5,0.0,0,1,7.0,1,1\n0,5,0.0,1,2,9.0,1,1\n\
                 1,1,0.0,0,3,{n1_tau},{r},{j}\n1,1,0.0,1,4,{n1_tau},{r},{j}\n"
            ),
        )
        .unwrap();
    };
    // N = 1 never jammed: it did not stay jammed longest.
    write(0, "", "");
    let c = evaluate(tmp.path());
    let x = find(&c, "Fig 6D");
    assert_eq!(x.verdict, Verdict::Differs, "{}", x.measured);
    assert!(
        x.measured.contains("N=1: never jammed (0/2 replicates)"),
        "{}",
        x.measured
    );
    // Jammed and slower to relieve: holds.
    write(2, "1.0", "12.0");
    assert_eq!(
        find(&evaluate(tmp.path()), "Fig 6D").verdict,
        Verdict::Holds
    );
}

#[test]
fn rules_on_intervals_hold_differ_or_are_undecided() {
    use axonjam_analysis::bootstrap::Interval;
    use axonjam_analysis::claims::Rule;
    let i = |lo: f64, hi: f64| Interval {
        estimate: 0.5 * (lo + hi),
        lo,
        hi,
    };
    assert_eq!(Rule::Above(0.0).decide(&i(0.1, 2.0)), Verdict::Holds);
    assert_eq!(Rule::Above(0.0).decide(&i(-0.1, 2.0)), Verdict::Undecided);
    assert_eq!(Rule::Above(0.0).decide(&i(-2.0, -0.1)), Verdict::Differs);
    // No change at all is decided: "rises" differs.
    assert_eq!(Rule::Above(0.0).decide(&i(0.0, 0.0)), Verdict::Differs);
    assert_eq!(Rule::Below(0.05).decide(&i(0.01, 0.04)), Verdict::Holds);
    assert_eq!(Rule::Below(0.05).decide(&i(0.01, 0.06)), Verdict::Undecided);
    assert_eq!(Rule::Inside(2.5, 4.5).decide(&i(2.6, 4.4)), Verdict::Holds);
    assert_eq!(
        Rule::Inside(2.5, 4.5).decide(&i(2.0, 3.0)),
        Verdict::Undecided
    );
    assert_eq!(
        Rule::Inside(2.5, 4.5).decide(&i(1.0, 2.4)),
        Verdict::Differs
    );
    // One replicate: no spread to take an interval over, undecided (exact values excepted).
    use axonjam_analysis::claims::{exact, Effect, Method};
    let one = Effect {
        label: "x".into(),
        interval: i(1.0, 1.0),
        rule: Rule::Above(0.0),
        method: Method::Rmst,
        n: 1,
        conditions: Vec::new(),
    };
    assert_eq!(one.verdict(), Verdict::Undecided);
    assert_eq!(Effect { n: 2, ..one }.verdict(), Verdict::Holds);
    assert_eq!(
        exact("N", 81.0, Rule::Inside(81.0, 81.0), 1).verdict(),
        Verdict::Holds
    );
    use Verdict::*;
    assert_eq!(Verdict::all([Holds, Holds]), Holds);
    assert_eq!(Verdict::all([Holds, Undecided]), Undecided);
    assert_eq!(Verdict::all([Undecided, Differs]), Differs);
    assert_eq!(Verdict::all([Differs, NoData]), NoData);
    assert_eq!(Verdict::all([]), Holds);
}

/// fig2 with per-replicate relief times: `times[d]` per density, `None` = unrelieved.
fn fig2_replicates(root: &Path, times: [&[Option<f64>]; 3]) {
    fig2(root, [(1.0, Some(1.0)); 3]);
    let dir = root.join("fig2");
    let mut c = format!("point,{D},replicate,seed,relief_time_s,relieved,jammed\n");
    for (p, (d, ts)) in ["0.3", "0.6", "0.9"].iter().zip(times).enumerate() {
        for (r, t) in ts.iter().enumerate() {
            let (t, rel) = t.map_or((String::new(), 0), |t| (t.to_string(), 1));
            c.push_str(&format!("{p},{d},{r},{r},{t},{rel},1\n"));
        }
    }
    fs::write(dir.join("conditions.csv"), c).unwrap();
}

#[test]
fn fig2_relief_trend_is_undecided_within_the_noise_and_decided_beyond_it() {
    let tmp = tempfile::tempdir().unwrap();
    let s = |v: &[f64]| v.iter().map(|&t| Some(t)).collect::<Vec<_>>();
    // Overlapping relief times: the RMST differences straddle 0.
    let (a, b, c) = (
        s(&[2.0, 9.0, 4.0, 12.0]),
        s(&[3.0, 10.0, 5.0, 11.0]),
        s(&[4.0, 8.0, 13.0, 6.0]),
    );
    fig2_replicates(tmp.path(), [&a, &b, &c]);
    let d = find(&evaluate(tmp.path()), "Fig 2D").clone();
    assert_eq!(d.verdict, Verdict::Undecided, "{}", d.measured);
    assert_eq!(d.replicates, Some((4, 4)));
    assert_eq!(d.effects.len(), 2);
    assert!(
        d.effects[0].text().contains("(KM) > 0: undecided"),
        "{}",
        d.effects[0].text()
    );
    assert!(d.measured.contains("log-rank χ²"), "{}", d.measured);
    // Well separated, with censoring at 0.9 (median not reached): holds; the KM median is
    // "> t_max" and τ_c is still printed.
    let (a, b) = (s(&[2.0, 2.5, 3.0, 2.2]), s(&[8.0, 9.0, 8.5, 9.5]));
    let c = [None, None, Some(20.0), None];
    fig2_replicates(tmp.path(), [&a, &b, &c]);
    let d = find(&evaluate(tmp.path()), "Fig 2D").clone();
    assert_eq!(d.verdict, Verdict::Holds, "{}", d.measured);
    assert!(
        d.measured
            .contains("φ 0.9: KM median > 30.00 s [20.00, > 30.00]"),
        "{}",
        d.measured
    );
    assert!(d.measured.contains("τ_c"), "{}", d.measured);
    assert!(!d.measured.to_lowercase().contains("nan"));
    // Reversed, well separated: differs.
    fig2_replicates(tmp.path(), [&b, &a, &a]);
    assert_eq!(
        find(&evaluate(tmp.path()), "Fig 2D").verdict,
        Verdict::Differs
    );
    // Without conditions.csv there are no replicates to take an interval over: no data.
    fs::remove_file(tmp.path().join("fig2/conditions.csv")).unwrap();
    let d = find(&evaluate(tmp.path()), "Fig 2D").clone();
    assert_eq!(d.verdict, Verdict::NoData);
    assert!(
        d.measured.contains("no per-replicate data"),
        "{}",
        d.measured
    );
}

#[test]
fn order_rows_are_undecided_when_the_replicates_straddle_the_threshold() {
    let tmp = tempfile::tempdir().unwrap();
    let kb = "mitochondria.bending_rigidity_n_m2";
    let dir = tmp.path().join("fig3");
    let mut rows: Vec<([&str; 2], f64)> = Vec::new();
    for k in ["1e-21", "1e-19"] {
        for d in ["0.3", "0.6", "0.9"] {
            rows.push(([k, d], 0.9));
        }
    }
    let r: Vec<Row> = rows
        .iter()
        .map(|(v, sx)| (v.as_slice(), (4, 1.0, Some(5.0), *sx, 0.3, 0.0)))
        .collect();
    write_summary(&dir, &[kb, D], &r);
    // Replace the replicates of 1e-19: 0.85–0.99 at every density (mean 0.92 > 0.9, but the
    // interval reaches below 0.9).
    let mut c = format!("point,{kb},{D},replicate,seed,min_nematic_order_loaded\n");
    for (p, (v, _)) in rows.iter().enumerate() {
        for (i, x) in [0.85, 0.99, 0.86, 0.98].iter().enumerate() {
            c.push_str(&format!("{p},{},{},{i},{i},{x}\n", v[0], v[1]));
        }
    }
    fs::write(dir.join("conditions.csv"), c).unwrap();
    let x = find(&evaluate(tmp.path()), "Fig 3C").clone();
    assert_eq!(x.verdict, Verdict::Undecided, "{:?}", x.effects);
    assert!(x
        .effects
        .iter()
        .all(|e| e.interval.lo < 0.9 && e.interval.hi > 0.9));
    assert!(x.effects[0].text().contains("(bootstrap) > 0.9: undecided"));
}

/// A `conditions_summary.csv` with the columns `cols` after `point` and the axes `keys`: one
/// row per (axis values, cells); an empty cell is a missing value. And its `conditions.csv`:
/// `n` replicates per point, each at the point's means (a column `X_mean` gives the runs' `X`;
/// `relief_time_mean_s` and `relieved_fraction` give round(f·n) replicates relieved at the
/// mean, the others unrelieved), so every interval is its point value.
fn write_table(dir: &Path, keys: &[&str], cols: &[&str], rows: &[(Vec<String>, Vec<String>)]) {
    fs::create_dir_all(dir).unwrap();
    let mut s = format!("point,{},{}\n", keys.join(","), cols.join(","));
    for (p, (vals, cells)) in rows.iter().enumerate() {
        s.push_str(&format!("{p},{},{}\n", vals.join(","), cells.join(",")));
    }
    fs::write(dir.join("conditions_summary.csv"), s).unwrap();
    let at = |name: &str| cols.iter().position(|c| *c == name);
    let means: Vec<(usize, &str)> = cols
        .iter()
        .enumerate()
        .filter_map(|(i, c)| c.strip_suffix("_mean").map(|run| (i, run)))
        .collect();
    let mut c = format!(
        "point,{},replicate,seed,relief_time_s,relieved,jammed{}\n",
        keys.join(","),
        means
            .iter()
            .map(|(_, m)| format!(",{m}"))
            .collect::<String>()
    );
    for (p, (vals, cells)) in rows.iter().enumerate() {
        let n: usize = at("n").map_or(10, |i| cells[i].parse().unwrap());
        let f: f64 = at("relieved_fraction").map_or(0.0, |i| cells[i].parse().unwrap());
        let tau = at("relief_time_mean_s").map_or("", |i| cells[i].as_str());
        let relieved = (f * n as f64).round() as usize;
        for r in 0..n {
            let (t, rel) = if r < relieved { (tau, 1) } else { ("", 0) };
            let m: String = means
                .iter()
                .map(|(i, _)| format!(",{}", cells[*i]))
                .collect();
            c.push_str(&format!("{p},{},{r},{r},{t},{rel},1{m}\n", vals.join(",")));
        }
    }
    fs::write(dir.join("conditions.csv"), c).unwrap();
}

fn cell(x: Option<f64>) -> String {
    x.map(|x| x.to_string()).unwrap_or_default()
}

#[test]
fn recovery_and_spread_statistics_known_values() {
    assert!((order_recovery(0.8, 0.5) - 0.3).abs() < 1e-15);
    // ORDER_KEPT 0.9, ORDER_RECOVERED 0.1.
    assert_eq!(recovery_class(0.95, 0.2), Recovery::Full);
    assert_eq!(
        recovery_class(0.9, 0.9),
        Recovery::Full,
        "never lost is kept"
    );
    assert_eq!(recovery_class(0.7, 0.5), Recovery::Partial);
    assert_eq!(recovery_class(0.65, 0.6), Recovery::Low);
    assert_eq!(relative_spread(&[5.0, 4.0, 4.5]), Some(0.2));
    assert_eq!(relative_spread(&[3.0]), Some(0.0));
    assert_eq!(relative_spread(&[]), None);
    assert_eq!(relative_spread(&[0.0, 0.0]), None);
    assert_eq!(sf_decay_ratio(0.1, 0.4), Some(0.25));
    assert_eq!(sf_decay_ratio(0.0, 0.0), None, "N = 1: SF ≡ 0, no ratio");
}

/// Fig 3 condition means: (k_b, φ) → (τ̄ with every replicate relieved, loaded min S_x, SF at
/// it, S_x end, SF end).
type Fig3 = dyn Fn(&str, &str) -> (f64, f64, f64, Option<f64>, Option<f64>);

fn fig3_table(root: &Path, f: &Fig3) {
    let kb = "mitochondria.bending_rigidity_n_m2";
    let cols = [
        "n",
        "jammed",
        "relieved_fraction",
        "relief_time_mean_s",
        "relief_time_std_s",
        "min_nematic_order_loaded_mean",
        "shape_factor_at_min_nematic_loaded_mean",
        "nematic_order_end_loaded_mean",
        "shape_factor_end_loaded_mean",
    ];
    let mut rows = Vec::new();
    for k in ["1e-21", "1e-20", "1e-19"] {
        for d in ["0.3", "0.6", "0.9"] {
            let (tau, min, sf, end, sf_end) = f(k, d);
            rows.push((
                vec![k.to_string(), d.to_string()],
                vec![
                    "10".into(),
                    "10".into(),
                    "1.0".into(),
                    tau.to_string(),
                    "1.0".into(),
                    min.to_string(),
                    sf.to_string(),
                    cell(end),
                    cell(sf_end),
                ],
            ));
        }
    }
    write_table(&root.join("fig3"), &[kb, D], &cols, &rows);
}

/// The paper's Fig 3 and S2: every new Fig 3 row holds.
fn paper_fig3(k: &str, d: &str) -> (f64, f64, f64, Option<f64>, Option<f64>) {
    let tau = match (k, d) {
        (_, "0.3") => [("1e-21", 5.0), ("1e-20", 5.5), ("1e-19", 5.2)],
        _ => [("1e-21", 20.0), ("1e-20", 18.0), ("1e-19", 10.0)],
    }
    .iter()
    .find(|x| x.0 == k)
    .unwrap()
    .1;
    let sf = match k {
        "1e-19" => 0.38,
        "1e-20" => 0.3,
        _ => 0.25,
    };
    // (loaded min, end S_x, end SF)
    let (min, end, sf_end) = match (k, d) {
        ("1e-19", "0.9") => (0.8, 0.95, 0.38),
        ("1e-20", "0.9") => (0.5, 0.7, 0.3),
        ("1e-21", "0.9") => (0.4, 0.45, 0.25),
        ("1e-19", "0.3") => (0.9, 0.97, 0.39),
        ("1e-20", "0.3") => (0.8, 0.93, 0.37),
        ("1e-21", "0.3") => (0.5, 0.7, 0.3),
        _ => (0.6, 0.7, 0.3),
    };
    (tau, min, sf, Some(end), Some(sf_end))
}

#[test]
fn fig3_recovery_shape_relief_and_s2_rows() {
    let tmp = tempfile::tempdir().unwrap();
    fig3_table(tmp.path(), &paper_fig3);
    let c = evaluate(tmp.path());
    for fig in ["Fig 3B", "Fig 3E", "Fig 3F", "Fig S2"] {
        let x = find(&c, fig);
        assert_eq!(x.verdict, Verdict::Holds, "{fig}: {}", x.measured);
    }
    let b = &find(&c, "Fig 3B").measured;
    assert!(
        b.contains("1e-20: S_x end 0.700 (loaded min 0.500, +0.200: partly)"),
        "{b}"
    );
    assert!(b.contains("1e-21: S_x end 0.450 (loaded min 0.400, +0.050: stays low)"));
    let f = &find(&c, "Fig 3F").measured;
    assert!(f.contains("φ 0.3: relative spread 0.091"), "{f}");
    assert!(
        f.contains("φ 0.9: τ_c(1e-19)/min(τ_c(1e-20), τ_c(1e-21)) 0.556"),
        "{f}"
    );
    assert!(find(&c, "Fig S2").measured.contains("SF end 0.390"));

    // What the 10-replicate run measured: rigid chains partly recover at 0.9 φmax (3B differs);
    // their SF at min S_x is 0.30, outside 0.4 ± 0.05 (3E differs).
    fig3_table(tmp.path(), &|k, d| {
        let (tau, min, sf, end, sf_end) = paper_fig3(k, d);
        match (k, d) {
            ("1e-19", "0.9") => (tau, 0.58, 0.3, Some(0.7), sf_end),
            ("1e-19", _) => (tau, min, 0.3, end, sf_end),
            _ => (tau, min, sf, end, sf_end),
        }
    });
    let c = evaluate(tmp.path());
    assert_eq!(find(&c, "Fig 3B").verdict, Verdict::Differs);
    assert_eq!(find(&c, "Fig 3E").verdict, Verdict::Differs);
    assert_eq!(find(&c, "Fig 3F").verdict, Verdict::Holds);
    assert_eq!(
        find(&c, "Fig S2").verdict,
        Verdict::Holds,
        "0.3 φmax unchanged"
    );

    // Flexible chains as fast as rigid ones at 0.9 φmax, but not at 0.3: 3F differs; at 0.3
    // 1e-20 recovers only partly and 1e-21 stays low: S2 differs.
    fig3_table(tmp.path(), &|k, d| {
        let (tau, min, sf, end, sf_end) = paper_fig3(k, d);
        match (k, d) {
            ("1e-19", "0.9") => (16.0, min, sf, end, sf_end),
            ("1e-20", "0.3") => (tau, min, sf, Some(0.85), sf_end),
            ("1e-21", "0.3") => (tau, 0.5, sf, Some(0.55), sf_end),
            _ => (tau, min, sf, end, sf_end),
        }
    });
    let c = evaluate(tmp.path());
    assert_eq!(find(&c, "Fig 3F").verdict, Verdict::Differs);
    assert_eq!(find(&c, "Fig S2").verdict, Verdict::Differs);
    assert_eq!(find(&c, "Fig 3B").verdict, Verdict::Holds);

    // Similar relief at 0.3 φmax is judged on the spread: 5 vs 10 s differs.
    fig3_table(tmp.path(), &|k, d| {
        let (tau, min, sf, end, sf_end) = paper_fig3(k, d);
        let tau = if (k, d) == ("1e-20", "0.3") {
            10.0
        } else {
            tau
        };
        (tau, min, sf, end, sf_end)
    });
    let f = find(&evaluate(tmp.path()), "Fig 3F").clone();
    assert_eq!(f.verdict, Verdict::Differs);
    assert!(
        f.measured.contains("relative spread 0.500"),
        "{}",
        f.measured
    );

    // A summary without the end-of-window columns (an older version): 3B and S2 have no data,
    // 3E and 3F are judged as before.
    fig3_table(tmp.path(), &|k, d| {
        let (tau, min, sf, _, _) = paper_fig3(k, d);
        (tau, min, sf, None, None)
    });
    let c = evaluate(tmp.path());
    assert_eq!(find(&c, "Fig 3B").verdict, Verdict::NoData);
    assert_eq!(find(&c, "Fig S2").verdict, Verdict::NoData);
    assert_eq!(find(&c, "Fig 3E").verdict, Verdict::Holds);
    assert_eq!(find(&c, "Fig 3F").verdict, Verdict::Holds);
}

fn s3_table(root: &Path, loaded: [f64; 5], tail: &dyn Fn(usize, &str) -> Option<f64>) {
    let cols = [
        "n",
        "mean_shape_factor_loaded_mean",
        "mean_shape_factor_tail_mean",
    ];
    let mut rows = Vec::new();
    for n in 1..=5 {
        for d in ["0.3", "0.6", "0.9"] {
            rows.push((
                vec![n.to_string(), d.to_string()],
                vec!["10".into(), loaded[n - 1].to_string(), cell(tail(n, d))],
            ));
        }
    }
    write_table(&root.join("fig4"), &[N, D], &cols, &rows);
}

#[test]
fn s3_shape_factor_grows_with_chain_length_and_decays_as_beads_exit() {
    let tmp = tempfile::tempdir().unwrap();
    let loaded = [0.0, 0.03, 0.14, 0.22, 0.32];
    // Only the sparse axon drains within the run; its tail SF is a fraction of the loaded one.
    let drains = |n: usize, d: &str| (d == "0.3").then(|| [0.0, 0.01, 0.05, 0.1, 0.1][n - 1]);
    s3_table(tmp.path(), loaded, &drains);
    let x = find(&evaluate(tmp.path()), "Fig S3").clone();
    assert_eq!(x.verdict, Verdict::Holds, "{}", x.measured);
    assert!(
        x.measured
            .contains("φ 0.3: loaded SF N=1..5 0.000, 0.030, 0.140, 0.220, 0.320; tail/loaded N=2..5 0.33, 0.36, 0.45, 0.31"),
        "{}",
        x.measured
    );
    assert!(x
        .measured
        .contains("φ 0.9: loaded SF N=1..5 0.000, 0.030, 0.140, 0.220, 0.320; tail/loaded N=2..5 no tail, no tail, no tail, no tail"));
    // N = 5 keeps its shape as it drains (0.30/0.32 > 0.8): differs.
    s3_table(tmp.path(), loaded, &|n, d| {
        if (n, d) == (5, "0.3") {
            Some(0.3)
        } else {
            drains(n, d)
        }
    });
    assert_eq!(
        find(&evaluate(tmp.path()), "Fig S3").verdict,
        Verdict::Differs
    );
    // Not rising in N (N = 4 above N = 5): differs.
    s3_table(tmp.path(), [0.0, 0.03, 0.14, 0.33, 0.32], &drains);
    assert_eq!(
        find(&evaluate(tmp.path()), "Fig S3").verdict,
        Verdict::Differs
    );
    // No axon drained: the decay cannot be seen, no data.
    s3_table(tmp.path(), loaded, &|_, _| None);
    assert_eq!(
        find(&evaluate(tmp.path()), "Fig S3").verdict,
        Verdict::NoData
    );
}

#[test]
fn fig6c_elongated_chains_stall_for_a_shorter_time() {
    let tmp = tempfile::tempdir().unwrap();
    let keys = [N, "lifecycle.fission_rate_per_s"];
    let cols = ["n", "stalled_s_mean", "min_mean_abs_vx_mean"];
    let write = |s5: Option<f64>, s1: f64| {
        let rows = vec![
            (
                vec!["5".into(), "0.0".into()],
                vec!["10".into(), cell(s5), "0.4".into()],
            ),
            (
                vec!["5".into(), "1.0".into()],
                vec!["10".into(), "20".into(), "0.2".into()],
            ),
            (
                vec!["1".into(), "0.0".into()],
                vec!["10".into(), s1.to_string(), "0.1".into()],
            ),
        ];
        write_table(&tmp.path().join("fig6"), &keys, &cols, &rows);
    };
    write(Some(4.0), 9.0);
    let x = find(&evaluate(tmp.path()), "Fig 6C").clone();
    assert_eq!(x.verdict, Verdict::Holds, "{}", x.measured);
    assert_eq!(
        x.measured,
        "N=5: stalled 4.000 s (min ⟨|v_x|⟩ 0.400 v0); N=1: stalled 9.000 s (min ⟨|v_x|⟩ 0.100 \
         v0); N=5 fission 1: stalled 20.000 s (min ⟨|v_x|⟩ 0.200 v0)"
    );
    write(Some(12.0), 9.0);
    assert_eq!(
        find(&evaluate(tmp.path()), "Fig 6C").verdict,
        Verdict::Differs
    );
    write(None, 9.0);
    assert_eq!(
        find(&evaluate(tmp.path()), "Fig 6C").verdict,
        Verdict::NoData
    );
}
