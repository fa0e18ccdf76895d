//! `axonjam forces`.

use anyhow::{Context, Result};
use axonjam_core::check::evaluate;
use axonjam_core::force::membrane::Method;
use axonjam_core::model::Model;
use axonjam_core::sim::Simulation;
use axonjam_io::state_json::{report_json, StateJson};
use clap::Args;
use std::path::PathBuf;

/// `axonjam forces`.
#[derive(Args)]
pub struct ForcesArgs {
    /// State file (JSON, reduced units).
    pub state: Option<PathBuf>,
    /// Instead, write a state built by the program's own mesh and injection code.
    #[arg(long)]
    pub example_state: bool,
    /// With --example-state: include a deformed membrane.
    #[arg(long)]
    pub deformable: bool,
}

pub fn forces(args: ForcesArgs) -> Result<()> {
    let ForcesArgs {
        state,
        example_state: example,
        deformable,
    } = args;
    if example {
        let state = example_state(deformable)?;
        crate::emit(&serde_json::to_string_pretty(&state)?)?;
        return Ok(());
    }
    let Some(path) = state else {
        anyhow::bail!("give a STATE.json, or --example-state to write one");
    };
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("cannot read {}", path.display()))?;
    let parsed = StateJson::parse(&text).map_err(anyhow::Error::msg)?;
    let check = parsed.to_check_state().map_err(anyhow::Error::msg)?;
    let report = evaluate(&check);
    if let Some(method) = report.membrane_method {
        // Which of the two membrane evaluations ran (the column path is the one a run takes).
        eprintln!(
            "membrane forces: {}",
            match method {
                Method::Columns => "column path (nodes numbered ring by ring, as in a run)",
                Method::Blocks => "block path (nodes not numbered ring by ring)",
            }
        );
    }
    crate::emit(&serde_json::to_string(&report_json(&report))?)?;
    Ok(())
}

/// The dense default run at t = 2.5 s: chains colliding mid-axon (steric, bending, springs
/// strained) and pressed against the membrane (WCA). The membrane is always included (for a
/// fixed axon it is the undisturbed mesh: bead WCA non-zero, and the flat-rest-angle bending force
/// of the cylinder; area, spectrin and actin are zero there until the axon deforms).
pub fn example_state(deformable: bool) -> Result<StateJson> {
    let mut model = Model::paper();
    model.axon.deformable = deformable;
    let mut sim = Simulation::new(model).map_err(|e| anyhow::anyhow!("{e}"))?;
    while sim.time < 2.5 {
        sim.step().map_err(|e| anyhow::anyhow!("{e}"))?;
    }
    Ok(StateJson::from_simulation(&sim, true))
}
