//! The summary of a run (`summary.json`, [`Summary`]) from its samples and its final state.

use axonjam_core::observe::{self, RELIEF_FRACTION};
use axonjam_core::sim::{Sample, Simulation};
use axonjam_core::traffic::{density_bins, jammed_time, Jam};
use axonjam_core::units;
use axonjam_io::results::{DensityRow, JamRow, SteadySummary, Summary};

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
        generated_mitochondria: sim.injector.generated_mitochondria
            + sim.traffic.as_ref().map_or(0, |t| {
                (t.antero.counts.entered + t.retro.counts.entered) as usize
            }),
        generated_beads: sim.injector.generated_beads
            + sim.traffic.as_ref().map_or(0, |t| {
                (t.antero.counts.entered_beads + t.retro.counts.entered_beads) as usize
            }),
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
        dockings: sim.counters.dockings,
        undockings: sim.counters.undockings,
        motor_switches: sim.counters.motor_switches,
        docked_at_end: sim.mito.count_in(axonjam_core::state::Motion::Docked),
        injection_wait_s: units::time_to_s(sim.injector.wait_steps as f64 * sim.model.run.dt),
        // filled in by the caller from tracks.csv (crate::tracks::summarize_file)
        tracks: Default::default(),
        steady: steady_summary(sim),
    }
}

/// The jams of a steady run at its end (ended ones and those still present), or none.
pub fn steady_jams(sim: &Simulation) -> Vec<Jam> {
    sim.traffic
        .as_ref()
        .map_or(Vec::new(), |t| t.jams.jams_at(sim.time))
}

/// The `steady` object of `summary.json` (none in burst mode). Before the statistics started
/// (a run stopped within its warm-up) every count is 0 and every rate NaN.
pub fn steady_summary(sim: &Simulation) -> Option<SteadySummary> {
    let t = sim.traffic.as_deref()?;
    let start = t.start.unwrap_or(sim.time);
    let window = sim.time - start;
    let per_s = |n: f64| n / units::time_to_s(window);
    let (a, r) = t.entries_since_start();
    let e = sim.counters.exits;
    let e0 = if t.start.is_some() {
        t.exits_at_start
    } else {
        e
    };
    let length_um = units::length_to_um(sim.model.axon.length);
    let steps = t.density_samples.max(1) as f64;
    let total = |j: usize| t.density_sums.iter().map(|b| b[j]).sum::<u64>() as f64;
    let jams = steady_jams(sim);
    let lifetimes: Vec<f64> = jams
        .iter()
        .map(|j| units::time_to_s(j.lifetime()))
        .collect();
    let mean = |xs: &[f64]| (!xs.is_empty()).then(|| xs.iter().sum::<f64>() / xs.len() as f64);
    let mut sorted = lifetimes.clone();
    sorted.sort_by(f64::total_cmp);
    let median = (!sorted.is_empty()).then(|| {
        let n = sorted.len();
        if n % 2 == 1 {
            sorted[n / 2]
        } else {
            0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
        }
    });
    let beads: Vec<f64> = jams.iter().map(|j| j.mean_beads).collect();
    let m = &t.middle;
    Some(SteadySummary {
        statistics_from_s: units::time_to_s(start),
        statistics_s: units::time_to_s(window),
        arrivals_antero: a.arrivals,
        arrivals_retro: r.arrivals,
        entered_antero: a.entered,
        entered_retro: r.entered,
        refused_antero: a.refused,
        refused_retro: r.refused,
        inflow_antero_per_s: per_s(a.entered_beads as f64),
        inflow_retro_per_s: per_s(r.entered_beads as f64),
        outflow_antero_per_s: per_s((e.far_antero - e0.far_antero) as f64),
        outflow_retro_per_s: per_s((e.far_retro - e0.far_retro) as f64),
        backflow_antero_per_s: per_s((e.back_antero - e0.back_antero) as f64),
        backflow_retro_per_s: per_s((e.back_retro - e0.back_retro) as f64),
        middle_antero_forward: m.antero_forward,
        middle_antero_backward: m.antero_backward,
        middle_retro_forward: m.retro_forward,
        middle_retro_backward: m.retro_backward,
        flux_middle_antero_per_s: per_s(m.net_antero() as f64),
        flux_middle_retro_per_s: per_s(m.net_retro() as f64),
        density_antero_per_um: total(0) / steps / length_um,
        density_retro_per_um: total(1) / steps / length_um,
        central_density_antero_per_um: t.central_sums[0] as f64 / steps / (0.5 * length_um),
        central_density_retro_per_um: t.central_sums[1] as f64 / steps / (0.5 * length_um),
        jam_count: jams.len() as u64,
        jams_censored: jams.iter().filter(|j| j.censored).count() as u64,
        jam_rate_per_s: per_s(jams.len() as f64),
        jam_mean_lifetime_s: mean(&lifetimes),
        jam_median_lifetime_s: median,
        jam_max_lifetime_s: sorted.last().copied(),
        jam_mean_beads: mean(&beads),
        jam_time_fraction: jammed_time(&jams, start, sim.time) / window,
    })
}

/// The rows of `density_profile.csv` of a steady run (none in burst mode).
pub fn density_rows(sim: &Simulation) -> Vec<DensityRow> {
    let Some(t) = sim.traffic.as_deref() else {
        return Vec::new();
    };
    let (length, bin) = (sim.model.axon.length, sim.model.protocol.steady.density_bin);
    let n = density_bins(length, bin);
    let steps = t.density_samples.max(1) as f64;
    (0..n)
        .map(|k| {
            let (lo, hi) = (k as f64 * bin, ((k + 1) as f64 * bin).min(length));
            let width = units::length_to_um(hi - lo);
            // The edges in µm to 1e-9 µm (k·bin in binary leaves 0.6000000000000001).
            let um = |x: f64| (units::length_to_um(x) * 1e9).round() / 1e9;
            let [a, r] = t.density_sums[k];
            let per_um = |c: u64| c as f64 / steps / width;
            DensityRow {
                x_start_um: um(lo),
                x_end_um: um(hi),
                density_per_um: per_um(a + r),
                density_antero_per_um: per_um(a),
                density_retro_per_um: per_um(r),
            }
        })
        .collect()
}

/// The rows of `jams.csv` of a steady run.
pub fn jam_rows(sim: &Simulation) -> Vec<JamRow> {
    let um = units::length_to_um;
    let s = units::time_to_s;
    steady_jams(sim)
        .iter()
        .map(|j| JamRow {
            id: j.id,
            start_s: s(j.start),
            end_s: s(j.end),
            lifetime_s: s(j.lifetime()),
            censored: j.censored as u8,
            samples: j.samples,
            peak_beads: j.peak_beads,
            peak_mitochondria: j.peak_mitochondria,
            mean_beads: j.mean_beads,
            mean_length_um: um(j.mean_length),
            max_length_um: um(j.max_length),
            position_um: um(j.mean_position),
        })
        .collect()
}
