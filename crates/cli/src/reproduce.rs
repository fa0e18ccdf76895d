//! `axonjam reproduce`: runs the paper's presets (configs/paper/*.toml, embedded in the binary)
//! as sweeps under DIR/<preset>/ (resumable: the sweep machinery skips complete runs), then
//! draws the figures into DIR/figures/ (`axonjam_viz::plot`) and writes DIR/REPRODUCTION.md from
//! their data (`axonjam_analysis::claims`). See docs/reproduction.md.

use crate::sweep::{prepare_with, run_all, Prepared, SweepArgs};
use anyhow::{bail, Context, Result};
use axonjam_analysis::claims::{write_report, PRESETS};
use axonjam_io::results::Summary;
use axonjam_io::sweep::{run_config, PlannedRun};
use clap::Args;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The presets, embedded: (name, sweep file text). The paper's (configs/paper/), then the
/// studies a target runs on its own (configs/studies/).
pub const EMBEDDED: [(&str, &str); 14] = [
    ("fig2", include_str!("../../../configs/paper/fig2.toml")),
    ("fig3", include_str!("../../../configs/paper/fig3.toml")),
    ("fig4", include_str!("../../../configs/paper/fig4.toml")),
    (
        "fig5_fission",
        include_str!("../../../configs/paper/fig5_fission.toml"),
    ),
    (
        "fig5_fusion",
        include_str!("../../../configs/paper/fig5_fusion.toml"),
    ),
    (
        "fig5_grid",
        include_str!("../../../configs/paper/fig5_grid.toml"),
    ),
    ("fig6", include_str!("../../../configs/paper/fig6.toml")),
    (
        "protocol",
        include_str!("../../../configs/paper/protocol.toml"),
    ),
    (
        "fundamental",
        include_str!("../../../configs/studies/fundamental.toml"),
    ),
    (
        "stationary",
        include_str!("../../../configs/studies/stationary.toml"),
    ),
    (
        "pausing",
        include_str!("../../../configs/studies/pausing.toml"),
    ),
    (
        "pearling",
        include_str!("../../../configs/studies/pearling.toml"),
    ),
    (
        "pearling_steady",
        include_str!("../../../configs/studies/pearling_steady.toml"),
    ),
    (
        "swelling",
        include_str!("../../../configs/studies/swelling.toml"),
    ),
];

/// The targets on the command line.
pub const TARGETS: [&str; 13] = [
    "fig2",
    "fig3",
    "fig4",
    "fig5",
    "fig6",
    "s2",
    "s3",
    "protocol",
    "movies",
    "atlas",
    "fundamental",
    "biology",
    "all",
];

/// `axonjam reproduce`.
#[derive(Args)]
pub struct ReproduceArgs {
    /// What to reproduce: fig2, fig3, fig4, fig5, fig6, s2, s3, protocol, all (default all;
    /// several allowed), movies (Movies 1–8 and the snapshot panels of Figs 2B, 3G, 6A), atlas
    /// (every fixed-axon claim under every reading of the protocol, into DIR/atlas/), or
    /// fundamental (the fundamental diagram of steady traffic, configs/studies/fundamental.toml;
    /// not in all), biology (the stationary fraction, the pause rate, pearled and swollen axons:
    /// configs/studies/stationary, pausing, pearling, pearling_steady and swelling.toml; not in
    /// all).
    #[arg(value_parser = TARGETS)]
    pub targets: Vec<String>,
    /// Replicates per condition instead of the presets' 10 (for quick looks; the atlas: 4).
    #[arg(long)]
    pub replicates: Option<usize>,
    /// Output directory.
    #[arg(long, default_value = "reproduction")]
    pub out: PathBuf,
    /// Runs in parallel (each single-threaded). Default: all cores.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// `atlas` only: these readings (comma-separated names, e.g. literal,exit=far) instead of
    /// all of them.
    #[arg(long, value_delimiter = ',')]
    pub readings: Vec<String>,
    /// Read the presets <NAME>.toml from this directory instead of the embedded ones (tests).
    #[arg(long, hide = true)]
    pub preset_dir: Option<PathBuf>,
    /// Add replicates to the conditions of undecided claims, round by round (--batch each), until
    /// every claim is decided or its conditions have --cap replicates; resumable.
    #[arg(long)]
    pub adaptive: bool,
    /// --adaptive: the most replicates per condition.
    #[arg(long, default_value_t = 100, requires = "adaptive",
          value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=100_000))]
    pub cap: usize,
    /// --adaptive: the replicates added per round at each condition of an undecided claim.
    #[arg(long, default_value_t = 10, requires = "adaptive",
          value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=100_000))]
    pub batch: usize,
    /// `movies` only: simulated seconds per run instead of 30 (tests).
    #[arg(long, hide = true)]
    pub movie_t_max_s: Option<f64>,
}

/// The presets a target needs (S2 reuses Fig 3's data, S3 Fig 4's).
pub fn presets_of(target: &str) -> Result<Vec<&'static str>> {
    Ok(match target {
        "fig2" => vec!["fig2"],
        "fig3" | "s2" => vec!["fig3"],
        "fig4" | "s3" => vec!["fig4"],
        "fig5" => vec!["fig5_fission", "fig5_fusion", "fig5_grid"],
        "fig6" => vec!["fig6"],
        "protocol" => vec!["protocol"],
        "fundamental" => vec!["fundamental"],
        "biology" => vec![
            "stationary",
            "pausing",
            "pearling",
            "pearling_steady",
            "swelling",
        ],
        "atlas" => crate::atlas::ATLAS_PRESETS.to_vec(),
        "all" => PRESETS.to_vec(),
        other => bail!(
            "unknown target {other:?}; expected one of {}",
            TARGETS.join(", ")
        ),
    })
}

/// The sweep file text with its top-level `replicates = …` line replaced.
pub fn with_replicates(text: &str, replicates: usize) -> Result<String> {
    let mut done = false;
    let mut in_table = false;
    let mut out = String::with_capacity(text.len() + 40);
    for line in text.lines() {
        let t = line.trim_start();
        in_table |= t.starts_with('[');
        let is_replicates = t
            .strip_prefix("replicates")
            .is_some_and(|rest| rest.trim_start().starts_with('='));
        if !done && !in_table && is_replicates {
            out.push_str(&format!(
                "replicates = {replicates}   # set by --replicates\n"
            ));
            done = true;
        } else {
            out.push_str(line);
            out.push('\n');
        }
    }
    if !done {
        bail!("the preset has no top-level `replicates = …` line to override");
    }
    Ok(out)
}

pub(crate) fn preset_text(name: &str, dir: Option<&Path>) -> Result<String> {
    if let Some(dir) = dir {
        let path = dir.join(format!("{name}.toml"));
        return std::fs::read_to_string(&path)
            .with_context(|| format!("cannot read the preset {}", path.display()));
    }
    EMBEDDED
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, t)| t.to_string())
        .with_context(|| format!("no embedded preset {name}"))
}

/// The number of complete runs of a sweep directory and the sum of their `wall_s` (summary.json).
fn run_seconds(sweep_dir: &Path) -> (usize, f64) {
    let Ok(entries) = std::fs::read_dir(sweep_dir.join("runs")) else {
        return (0, 0.0);
    };
    entries
        .filter_map(|e| {
            let wall_s = Summary::read(&e.ok()?.path()).ok()?.wall_s;
            wall_s.is_finite().then_some(wall_s)
        })
        .fold((0, 0.0), |(n, s), w| (n + 1, s + w))
}

/// A run's expected cost for ordering, in step units: its steps, a deformable axon's weighted by
/// its membrane's share of a step. An unreadable config costs nothing here (the run reports it).
fn expected_cost(run: &PlannedRun) -> f64 {
    let Ok(model) = run_config(run).and_then(|c| c.to_model()) else {
        return 0.0;
    };
    let steps = model.run.t_max / model.run.dt;
    if model.axon.deformable {
        steps * DEFORMABLE_STEP_COST
    } else {
        steps
    }
}

/// A deformable step's cost in fixed-axon steps of the paper's system (`axonjam bench`: the
/// dense default's two axons), for ordering only.
const DEFORMABLE_STEP_COST: f64 = 30.0;

fn git_commit() -> Option<String> {
    let out = std::process::Command::new("git")
        .args(["rev-parse", "--short", "HEAD"])
        .output()
        .ok()?;
    if !out.status.success() {
        return None;
    }
    let mut c = String::from_utf8_lossy(&out.stdout).trim().to_string();
    let dirty = std::process::Command::new("git")
        .args(["status", "--porcelain", "--untracked-files=no"])
        .output()
        .ok()
        .is_some_and(|o| !o.stdout.is_empty());
    if dirty {
        c.push_str(" (with uncommitted changes)");
    }
    Some(c)
}

/// Runs the pending runs of the prepared sweeps through one pool of `jobs` workers, the most
/// expensive first (ties keep the given order), so that no sweep's last long run leaves a core
/// idle while the next one waits. After an interrupt the error says that `command` with the same
/// arguments resumes.
pub(crate) fn run_pool(sweeps: &[&Prepared], jobs: Option<usize>, command: &str) -> Result<()> {
    let mut pending: Vec<(f64, (&Path, &PlannedRun))> = sweeps
        .iter()
        .flat_map(|p| p.pending())
        .map(|run| (expected_cost(run.1), run))
        .collect();
    pending.sort_by(|a, b| b.0.total_cmp(&a.0));
    let pending: Vec<(&Path, &PlannedRun)> = pending.into_iter().map(|(_, r)| r).collect();
    let total: usize = sweeps.iter().map(|p| p.plan.runs.len()).sum();
    run_all(
        &pending,
        total,
        total - pending.len(),
        jobs,
        false,
        crate::run::Progress::Bar,
    )?;
    if crate::run::interrupted() {
        return Err(crate::run::Interrupted(format!(
            "interrupted: the unfinished runs are checkpointed; `{command}` with the same \
             arguments resumes them"
        ))
        .into());
    }
    Ok(())
}

/// One pass over the presets: writes their sweep files, prepares every sweep directory (with
/// the extra replicates of `replicates_at`), runs all their pending runs through one pool and
/// aggregates them. Returns each preset's sweep error and (complete runs, summed wall_s).
fn run_presets(
    args: &ReproduceArgs,
    presets: &[&'static str],
    replicates_at: &crate::adaptive::Counts,
) -> Result<Vec<Pass>> {
    // Every preset's sweep directory is prepared first, then all their pending runs go through
    // one pool, the most expensive first, so that no preset's last long run leaves a core idle
    // while the next preset waits.
    let mut passes = Vec::new();
    let mut prepared = Vec::new();
    for name in presets {
        let mut text = preset_text(name, args.preset_dir.as_deref())?;
        if let Some(r) = args.replicates {
            text = with_replicates(&text, r).with_context(|| format!("preset {name}"))?;
        }
        let file = args.out.join("presets").join(format!("{name}.toml"));
        std::fs::write(&file, &text).with_context(|| format!("cannot write {}", file.display()))?;
        let sweep_args = SweepArgs {
            file,
            out: Some(args.out.join(name)),
            jobs: args.jobs,
            aggregate_only: false,
            trajectory: false,
        };
        let more = replicates_at.get(*name).cloned().unwrap_or_default();
        match prepare_with(&sweep_args, &more) {
            Ok(p) => prepared.push((*name, p)),
            Err(e) => {
                eprintln!("{name}: {e:#}");
                passes.push(Pass {
                    name,
                    error: Some(format!("{e:#}")),
                    run_time: None,
                });
            }
        }
    }
    let sweeps: Vec<&Prepared> = prepared.iter().map(|(_, p)| p).collect();
    run_pool(&sweeps, args.jobs, "axonjam reproduce")?;
    for (name, p) in prepared {
        let dir = p.out.clone();
        let error = p.finish(false).err().map(|e| format!("{e:#}"));
        if let Some(e) = &error {
            eprintln!("{name}: {e}");
        }
        passes.push(Pass {
            name,
            error,
            run_time: Some(run_seconds(&dir)),
        });
    }
    Ok(passes)
}

/// A preset's outcome in [`run_presets`]: its sweep's error, and its complete runs with their
/// summed `wall_s` (when it was prepared).
struct Pass {
    name: &'static str,
    error: Option<String>,
    run_time: Option<(usize, f64)>,
}

pub fn reproduce(args: ReproduceArgs) -> Result<()> {
    let start = Instant::now();
    let mut targets = if args.targets.is_empty() {
        vec!["all".to_string()]
    } else {
        args.targets.clone()
    };
    // Movies and snapshot panels are runs and renders, not sweeps: done apart, and only when asked
    // for by name (they take tens of minutes for the deformable ones).
    if targets.iter().any(|t| t == "movies") {
        crate::movies::reproduce_movies(&args.out, args.jobs, args.movie_t_max_s)?;
        targets.retain(|t| t != "movies");
        if targets.is_empty() {
            println!(
                "movies: {:.1} s total wall time",
                start.elapsed().as_secs_f64()
            );
            return Ok(());
        }
    }
    // The atlas runs the presets under every reading, into DIR/atlas/, apart from the rest.
    if targets.iter().any(|t| t == "atlas") {
        crate::atlas::reproduce_atlas(
            &args.out,
            &args.readings,
            args.replicates,
            args.jobs,
            args.preset_dir.as_deref(),
        )?;
        targets.retain(|t| t != "atlas");
        if targets.is_empty() {
            return Ok(());
        }
    }
    let mut presets: Vec<&str> = Vec::new();
    for t in &targets {
        for p in presets_of(t)? {
            if !presets.contains(&p) {
                presets.push(p);
            }
        }
    }
    // Report order.
    presets.sort_by_key(|p| PRESETS.iter().position(|q| q == p));
    std::fs::create_dir_all(args.out.join("presets"))
        .with_context(|| format!("cannot create {}", args.out.display()))?;

    let mut replicates_at = if args.adaptive {
        crate::adaptive::load(&args.out)?
    } else {
        Default::default()
    };
    // --adaptive: rounds of more replicates, each over the presets it adds runs to.
    let mut passes: Vec<Pass> = Vec::new();
    let mut todo = presets.clone();
    loop {
        for pass in run_presets(&args, &todo, &replicates_at)? {
            passes.retain(|p| p.name != pass.name);
            passes.push(pass);
        }
        if !args.adaptive {
            break;
        }
        let Some(round) = crate::adaptive::next_round(&args.out, &presets, args.cap, args.batch)?
        else {
            break;
        };
        println!(
            "adaptive: {} more runs at {} conditions for the undecided {}",
            round.runs,
            round.conditions,
            round.claims.join(", ")
        );
        crate::adaptive::merge(&mut replicates_at, &round.counts);
        crate::adaptive::save(&args.out, &replicates_at)?;
        todo = presets
            .iter()
            .copied()
            .filter(|p| round.counts.contains_key(*p))
            .collect();
    }
    passes.sort_by_key(|p| presets.iter().position(|q| *q == p.name));
    let errors: Vec<String> = passes
        .iter()
        .filter_map(|p| Some(format!("{}: {}", p.name, p.error.as_ref()?)))
        .collect();
    let run_time: Vec<(String, (usize, f64))> = passes
        .iter()
        .filter_map(|p| Some((p.name.to_string(), p.run_time?)))
        .collect();
    let runs_wall = start.elapsed().as_secs_f64();

    // Figures: the paper's panels from the same directories (axonjam_viz::plot, as `axonjam plot`).
    let figures = match axonjam_viz::plot::plot_dir(&args.out, None) {
        Ok(paths) => {
            let n = paths
                .iter()
                .filter(|p| p.extension().is_some_and(|e| e == "png"))
                .count();
            println!(
                "figures: {n} (PNG + SVG) in {}",
                args.out.join("figures").display()
            );
            format!("{n} figures (PNG + SVG) in figures/")
        }
        Err(e) => {
            eprintln!("figures: not drawn: {e}");
            format!("not drawn ({e})")
        }
    };
    let wall = start.elapsed().as_secs_f64();
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    let command: Vec<String> = std::env::args().collect();
    let mut header = format!(
        "Written by `axonjam reproduce` from the sweep directories next to this file.\n\n\
         - command: `{}`\n- presets: {}\n- replicates: {}\n- wall time: {wall:.0} s (the runs \
         {runs_wall:.0} s, then the figures and this report) on {cores} cores, --jobs {}\n",
        command.join(" "),
        presets.join(", "),
        args.replicates
            .map(|r| format!("{r} per condition (--replicates; the presets say 10)"))
            .unwrap_or_else(|| "as in the presets (10)".into()),
        args.jobs
            .map(|j| j.to_string())
            .unwrap_or_else(|| "all cores".into()),
    );
    let (runs, seconds) = run_time
        .iter()
        .fold((0, 0.0), |(n, s), (_, (k, t))| (n + k, s + t));
    header.push_str(&format!(
        "- run time: {seconds:.0} s summed over the {runs} complete runs' own `wall_s` (each on one \
         thread; unlike the wall time above, it does not drop when a rerun finds the runs done): {}\n",
        run_time
            .iter()
            .map(|(name, (_, t))| format!("{name} {t:.0} s"))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    if let Some(c) = git_commit() {
        header.push_str(&format!("- commit: {c}\n"));
    }
    if args.adaptive {
        header.push_str(&crate::adaptive::summary_line(
            &args.out, &presets, args.cap, args.batch,
        ));
    }
    header.push_str(&format!("- figures: {figures}\n"));
    if !errors.is_empty() {
        header.push_str(&format!("- sweeps with errors: {}\n", errors.join("; ")));
    }
    let path = write_report(&args.out, &header)
        .with_context(|| format!("cannot write the report in {}", args.out.display()))?;
    println!(
        "{}: {} presets in {wall:.1} s total wall time",
        path.display(),
        presets.len()
    );
    if !errors.is_empty() {
        bail!(
            "{} of {} sweeps reported errors",
            errors.len(),
            presets.len()
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    fn run(overrides: &[(&str, toml::Value)]) -> PlannedRun {
        PlannedRun {
            index: 0,
            point: 0,
            replicate: 0,
            seed: 1,
            overrides: overrides
                .iter()
                .map(|(k, v)| (k.to_string(), v.clone()))
                .collect::<BTreeMap<_, _>>(),
            dir: "runs/p000-r00".into(),
        }
    }

    #[test]
    fn runs_are_ordered_by_steps_and_axon() {
        let fixed_30 = expected_cost(&run(&[("run.t_max_s", 30.into())]));
        let fixed_10 = expected_cost(&run(&[("run.t_max_s", 10.into())]));
        let deformable_10 = expected_cost(&run(&[
            ("run.t_max_s", 10.into()),
            ("axon.deformable", true.into()),
        ]));
        let bad = expected_cost(&run(&[("run.t_max_s", (-1).into())]));
        assert!((fixed_30 - 30_000.0).abs() < 1e-6, "{fixed_30}");
        assert!(fixed_10 < fixed_30 && fixed_30 < deformable_10);
        assert_eq!(bad, 0.0);
    }
}
