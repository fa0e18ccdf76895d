//! The summary of a run (`summary.json`, [`Summary`]) from its samples and its final state.

use axonjam_core::observe::{self, RELIEF_FRACTION};
use axonjam_core::sim::{Sample, Simulation};
use axonjam_core::units;
use axonjam_io::results::Summary;

/// The summary of a run from its samples. `wall_s`: the run's wall time; `frames`: the
/// trajectory frames recorded.
pub fn summarize(samples: &[Sample], sim: &Simulation, wall_s: f64, frames: u64) -> Summary {
    let t: Vec<f64> = samples.iter().map(|s| units::time_to_s(s.t)).collect();
    // Samples without beads carry no speed or order: leave them out of minima.
    let with_beads: Vec<usize> = (0..samples.len())
        .filter(|&i| samples[i].n_beads > 0 && samples[i].speeds.mean_abs_vx.is_some())
        .collect();
    let tb: Vec<f64> = with_beads.iter().map(|&i| t[i]).collect();
    let vb: Vec<f64> = with_beads
        .iter()
        .map(|&i| samples[i].speeds.mean_abs_vx.unwrap_or(f64::NAN))
        .collect();
    let threshold = RELIEF_FRACTION * sim.reference_speed();
    // Jam and relief from the samples after t = 0, whose velocities come from forces (those at
    // t = 0 are the free ones by construction).
    let after_start: Vec<usize> = (0..tb.len()).filter(|&k| tb[k] > 0.0).collect();
    let (ta, va): (Vec<f64>, Vec<f64>) = after_start.iter().map(|&k| (tb[k], vb[k])).unzip();
    let jammed = observe::jammed(&va, threshold);
    let relief = observe::relief_time(&ta, &va, threshold);
    let sx: Vec<f64> = with_beads
        .iter()
        .map(|&i| samples[i].nematic_order)
        .collect();
    let i_s = observe::argmin(&sx);
    let i_v = observe::argmin(&vb);
    let e = sim.counters.exits;
    Summary {
        relief_time_s: relief,
        jammed: Some(jammed),
        min_nematic_order: i_s.map_or(0.0, |i| sx[i]),
        t_min_nematic_order_s: i_s.map_or(0.0, |i| tb[i]),
        shape_factor_at_min_nematic: i_s.map_or(0.0, |i| samples[with_beads[i]].shape_factor),
        max_dilation: samples.iter().map(|s| s.max_dilation).fold(0.0, f64::max),
        steps: sim.step,
        wall_s,
        seed: sim.model.seed,
        t_end_s: units::time_to_s(sim.time),
        ended_by: if sim.model.run.stop_when_empty && sim.emptied() {
            "all_beads_left".into()
        } else {
            "t_max".into()
        },
        min_mean_abs_vx: i_v.map_or(0.0, |i| vb[i]),
        t_min_mean_abs_vx_s: i_v.map_or(0.0, |i| tb[i]),
        generated_mitochondria: sim.injector.generated_mitochondria,
        generated_beads: sim.injector.generated_beads,
        exits_far_antero: e.far_antero,
        exits_far_retro: e.far_retro,
        exits_back_antero: e.back_antero,
        exits_back_retro: e.back_retro,
        wall_contacts: e.wall_contacts,
        beads_remaining: sim.mito.n_beads(),
        fissions: sim.counters.fissions,
        fusions: sim.counters.fusions,
        mixed_fusions: sim.counters.mixed_fusions,
        max_leaked_beads: samples.iter().map(|s| s.leaked_beads).max().unwrap_or(0),
        first_leak_t_s: samples
            .iter()
            .find(|s| s.leaked_beads > 0)
            .map(|s| units::time_to_s(s.t)),
        samples: samples.len(),
        frames,
        retried_steps: sim.counters.retried_steps,
        substeps: sim.counters.substeps,
        max_substep_halvings: sim.counters.max_substep_halvings,
        injection_waits: sim.injector.waited_chains,
        injection_wait_s: units::time_to_s(sim.injector.wait_steps as f64 * sim.model.run.dt),
        // filled in by the caller from tracks.csv (crate::tracks::summarize_file)
        tracks: Default::default(),
    }
}
