//! Fission and fusion in the full simulation (paper Module 2; docs/design.md "Fission and fusion"):
//! what the rates do to the chains of the default dense (0.9 φmax) fixed axon, that the fission
//! count follows the stated per-step probability, and that the random streams keep the promises
//! of docs/design.md (fusion does not shift the injection sequence; the thread count does not matter).
//!
//! Every run uses the fixed seed of `Model::paper()`, so the statistical checks (4σ) are
//! deterministic. Each test takes well under 5 s in the test profile (opt-level 2).

use axonjam_core::model::Model;
use axonjam_core::sim::Simulation;
use axonjam_core::DVec3;

/// The default dense model with the given rates (s⁻¹ = reduced) and t_max (s).
fn model(fission: f64, fusion: f64, t_max: f64) -> Model {
    let mut m = Model::paper();
    m.lifecycle.fission_rate = fission;
    m.lifecycle.fusion_rate = fusion;
    m.run.t_max = t_max;
    m
}

fn longest_chain(sim: &Simulation) -> usize {
    sim.mito
        .chains
        .iter()
        .map(|c| c.beads.len())
        .max()
        .unwrap_or(0)
}

/// Paper Fig 5A–C: k_fission = 100 s⁻¹ (p = 0.1 per chain per step) fragments every
/// mitochondrion into single beads within a few hundred steps of its injection (the last chain
/// is injected at 1.2 s), so from t = 2 s on the mean chain length stays below 1.2 and the shape
/// factor below 0.05 (0 for single beads, 0.4 for the injected straight 5-bead chains).
#[test]
fn fast_fission_fragments_to_single_beads() {
    let mut sim = Simulation::new(model(100.0, 0.0, 3.0)).unwrap();
    let s0 = sim.sample();
    assert!((s0.mean_chain_length - 5.0).abs() < 1e-12, "{s0:?}");
    assert!((s0.shape_factor - 0.4).abs() < 1e-9, "{s0:?}");
    let mut checked = 0;
    while !sim.finished() {
        sim.step().unwrap();
        if sim.time >= 2.0 - 1e-9 && sim.step.is_multiple_of(50) {
            let s = sim.sample();
            assert!(s.n_mitochondria > 0, "axon emptied: {s:?}");
            assert!(
                s.mean_chain_length < 1.2,
                "mean chain length {} at t = {}",
                s.mean_chain_length,
                s.t
            );
            assert!(
                s.shape_factor < 0.05,
                "shape factor {} at t = {}",
                s.shape_factor,
                s.t
            );
            checked += 1;
        }
    }
    assert!(checked >= 20, "only {checked} samples after 2 s");
    let s = sim.sample();
    assert!(s.fissions > 0 && s.fissions == sim.counters.fissions);
    assert_eq!(s.fusions, 0);
    sim.mito.check_invariants().unwrap();
}

/// Paper Fig 5D: k_fusion = 100 s⁻¹ joins the injected 5-bead chains into longer ones: within
/// the first 5 s the longest chain and the mean chain length both exceed N_chain = 5, and the
/// fusion events are counted (sample and counters agree; no fission happens).
#[test]
fn fast_fusion_grows_chains_beyond_n_chain() {
    let mut sim = Simulation::new(model(0.0, 100.0, 5.0)).unwrap();
    let n_chain = sim.model.protocol.beads_per_mitochondrion;
    assert_eq!(n_chain, 5);
    let (mut max_len, mut max_mean) = (0usize, 0.0f64);
    let mut last_fusions = 0;
    while !sim.finished() {
        sim.step().unwrap();
        max_len = max_len.max(longest_chain(&sim));
        if sim.step.is_multiple_of(50) {
            let s = sim.sample();
            max_mean = max_mean.max(s.mean_chain_length);
            assert!(s.fusions >= last_fusions, "fusion count decreased");
            last_fusions = s.fusions;
        }
    }
    let s = sim.sample();
    println!(
        "longest chain {max_len}, largest mean {max_mean:.3}, fusions {}",
        s.fusions
    );
    assert!(max_len > n_chain, "longest chain ever {max_len} beads");
    assert!(
        max_mean > n_chain as f64,
        "largest sampled mean chain length {max_mean}"
    );
    assert!(s.fusions > 0, "no fusion counted: {s:?}");
    assert_eq!(s.fusions, sim.counters.fusions);
    assert_eq!(s.fissions, 0);
    sim.mito.check_invariants().unwrap();
}

/// With fission only (k = 1 s⁻¹, p = k·Δt = 1e-3), the events of one step are a sum of
/// Bernoulli(p) over the chains of ≥ 2 beads present when fission runs. Those are the chains
/// present before `step()` (integration does not change membership; exits and injection come
/// after fission). So the total over a run is within 4σ of Σ_t p·eligible_t,
/// σ² = Σ_t p(1 − p)·eligible_t. One run can split at most 245 − 49 = 196 times (at this rate
/// the jammed axon is nearly all single beads by t ≈ 10 s), so four fixed seeds are pooled to
/// make the check sharper (~700 expected events, 4σ ≈ 15 % of the mean).
#[test]
fn fission_count_matches_rate_times_eligible_chains() {
    let (mut events, mut mean, mut var) = (0u64, 0.0f64, 0.0f64);
    for seed in 1..=4 {
        let mut m = model(1.0, 0.0, 10.0);
        m.seed = seed;
        let mut sim = Simulation::new(m).unwrap();
        let p = sim.model.lifecycle.fission_rate * sim.model.run.dt;
        assert!((p - 1e-3).abs() < 1e-15);
        let mean_before = mean;
        while !sim.finished() {
            let eligible = sim
                .mito
                .chains
                .iter()
                .filter(|c| c.beads.len() >= 2)
                .count() as f64;
            mean += p * eligible;
            var += p * (1.0 - p) * eligible;
            sim.step().unwrap();
        }
        assert!(
            mean - mean_before > 100.0,
            "seed {seed}: too few expected events ({})",
            mean - mean_before
        );
        assert_eq!(sim.sample().fissions, sim.counters.fissions);
        assert_eq!(sim.counters.fusions, 0);
        events += sim.counters.fissions;
    }
    let sigma = var.sqrt();
    println!("fissions {events}, expected {mean:.1} ± {sigma:.1}");
    assert!(
        (events as f64 - mean).abs() < 4.0 * sigma,
        "fissions {events}, expected {mean:.1} ± {sigma:.1} (4σ)"
    );
}

/// (step of injection, bits of the chain's bead positions).
type Injected = (u64, Vec<[u64; 3]>);

/// Bits of the beads of every freshly injected chain, in injection order, with the step it was
/// injected at, and the fusion count when injection ended. Injection is the last thing `step()`
/// does and appends chains, so the newly generated chains are the last ones in `chains` right
/// after the step.
fn injections(mut sim: Simulation) -> (Vec<Injected>, u64) {
    let mut out = Vec::new();
    let mut record = |sim: &Simulation, before: usize| {
        let new = sim.injector.generated_mitochondria - before;
        let chains = &sim.mito.chains;
        for c in &chains[chains.len() - new..] {
            let beads: Vec<[u64; 3]> = c
                .beads
                .iter()
                .map(|&b| sim.mito.pos[b as usize].to_array().map(f64::to_bits))
                .collect();
            // Sanity: a fresh chain is straight along x, its rear bead exactly at x = 0 or L.
            let rear = sim.mito.pos[*c.beads.last().unwrap() as usize];
            assert!(rear.x == 0.0 || rear.x == sim.model.axon.length, "{rear:?}");
            out.push((sim.step, beads));
        }
    };
    record(&sim, 0);
    while !sim.injector.done {
        let before = sim.injector.generated_mitochondria;
        sim.step().unwrap();
        record(&sim, before);
    }
    assert_eq!(out.len(), sim.injector.target_mitochondria);
    (out, sim.counters.fusions)
}

/// docs/design.md: injection, fission and fusion draw from separate streams, so switching fusion on
/// leaves the injection sequence alone: the same chains enter at the same steps at bitwise the
/// same (x, y, z), with fission off and with fission on in both runs. Fusion does happen in the
/// runs with it on, so the two trajectories really differ.
#[test]
fn fusion_does_not_change_the_injection_sequence() {
    for fission in [0.0, 10.0] {
        let (off, n_off) = injections(Simulation::new(model(fission, 0.0, 30.0)).unwrap());
        let (on, n_on) = injections(Simulation::new(model(fission, 100.0, 30.0)).unwrap());
        assert_eq!(n_off, 0);
        assert!(n_on > 0, "no fusion during injection (fission {fission})");
        assert_eq!(off.len(), on.len());
        for (i, (a, b)) in off.iter().zip(&on).enumerate() {
            assert_eq!(a, b, "injected chain {i} differs (fission {fission})");
        }
    }
}

/// Everything a trajectory is: bead positions (bits), ids, chain membership, counters.
#[derive(Debug, PartialEq)]
struct Snapshot {
    pos: Vec<[u64; 3]>,
    bead_id: Vec<u64>,
    chains: Vec<(u64, Vec<u32>)>,
    fissions: u64,
    fusions: u64,
    exits: u64,
}

fn snapshot(sim: &Simulation) -> Snapshot {
    Snapshot {
        pos: sim
            .mito
            .pos
            .iter()
            .map(|p: &DVec3| p.to_array().map(f64::to_bits))
            .collect(),
        bead_id: sim.mito.bead_id.clone(),
        chains: sim
            .mito
            .chains
            .iter()
            .map(|c| (c.id, c.beads.clone()))
            .collect(),
        fissions: sim.counters.fissions,
        fusions: sim.counters.fusions,
        exits: sim.counters.exits.total(),
    }
}

/// docs/design.md: a result never depends on how many threads ran. The same fission + fusion run
/// (k = 10 s⁻¹ each, 2 s) inside rayon pools of 1 and 2 threads gives bitwise the same state
/// every 250 steps. (Today only the membrane forces use rayon, and the fixed axon does not
/// evaluate them, so this guards against a future parallel bead or lifecycle path.)
#[test]
fn thread_count_does_not_change_the_trajectory() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut sim = Simulation::new(model(10.0, 10.0, 2.0)).unwrap();
            let mut snaps = Vec::new();
            while !sim.finished() {
                sim.step().unwrap();
                if sim.step.is_multiple_of(250) {
                    snaps.push(snapshot(&sim));
                }
            }
            snaps
        })
    };
    let one = run(1);
    let two = run(2);
    assert_eq!(one.len(), 8);
    let last = one.last().unwrap();
    assert!(last.fissions > 0 && last.fusions > 0, "{last:?}");
    for (k, (a, b)) in one.iter().zip(&two).enumerate() {
        assert!(a == b, "1 vs 2 threads differ at snapshot {k}");
    }
}
