//! The deformable axon (paper Module 3) in the step loop: the undisturbed mesh stays put, the run
//! does not depend on the number of rayon threads, a dense granular run dilates the axon and stays
//! finite, and clamped nodes never move. Each test is a few seconds in the test profile (the
//! deformable step costs ~1.3 ms).

use axonjam_core::model::Model;
use axonjam_core::observe::max_dilation;
use axonjam_core::sim::Simulation;
use axonjam_core::state::Mitochondria;
use glam::DVec3;

fn deformable() -> Model {
    let mut model = Model::paper();
    model.axon.deformable = true;
    model
}

fn max_node_displacement(sim: &Simulation) -> f64 {
    sim.mesh
        .nodes
        .iter()
        .zip(&sim.mesh.rest_nodes)
        .map(|(p, p0)| (*p - *p0).length())
        .fold(0.0, f64::max)
}

fn all_finite(sim: &Simulation) -> bool {
    sim.mesh.nodes.iter().all(|p| p.is_finite()) && sim.mito.pos.iter().all(|p| p.is_finite())
}

/// No mitochondria: the membrane forces of the rest mesh vanish (up to rounding), so nothing moves.
#[test]
fn undisturbed_axon_stays_put() {
    let mut model = deformable();
    model.protocol.density_fraction = 0.01;
    let mut sim = Simulation::new(model).unwrap();
    assert!(sim.membrane.is_some());
    sim.mito = Mitochondria::new();
    sim.velocity.clear();
    sim.injector.done = true;
    sim.lists.invalidate();
    for _ in 0..1000 {
        sim.step().unwrap();
    }
    assert_eq!(sim.mito.n_beads(), 0);
    let d = max_node_displacement(&sim);
    assert!(d < 1e-9, "max node displacement {d:e}");
}

fn positions_after(threads: usize, steps: usize) -> (Vec<DVec3>, Vec<DVec3>) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut sim = Simulation::new(deformable()).unwrap();
        for _ in 0..steps {
            sim.step().unwrap();
        }
        (sim.mesh.nodes.clone(), sim.mito.pos.clone())
    })
}

fn bits(v: &[DVec3]) -> Vec<[u64; 3]> {
    v.iter()
        .map(|p| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()])
        .collect()
}

/// The membrane evaluator runs on the rayon pool; its result must not depend on the pool size.
#[test]
fn deformable_run_is_independent_of_thread_count() {
    let (nodes1, beads1) = positions_after(1, 300);
    let (nodes2, beads2) = positions_after(2, 300);
    assert!(!beads1.is_empty());
    assert_eq!(nodes1.len(), nodes2.len());
    assert_eq!(bits(&nodes1), bits(&nodes2), "node positions differ");
    assert_eq!(bits(&beads1), bits(&beads2), "bead positions differ");
}

/// Granular mitochondria (N_chain = 1) at 0.9 φmax push the membrane outwards. Measured (seed 1):
/// max_dilation = 0.0219 after 2,000 steps (t = 2 s, 42 beads; 0.116 at t = 5 s); threshold 0.01.
/// ~6 s in the test profile on 2 cores.
#[test]
fn dense_granular_run_dilates_and_stays_finite() {
    const STEPS: usize = 2000;
    const MIN_DILATION: f64 = 0.01;
    let mut model = deformable();
    model.protocol.density_fraction = 0.9;
    model.protocol.beads_per_mitochondrion = 1;
    let mut sim = Simulation::new(model).unwrap();
    for s in 0..STEPS {
        if let Err(e) = sim.step() {
            panic!("step {s}: {e}");
        }
    }
    assert!(all_finite(&sim), "non-finite node or bead");
    let dil = max_dilation(&sim.mesh);
    eprintln!(
        "granular: t = {:.3} s, {} beads, max_dilation = {dil:.5}",
        sim.time,
        sim.mito.n_beads()
    );
    assert!(dil > MIN_DILATION, "max_dilation {dil} after {STEPS} steps");
}

/// Clamped end columns are exactly at rest after a dense run, while the free mesh has moved.
#[test]
fn clamped_nodes_never_move() {
    let mut sim = Simulation::new(deformable()).unwrap();
    let n_clamped = sim.mesh.clamped.iter().filter(|&&c| c).count();
    assert!(n_clamped > 0);
    for _ in 0..1500 {
        sim.step().unwrap();
        for (i, _) in sim.mesh.clamped.iter().enumerate().filter(|(_, &c)| c) {
            assert_eq!(
                sim.mesh.nodes[i], sim.mesh.rest_nodes[i],
                "clamped node {i} moved at step {}",
                sim.step
            );
        }
    }
    assert!(
        max_node_displacement(&sim) > 0.0,
        "the free mesh never moved: the test would be vacuous"
    );
}

/// The bead–node lists follow the moving membrane through the integrator's bound on node motion
/// (no scan of the nodes): at several times of the dense default run, whose jam pushes the
/// membrane out, the WCA on beads and nodes from the simulation's own lists is bitwise the
/// brute-force one (same pairs in the same order).
#[test]
fn node_lists_follow_the_moving_membrane() {
    use axonjam_core::neighbor::{brute_force_cross, brute_force_pairs, VerletLists};
    use axonjam_core::sim::{bead_forces, BeadForces};
    let mut sim = Simulation::new(deformable()).unwrap();
    let mut checked = 0;
    while sim.time < 4.0 {
        sim.step().unwrap();
        if !sim.step.is_multiple_of(500) || sim.time < 1.0 {
            continue;
        }
        sim.compute_forces();
        let p = sim.model.force.clone();
        let mut brute = VerletLists::new(0.0, 0.0);
        brute.bead_pairs = brute_force_pairs(&sim.mito.pos, 2.0 * p.r_m);
        brute.bead_nodes = brute_force_cross(&sim.mito.pos, &sim.mesh.nodes, p.wca_cutoff());
        let mut fb = BeadForces::default();
        let mut node_wca = vec![DVec3::ZERO; sim.mesh.nodes.len()];
        bead_forces(
            &sim.model,
            &sim.mito,
            &sim.mesh.nodes,
            &brute,
            &mut fb,
            Some(&mut node_wca),
        );
        assert!(
            fb.wca.iter().any(|f| f.length() > 1e-6),
            "no WCA at t = {}",
            sim.time
        );
        assert_eq!(fb.wca, sim.forces.wca, "bead WCA at t = {}", sim.time);
        let own = &sim.membrane.as_ref().unwrap().wca;
        assert_eq!(&node_wca, own, "node WCA at t = {}", sim.time);
        checked += 1;
    }
    assert_eq!(checked, 7);
    // Several times the lists' node skin (0.02): the bound, not luck, kept them exact.
    let moved = max_node_displacement(&sim);
    assert!(moved > 0.05, "the membrane barely moved ({moved})");
}

/// A membrane node pulled far out runs away even in sub-steps of the finest division: the step
/// stops with the lowest-index node whose sub-step exceeds r_m, the one a serial scan over the
/// nodes finds (the integrator works in parallel chunks), named with the term that pulls hardest
/// on it.
#[test]
fn membrane_runaway_names_the_lowest_index_node() {
    use axonjam_core::force::membrane::membrane_forces;
    use axonjam_core::sim::{SimError, MAX_SUBSTEP_HALVINGS};
    let mut model = deformable();
    model.protocol.density_fraction = 0.01;
    let mut sim = Simulation::new(model).unwrap();
    sim.mito = Mitochondria::new();
    sim.velocity.clear();
    sim.injector.done = true;
    // Two free nodes in different integrator chunks (1,024 nodes each), moved radially outward.
    for node in [5000, 3000] {
        let p = sim.mesh.nodes[node];
        // k_S = 2.06e-4, γ_a = 1, dt = 1e-3: a step of r_m needs a stretch of ~1e6, and one
        // of r_m in a sub-step of dt/256 (the finest) ~2.6e8.
        sim.mesh.nodes[node] = p + DVec3::new(0.0, p.y, p.z) * 5e9;
    }
    sim.lists.invalidate();
    let p = sim.model.force.clone();
    let f = membrane_forces(&sim.mesh, &p);
    let limit = p.r_m;
    let finest = sim.model.run.dt / (1u64 << MAX_SUBSTEP_HALVINGS) as f64;
    let expected = (0..sim.mesh.nodes.len())
        .find(|&i| !sim.mesh.clamped[i] && (f.total(i) * (finest / p.gamma_a)).length() > limit)
        .expect("some node runs away");
    assert!(
        expected < 3000,
        "a neighbour of node 3000 comes first ({expected})"
    );
    let before = sim.mesh.nodes.clone();
    match sim.step() {
        Err(SimError::Runaway {
            object,
            index,
            term,
            step,
            substep,
            substeps,
            ..
        }) => {
            assert_eq!(object, "membrane node");
            assert_eq!((substep, substeps), (1, 1 << MAX_SUBSTEP_HALVINGS));
            assert_eq!(index, expected);
            let terms = [
                ("bending", f.bending[index]),
                ("area", f.area[index]),
                ("spectrin", f.spectrin[index]),
                ("actin", f.actin[index]),
            ];
            let largest = terms
                .iter()
                .max_by(|a, b| a.1.length().total_cmp(&b.1.length()))
                .unwrap()
                .0;
            assert_eq!(term, largest);
            assert_eq!(step, 1);
        }
        other => panic!("expected a runaway, got {other:?}"),
    }
    // The failed step left every node where it was evaluated (the new positions go to a second
    // buffer, swapped in only after a step without a runaway).
    assert!(sim.mesh.nodes == before, "a failed step moved the membrane");
}
