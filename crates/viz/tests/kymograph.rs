//! Kymographs of synthetic run directories (trajectory.gsd written by the io crate's writer):
//! the lines the picture is drawn from, from the file.

use axonjam_io::gsd::{GsdWriter, TrajectoryFrame};
use axonjam_viz::plot::kymograph::{from_run, Options, Style};
use std::path::Path;

/// One bead (chain 7, anterograde) at 0.5 µm/s from x = 1 µm for 2 s, then paused 1 s; one
/// retrograde bead (chain 9) at −0.25 µm/s from x = 3.5 µm; frames every 0.1 s, GSD x centred
/// (x − L/2, L = 3.8 µm).
fn write_run(dir: &Path) {
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(dir.join("config.toml"), "[run]\ndt_s = 0.001\n").unwrap();
    let mut g = GsdWriter::create(&dir.join("trajectory.gsd")).unwrap();
    for k in 0..=30u64 {
        let t = 0.1 * k as f64;
        let xa = 1.0 + 0.5 * t.min(2.0);
        let xr = 3.5 - 0.25 * t;
        let pos = [[(xa - 1.9) as f32, 0.0, 0.0], [(xr - 1.9) as f32, 0.1, 0.0]];
        g.write_frame(&TrajectoryFrame {
            step: 100 * k,
            box_: [3.8, 2.0, 2.0, 0.0, 0.0, 0.0],
            type_names: &["anterograde", "retrograde"],
            positions: &pos,
            typeid: &[0, 1],
            diameter: &[0.25, 0.25],
            bonds: &[],
            bond_typeid: &[],
            bond_type_names: &["mitochondrion"],
            chain_id: &[7, 9],
            direction: &[1, -1],
        })
        .unwrap();
    }
    g.finish().unwrap();
}

fn opts(style: Style) -> Options {
    Options {
        from_s: None,
        to_s: None,
        bin_um: None,
        style,
    }
}

#[test]
fn lines_from_the_trajectory_have_the_beads_speeds_and_the_pause_is_vertical() {
    let tmp = tempfile::tempdir().unwrap();
    write_run(tmp.path());
    let k = from_run(tmp.path(), opts(Style::Auto)).unwrap();
    assert!(k.density.is_none() && k.dilation.is_none());
    assert_eq!((k.t0, k.t1, k.length_um), (0.0, 3.0, 3.8));
    assert_eq!(k.lines.len(), 2);
    let (a, r) = (&k.lines[0], &k.lines[1]);
    assert_eq!(
        (a.id, a.anterograde, r.id, r.anterograde),
        (7, true, 9, false)
    );
    let tol = 1e-5; // f32 positions in the file
    for w in a.points[..21].windows(2) {
        let v = (w[1].0 - w[0].0) / (w[1].1 - w[0].1);
        assert!((v - 0.5).abs() < 10.0 * tol / 0.1, "{v}");
    }
    assert!((a.points[0].0 - 1.0).abs() < tol && (a.points[20].0 - 2.0).abs() < tol);
    for p in &a.points[20..] {
        assert!(
            (p.0 - 2.0).abs() < tol,
            "the pause stays at x = 2 µm: {p:?}"
        );
    }
    let last = r.points.last().unwrap();
    assert!((last.0 - 2.75).abs() < tol && (last.1 - 3.0).abs() < 1e-9);
    // the pixels: the pause is one column of the picture, time growing down
    let (layouts, (w, h)) = k.layouts();
    assert!(w > 0 && h > 0);
    let px: Vec<(f64, f64)> = a.points[20..]
        .iter()
        .map(|&(x, t)| layouts[0].pixel(x, t))
        .collect();
    assert!(px
        .windows(2)
        .all(|p| (p[1].0 - p[0].0).abs() < 0.01 && p[1].1 > p[0].1));

    // a window, and the density of the same run
    let win = from_run(
        tmp.path(),
        Options {
            from_s: Some(1.0),
            to_s: Some(2.0),
            ..opts(Style::Lines)
        },
    )
    .unwrap();
    assert_eq!(win.lines[0].points.len(), 11);
    let d = from_run(tmp.path(), opts(Style::Density)).unwrap();
    let d = d.density.unwrap();
    let total: f64 = d.antero.iter().sum::<f64>() + d.retro.iter().sum::<f64>();
    // two mitochondria in every time bin that holds a frame
    let bins_with_frames = (0..d.nt)
        .filter(|&it| (0..d.nx).any(|ix| d.antero[it * d.nx + ix] > 0.0))
        .count();
    assert!((total - 2.0 * bins_with_frames as f64).abs() < 1e-9);

    let png = tmp.path().join("k.png");
    k.save(&png).unwrap();
    assert!(png.metadata().unwrap().len() > 1000);
    let e = k.save(&tmp.path().join("k.jpg")).unwrap_err();
    assert!(e.to_string().contains(".png or .svg"), "{e}");
}
