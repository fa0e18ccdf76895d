//! `membrane.gsd` of a deformable run against its VTK frames: read back with the crate's own
//! GSD reader, with the Python `gsd` package (`tests/python/check_membrane_gsd.py gsd`) and with
//! OVITO (`... ovito`). The Python checks are skipped with a note when `gsd` or `ovito` cannot
//! be imported, unless `AXONJAM_REQUIRE_PYTHON=1` (gsd) or `AXONJAM_REQUIRE_OVITO=1` (OVITO):
//! then they fail.

mod common;

use axonjam_io::gsd::{read_chunk_bytes, read_gsd_index, ChunkInfo, GsdIndex, TRIANGLES_CHUNK};
use common::{cannot_run, ok, s};
use serde_json::json;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

const SCRIPT: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../tests/python/check_membrane_gsd.py"
);

/// A small deformable axon (61 × 24 nodes, 1.14 µm): 230 steps, membrane frames at 0, 0.05,
/// ..., 0.2 s and the last one at 0.23 s.
const RUN: [&str; 12] = [
    "--set",
    "axon.deformable=true",
    "--set",
    "axon.columns=61",
    "--set",
    "axon.length_um=1.14",
    "--set",
    "axon.nodes_per_column=24",
    "--set",
    "run.t_max_s=0.23",
    "--set",
    "run.membrane_frame_interval_s=0.05",
];

/// What a legacy VTK membrane frame holds (one value per line, as written).
struct VtkFrame {
    time_s: f64,
    points: Vec<[f64; 3]>,
    triangles: Vec<[u32; 3]>,
    lines: Vec<[u32; 2]>,
    dilation: Vec<f64>,
    displacement: Vec<[f64; 3]>,
}

fn numbers(line: &str) -> Vec<f64> {
    line.split_whitespace()
        .map(|t| t.parse().unwrap_or_else(|_| panic!("not a number: {line}")))
        .collect()
}

/// The rows after the section line starting with `head` (the count is its second word, or
/// `count` when given).
fn section(lines: &[&str], head: &str, count: Option<usize>) -> Vec<Vec<f64>> {
    let at = lines
        .iter()
        .position(|l| l.starts_with(head))
        .unwrap_or_else(|| panic!("no {head}"));
    let n = count.unwrap_or_else(|| lines[at].split(' ').nth(1).unwrap().parse().unwrap());
    let skip = usize::from(head.starts_with("SCALARS")); // LOOKUP_TABLE line
    lines[at + 1 + skip..at + 1 + skip + n]
        .iter()
        .map(|l| numbers(l))
        .collect()
}

fn read_vtk(path: &Path, time_s: f64) -> VtkFrame {
    let text = fs::read_to_string(path).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let points: Vec<[f64; 3]> = section(&lines, "POINTS", None)
        .iter()
        .map(|r| [r[0], r[1], r[2]])
        .collect();
    let n = points.len();
    VtkFrame {
        time_s,
        triangles: section(&lines, "POLYGONS", None)
            .iter()
            .map(|r| {
                assert_eq!(r[0], 3.0);
                [r[1] as u32, r[2] as u32, r[3] as u32]
            })
            .collect(),
        lines: section(&lines, "LINES", None)
            .iter()
            .map(|r| [r[1] as u32, r[2] as u32])
            .collect(),
        dilation: section(&lines, "SCALARS dilation", Some(n))
            .iter()
            .map(|r| r[0])
            .collect(),
        displacement: section(&lines, "VECTORS displacement", Some(n))
            .iter()
            .map(|r| [r[0], r[1], r[2]])
            .collect(),
        points,
    }
}

/// Runs the deformable axon into `tmp/run`; returns the run directory and its VTK frames (in
/// the order and with the times `membrane.pvd` lists).
fn deformable_run(tmp: &Path) -> (PathBuf, Vec<VtkFrame>) {
    let dir = tmp.join("run");
    let mut a = vec!["run", "--out", s(&dir)];
    a.extend(RUN);
    ok(&a, tmp);
    let pvd = fs::read_to_string(dir.join("membrane.pvd")).unwrap();
    let frames: Vec<VtkFrame> = pvd
        .lines()
        .filter(|l| l.trim_start().starts_with("<DataSet"))
        .map(|l| {
            let attr = |name: &str| {
                let key = format!(" {name}=\"");
                let at = l.find(&key).unwrap() + key.len();
                l[at..at + l[at..].find('"').unwrap()].to_string()
            };
            let vtu = attr("file");
            let vtk = dir.join(vtu.replace(".vtu", ".vtk"));
            read_vtk(&vtk, attr("timestep").parse().unwrap())
        })
        .collect();
    let on_disk = fs::read_dir(dir.join("membrane"))
        .unwrap()
        .filter(|e| e.as_ref().unwrap().path().extension().unwrap() == "vtk")
        .count();
    assert_eq!(frames.len(), on_disk);
    (dir, frames)
}

fn chunk<'a>(idx: &'a GsdIndex, frame: u64, name: &str) -> &'a ChunkInfo {
    idx.find(frame, name)
        .unwrap_or_else(|| panic!("no {name} in frame {frame}"))
}

fn words(path: &Path, c: &ChunkInfo) -> Vec<[u8; 4]> {
    read_chunk_bytes(path, c)
        .unwrap()
        .chunks_exact(4)
        .map(|b| b.try_into().unwrap())
        .collect()
}

fn f32s(path: &Path, c: &ChunkInfo) -> Vec<f32> {
    words(path, c).into_iter().map(f32::from_le_bytes).collect()
}

fn u32s(path: &Path, c: &ChunkInfo) -> Vec<u32> {
    words(path, c).into_iter().map(u32::from_le_bytes).collect()
}

/// Read back with the crate's reader: one frame per VTK frame at its time, the nodes with the
/// VTK's dilation and displacement to f32 and its points shifted by −L/2 along x (the
/// trajectory's coordinates), the VTK's actin lines as bonds and its triangles, the topology in
/// frame 0 only.
#[test]
fn membrane_gsd_holds_the_vtk_frames() {
    let tmp = tempfile::tempdir().unwrap();
    let (dir, vtk) = deformable_run(tmp.path());
    assert_eq!(vtk.len(), 6);
    let path = dir.join("membrane.gsd");
    let idx = read_gsd_index(&path).unwrap();
    assert_eq!(idx.frames(), vtk.len() as u64);
    assert_eq!(idx.header.schema, "hoomd");
    let n = vtk[0].points.len();
    assert_eq!(n, 61 * 24);
    let trajectory = read_gsd_index(&dir.join("trajectory.gsd")).unwrap();
    let traj_box = f32s(
        &dir.join("trajectory.gsd"),
        chunk(&trajectory, 0, "configuration/box"),
    );
    assert_eq!(f32s(&path, chunk(&idx, 0, "configuration/box")), traj_box);
    let half_length = 0.5 * 1.14;
    let mut last_step = None;
    for (k, v) in vtk.iter().enumerate() {
        let k = k as u64;
        assert_eq!(u32s(&path, chunk(&idx, k, "particles/N")), [n as u32]);
        let step = u64::from_le_bytes(
            read_chunk_bytes(&path, chunk(&idx, k, "configuration/step"))
                .unwrap()
                .try_into()
                .unwrap(),
        );
        assert!(last_step < Some(step), "steps increase");
        last_step = Some(step);
        let t = read_chunk_bytes(&path, chunk(&idx, k, "log/time_s")).unwrap();
        assert_eq!(f64::from_le_bytes(t.try_into().unwrap()), v.time_s);

        let dil = f32s(&path, chunk(&idx, k, "log/particles/dilation"));
        let expected: Vec<f32> = v.dilation.iter().map(|&d| d as f32).collect();
        assert_eq!(dil, expected, "dilation of frame {k}");
        let disp = f32s(&path, chunk(&idx, k, "log/particles/displacement"));
        let expected: Vec<f32> = v.displacement.iter().flatten().map(|&d| d as f32).collect();
        assert_eq!(disp, expected, "displacement of frame {k}");
        let pos = f32s(&path, chunk(&idx, k, "particles/position"));
        assert_eq!(pos.len(), 3 * n);
        for (i, p) in v.points.iter().enumerate() {
            let q = [p[0] - half_length, p[1], p[2]];
            for c in 0..3 {
                assert!((pos[3 * i + c] as f64 - q[c]).abs() < 1e-6, "node {i}");
            }
        }
        for name in ["bonds/group", TRIANGLES_CHUNK, "particles/typeid"] {
            assert_eq!(idx.find(k, name).is_some(), k == 0, "{name} in frame {k}");
        }
    }
    // the frames move: the last dilation is not the first
    assert_ne!(vtk[0].dilation, vtk[5].dilation);
    let bonds = u32s(&path, chunk(&idx, 0, "bonds/group"));
    let lines: Vec<u32> = vtk[0].lines.iter().flatten().copied().collect();
    assert!(!lines.is_empty());
    assert_eq!(bonds, lines);
    let tri = u32s(&path, chunk(&idx, 0, TRIANGLES_CHUNK));
    let expected: Vec<u32> = vtk[0].triangles.iter().flatten().copied().collect();
    assert_eq!(tri, expected);
    assert!(vtk
        .iter()
        .all(|v| v.triangles == vtk[0].triangles && v.lines == vtk[0].lines));
    let clamped = read_chunk_bytes(&path, chunk(&idx, 0, "log/particles/clamped")).unwrap();
    assert_eq!(clamped.iter().filter(|&&c| c == 1).count(), 4 * 24);

    let vtk_bytes: u64 = fs::read_dir(dir.join("membrane"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().unwrap() == "vtk")
        .map(|p| fs::metadata(p).unwrap().len())
        .sum();
    eprintln!(
        "membrane.gsd: {} bytes for {} frames; legacy VTK frames: {vtk_bytes} bytes",
        fs::metadata(&path).unwrap().len(),
        vtk.len()
    );
}

/// Whether `python3 -c "import <module>"` works; otherwise a note, or a failure when
/// `AXONJAM_REQUIRE_<what>=1`.
fn python_has(module: &str, what: &str) -> bool {
    let o = Command::new("python3")
        .args(["-c", &format!("import {module}")])
        .output();
    match o {
        Ok(o) if o.status.success() => true,
        Ok(o) => {
            cannot_run(
                what,
                &format!(
                    "python3 cannot import {module}: {}",
                    String::from_utf8_lossy(&o.stderr)
                        .lines()
                        .last()
                        .unwrap_or("")
                ),
            );
            false
        }
        Err(e) => {
            cannot_run(what, &format!("cannot start python3: {e}"));
            false
        }
    }
}

/// Runs the check script in `mode` on the run's `membrane.gsd` against what its VTK frames
/// hold; returns the script's output.
fn python_check(mode: &str) -> String {
    let tmp = tempfile::tempdir().unwrap();
    let (dir, vtk) = deformable_run(tmp.path());
    let expected = json!({
        "nodes": vtk[0].points.len(),
        "bonds": vtk[0].lines,
        "triangles": vtk[0].triangles,
        "frames": vtk.iter().map(|v| json!({
            "time_s": v.time_s,
            "dilation": v.dilation.iter().map(|&d| d as f32).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
    });
    let exp = tmp.path().join("expected.json");
    fs::write(&exp, serde_json::to_vec(&expected).unwrap()).unwrap();
    let out = Command::new("python3")
        .arg(SCRIPT)
        .arg(mode)
        .arg(dir.join("membrane.gsd"))
        .arg(&exp)
        .output()
        .expect("cannot run python3");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success() && stdout.contains("RESULT: PASS"),
        "check_membrane_gsd.py {mode} failed:\n{stdout}\n{stderr}"
    );
    eprintln!("{}", stdout.trim());
    stdout
}

#[test]
fn python_gsd_reads_membrane_gsd() {
    if python_has("gsd.hoomd, gsd.fl, gsd.pygsd, numpy", "PYTHON") {
        python_check("gsd");
    }
}

#[test]
fn ovito_reads_membrane_gsd() {
    if python_has("ovito.io, numpy", "OVITO") {
        let out = python_check("ovito");
        assert!(out.contains("ovito 3.17"), "{out}");
    }
}
