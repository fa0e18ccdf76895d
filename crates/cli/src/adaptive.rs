//! Adaptive replication for `axonjam reproduce --adaptive`: after each pass over the presets,
//! every undecided claim gets `--batch` more replicates at the conditions of its undecided
//! effects (`Claim::undecided_conditions`), up to `--cap` per condition, until no claim is
//! undecided or every such condition is at the cap. See docs/reproduction.md ("Usage").
//!
//! State: the requested replicate counts are written to DIR/adaptive.json before the round that
//! runs them, and each sweep's plan.json lists its extra replicates (`replicates_at`), so a
//! killed reproduction resumes the unfinished round (complete runs are skipped) and then takes
//! the same decisions: replicate r of a condition has the same seed whichever round adds it,
//! and the verdicts are a function of the complete runs.

use anyhow::{Context, Result};
use axonjam_analysis::claims::{evaluate, Claim};
use axonjam_io::run_dir::{read_json, write_atomic};
use axonjam_io::sweep::{Plan, PLAN_FILE};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// The file of the requested replicate counts in the reproduction directory.
pub const ADAPTIVE_FILE: &str = "adaptive.json";

/// Preset → point → its replicate count (only points above the preset's own count).
pub type Counts = BTreeMap<String, BTreeMap<usize, usize>>;

/// DIR/adaptive.json.
#[derive(Debug, Default, Serialize, Deserialize)]
struct State {
    replicates_at: Counts,
}

/// The counts of DIR/adaptive.json (none without the file).
pub fn load(out: &Path) -> Result<Counts> {
    let path = out.join(ADAPTIVE_FILE);
    if !path.exists() {
        return Ok(Counts::new());
    }
    let state: State =
        read_json(&path).with_context(|| format!("cannot read {}", path.display()))?;
    Ok(state.replicates_at)
}

/// Writes DIR/adaptive.json atomically.
pub fn save(out: &Path, counts: &Counts) -> Result<()> {
    let path = out.join(ADAPTIVE_FILE);
    let state = State {
        replicates_at: counts.clone(),
    };
    let text = serde_json::to_string_pretty(&state).unwrap_or_default() + "\n";
    write_atomic(&path, text.as_bytes()).with_context(|| format!("cannot write {}", path.display()))
}

/// A round of more replicates.
pub struct Round {
    /// Preset → point → its new replicate count.
    pub counts: Counts,
    /// The figure panels of the undecided claims asking for them.
    pub claims: Vec<String>,
    /// The runs added, and at how many conditions.
    pub runs: usize,
    pub conditions: usize,
}

/// The next round: `batch` more replicates (at most `cap` in all) at the conditions of
/// `presets` that the undecided claims under `out` could be decided at. `None` when there is
/// none (every claim decided, or each such condition at the cap).
pub fn next_round(out: &Path, presets: &[&str], cap: usize, batch: usize) -> Result<Option<Round>> {
    let claims = evaluate(out);
    let mut plans: BTreeMap<String, Plan> = BTreeMap::new();
    for name in presets {
        let dir = out.join(name);
        let plan = Plan::load(&dir)
            .with_context(|| format!("cannot read {}", dir.join(PLAN_FILE).display()))?;
        plans.insert(name.to_string(), plan);
    }
    Ok(
        more_replicates(&claims, &plans, cap, batch).map(|(counts, claims)| {
            let (runs, conditions) = added(&counts, &plans);
            Round {
                counts,
                claims,
                runs,
                conditions,
            }
        }),
    )
}

/// [`next_round`] on evaluated claims and the presets' plans.
pub fn more_replicates(
    claims: &[Claim],
    plans: &BTreeMap<String, Plan>,
    cap: usize,
    batch: usize,
) -> Option<(Counts, Vec<String>)> {
    let mut counts = Counts::new();
    let mut asking = Vec::new();
    for claim in claims {
        let mut asked = false;
        for (preset, point) in claim.undecided_conditions() {
            let Some(plan) = plans.get(&preset) else {
                continue;
            };
            let n = plan.replicates_of(point);
            if n >= cap || point >= plan.points.len() {
                continue;
            }
            counts
                .entry(preset)
                .or_default()
                .insert(point, (n + batch).min(cap));
            asked = true;
        }
        if asked {
            asking.push(claim.figure.clone());
        }
    }
    (!counts.is_empty()).then_some((counts, asking))
}

/// `counts` merged into `into` (the larger count of each point).
pub fn merge(into: &mut Counts, counts: &Counts) {
    for (preset, points) in counts {
        let at = into.entry(preset.clone()).or_default();
        for (&p, &n) in points {
            let e = at.entry(p).or_insert(n);
            *e = (*e).max(n);
        }
    }
}

/// The runs `counts` adds over `plans`' current counts, and at how many conditions.
pub fn added(counts: &Counts, plans: &BTreeMap<String, Plan>) -> (usize, usize) {
    let mut runs = 0;
    let mut conditions = 0;
    for (preset, points) in counts {
        for (&p, &n) in points {
            let have = plans.get(preset).map_or(0, |plan| plan.replicates_of(p));
            if n > have {
                runs += n - have;
                conditions += 1;
            }
        }
    }
    (runs, conditions)
}

/// The report header's line: how many conditions have extra replicates, and how many.
pub fn summary_line(out: &Path, presets: &[&str], cap: usize, batch: usize) -> String {
    let (mut conditions, mut extra, mut most) = (0, 0, 0);
    for name in presets {
        let Ok(plan) = Plan::load(&out.join(name)) else {
            continue;
        };
        for &p in plan.replicates_at.keys() {
            let n = plan.replicates_of(p);
            conditions += 1;
            extra += n - plan.replicates;
            most = most.max(n);
        }
    }
    let now = if conditions == 0 {
        "no condition needed more".to_string()
    } else {
        format!("{extra} runs added at {conditions} conditions (up to {most} replicates)")
    };
    format!(
        "- adaptive replication (--adaptive --batch {batch} --cap {cap}): {batch} more replicates \
         per round at the conditions of undecided claims, until decided or {cap} per condition: \
         {now}\n"
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use axonjam_analysis::bootstrap::Interval;
    use axonjam_analysis::claims::{Effect, Method, Rule, Verdict};
    use axonjam_io::sweep::SweepSpec;

    fn effect(lo: f64, hi: f64, conditions: &[usize]) -> Effect {
        Effect {
            label: "x".into(),
            interval: Interval {
                estimate: (lo + hi) / 2.0,
                lo,
                hi,
            },
            rule: Rule::Above(0.0),
            method: Method::Bootstrap,
            n: 2,
            conditions: conditions.iter().map(|&p| ("fig4".into(), p)).collect(),
        }
    }

    fn claim(figure: &str, effects: Vec<Effect>) -> Claim {
        let verdict = Verdict::all(effects.iter().map(|e| e.verdict()));
        Claim {
            figure: figure.into(),
            claim: String::new(),
            rule: String::new(),
            measured: String::new(),
            replicates: None,
            effects,
            verdict,
        }
    }

    #[test]
    fn replicates_go_to_the_undecided_effects_conditions_up_to_the_cap() {
        let text = "replicates = 2\n[axes]\n\"run.t_max_s\" = [1, 2, 3, 4]\n";
        let plan = SweepSpec::parse(text).unwrap().expand().unwrap();
        let plan = plan.with_replicates_at(&[(1, 5)].into_iter().collect());
        let plans: BTreeMap<String, Plan> = [("fig4".to_string(), plan)].into();
        let claims = [
            // Undecided: its undecided effect's points 0 and 1 (1 is near the cap), not the
            // point 2 of its effect that holds.
            claim(
                "A",
                vec![effect(-1.0, 1.0, &[0, 1]), effect(1.0, 2.0, &[2])],
            ),
            // Holds, differs: nothing.
            claim("B", vec![effect(1.0, 2.0, &[3])]),
            claim("C", vec![effect(-2.0, -1.0, &[3]), effect(-1.0, 1.0, &[3])]),
        ];
        let (counts, asking) = more_replicates(&claims, &plans, 6, 4).unwrap();
        assert_eq!(asking, ["A"]);
        assert_eq!(counts["fig4"], [(0, 6), (1, 6)].into());
        assert_eq!(added(&counts, &plans), (4 + 1, 2));
        // At the cap: no round.
        assert!(more_replicates(&claims, &plans, 2, 4).is_none());
        let mut into = Counts::new();
        merge(&mut into, &counts);
        merge(
            &mut into,
            &[("fig4".to_string(), [(0, 3), (2, 4)].into())].into(),
        );
        assert_eq!(into["fig4"], [(0, 6), (1, 6), (2, 4)].into());
    }
}
