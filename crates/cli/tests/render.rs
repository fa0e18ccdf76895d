//! `axonjam render` on real runs: a tiny fixed-axon run (movie, snapshots, note, determinism),
//! a short deformable run (membrane drawn), MP4 (through ffmpeg; without it a clear error, and
//! the encoding check fails when `AXONJAM_REQUIRE_FFMPEG=1`), bad arguments.

use axonjam_viz::render::movie::read_gif;
use axonjam_viz::render::scene::{ANTEROGRADE, RETROGRADE};
use axonjam_viz::render::Pixmap;
use std::path::Path;
use std::process::{Command, Output, Stdio};

mod common;

const BIN: &str = env!("CARGO_BIN_EXE_axonjam");

fn axonjam(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("cannot run axonjam")
}

fn ok(args: &[&str]) -> Output {
    let out = axonjam(args);
    assert!(
        out.status.success(),
        "axonjam {} failed: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn count(rgba: &[u8], c: [u8; 3], tol: i32) -> usize {
    rgba.chunks_exact(4)
        .filter(|p| (0..3).all(|k| (p[k] as i32 - c[k] as i32).abs() <= tol))
        .count()
}

fn png(path: &Path) -> Pixmap {
    Pixmap::decode_png(&std::fs::read(path).unwrap()).unwrap()
}

#[test]
fn fixed_run_movie_snapshots_and_note() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    ok(&[
        "run",
        "--out",
        s(&run),
        "--set",
        "run.t_max_s=1",
        "--set",
        "mitochondria.density_fraction=0.3",
    ]);
    let movie = tmp.path().join("m.gif");
    let args = [
        "render",
        s(&run),
        "--movie",
        s(&movie),
        "--snapshot",
        "0.5",
        "--snapshot",
        "0.55",
        "--width",
        "320",
        "--height",
        "160",
    ];
    let out = ok(&args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("membrane was not drawn"), "{stderr}");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("snapshot_t0.5.png") && stdout.contains("m.gif"),
        "{stdout}"
    );

    let (w, h, frames) = read_gif(&movie).unwrap();
    assert_eq!((w, h), (320, 160));
    assert_eq!(
        frames.len(),
        11,
        "one movie frame per trajectory frame (0 to 1 s every 0.1 s)"
    );

    let snap = run.join("render/snapshot_t0.5.png");
    let p = png(&snap);
    assert_eq!((p.width(), p.height()), (320, 160));
    for c in [ANTEROGRADE, RETROGRADE] {
        let n = count(p.data(), c, 10);
        assert!(n > 300, "{c:?}: {n} pixels");
    }
    // 0.55 s draws the frame at 0.5 s
    assert_eq!(
        std::fs::read(&snap).unwrap(),
        std::fs::read(run.join("render/snapshot_t0.55.png")).unwrap()
    );

    // same input, same bytes
    let (gif1, png1) = (
        std::fs::read(&movie).unwrap(),
        std::fs::read(&snap).unwrap(),
    );
    ok(&args);
    assert!(gif1 == std::fs::read(&movie).unwrap(), "GIF differs");
    assert!(png1 == std::fs::read(&snap).unwrap(), "PNG differs");

    // default movie and the other views
    ok(&["render", s(&run), "--width", "200", "--height", "100"]);
    assert_eq!(read_gif(&run.join("render/movie.gif")).unwrap().2.len(), 11);
    for view in ["oblique", "section"] {
        ok(&["render", s(&run), "--view", view, "--snapshot", "1"]);
        let p = png(&run.join(format!("render/snapshot_t1.0_{view}.png")));
        assert!(count(p.data(), ANTEROGRADE, 10) + count(p.data(), RETROGRADE, 10) > 300);
    }

    // MP4: ffmpeg when on the PATH, else a clear error
    let mp4 = tmp.path().join("m.mp4");
    let out = Command::new(BIN)
        .args(["render", s(&run), "--movie", s(&mp4)])
        .env("PATH", tmp.path())
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("ffmpeg") && e.contains("m.gif"), "{e}");
    assert!(!mp4.exists());
    if axonjam_viz::render::movie::find_ffmpeg().is_none() {
        common::cannot_run(
            "FFMPEG",
            "ffmpeg is not on the PATH (apt-get install ffmpeg): the MP4 check did not run",
        );
    } else {
        ok(&[
            "render",
            s(&run),
            "--movie",
            s(&mp4),
            "--width",
            "321",
            "--height",
            "161",
        ]);
        let b = std::fs::read(&mp4).unwrap();
        assert_eq!(&b[4..8], b"ftyp", "an MP4 file");
    }

    // bad arguments
    let out = axonjam(&["render", s(&run), "--view", "top"]);
    assert!(!out.status.success());
    let out = axonjam(&["render", s(&run), "--movie", s(&tmp.path().join("m.avi"))]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains(".gif or .mp4"));
}

#[test]
fn deformable_run_renders_the_membrane() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("def");
    ok(&[
        "run",
        "--out",
        s(&run),
        "--set",
        "axon.deformable=true",
        "--set",
        "run.t_max_s=0.6",
        "--set",
        "run.membrane_frame_interval_s=0.2",
    ]);
    for view in ["side", "oblique"] {
        let out = ok(&[
            "render",
            s(&run),
            "--view",
            view,
            "--snapshot",
            "0.3",
            "--width",
            "480",
            "--height",
            "240",
        ]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!stderr.contains("not drawn"), "{stderr}");
        let name = if view == "side" {
            "render/snapshot_t0.3.png".to_string()
        } else {
            format!("render/snapshot_t0.3_{view}.png")
        };
        let p = png(&run.join(name));
        // tan membrane (shaded, translucent over white): r > g > b, not grey
        let tan = p
            .data()
            .chunks_exact(4)
            .filter(|q| {
                let (r, g, b) = (q[0] as i32, q[1] as i32, q[2] as i32);
                r > g && g > b && r - b > 25 && r - b < 130
            })
            .count();
        assert!(tan > 480 * 240 / 8, "{view}: {tan} membrane pixels");
        assert!(count(p.data(), ANTEROGRADE, 25) + count(p.data(), RETROGRADE, 25) > 300);
    }
}
