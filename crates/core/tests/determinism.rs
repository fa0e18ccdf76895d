//! Same seed → the same trajectory, bit for bit.
//!
//! The hash covers every bead position (f64 bits), chain membership and exit count of a short run
//! of the embedded default (`EXPECTED`), and of a short deformable run with fission and fusion,
//! with every membrane node too, on 1 and on 2 threads (`EXPECTED_DEFORMABLE`, and
//! `EXPECTED_DEFORMABLE_CLOCK` with the nodes moving every 5 steps). If you change the
//! physics or the protocol on purpose, the hashes change: run
//! `cargo test -p axonjam-core --test determinism -- --nocapture`, check the change is the one
//! you meant, and paste the printed values into `EXPECTED` and `EXPECTED_DEFORMABLE`.

use axonjam_core::model::Model;
use axonjam_core::sim::Simulation;

const EXPECTED: u64 = 0x8f25_8768_2a4b_d1f8;

/// FNV-1a over 64-bit words (written out so no dependency can change it).
fn fnv(hash: &mut u64, word: u64) {
    for b in word.to_le_bytes() {
        *hash ^= b as u64;
        *hash = hash.wrapping_mul(0x0100_0000_01b3);
    }
}

fn trajectory_hash(model: Model, steps: u64) -> u64 {
    let mut sim = Simulation::new(model).unwrap();
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for _ in 0..steps {
        sim.step().unwrap();
        if sim.step.is_multiple_of(100) {
            for p in &sim.mito.pos {
                for x in p.to_array() {
                    fnv(&mut h, x.to_bits());
                }
            }
            for c in &sim.mito.chains {
                fnv(&mut h, c.id);
                fnv(&mut h, c.beads.len() as u64);
            }
            fnv(&mut h, sim.counters.exits.total());
        }
    }
    h
}

fn short_model() -> Model {
    let mut m = Model::paper();
    m.lifecycle.fission_rate = 1.0;
    m.lifecycle.fusion_rate = 1.0;
    m
}

#[test]
fn same_seed_same_hash_and_the_recorded_value() {
    let a = trajectory_hash(short_model(), 2500);
    let b = trajectory_hash(short_model(), 2500);
    assert_eq!(a, b, "two runs with the same seed differ");
    println!("trajectory hash: {a:#018x}");
    assert_eq!(
        a, EXPECTED,
        "the trajectory changed (hash {a:#018x}); if intended, update EXPECTED (see module docs)"
    );
}

#[test]
fn different_seed_different_hash() {
    let mut other = short_model();
    other.seed += 1;
    assert_ne!(
        trajectory_hash(short_model(), 300),
        trajectory_hash(other, 300)
    );
}

const EXPECTED_DEFORMABLE: u64 = 0x4d0f_01d3_3505_b8cc;

/// A short run of the deformable axon with fission and fusion on: the beads and chains as in
/// [`trajectory_hash`], every membrane node, and the fission and fusion counts, every 50 steps.
/// Returns the hash, the fission and fusion counts and the largest node displacement.
fn deformable_hash(steps: u64, membrane_interval: u64) -> (u64, u64, u64, f64) {
    let mut m = short_model();
    m.axon.deformable = true;
    m.run.membrane_interval = membrane_interval;
    m.lifecycle.fission_rate = 20.0;
    m.lifecycle.fusion_rate = 20.0;
    let mut sim = Simulation::new(m).unwrap();
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for _ in 0..steps {
        sim.step().unwrap();
        if sim.step.is_multiple_of(50) {
            for p in sim.mito.pos.iter().chain(&sim.mesh.nodes) {
                for x in p.to_array() {
                    fnv(&mut h, x.to_bits());
                }
            }
            for c in &sim.mito.chains {
                fnv(&mut h, c.id);
                fnv(&mut h, c.beads.len() as u64);
            }
            fnv(&mut h, sim.counters.fissions);
            fnv(&mut h, sim.counters.fusions);
            fnv(&mut h, sim.counters.exits.total());
        }
    }
    let moved = sim
        .mesh
        .nodes
        .iter()
        .zip(&sim.mesh.rest_nodes)
        .map(|(p, q)| p.distance(*q))
        .fold(0.0, f64::max);
    (h, sim.counters.fissions, sim.counters.fusions, moved)
}

/// The deformable axon with fission and fusion gives the recorded hash on a 2-thread pool (the
/// membrane and the bead forces in parallel) and on 1 thread; with the nodes moving every step
/// (`run.membrane_interval_steps` = 1, the plain step).
#[test]
fn deformable_run_with_fission_and_fusion_has_the_recorded_hash_at_1_and_2_threads() {
    let h = deformable_hash_at_1_and_2_threads(1);
    assert_eq!(
        h, EXPECTED_DEFORMABLE,
        "the deformable trajectory changed (hash {h:#018x}); if intended, update \
         EXPECTED_DEFORMABLE (see module docs)"
    );
}

const EXPECTED_DEFORMABLE_CLOCK: u64 = 0xa5ad_dab5_a011_4359;

/// The same with the membrane clock: nodes moving every 5 steps (`mts`), 60 node steps.
#[test]
fn deformable_run_on_the_membrane_clock_has_the_recorded_hash_at_1_and_2_threads() {
    let h = deformable_hash_at_1_and_2_threads(5);
    assert_eq!(
        h, EXPECTED_DEFORMABLE_CLOCK,
        "the deformable trajectory at k = 5 changed (hash {h:#018x}); if intended, update \
         EXPECTED_DEFORMABLE_CLOCK (see module docs)"
    );
}

/// The hash of [`deformable_hash`] on 2 and 1 threads, checked equal, with fission, fusion and
/// moving nodes.
fn deformable_hash_at_1_and_2_threads(membrane_interval: u64) -> u64 {
    let steps = 300;
    let mut hashes = Vec::new();
    for threads in [2, 1] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let t = std::time::Instant::now();
        let (h, fissions, fusions, moved) =
            pool.install(|| deformable_hash(steps, membrane_interval));
        println!(
            "{threads} thread(s): hash {h:#018x}, {fissions} fissions, {fusions} fusions, \
             largest node displacement {moved:.2e}, {:.2?}",
            t.elapsed()
        );
        assert!(
            fissions > 0 && fusions > 0,
            "{fissions} fissions, {fusions} fusions"
        );
        assert!(moved > 1e-6, "the membrane did not move ({moved:e})");
        hashes.push(h);
    }
    assert_eq!(hashes[0], hashes[1], "1 and 2 threads differ");
    hashes[0]
}
