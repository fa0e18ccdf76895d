//! Sweep files: expansion, seeds, bad files (tests/data/sweep/bad-*.toml, each starting with
//! `# expect: <message>`). The aggregation's tests are in crates/analysis/tests/sweep.rs.

use axonjam_core::rng::derive_seed;
use axonjam_io::sweep::{run_config, run_seed, Plan, SweepSpec};
use std::collections::{BTreeMap, HashSet};
use std::fs;
use std::path::{Path, PathBuf};
use toml::Value;

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/sweep")
}

fn plan(text: &str) -> Plan {
    SweepSpec::parse(text)
        .unwrap_or_else(|e| panic!("{}", e.message()))
        .expand()
        .unwrap_or_else(|e| panic!("{}", e.message()))
}

fn message(text: &str) -> String {
    match SweepSpec::parse(text).and_then(|s| s.expand()) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.message().to_string(),
    }
}

#[test]
fn grid_expands_in_file_order_last_axis_fastest() {
    // File order differs from alphabetical order (toml tables sort their keys).
    let p = plan(
        r#"
        replicates = 2
        master_seed = 5
        [base]
        "run.t_max_s" = 1
        [axes]
        "protocol.exit" = ["any", "far"]
        "mitochondria.density_fraction" = [0.3, 0.6, 0.9]
        "#,
    );
    assert_eq!(p.design, "grid");
    assert_eq!(
        p.columns,
        ["protocol.exit", "mitochondria.density_fraction"]
    );
    assert_eq!(p.points.len(), 6);
    assert_eq!(p.runs.len(), 12);
    let expected = [
        ("any", 0.3),
        ("any", 0.6),
        ("any", 0.9),
        ("far", 0.3),
        ("far", 0.6),
        ("far", 0.9),
    ];
    for (i, (exit, phi)) in expected.iter().enumerate() {
        let pt = &p.points[i];
        assert_eq!(pt.point, i);
        assert_eq!(pt.overrides["protocol.exit"].as_str(), Some(*exit));
        assert_eq!(
            pt.overrides["mitochondria.density_fraction"].as_float(),
            Some(*phi)
        );
        assert_eq!(
            pt.values,
            vec![
                Some(Value::String(exit.to_string())),
                Some(Value::Float(*phi))
            ]
        );
    }
    let mut seeds = HashSet::new();
    for (i, run) in p.runs.iter().enumerate() {
        assert_eq!(run.index, i);
        assert_eq!(run.point, i / 2);
        assert_eq!(run.replicate, i % 2);
        assert_eq!(
            run.dir,
            format!("runs/p{:03}-r{:02}", run.point, run.replicate)
        );
        assert_eq!(run.seed, run_seed(5, run.point, run.replicate));
        assert_eq!(
            run.seed,
            derive_seed(5, run.point as u64, run.replicate as u64) & (i64::MAX as u64)
        );
        assert!(seeds.insert(run.seed), "seed {} twice", run.seed);
        // Base and point overrides, and the seed, reach the run's configuration.
        assert_eq!(run.overrides["run.t_max_s"].as_integer(), Some(1));
        let c = run_config(run).unwrap();
        assert_eq!(c.seed, run.seed);
        assert_eq!(c.run.t_max_s, 1.0);
        assert_eq!(c.mitochondria.density_fraction, expected[run.point].1);
        c.to_model().unwrap();
    }
}

#[test]
fn master_seed_defaults_to_one_and_changes_every_seed() {
    let a = plan("replicates = 3\n");
    let b = plan("replicates = 3\nmaster_seed = 1\n");
    let c = plan("replicates = 3\nmaster_seed = 2\n");
    assert_eq!(a.design, "single");
    assert_eq!(a.points.len(), 1);
    assert!(a.columns.is_empty());
    assert_eq!(a.runs, b.runs);
    for (x, y) in a.runs.iter().zip(&c.runs) {
        assert_ne!(x.seed, y.seed);
    }
    assert!(a.expansion_difference(&b).is_none());
    let diff = a.expansion_difference(&c).unwrap();
    assert!(diff.contains("seed"), "{diff}");
    let d = plan("replicates = 4\n");
    assert!(a.expansion_difference(&d).unwrap().contains("3 runs"));
}

#[test]
fn points_form_gives_one_point_each_and_the_union_of_keys_as_columns() {
    let p = plan(
        r#"
        replicates = 1
        name = "pts"
        points = [
            { "mitochondria.density_fraction" = 0.3 },
            { "mitochondria.density_fraction" = 0.6, "lifecycle.fission_rate_per_s" = 2 },
            { lifecycle = { fusion_rate_per_s = 1.5 } },
        ]
        [base]
        "lifecycle.fission_rate_per_s" = 1
        "#,
    );
    assert_eq!(p.name, "pts");
    assert_eq!(p.design, "points");
    assert_eq!(
        p.columns,
        [
            "mitochondria.density_fraction",
            "lifecycle.fission_rate_per_s",
            "lifecycle.fusion_rate_per_s"
        ]
    );
    assert_eq!(p.runs.len(), 3);
    let f = |v: &Option<Value>| v.as_ref().and_then(Value::as_float);
    // Resolved values: the point's, else the base's, else the default (0.9, 0).
    assert_eq!(
        p.points[0].values.iter().map(f).collect::<Vec<_>>(),
        [Some(0.3), Some(1.0), Some(0.0)]
    );
    assert_eq!(
        p.points[1].values.iter().map(f).collect::<Vec<_>>(),
        [Some(0.6), Some(2.0), Some(0.0)]
    );
    assert_eq!(
        p.points[2].values.iter().map(f).collect::<Vec<_>>(),
        [Some(0.9), Some(1.0), Some(1.5)]
    );
    let c = run_config(&p.runs[1]).unwrap();
    assert_eq!(c.lifecycle.fission_rate_per_s, 2.0);
}

#[test]
fn plan_json_round_trips() {
    let p = plan(&fs::read_to_string(data_dir().join("tiny.toml")).unwrap());
    let tmp = tempfile::tempdir().unwrap();
    p.write(tmp.path()).unwrap();
    let back = Plan::load(tmp.path()).unwrap();
    assert_eq!(back, p);
    assert!(back.expansion_difference(&p).is_none());
    assert_eq!(p.runs.len(), 4);
}

#[test]
fn extra_replicates_are_the_runs_of_a_larger_sweep_whatever_the_round() {
    let grid = "replicates = 2\nmaster_seed = 7\n[axes]\n\"run.t_max_s\" = [1, 2, 3]\n";
    let base = plan(grid);
    let larger = plan(&grid.replace("replicates = 2", "replicates = 6"));
    let at = |pairs: &[(usize, usize)]| pairs.iter().copied().collect::<BTreeMap<_, _>>();
    // Point 1 to 6 replicates in one round, or in two (4 then 6, with point 2 to 3 between).
    let once = base.with_replicates_at(&at(&[(1, 6)]));
    let twice = base
        .with_replicates_at(&at(&[(1, 4), (2, 3)]))
        .with_replicates_at(&at(&[(1, 6), (2, 1), (9, 5)]));
    assert_eq!(once.runs.len(), 6 + 4);
    assert_eq!(twice.runs.len(), 6 + 4 + 1);
    assert_eq!(twice.replicates_at, at(&[(1, 6), (2, 3)]));
    assert_eq!(
        (0..3).map(|p| twice.replicates_of(p)).collect::<Vec<_>>(),
        [2, 6, 3]
    );
    let key = |r: &axonjam_io::sweep::PlannedRun| {
        (
            r.point,
            r.replicate,
            r.seed,
            r.dir.clone(),
            r.overrides.clone(),
        )
    };
    for plan in [&once, &twice] {
        // Every run is the run of the same (point, replicate) in the 6-replicate sweep.
        for r in &plan.runs {
            let same = larger
                .runs
                .iter()
                .find(|l| (l.point, l.replicate) == (r.point, r.replicate))
                .unwrap();
            assert_eq!(key(r), key(same));
        }
        // Indices are positions; the base runs come first, unchanged.
        assert!(plan.runs.iter().enumerate().all(|(i, r)| r.index == i));
        assert_eq!(plan.runs[..6], base.runs[..]);
        assert!(plan.base().expansion_difference(&base).is_none());
        assert_eq!(plan.base(), base);
    }
    assert_eq!(twice.runs[6].dir, "runs/p001-r02");
    assert_eq!(twice.runs[10].dir, "runs/p002-r02");
    // plan.json keeps them; without extras it has no such key.
    let tmp = tempfile::tempdir().unwrap();
    twice.write(tmp.path()).unwrap();
    assert_eq!(Plan::load(tmp.path()).unwrap(), twice);
    assert!(!base.to_json().contains("replicates_at"));
    assert!(twice.to_json().contains("replicates_at"));
}

#[test]
fn bad_sweep_files_fail_with_one_line_naming_the_key() {
    let mut n = 0;
    for entry in fs::read_dir(data_dir()).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if !name.starts_with("bad-") {
            continue;
        }
        let text = fs::read_to_string(&path).unwrap();
        let expect = text
            .lines()
            .next()
            .and_then(|l| l.strip_prefix("# expect: "))
            .unwrap_or_else(|| panic!("{name}: first line must be `# expect: <message>`"));
        let m = message(&text);
        assert!(!m.contains('\n'), "{name}: not one line: {m}");
        assert!(m.contains(expect), "{name}: {m:?} lacks {expect:?}");
        n += 1;
    }
    assert!(n >= 8, "only {n} bad sweep files");
}

#[test]
fn more_bad_inputs() {
    for (text, needle) in [
        (
            "replicates = 2\n[axes]\n\"run.t_max_s\" = []\n",
            "axes.\"run.t_max_s\" = []",
        ),
        (
            "replicates = 2\npoints = [3]\n",
            "points[0] = 3: expected a table",
        ),
        ("replicates = 2\npoints = []\n", "points = []"),
        ("replicates = 2\nmaster_seed = -1\n", "master_seed = -1"),
        ("replicates = 1.5\n", "replicates = 1.5"),
        ("[base]\n\"run.t_max_s\" = 1\n", "missing `replicates`"),
        (
            "replicates = 1\n[base]\n\"run.t_max_s\" = \"long\"\n",
            "run.t_max_s = \"long\": expected a number",
        ),
        (
            "replicates = 1\n[axes]\n\"run.t_max_s\" = [1]\n[axes.run]\nt_max_s = [2]\n",
            "`run.t_max_s` is given twice",
        ),
        (
            "replicates = 1\n[base]\n\"run.t_max_s\" = 1\nrun.t_max_s = 2\n",
            "`run.t_max_s` is given twice",
        ),
    ] {
        match SweepSpec::parse(text).and_then(|s| s.expand()) {
            Ok(_) => panic!("accepted:\n{text}"),
            Err(e) => assert!(
                e.message().contains(needle),
                "{:?} lacks {needle:?}",
                e.message()
            ),
        }
    }
}

/// Every study preset (`configs/studies/`) reads and expands: each of its runs is a valid
/// configuration.
#[test]
fn study_presets_expand() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/studies");
    let mut n = 0;
    for entry in fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let spec = SweepSpec::load(&path)
            .unwrap_or_else(|e| panic!("{}: {}", path.display(), e.message()));
        let plan = spec
            .expand()
            .unwrap_or_else(|e| panic!("{}: {}", path.display(), e.message()));
        if path.file_stem().is_some_and(|s| s == "convergence") {
            // 7 settings × N_chain 5 and 1; the steps key resolves against each point's dt.
            assert_eq!(plan.points.len(), 14);
            for run in plan.runs.iter().filter(|r| r.replicate == 0) {
                let model = run_config(run).unwrap().to_model().unwrap();
                let per_bead = model.protocol.injection_interval_per_bead;
                let steps = run
                    .overrides
                    .contains_key("protocol.injection_interval_steps_per_bead");
                let want = if steps { 10.0 * model.run.dt } else { 0.01 };
                assert!((per_bead - want).abs() < 1e-15, "point {}", run.point);
            }
        }
        n += 1;
    }
    assert!(n >= 2, "{n} study presets");
}
