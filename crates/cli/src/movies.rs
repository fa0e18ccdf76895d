//! `axonjam reproduce movies`: the paper's Movies 1–8 (its supplementary list) and the snapshot
//! panels of Figs 2B, 3G and 6A, rendered from runs made here.
//!
//! Each run lives in DIR/movies/runs/<name>/ and is skipped when complete (summary.json), so a
//! rerun only renders. Movies are GIFs (side view, 10 fps = real time at the 0.1 s frame interval)
//! in DIR/movies/; panels are PNGs in DIR/movies/panels/. Snapshot times: Fig 2B at the time of
//! most severe jamming of each density (the minimum of ⟨|v_x|⟩, `t_min_mean_abs_vx_s`), Fig 3G at
//! the time of minimum nematic order (the paper: "near the initial collision time"), Fig 6A at
//! 5, 10 and 15 s (the paper's rows).

use crate::run::{execute_run, load_config};
use anyhow::{Context, Result};
use axonjam_io::config::resolved_toml;
use axonjam_io::results::{Summary, SUMMARY_FILE};
use axonjam_viz::render::{render_run, snapshot_path_in_view, RenderOptions, View};
use std::path::{Path, PathBuf};

/// One run of the movie set: a name and its config overrides (on the embedded default).
struct MovieRun {
    name: &'static str,
    overrides: &'static [&'static str],
}

const DENSE: &str = "mitochondria.density_fraction=0.9";
const RUNS: [MovieRun; 13] = [
    MovieRun {
        name: "movie1",
        overrides: &[
            "mitochondria.density_fraction=0.3",
            "mitochondria.bending_rigidity_n_m2=1e-21",
        ],
    },
    MovieRun {
        name: "movie2",
        overrides: &[DENSE, "mitochondria.bending_rigidity_n_m2=1e-21"],
    },
    MovieRun {
        name: "movie3",
        overrides: &[DENSE, "mitochondria.bending_rigidity_n_m2=1e-19"],
    },
    MovieRun {
        name: "movie4",
        overrides: &[DENSE, "mitochondria.beads_per_mitochondrion=1"],
    },
    MovieRun {
        name: "movie5",
        overrides: &[DENSE, "lifecycle.fission_rate_per_s=100"],
    },
    MovieRun {
        name: "movie6",
        overrides: &[DENSE, "lifecycle.fusion_rate_per_s=100"],
    },
    MovieRun {
        name: "movie7",
        overrides: &[DENSE, "axon.deformable=true"],
    },
    MovieRun {
        name: "movie8",
        overrides: &[
            DENSE,
            "axon.deformable=true",
            "mitochondria.beads_per_mitochondrion=1",
        ],
    },
    MovieRun {
        name: "fig2b-phi0.3",
        overrides: &["mitochondria.density_fraction=0.3"],
    },
    MovieRun {
        name: "fig2b-phi0.6",
        overrides: &["mitochondria.density_fraction=0.6"],
    },
    MovieRun {
        name: "fig6a-fission0.1",
        overrides: &[
            DENSE,
            "axon.deformable=true",
            "lifecycle.fission_rate_per_s=0.1",
        ],
    },
    MovieRun {
        name: "fig6a-fission1",
        overrides: &[
            DENSE,
            "axon.deformable=true",
            "lifecycle.fission_rate_per_s=1",
        ],
    },
    MovieRun {
        name: "fig6a-fission10",
        overrides: &[
            DENSE,
            "axon.deformable=true",
            "lifecycle.fission_rate_per_s=10",
        ],
    },
];

/// (panel file stem, run, how the time is chosen).
enum When {
    MinSpeed,
    MinNematic,
    At(f64),
}
const PANELS: [(&str, &str, When); 22] = [
    ("fig2b_phi0.3", "fig2b-phi0.3", When::MinSpeed),
    ("fig2b_phi0.6", "fig2b-phi0.6", When::MinSpeed),
    ("fig2b_phi0.9", "movie3", When::MinSpeed),
    ("fig3g_rigid", "movie3", When::MinNematic),
    ("fig3g_flexible", "movie2", When::MinNematic),
    ("fig6a_N5_fission0_t5", "movie7", When::At(5.0)),
    ("fig6a_N5_fission0_t10", "movie7", When::At(10.0)),
    ("fig6a_N5_fission0_t15", "movie7", When::At(15.0)),
    ("fig6a_N5_fission0.1_t5", "fig6a-fission0.1", When::At(5.0)),
    (
        "fig6a_N5_fission0.1_t10",
        "fig6a-fission0.1",
        When::At(10.0),
    ),
    (
        "fig6a_N5_fission0.1_t15",
        "fig6a-fission0.1",
        When::At(15.0),
    ),
    ("fig6a_N5_fission1_t5", "fig6a-fission1", When::At(5.0)),
    ("fig6a_N5_fission1_t10", "fig6a-fission1", When::At(10.0)),
    ("fig6a_N5_fission1_t15", "fig6a-fission1", When::At(15.0)),
    ("fig6a_N5_fission10_t5", "fig6a-fission10", When::At(5.0)),
    ("fig6a_N5_fission10_t10", "fig6a-fission10", When::At(10.0)),
    ("fig6a_N5_fission10_t15", "fig6a-fission10", When::At(15.0)),
    ("fig6a_N1_t5", "movie8", When::At(5.0)),
    ("fig6a_N1_t10", "movie8", When::At(10.0)),
    ("fig6a_N1_t15", "movie8", When::At(15.0)),
    // The collision snapshot of the sparse flexible movie, for the talk slide beside Movie 1.
    ("movie1_min_speed", "movie1", When::MinSpeed),
    ("movie2_min_speed", "movie2", When::MinSpeed),
];

/// Runs what is missing, then renders every movie and panel. `t_max_s` overrides the run length
/// (the paper's 30 s by default; tests use a fraction of a second).
pub fn reproduce_movies(out: &Path, jobs: Option<usize>, t_max_s: Option<f64>) -> Result<()> {
    let runs_dir = out.join("movies").join("runs");
    let panels_dir = out.join("movies").join("panels");
    std::fs::create_dir_all(&panels_dir)
        .with_context(|| format!("cannot create {}", panels_dir.display()))?;
    // Plain worker threads, not a rayon pool: see crates/cli/src/workers.rs.
    let results: Vec<Result<()>> = crate::workers::map_bounded(&RUNS, jobs, |r: &MovieRun| {
        ensure_run(&runs_dir.join(r.name), r.overrides, t_max_s)
    });
    for (r, res) in RUNS.iter().zip(results) {
        res.with_context(|| format!("run {}", r.name))?;
    }
    let movies: Vec<&MovieRun> = RUNS
        .iter()
        .filter(|r| r.name.starts_with("movie"))
        .collect();
    let rendered: Vec<Result<PathBuf>> = crate::workers::map_bounded(&movies, jobs, |r| {
        let gif = out.join("movies").join(format!("{}.gif", r.name));
        let mut opts = RenderOptions::new(runs_dir.join(r.name));
        opts.movie = Some(gif.clone());
        render_run(&opts).with_context(|| format!("rendering {}", r.name))?;
        Ok(gif)
    });
    for res in rendered {
        println!("{}", res?.display());
    }
    for (stem, run, when) in &PANELS {
        let dir = runs_dir.join(run);
        let summary = read_summary(&dir)?;
        let t = match when {
            When::MinSpeed => summary.t_min_mean_abs_vx_s,
            When::MinNematic => summary.t_min_nematic_order_s,
            When::At(t) => *t,
        };
        let view = if stem.starts_with("fig6a") {
            View::Oblique
        } else {
            View::Side
        };
        let mut opts = RenderOptions::new(&dir);
        opts.snapshots = vec![t];
        opts.view = view;
        let report = render_run(&opts).with_context(|| format!("panel {stem}"))?;
        for note in report.notes.iter().filter(|n| n.contains("ends at")) {
            eprintln!("{stem}: {note}");
        }
        let target = panels_dir.join(format!("{stem}.png"));
        std::fs::copy(snapshot_path_in_view(&dir, t, view), &target)
            .with_context(|| format!("cannot write {}", target.display()))?;
        println!("{} (t = {t:.2} s)", target.display());
    }
    Ok(())
}

fn read_summary(dir: &Path) -> Result<Summary> {
    Summary::read(dir).map_err(|e| {
        let what = match e.kind() {
            std::io::ErrorKind::InvalidData => "invalid",
            _ => "cannot read",
        };
        let path = dir.join(SUMMARY_FILE);
        anyhow::Error::new(e).context(format!("{what} {}", path.display()))
    })
}

/// Makes the run in `dir` unless it is complete already.
fn ensure_run(dir: &Path, overrides: &[&str], t_max_s: Option<f64>) -> Result<()> {
    if dir.join(SUMMARY_FILE).exists() {
        return Ok(());
    }
    let mut set: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    if let Some(t) = t_max_s {
        set.push(format!("run.t_max_s={t}"));
    }
    let config = load_config(None, &set, None)?;
    let model = config
        .to_model()
        .map_err(|e| anyhow::anyhow!("{}", e.message()))?;
    let text = resolved_toml(&config, &model);
    execute_run(model, &text, dir, true, crate::run::Progress::Hidden)?;
    Ok(())
}
