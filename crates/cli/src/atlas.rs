//! `axonjam reproduce atlas`: the robustness atlas. The fixed-axon presets run under every
//! reading of the protocol ([`READINGS`]: one override set each, applied to every run of every
//! preset) as sweeps under `DIR/atlas/<reading>/<preset>/`, all in one pool; then each reading's
//! claims report (`DIR/atlas/<reading>/REPRODUCTION.md`), and the atlas of verdicts, claims ×
//! readings (`DIR/atlas/ATLAS.md`, `DIR/atlas/figures/atlas.png` and `.svg`). See
//! docs/reproduction.md, "The robustness atlas".

use crate::reproduce::{preset_text, run_pool, with_replicates};
use crate::sweep::{prepare, SweepArgs};
use anyhow::{bail, Context, Result};
use axonjam_analysis::claims::{write_report, Atlas, Reading, PRESETS};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// One reading of the protocol: its name (a column of the atlas), what it means, and the
/// config overrides (dotted key, TOML value) it puts into every run.
pub struct ReadingSpec {
    pub name: &'static str,
    pub what: &'static str,
    pub overrides: &'static [(&'static str, &'static str)],
}

/// The readings: the literal one (the embedded default, as `axonjam reproduce` runs it), then
/// each alternative the text leaves open, one at a time (docs/design.md "Protocol").
pub const READINGS: [ReadingSpec; 9] = [
    ReadingSpec {
        name: "literal",
        what: "the embedded default: stop when N/N_chain mitochondria were generated, exit at \
               either end, a pair every 10·N_chain steps of 1 ms, disc R − 2^(1/6) r_m, t_max 30 s",
        overrides: &[],
    },
    ReadingSpec {
        name: "stop=present",
        what: "generation stops when N beads are present (protocol.stop_generation = \"present\")",
        overrides: &[("protocol.stop_generation", "\"present\"")],
    },
    ReadingSpec {
        name: "exit=far",
        what: "a bead leaves only at the end it moves towards (protocol.exit = \"far\")",
        overrides: &[("protocol.exit", "\"far\"")],
    },
    ReadingSpec {
        name: "spacing=chain",
        what: "one chain length per chain: 0.5 s per bead between injections, t_max 90 s so that \
               the injection ends (protocol.injection_interval_s_per_bead = 0.5)",
        overrides: &[
            ("protocol.injection_interval_s_per_bead", "0.5"),
            ("run.t_max_s", "90"),
        ],
    },
    ReadingSpec {
        name: "disc=axis",
        what: "every chain injected on the axis (protocol.injection_disc_radius_nm = 0)",
        overrides: &[("protocol.injection_disc_radius_nm", "0")],
    },
    ReadingSpec {
        name: "disc=R-r_m",
        what: "the widest disc that keeps a bead inside the axon, R − r_m = 375 nm \
               (protocol.injection_disc_radius_nm = 375)",
        overrides: &[("protocol.injection_disc_radius_nm", "375")],
    },
    ReadingSpec {
        name: "cleared",
        what: "an injection waits until no bead is within 2 r_m of the new chain \
               (protocol.cleared_entrance = true)",
        overrides: &[("protocol.cleared_entrance", "true")],
    },
    ReadingSpec {
        name: "dt=0.5ms,steps",
        what: "dt = 0.5 ms with the injection interval held in steps, a pair every 10·N_chain \
               steps (run.dt_s = 5e-4, protocol.injection_interval_steps_per_bead = 10)",
        overrides: &[
            ("run.dt_s", "5e-4"),
            ("protocol.injection_interval_steps_per_bead", "10"),
        ],
    },
    ReadingSpec {
        name: "t_max=120",
        what: "runs of 120 s instead of 30 (run.t_max_s = 120)",
        overrides: &[("run.t_max_s", "120")],
    },
];

/// The presets of the fixed-axon claims: those of the report before fig6 (the deformable axon)
/// and protocol (itself a set of readings).
pub const ATLAS_PRESETS: &[&str] = PRESETS.split_at(6).0;

/// Replicates per condition unless `--replicates` says otherwise.
pub const ATLAS_REPLICATES: usize = 4;

/// The preset's sweep text with the reading's overrides in its `[base]` (replacing the same
/// keys there). A preset whose axes or points vary a key the reading sets is refused: the
/// reading would not apply to it.
pub fn with_reading(text: &str, reading: &ReadingSpec) -> Result<String> {
    let mut doc: toml::Table = text.parse().context("the preset is not valid TOML")?;
    let varied: Vec<String> = doc
        .get("axes")
        .and_then(|a| a.as_table())
        .map(|a| a.keys().cloned().collect::<Vec<_>>())
        .unwrap_or_default()
        .into_iter()
        .chain(
            doc.get("points")
                .and_then(|p| p.as_array())
                .into_iter()
                .flatten()
                .filter_map(|p| p.as_table())
                .flat_map(|p| p.keys().cloned()),
        )
        .collect();
    let base = doc
        .entry("base")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()))
        .as_table_mut()
        .context("the preset's `base` is not a table")?;
    for (key, value) in reading.overrides {
        if varied.iter().any(|k| k == key) {
            bail!(
                "reading {}: the preset varies {key}, which the reading sets",
                reading.name
            );
        }
        let v: toml::Table = format!("v = {value}").parse().with_context(|| {
            format!(
                "reading {}: {key} = {value} is not a TOML value",
                reading.name
            )
        })?;
        base.insert(key.to_string(), v["v"].clone());
    }
    toml::to_string(&doc).context("cannot write the preset")
}

/// The readings named in `names` (all of them for none), in [`READINGS`] order; an unknown
/// name is an error listing the known ones.
pub fn chosen(names: &[String]) -> Result<Vec<&'static ReadingSpec>> {
    for n in names {
        if !READINGS.iter().any(|r| r.name == n) {
            bail!(
                "--readings: unknown reading {n:?}; the readings are {}",
                READINGS.map(|r| r.name).join(", ")
            );
        }
    }
    Ok(READINGS
        .iter()
        .filter(|r| names.is_empty() || names.iter().any(|n| n == r.name))
        .collect())
}

/// Runs the atlas into `out/atlas/`: the readings `names` (all for none), `replicates` per
/// condition (default [`ATLAS_REPLICATES`]), `jobs` workers; presets from `preset_dir` instead
/// of the embedded ones (tests). Resumable like `axonjam reproduce`.
pub fn reproduce_atlas(
    out: &Path,
    names: &[String],
    replicates: Option<usize>,
    jobs: Option<usize>,
    preset_dir: Option<&Path>,
) -> Result<PathBuf> {
    let start = Instant::now();
    let root = out.join("atlas");
    let replicates = replicates.unwrap_or(ATLAS_REPLICATES);
    let chosen = chosen(names)?;
    let mut prepared = Vec::new();
    let mut errors = Vec::new();
    for &reading in &chosen {
        let dir = root.join(reading.name);
        std::fs::create_dir_all(dir.join("presets"))
            .with_context(|| format!("cannot create {}", dir.display()))?;
        for name in ATLAS_PRESETS {
            let text = preset_text(name, preset_dir)?;
            let text = with_replicates(&with_reading(&text, reading)?, replicates)
                .with_context(|| format!("preset {name}"))?;
            let file = dir.join("presets").join(format!("{name}.toml"));
            std::fs::write(&file, &text)
                .with_context(|| format!("cannot write {}", file.display()))?;
            let args = SweepArgs {
                file,
                out: Some(dir.join(name)),
                jobs,
                aggregate_only: false,
                trajectory: false,
            };
            match prepare(&args) {
                Ok(p) => prepared.push((reading.name, name, p)),
                Err(e) => errors.push(format!("{}/{name}: {e:#}", reading.name)),
            }
        }
    }
    let sweeps: Vec<_> = prepared.iter().map(|(_, _, p)| p).collect();
    run_pool(&sweeps, jobs, "axonjam reproduce atlas")?;
    for (reading, name, p) in prepared {
        if let Err(e) = p.finish(false) {
            errors.push(format!("{reading}/{name}: {e:#}"));
        }
    }
    let mut readings = Vec::new();
    for &spec in &chosen {
        let dir = root.join(spec.name);
        let header = format!(
            "The claims under the reading **{}** of the atlas ({}), {replicates} replicates per \
             condition; `axonjam reproduce atlas` wrote it next to ../ATLAS.md.\n",
            spec.name, spec.what
        );
        write_report(&dir, &header)
            .with_context(|| format!("cannot write the report in {}", dir.display()))?;
        readings.push(Reading {
            name: spec.name.into(),
            what: spec.what.into(),
            dir,
        });
    }
    let atlas = Atlas::judge(readings, ATLAS_PRESETS);
    let figure = axonjam_viz::plot::atlas::atlas_figure(&atlas)
        .save(&root.join("figures"))
        .map_err(|e| anyhow::anyhow!("the atlas figure: {e}"))?;
    let wall = start.elapsed().as_secs_f64();
    let mut text = format!(
        "# The robustness atlas\n\nWritten by `axonjam reproduce atlas`: every fixed-axon claim \
         judged under every reading of the protocol, {replicates} replicates per condition \
         (the same seeds under every reading), {wall:.0} s of wall time. Each reading's full \
         report is `<reading>/REPRODUCTION.md`; the figure is `figures/atlas.png`.\n\n"
    );
    if !errors.is_empty() {
        text.push_str(&format!("Sweeps with errors: {}\n\n", errors.join("; ")));
    }
    text.push_str(&atlas.markdown());
    let path = root.join("ATLAS.md");
    std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))?;
    println!(
        "{}: {} claims × {} readings, figure {}, {wall:.1} s",
        path.display(),
        atlas.rows.len(),
        atlas.readings.len(),
        figure[0].display()
    );
    if !errors.is_empty() {
        bail!("{} sweeps reported errors", errors.len());
    }
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_reading_goes_into_the_base_of_every_preset() {
        for (name, text) in crate::reproduce::EMBEDDED {
            if !ATLAS_PRESETS.contains(&name) {
                continue;
            }
            for r in &READINGS {
                let out = with_reading(text, r).unwrap();
                let doc: toml::Table = out.parse().unwrap();
                let base = doc["base"].as_table().unwrap();
                for (k, v) in r.overrides {
                    let want: toml::Table = format!("v = {v}").parse().unwrap();
                    assert_eq!(base[*k], want["v"], "{name}, {}", r.name);
                }
                // The rest of the preset is kept.
                let orig: toml::Table = text.parse().unwrap();
                assert_eq!(doc.get("axes"), orig.get("axes"), "{name}");
                assert_eq!(doc.get("points"), orig.get("points"), "{name}");
                assert_eq!(doc["replicates"], orig["replicates"]);
            }
        }
        // The literal reading leaves t_max at the preset's 30 s; t_max=120 replaces it.
        let fig2 = crate::reproduce::EMBEDDED[0].1;
        let t = |r: &ReadingSpec| {
            let doc: toml::Table = with_reading(fig2, r).unwrap().parse().unwrap();
            doc["base"]["run.t_max_s"].as_integer()
        };
        assert_eq!(t(&READINGS[0]), Some(30));
        assert_eq!(t(&READINGS[8]), Some(120));
    }

    #[test]
    fn the_atlas_takes_the_fixed_axon_presets() {
        assert_eq!(ATLAS_PRESETS.len(), 6);
        assert!(ATLAS_PRESETS
            .iter()
            .all(|p| p.starts_with("fig") && *p != "fig6"));
        assert_eq!(&PRESETS[6..], &["fig6", "protocol"]);
    }

    #[test]
    fn a_preset_that_varies_a_reading_key_is_refused() {
        let text = "replicates = 1\n[axes]\n\"protocol.exit\" = [\"any\", \"far\"]\n";
        let e = with_reading(text, &READINGS[2]).unwrap_err().to_string();
        assert_eq!(
            e,
            "reading exit=far: the preset varies protocol.exit, which the reading sets"
        );
        assert!(with_reading(text, &READINGS[1]).is_ok());
    }
}
