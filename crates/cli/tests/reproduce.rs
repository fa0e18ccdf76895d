//! `axonjam reproduce` on tiny presets (--preset-dir, 1 s and 6 s runs): sweeps, resume, report.

use std::fs;
use std::process::Command;

fn axonjam() -> Command {
    Command::new(env!("CARGO_BIN_EXE_axonjam"))
}

const TINY_FIG2: &str = r#"# tiny fig2 for the test
name = "fig2"
replicates = 10
master_seed = 2

[base]
"run.t_max_s" = 1

[axes]
"mitochondria.density_fraction" = [0.3, 0.6, 0.9]
"#;

const TINY_FIG4: &str = r#"name = "fig4"
replicates = 10
master_seed = 4
points = [
  { "mitochondria.beads_per_mitochondrion" = 1, "mitochondria.density_fraction" = 0.9 },
  { "mitochondria.beads_per_mitochondrion" = 5, "mitochondria.density_fraction" = 0.9 },
]

# 6 s: both conditions jam (in 1 s neither does, and a run that never jams has no relief time).
[base]
"run.t_max_s" = 6
"#;

#[test]
fn reproduce_tiny_presets_resumes_and_reports() {
    let tmp = tempfile::tempdir().unwrap();
    let presets = tmp.path().join("presets-in");
    fs::create_dir_all(&presets).unwrap();
    fs::write(presets.join("fig2.toml"), TINY_FIG2).unwrap();
    fs::write(presets.join("fig4.toml"), TINY_FIG4).unwrap();
    let out = tmp.path().join("out");
    let run = || {
        axonjam()
            .args([
                "reproduce",
                "fig2",
                "s3",
                "--replicates",
                "1",
                "--jobs",
                "2",
            ])
            .arg("--out")
            .arg(&out)
            .arg("--preset-dir")
            .arg(&presets)
            .output()
            .unwrap()
    };
    let first = run();
    let stdout = String::from_utf8_lossy(&first.stdout);
    assert!(
        first.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&first.stderr)
    );
    assert!(stdout.contains("3 run now, 0 already complete"), "{stdout}");
    assert!(stdout.contains("total wall time"), "{stdout}");
    // --replicates 1 overrode the presets' 10.
    let used = fs::read_to_string(out.join("presets/fig2.toml")).unwrap();
    assert!(used.contains("replicates = 1 "), "{used}");
    assert!(used.starts_with("# tiny fig2 for the test"));
    let summary = fs::read_to_string(out.join("fig4/conditions_summary.csv")).unwrap();
    assert_eq!(summary.lines().count(), 3, "{summary}");

    let report = fs::read_to_string(out.join("REPRODUCTION.md")).unwrap();
    assert!(report.contains("- replicates: 1 per condition"), "{report}");
    assert!(report.contains("- presets: fig2, fig4"), "{report}");
    assert!(
        report.contains("summed over the 5 complete runs' own `wall_s`"),
        "{report}"
    );
    let beads = report
        .lines()
        .find(|l| l.starts_with("| Table 1 / Fig 2 |"))
        .unwrap();
    assert!(beads.contains("N 81") && beads.contains("N 243"), "{beads}");
    assert!(beads.ends_with("**holds** |"), "{beads}");
    let ratio = report
        .lines()
        .find(|l| l.starts_with("| Fig 4D |"))
        .unwrap();
    assert!(!ratio.contains("**no data**"), "{ratio}");
    assert!(report.contains("| Fig 5I |") && report.contains("no fig5_grid/"));

    // Rerun: nothing recomputed.
    let second = run();
    let stdout = String::from_utf8_lossy(&second.stdout);
    assert!(second.status.success(), "{stdout}");
    assert!(stdout.contains("0 run now, 3 already complete"), "{stdout}");
    assert!(stdout.contains("0 run now, 2 already complete"), "{stdout}");
}

#[test]
fn reproduce_rejects_an_unknown_target() {
    let out = axonjam().args(["reproduce", "fig9"]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("fig9"));
}

#[test]
fn embedded_presets_expand_with_the_paper_values() {
    // Every shipped preset is a valid sweep file (checked through `sweep --aggregate-only`'s
    // refusal path would need a run; instead parse them with the library here).
    for name in [
        "fig2",
        "fig3",
        "fig4",
        "fig5_fission",
        "fig5_fusion",
        "fig5_grid",
        "fig6",
        "protocol",
    ] {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../configs/paper")
            .join(format!("{name}.toml"));
        let spec = axonjam_io::sweep::SweepSpec::load(&path)
            .unwrap_or_else(|e| panic!("{name}: {}", e.message()));
        assert_eq!(spec.replicates, 10, "{name}");
        let plan = spec
            .expand()
            .unwrap_or_else(|e| panic!("{name}: {}", e.message()));
        let points = plan.points.len();
        let want = match name {
            "fig2" => 3,
            "fig3" => 9,
            "fig4" => 15,
            "fig5_fission" | "fig5_fusion" => 6,
            "fig5_grid" => 36,
            "fig6" => 5,
            _ => 32,
        };
        assert_eq!(points, want, "{name}");
        assert!(plan
            .runs
            .iter()
            .all(|r| r.overrides.contains_key("run.t_max_s")));
    }
}

/// A tiny preset: one point at 0.3 φmax, 1 s runs.
fn tiny(name: &str, seed: u64, extra: &str) -> String {
    format!(
        "name = \"{name}\"\nreplicates = 10\nmaster_seed = {seed}\n\n[base]\n\"run.t_max_s\" = 1\n\
         \"mitochondria.density_fraction\" = 0.3\n{extra}"
    )
}

#[test]
fn atlas_on_tiny_presets_judges_every_reading_and_resumes() {
    let tmp = tempfile::tempdir().unwrap();
    let presets = tmp.path().join("presets-in");
    fs::create_dir_all(&presets).unwrap();
    for (i, (name, extra)) in [
        ("fig2", ""),
        ("fig3", ""),
        ("fig4", ""),
        ("fig5_fission", "\"lifecycle.fission_rate_per_s\" = 1\n"),
        ("fig5_fusion", "\"lifecycle.fusion_rate_per_s\" = 1\n"),
        ("fig5_grid", ""),
    ]
    .into_iter()
    .enumerate()
    {
        fs::write(
            presets.join(format!("{name}.toml")),
            tiny(name, i as u64, extra),
        )
        .unwrap();
    }
    let out = tmp.path().join("out");
    let run = |readings: &str| {
        axonjam()
            .args(["reproduce", "atlas", "--replicates", "2", "--jobs", "2"])
            .args(["--readings", readings])
            .arg("--out")
            .arg(&out)
            .arg("--preset-dir")
            .arg(&presets)
            .output()
            .unwrap()
    };
    let first = run("literal,exit=far,disc=axis");
    let stdout = String::from_utf8_lossy(&first.stdout);
    assert!(
        first.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&first.stderr)
    );
    // 3 readings × 6 presets, 2 runs each.
    assert_eq!(
        stdout.matches("(2 run now, 0 already complete)").count(),
        18,
        "{stdout}"
    );
    let atlas = out.join("atlas");
    // The reading went into every preset's base; the literal one left it alone.
    let far = fs::read_to_string(atlas.join("exit=far/presets/fig4.toml")).unwrap();
    assert!(far.contains("\"protocol.exit\" = \"far\""), "{far}");
    assert!(far.contains("replicates = 2"), "{far}");
    let config = fs::read_dir(atlas.join("disc=axis/fig2/runs"))
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path()
        .join("config.toml");
    let config = fs::read_to_string(config).unwrap();
    assert!(config.contains("injection_disc_radius_nm = 0"), "{config}");
    for r in ["literal", "exit=far", "disc=axis"] {
        assert!(atlas.join(r).join("REPRODUCTION.md").is_file(), "{r}");
    }
    let md = fs::read_to_string(atlas.join("ATLAS.md")).unwrap();
    assert!(
        md.contains("| claim | literal | exit=far | disc=axis | across readings |"),
        "{md}"
    );
    // Fixed-axon claims only: Fig 6 is not in the atlas; every row has three verdicts.
    assert!(!md.contains("Fig 6"), "{md}");
    let row = md
        .lines()
        .find(|l| l.starts_with("| Table 1 / Fig 2:"))
        .unwrap();
    assert_eq!(row.matches(" | ").count(), 4, "{row}");
    assert!(
        md.contains("The reading that satisfies the most claims:"),
        "{md}"
    );
    for f in ["atlas.png", "atlas.svg"] {
        assert!(fs::metadata(atlas.join("figures").join(f)).unwrap().len() > 1000);
    }
    // Resumable: nothing recomputed.
    let second = run("literal,exit=far,disc=axis");
    let stdout = String::from_utf8_lossy(&second.stdout);
    assert!(second.status.success(), "{stdout}");
    assert_eq!(
        stdout.matches("(0 run now, 2 already complete)").count(),
        18,
        "{stdout}"
    );
    // An unknown reading is refused with the known ones.
    let bad = run("literal,exit=near");
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        err.contains(
            "--readings: unknown reading \"exit=near\"; the readings are literal, stop=present"
        ),
        "{err}"
    );
}

/// Fig 4D on two cheap conditions: N = 1 relieves in about 9 s; N = 5 jams and is censored at
/// its own t_max of 3.6 s, so the RMST ratio (about 2.4) sits near the claim's 2.5 threshold:
/// undecided at 2 replicates (and still at 6), differs at 10 (fixed seeds).
const ADAPTIVE_FIG4: &str = r#"name = "fig4"
replicates = 10
master_seed = 4
points = [
  { "mitochondria.beads_per_mitochondrion" = 1, "mitochondria.density_fraction" = 0.9, "run.t_max_s" = 15 },
  { "mitochondria.beads_per_mitochondrion" = 5, "mitochondria.density_fraction" = 0.9, "run.t_max_s" = 3.6 },
]
"#;

/// The presets of the adaptive tests: the tiny fig2 (decided or without data at 2 replicates)
/// and [`ADAPTIVE_FIG4`].
fn adaptive_presets(root: &std::path::Path) -> std::path::PathBuf {
    let presets = root.join("presets-in");
    fs::create_dir_all(&presets).unwrap();
    fs::write(presets.join("fig2.toml"), TINY_FIG2).unwrap();
    fs::write(presets.join("fig4.toml"), ADAPTIVE_FIG4).unwrap();
    presets
}

fn adaptive_command(presets: &std::path::Path, out: &std::path::Path, extra: &[&str]) -> Command {
    let mut cmd = axonjam();
    cmd.args(["reproduce", "fig2", "s3", "--replicates", "2"])
        .args(extra)
        .arg("--out")
        .arg(out)
        .arg("--preset-dir")
        .arg(presets);
    cmd
}

fn adaptive_run(presets: &std::path::Path, out: &std::path::Path, extra: &[&str]) -> String {
    let o = adaptive_command(presets, out, extra).output().unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        o.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    stdout
}

/// The replicate count of each point of a sweep directory's plan.json.
fn replicates_per_point(dir: &std::path::Path) -> Vec<usize> {
    let plan = axonjam_io::sweep::Plan::load(dir).unwrap();
    (0..plan.points.len())
        .map(|p| plan.runs_of(p).count())
        .collect()
}

fn report_row(out: &std::path::Path, panel: &str) -> String {
    let report = fs::read_to_string(out.join("REPRODUCTION.md")).unwrap();
    report
        .lines()
        .find(|l| l.starts_with(&format!("| {panel} |")))
        .unwrap_or_else(|| panic!("no {panel} row in\n{report}"))
        .to_string()
}

/// The modification times of the complete runs' summary.json under a reproduction directory.
fn run_mtimes(out: &std::path::Path) -> std::collections::BTreeMap<String, std::time::SystemTime> {
    let mut times = std::collections::BTreeMap::new();
    for preset in ["fig2", "fig4"] {
        let Ok(entries) = fs::read_dir(out.join(preset).join("runs")) else {
            continue;
        };
        for e in entries {
            let dir = e.unwrap().path();
            if let Ok(meta) = fs::metadata(dir.join("summary.json")) {
                times.insert(dir.display().to_string(), meta.modified().unwrap());
            }
        }
    }
    times
}

#[test]
fn adaptive_replication_stops_at_the_cap_or_when_decided() {
    let tmp = tempfile::tempdir().unwrap();
    let presets = adaptive_presets(tmp.path());
    let out = tmp.path().join("out");

    // Without --adaptive: 2 replicates, Fig 4D undecided, no adaptive state.
    let plain = adaptive_run(&presets, &out, &["--jobs", "2"]);
    assert!(!plain.contains("adaptive:"), "{plain}");
    assert!(report_row(&out, "Fig 4D").ends_with("| 2 | **undecided** |"));
    assert!(!out.join("adaptive.json").exists());
    assert!(!fs::read_to_string(out.join("REPRODUCTION.md"))
        .unwrap()
        .contains("adaptive replication"));

    // Cap 6: two rounds of 2 at Fig 4D's two conditions only; still undecided at the cap.
    let args = ["--jobs", "2", "--adaptive", "--batch", "2", "--cap", "6"];
    let capped = adaptive_run(&presets, &out, &args);
    assert_eq!(
        capped
            .matches("adaptive: 4 more runs at 2 conditions for the undecided Fig 4D")
            .count(),
        2,
        "{capped}"
    );
    assert_eq!(replicates_per_point(&out.join("fig4")), [6, 6]);
    assert_eq!(replicates_per_point(&out.join("fig2")), [2, 2, 2]);
    // The rounds go over fig4 alone: fig2 is prepared and aggregated once.
    assert_eq!(capped.matches("/fig2: ").count(), 1, "{capped}");
    assert_eq!(capped.matches("/fig4: ").count(), 3, "{capped}");
    assert!(fs::read_to_string(out.join("fig2/plan.json"))
        .unwrap()
        .find("replicates_at")
        .is_none());
    let row = report_row(&out, "Fig 4D");
    assert!(row.ends_with("| 6 | **undecided** |"), "{row}");
    let report = fs::read_to_string(out.join("REPRODUCTION.md")).unwrap();
    assert!(
        report.contains("8 runs added at 2 conditions (up to 6 replicates)"),
        "{report}"
    );

    // The same again: nothing to run or add (every condition of the undecided claim is at the cap).
    let before = run_mtimes(&out);
    let again = adaptive_run(&presets, &out, &args);
    assert!(!again.contains("adaptive:"), "{again}");
    assert!(again.contains("0 run now, 12 already complete"), "{again}");
    assert_eq!(run_mtimes(&out), before);

    // A higher cap continues from 6 and stops when the claim is decided (at 10), not at 20.
    let decided = adaptive_run(
        &presets,
        &out,
        &["--jobs", "2", "--adaptive", "--batch", "2", "--cap", "20"],
    );
    assert!(
        decided.contains("4 run now, 12 already complete"),
        "{decided}"
    );
    assert_eq!(replicates_per_point(&out.join("fig4")), [10, 10]);
    assert_eq!(replicates_per_point(&out.join("fig2")), [2, 2, 2]);
    let row = report_row(&out, "Fig 4D");
    assert!(row.ends_with("| 10 | **differs** |"), "{row}");
    assert_eq!(run_mtimes(&out).len(), 26);
    for (dir, t) in &before {
        assert_eq!(run_mtimes(&out)[dir], *t, "{dir} was recomputed");
    }

    // Without --adaptive the extra replicates stay in the data and nothing runs.
    let plain = adaptive_run(&presets, &out, &["--jobs", "2"]);
    assert!(plain.contains("0 run now, 20 already complete"), "{plain}");
    assert!(report_row(&out, "Fig 4D").ends_with("| 10 | **differs** |"));
}

#[test]
fn adaptive_replication_resumes_after_a_kill_without_recomputing() {
    let tmp = tempfile::tempdir().unwrap();
    let presets = adaptive_presets(tmp.path());
    let args = ["--jobs", "1", "--adaptive", "--batch", "2", "--cap", "20"];

    // Uninterrupted reference.
    let reference = tmp.path().join("reference");
    adaptive_run(&presets, &reference, &args);

    // Killed (SIGKILL: no checkpoint or cleanup) as soon as the first round of extra
    // replicates is planned, then resumed with the same arguments.
    let out = tmp.path().join("out");
    let mut child = adaptive_command(&presets, &out, &args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let plan = out.join("fig4/plan.json");
    let start = std::time::Instant::now();
    while !fs::read_to_string(&plan).is_ok_and(|t| t.contains("replicates_at")) {
        assert!(
            start.elapsed().as_secs() < 120,
            "no adaptive round was planned"
        );
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let killed = run_mtimes(&out);
    eprintln!("killed with {} complete runs", killed.len());
    assert!(killed.len() >= 10, "{killed:?}");
    let resumed = adaptive_run(&presets, &out, &args);
    let done = run_mtimes(&out);
    for (dir, t) in &killed {
        assert_eq!(done[dir], *t, "{dir} was recomputed");
    }
    // The same state as the uninterrupted reproduction: the same runs (seeds, directories) and
    // the same verdict.
    for preset in ["fig2", "fig4"] {
        let a = axonjam_io::sweep::Plan::load(&reference.join(preset)).unwrap();
        let b = axonjam_io::sweep::Plan::load(&out.join(preset)).unwrap();
        assert_eq!(a, b, "{preset}: {resumed}");
    }
    assert_eq!(
        fs::read_to_string(reference.join("fig4/conditions.csv"))
            .unwrap()
            .lines()
            .count(),
        21
    );
    let row = |dir: &std::path::Path| {
        let r = report_row(dir, "Fig 4D");
        r.split('|').skip(4).collect::<Vec<_>>().join("|")
    };
    assert_eq!(row(&reference), row(&out));
    assert_eq!(
        fs::read_to_string(reference.join("adaptive.json")).unwrap(),
        fs::read_to_string(out.join("adaptive.json")).unwrap()
    );
}
