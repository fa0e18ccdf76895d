//! Shaped axons (`axon.shape`) through the `axonjam` binary: a pearled fixed axon runs without
//! a leak, its config.toml carries the shape, and `render` and `kymograph` draw its R(x).

mod common;

use axonjam_io::results::Summary;
use common::{axonjam, ok, s};

/// The dense default in a fixed axon of two deep pearls (necks at 0.6 R0) for 3 s: the run
/// completes (a leak would stop it: `run.leak_policy` is "error" on a fixed axon), counts no
/// bead outside, and its config.toml feeds the pictures their R(x).
#[test]
fn a_pearled_fixed_axon_runs_without_leaks_and_is_drawn_with_its_pearls() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("pearled");
    ok(
        &[
            "run",
            "--out",
            s(&run),
            "--set",
            "axon.shape=\"pearled\"",
            "--set",
            "axon.pearl_amplitude=0.4",
            "--set",
            "run.t_max_s=3",
        ],
        tmp.path(),
    );
    let summary = Summary::read(&run).unwrap();
    assert_eq!(summary.max_leaked_beads, 0);
    assert!(summary.generated_beads > 100, "{}", summary.generated_beads);
    let config = std::fs::read_to_string(run.join("config.toml")).unwrap();
    assert!(config.contains("shape = \"pearled\"") && config.contains("pearl_amplitude = 0.4"));

    // The render notes the outline's radius range: 0.3 to 0.7 µm.
    let out = axonjam(&["render", s(&run), "--snapshot", "3"], tmp.path());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("R(x) from 0.300 to 0.700 µm"), "{err}");
    assert!(run.join("render/snapshot_t3.0.png").is_file());

    // The kymograph gains the radius strip: taller than a cylinder's.
    let png = |p: &std::path::Path| axonjam_viz::render::Pixmap::load_png(p).unwrap();
    let kymo = tmp.path().join("k.png");
    ok(&["kymograph", s(&run), "--out", s(&kymo)], tmp.path());
    let cylinder = tmp.path().join("cylinder");
    ok(
        &["run", "--out", s(&cylinder), "--set", "run.t_max_s=1"],
        tmp.path(),
    );
    let kymo_c = tmp.path().join("kc.png");
    ok(
        &["kymograph", s(&cylinder), "--out", s(&kymo_c)],
        tmp.path(),
    );
    assert_eq!(png(&kymo).height(), png(&kymo_c).height() + 68);
}
