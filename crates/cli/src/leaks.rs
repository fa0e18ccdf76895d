//! Beads leaking through the membrane during a run. Checked at every sample: the first sample
//! with a bead outside the membrane ([`axonjam_core::observe::leaked`]) prints one warning line
//! on stderr naming the time, the bead and the place, or, under `run.leak_policy = "error"`
//! (the default on a fixed axon), stops the run with that line as its error. The count is in
//! `timeseries.csv` (`leaked_beads`), `summary.json` (`max_leaked_beads`, `first_leak_t_s`) and
//! `conditions.csv` either way.
//!
//! The check reads only the samples recorded so far and the state they were taken from, so a
//! run continued from a checkpoint behaves as one that was never interrupted.

use anyhow::{bail, Result};
use axonjam_core::model::LeakPolicy;
use axonjam_core::observe;
use axonjam_core::sim::{Sample, Simulation};
use axonjam_core::units;
use indicatif::ProgressBar;
use std::path::Path;

/// What the first leaked bead looks like, in one line: "t = 0.300 s: bead 17 (retrograde, id
/// 40) is outside the membrane at x = 1.234 µm, ρ = 512.3 nm > 500.0 nm, the membrane there; 2
/// beads outside".
pub fn describe(sample: &Sample, sim: &Simulation) -> Option<String> {
    let leak = *observe::leaked(&sim.mito.pos, &sim.mesh, sim.model.axon.deformable).first()?;
    let m = &sim.mito;
    let p = m.pos[leak.bead];
    let nm = |x: f64| units::length_to_um(x) * 1e3;
    let direction = match m.direction[leak.bead] {
        axonjam_core::state::Direction::Anterograde => "anterograde",
        axonjam_core::state::Direction::Retrograde => "retrograde",
    };
    Some(format!(
        "t = {:.3} s: bead {} ({direction}, id {}) is outside the membrane at x = {:.3} µm of \
         {:.3} µm, ρ = {:.1} nm > {:.1} nm, the membrane there; {} bead{} outside",
        units::time_to_s(sample.t),
        leak.bead,
        m.bead_id[leak.bead],
        units::length_to_um(p.x),
        units::length_to_um(sim.model.axon.length),
        nm(leak.rho),
        nm(leak.membrane_rho),
        sample.leaked_beads,
        if sample.leaked_beads == 1 { "" } else { "s" },
    ))
}

/// Call right after each sample is recorded (`samples` the samples so far, the last one taken
/// from `sim` now): at the first sample with a leaked bead, warns on stderr (through `bar`, so
/// a progress bar is not torn) or fails, as `run.leak_policy` says. `out`: the run directory,
/// named in the message.
pub fn check(samples: &[Sample], sim: &Simulation, out: &Path, bar: &ProgressBar) -> Result<()> {
    let Some((last, earlier)) = samples.split_last() else {
        return Ok(());
    };
    // From the newest back: in a leaking run the sample before is usually leaky too.
    if last.leaked_beads == 0 || earlier.iter().rev().any(|s| s.leaked_beads > 0) {
        return Ok(());
    }
    let what = describe(last, sim).unwrap_or_else(|| {
        format!(
            "t = {:.3} s: {} beads outside the membrane",
            units::time_to_s(last.t),
            last.leaked_beads
        )
    });
    match sim.model.run.leak_policy {
        LeakPolicy::Warn => {
            bar.suspend(|| {
                crate::report::warn(&format!(
                    "warning: {}: {what} (run.leak_policy = \"warn\": the run goes on; the count \
                     is in timeseries.csv and summary.json)",
                    out.display()
                ))
            });
            Ok(())
        }
        LeakPolicy::Error | LeakPolicy::Auto => bail!(
            "{}: {what}: a bead leaked through the membrane (the mesh or the WCA does not \
             confine the beads); run.leak_policy = \"warn\" lets the run go on",
            out.display()
        ),
    }
}
