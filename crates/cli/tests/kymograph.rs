//! `axonjam run` writes tracks.csv and lineage.csv whose identities follow fission and fusion,
//! and `axonjam kymograph` draws the run (PNG, SVG, the metrics figure).

use axonjam_io::results::{LineageRow, Summary, TrackRow};
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_axonjam");

fn ok(args: &[&str]) -> Output {
    let out = Command::new(BIN).args(args).output().expect("axonjam runs");
    assert!(
        out.status.success(),
        "axonjam {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn rows<T: serde::de::DeserializeOwned>(path: &Path) -> Vec<T> {
    csv::Reader::from_path(path)
        .unwrap()
        .deserialize()
        .map(|r| r.unwrap())
        .collect()
}

/// 2 s of the default with fission and fusion at 2 s⁻¹ each: every track starts either as a
/// chain injected (an id no event made) or as a child of an event at its first frame; every
/// parent's track ends before the event; the summary counts the tracks.
#[test]
fn tracks_follow_fission_and_fusion_and_the_kymograph_draws() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    let r = run.to_str().unwrap();
    ok(&[
        "run",
        "--out",
        r,
        "--set",
        "run.t_max_s=2",
        "--set",
        "lifecycle.fission_rate_per_s=2",
        "--set",
        "lifecycle.fusion_rate_per_s=2",
    ]);
    let tracks: Vec<TrackRow> = rows(&run.join("tracks.csv"));
    let lineage: Vec<LineageRow> = rows(&run.join("lineage.csv"));
    let kinds: BTreeSet<&str> = lineage.iter().map(|e| e.event.as_str()).collect();
    assert!(
        kinds.contains("fission") && kinds.contains("fusion"),
        "{kinds:?}"
    );
    let mut first: BTreeMap<u64, f64> = BTreeMap::new();
    let mut last: BTreeMap<u64, f64> = BTreeMap::new();
    for t in &tracks {
        first.entry(t.id).or_insert(t.t_s);
        last.insert(t.id, t.t_s);
        assert_eq!(t.state == "paused", t.v_x_um_per_s.abs() <= 0.2, "{t:?}");
    }
    let mut born: BTreeMap<u64, f64> = BTreeMap::new();
    let mut ended: BTreeMap<u64, f64> = BTreeMap::new();
    for e in &lineage {
        let (p, c) = (
            LineageRow::ids(&e.parents).unwrap(),
            LineageRow::ids(&e.children).unwrap(),
        );
        match e.event.as_str() {
            "fission" => assert_eq!((p.len(), c.len()), (1, 2)),
            "fusion" => assert_eq!((p.len(), c.len()), (2, 1)),
            _ => {}
        }
        for id in p {
            assert!(ended.insert(id, e.t_s).is_none(), "id {id} ends twice");
        }
        for id in c {
            assert!(born.insert(id, e.t_s).is_none(), "id {id} born twice");
        }
    }
    for (id, &t0) in &first {
        if let Some(&tb) = born.get(id) {
            assert!(
                (t0 - tb).abs() < 1e-9,
                "track {id} starts at {t0}, born at {tb}"
            );
        }
    }
    for (id, &te) in &ended {
        if let Some(&tl) = last.get(id) {
            assert!(
                tl < te,
                "track {id} has a row at {tl}, after it ended at {te}"
            );
        }
    }
    let summary = Summary::read(&run).unwrap();
    assert_eq!(
        summary.tracks.tracks,
        first.keys().filter(|id| first[id] < last[id]).count()
    );
    assert_eq!(summary.tracks.pause_speed_um_per_s, 0.2);
    assert!(summary.tracks.runs > 0 && summary.tracks.fraction_moving > 0.0);

    let png = tmp.path().join("k.png");
    let out = ok(&["kymograph", r, "--out", png.to_str().unwrap(), "--metrics"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("k_metrics.png"), "{text}");
    for f in ["k.png", "k_metrics.png", "k_metrics.svg"] {
        assert!(tmp.path().join(f).metadata().unwrap().len() > 1000, "{f}");
    }
    let svg = tmp.path().join("k.svg");
    ok(&[
        "kymograph",
        r,
        "--out",
        svg.to_str().unwrap(),
        "--from",
        "0.5",
        "--to",
        "1.5",
        "--bin-um",
        "0.1",
    ]);
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
    let bad = Command::new(BIN)
        .args(["kymograph", r, "--bin-um", "0"])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    let msg = String::from_utf8_lossy(&bad.stderr);
    assert!(
        msg.contains("--bin-um 0") && msg.lines().count() == 1,
        "{msg}"
    );
}
