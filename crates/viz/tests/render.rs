//! Rendering of synthetic run directories (written with the io crate's own writers): frame
//! reading, picture size and colours, GIF frame count, determinism, runs with and without
//! membrane frames.

use axonjam_core::mesh::Mesh;
use axonjam_core::model::AxonSpec;
use axonjam_io::gsd::{GsdWriter, TrajectoryFrame};
use axonjam_io::vtk::MembraneFrames;
use axonjam_viz::render::movie::read_gif;
use axonjam_viz::render::scene::{ACTIN_TAN, ANTEROGRADE, MEMBRANE_TAN, RETROGRADE};
use axonjam_viz::render::{render_run, snapshot_path, RenderOptions, Renderer, RunData, View};
use std::path::Path;

const FRAMES: usize = 6;

/// Beads of frame `k`: a 5-bead anterograde chain on the left and a retrograde one on the
/// right, moving towards each other; frame 1 is empty (N = 0).
fn beads(k: usize) -> (Vec<[f32; 3]>, Vec<u32>, Vec<[u32; 2]>) {
    if k == 1 {
        return (Vec::new(), Vec::new(), Vec::new());
    }
    let s = 0.05 * k as f32;
    let mut pos = Vec::new();
    let mut tid = Vec::new();
    for i in 0..5 {
        pos.push([-1.5 + 0.25 * i as f32 + s, 0.15, 0.0]);
        tid.push(0);
    }
    for i in 0..5 {
        pos.push([1.5 - 0.25 * i as f32 - s, -0.15, 0.1]);
        tid.push(1);
    }
    let mut bonds = Vec::new();
    for c in 0..2u32 {
        for i in 0..4u32 {
            bonds.push([5 * c + i, 5 * c + i + 1]);
        }
    }
    (pos, tid, bonds)
}

fn write_run(dir: &Path, membrane: bool) {
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(dir.join("config.toml"), "[run]\ndt_s = 0.001\n").unwrap();
    let mut g = GsdWriter::create(&dir.join("trajectory.gsd")).unwrap();
    for k in 0..FRAMES {
        let (pos, tid, bonds) = beads(k);
        let n = pos.len();
        let dia = vec![0.25f32; n];
        let chain: Vec<u32> = (0..n as u32).map(|i| i / 5).collect();
        let dir_: Vec<i8> = tid.iter().map(|&t| if t == 0 { 1 } else { -1 }).collect();
        let bt = vec![0u32; bonds.len()];
        g.write_frame(&TrajectoryFrame {
            step: 100 * k as u64,
            box_: [3.8, 2.0, 2.0, 0.0, 0.0, 0.0],
            type_names: &["anterograde", "retrograde"],
            positions: &pos,
            typeid: &tid,
            diameter: &dia,
            bonds: &bonds,
            bond_typeid: &bt,
            bond_type_names: &["mitochondrion"],
            chain_id: &chain,
            direction: &dir_,
        })
        .unwrap();
    }
    g.finish().unwrap();
    if membrane {
        let spec = AxonSpec {
            nodes_per_column: 24,
            columns: 61,
            actin_ring_every: 6,
            ..AxonSpec::paper()
        };
        let mut mesh = Mesh::cylinder(&spec);
        let mut frames = MembraneFrames::new(dir).unwrap();
        for k in 0..3 {
            // a bulge growing in the middle
            for (i, p) in mesh.nodes.iter_mut().enumerate() {
                let r = mesh.rest_nodes[i];
                let x = r.x / spec.length - 0.5;
                let f = 1.0 + 0.1 * k as f64 * (-(x * x) / 0.02).exp();
                p.y = r.y * f;
                p.z = r.z * f;
            }
            frames.write(&mesh, 0.2 * k as f64).unwrap();
        }
    }
}

fn near(px: &[u8], c: [u8; 3], tol: i32) -> bool {
    (0..3).all(|k| (px[k] as i32 - c[k] as i32).abs() <= tol)
}

fn count(rgba: &[u8], c: [u8; 3], tol: i32) -> usize {
    rgba.chunks_exact(4).filter(|p| near(p, c, tol)).count()
}

#[test]
fn reads_frames_and_membrane() {
    let tmp = tempfile::tempdir().unwrap();
    write_run(tmp.path(), true);
    let run = RunData::open(tmp.path()).unwrap();
    assert_eq!(run.trajectory.len(), FRAMES);
    assert_eq!(run.frame_times.len(), FRAMES);
    assert!((run.frame_times[3] - 0.3).abs() < 1e-12);
    for k in 0..FRAMES {
        let f = run.frame(k).unwrap();
        let (pos, tid, bonds) = beads(k);
        assert_eq!(f.positions, pos, "frame {k}");
        assert_eq!(f.typeid, tid);
        assert_eq!(f.bonds, bonds);
        assert_eq!(f.diameter.len(), pos.len());
    }
    assert_eq!(run.frame_at_or_before(0.25), Some(2));
    assert_eq!(run.frame_at_or_before(0.3), Some(3));
    assert_eq!(run.frame_at_or_before(-1.0), None);
    assert_eq!(run.membrane_files.len(), 3);
    let m0 = run.membrane_at(0.0).unwrap().unwrap();
    assert_eq!(m0.points.len(), 24 * 61);
    assert_eq!(m0.triangles.len(), 2 * 24 * 59);
    assert!(!m0.lines.is_empty());
    // centred like the trajectory: x from -L/2 to L/2 = ±1.9 µm
    let xs: Vec<f64> = m0.points.iter().map(|p| p[0]).collect();
    let (lo, hi) = xs
        .iter()
        .fold((f64::MAX, f64::MIN), |a, &x| (a.0.min(x), a.1.max(x)));
    assert!(
        (lo + 1.9).abs() < 1e-9 && (hi - 1.9).abs() < 1e-9,
        "{lo} {hi}"
    );
    // halfway between membrane frames 0 and 1: interpolated
    let rho = |m: &axonjam_viz::render::MembraneMesh| {
        m.points
            .iter()
            .map(|p| (p[1] * p[1] + p[2] * p[2]).sqrt())
            .fold(0.0, f64::max)
    };
    let (a, b) = (
        rho(&run.membrane_at(0.2).unwrap().unwrap()),
        rho(&run.membrane_at(0.4).unwrap().unwrap()),
    );
    let mid = rho(&run.membrane_at(0.3).unwrap().unwrap());
    assert!(a < mid && mid < b, "{a} {mid} {b}");
}

#[test]
fn frames_have_the_size_and_the_colours() {
    let tmp = tempfile::tempdir().unwrap();
    write_run(tmp.path(), false);
    for view in [View::Side, View::Oblique, View::Section] {
        let run = RunData::open(tmp.path()).unwrap();
        let r = Renderer::new(run, view, Some(320), Some(200)).unwrap();
        let full = r.frame(3).unwrap();
        let empty = r.frame(1).unwrap();
        assert_eq!((full.width(), full.height()), (320, 200));
        for c in [ANTEROGRADE, RETROGRADE] {
            let (n, n0) = (count(full.data(), c, 10), count(empty.data(), c, 10));
            // the legend holds a few; ten beads of radius ≈ 6–8 px hold many more
            assert!(n > n0 + 150, "{view:?} {c:?}: {n} vs {n0} without beads");
        }
        // white background, opaque
        assert!(full.data().chunks_exact(4).all(|p| p[3] == 255));
        assert!(count(full.data(), [255, 255, 255], 0) > 320 * 200 / 3);
    }
}

#[test]
fn gif_decodes_with_one_frame_per_trajectory_frame_and_same_bytes_twice() {
    let tmp = tempfile::tempdir().unwrap();
    write_run(tmp.path(), true);
    let render = |name: &str| {
        let mut o = RenderOptions::new(tmp.path());
        o.movie = Some(tmp.path().join(name));
        o.snapshots = vec![0.3];
        o.view = View::Side;
        o.width = Some(300);
        o.height = Some(180);
        let rep = render_run(&o).unwrap();
        assert_eq!(rep.movie_frames, FRAMES);
        assert!(rep.notes.is_empty(), "{:?}", rep.notes);
        let png = std::fs::read(snapshot_path(tmp.path(), 0.3)).unwrap();
        (std::fs::read(tmp.path().join(name)).unwrap(), png)
    };
    let (gif1, png1) = render("a.gif");
    let (gif2, png2) = render("b.gif");
    assert!(gif1 == gif2, "GIF bytes differ between two renders");
    assert!(png1 == png2, "PNG bytes differ between two renders");

    let (w, h, frames) = read_gif(&tmp.path().join("a.gif")).unwrap();
    assert_eq!((w, h), (300, 180));
    assert_eq!(frames.len(), FRAMES);
    // the quantised palette keeps the colours recognisable
    let f = &frames[3];
    assert!(
        count(f, ANTEROGRADE, 16) > 100,
        "{}",
        count(f, ANTEROGRADE, 16)
    );
    assert!(
        count(f, RETROGRADE, 16) > 100,
        "{}",
        count(f, RETROGRADE, 16)
    );
}

/// Pixels of the membrane: tan (shaded, blended over white) or actin dark tan.
fn tan_pixels(rgba: &[u8]) -> usize {
    rgba.chunks_exact(4)
        .filter(|p| {
            let (r, g, b) = (p[0] as i32, p[1] as i32, p[2] as i32);
            // tan hues: r > g > b, clearly not grey, not green or plum
            r > g && g > b && r - b > 25 && r - b < 130
        })
        .count()
        + count(rgba, ACTIN_TAN, 12)
}

#[test]
fn membrane_drawn_when_present_outline_and_note_otherwise() {
    let tmp = tempfile::tempdir().unwrap();
    let (with, without) = (tmp.path().join("with"), tmp.path().join("without"));
    write_run(&with, true);
    write_run(&without, false);
    for view in [View::Side, View::Oblique] {
        let a = Renderer::new(RunData::open(&with).unwrap(), view, Some(320), Some(200)).unwrap();
        let b =
            Renderer::new(RunData::open(&without).unwrap(), view, Some(320), Some(200)).unwrap();
        let (pa, pb) = (a.frame(4).unwrap(), b.frame(4).unwrap());
        let (ta, tb) = (tan_pixels(pa.data()), tan_pixels(pb.data()));
        assert!(ta > 320 * 200 / 8, "{view:?}: {ta} membrane pixels");
        assert!(
            tb < ta / 4,
            "{view:?}: {tb} tan pixels without membrane ({ta} with)"
        );
        assert!(tb > 100, "{view:?}: the outline is drawn ({tb})");
        // the beads keep their colours through the translucent front of the oblique view
        for c in [ANTEROGRADE, RETROGRADE] {
            assert!(count(pa.data(), c, 25) > 150, "{view:?} {c:?}");
        }
    }
    let _ = MEMBRANE_TAN;
    let mut o = RenderOptions::new(&without);
    o.snapshots = vec![0.2, 9.0];
    o.width = Some(200);
    o.height = Some(100);
    let rep = render_run(&o).unwrap();
    assert_eq!(rep.written.len(), 2);
    assert!(
        rep.notes
            .iter()
            .any(|n| n.contains("membrane was not drawn")),
        "{:?}",
        rep.notes
    );
    assert!(
        rep.notes.iter().any(|n| n.contains("last frame")),
        "{:?}",
        rep.notes
    );
    assert!(snapshot_path(&without, 0.2).ends_with("render/snapshot_t0.2.png"));
    assert!(snapshot_path(&without, 9.0).ends_with("render/snapshot_t9.0.png"));
    assert!(snapshot_path(&without, 9.0).is_file());
    // same framing for all pictures of a run, and a picture of the last frame for t past the end
    let last = std::fs::read(snapshot_path(&without, 9.0)).unwrap();
    o.snapshots = vec![0.5];
    render_run(&o).unwrap();
    assert!(last == std::fs::read(snapshot_path(&without, 0.5)).unwrap());
}

#[test]
fn bad_requests_are_clear_errors() {
    let tmp = tempfile::tempdir().unwrap();
    write_run(tmp.path(), false);
    let mut o = RenderOptions::new(tmp.path());
    o.movie = Some(tmp.path().join("movie.avi"));
    let e = render_run(&o).unwrap_err().to_string();
    assert!(e.contains(".gif or .mp4"), "{e}");
    o.movie = None;
    o.snapshots = vec![-1.0];
    assert!(render_run(&o).is_err());
    let e = render_run(&RenderOptions::new(tmp.path().join("nope")))
        .unwrap_err()
        .to_string();
    assert!(e.contains("config.toml"), "{e}");
}

/// A `trajectory.gsd` whose frame-2 `particles/N` chunk claims no rows (N = 0: legal in the file
/// layer, so the index reader accepts it) is refused with a message naming the chunk, not a panic.
#[test]
fn an_empty_count_chunk_is_an_error_not_a_panic() {
    let tmp = tempfile::tempdir().unwrap();
    write_run(tmp.path(), false);
    let path = tmp.path().join("trajectory.gsd");
    let index = axonjam_io::gsd::read_gsd_index(&path).unwrap();
    let k = index
        .chunks
        .iter()
        .position(|c| c.frame == 2 && c.name == "particles/N")
        .unwrap();
    let mut bytes = std::fs::read(&path).unwrap();
    let at = index.header.index_location as usize + 32 * k + 8;
    bytes[at..at + 8].copy_from_slice(&0u64.to_le_bytes());
    std::fs::write(&path, &bytes).unwrap();
    let run = RunData::open(tmp.path()).unwrap();
    assert!(run.frame(1).is_ok());
    let e = run.frame(2).unwrap_err().to_string();
    assert!(
        e.contains("chunk particles/N of frame 2 holds no value (N = 0)"),
        "{e}"
    );
}
