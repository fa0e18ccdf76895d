//! Sub-stepping of a step that runs away (docs/design.md "Motion"): a step that would move a bead
//! or node farther than r_m is redone from its start in 2, 4, … sub-steps; it then equals running
//! the same state at the sub-step's dt, bit for bit; a step that still runs away at the finest
//! division stops the run and names the term that moved the object farthest, propulsion included.

use axonjam_core::model::Model;
use axonjam_core::sim::{SimError, Simulation, MAX_SUBSTEP_HALVINGS, PROPULSION};
use axonjam_core::state::{Direction, Mitochondria};
use axonjam_core::DVec3;

/// A run with one bead at `gap` (reduced) from membrane node 2000, towards the axis, and nothing
/// else: no injection, fission or fusion, so a step is forces + integration only.
fn bead_near_node(deformable: bool, gap: f64) -> Simulation {
    let mut model = Model::paper();
    model.axon.deformable = deformable;
    model.protocol.density_fraction = 0.01;
    let mut sim = Simulation::new(model).unwrap();
    sim.mito = Mitochondria::new();
    let node = sim.mesh.nodes[2000];
    assert!(!sim.mesh.clamped[2000]);
    let inward = -DVec3::new(0.0, node.y, node.z).normalize() * gap;
    sim.mito.add_chain(&[node + inward], Direction::Anterograde);
    sim.velocity = vec![DVec3::ZERO; 1];
    sim.injector.done = true;
    sim.lists.invalidate();
    sim
}

/// The i-th gap of a scan inward from the WCA cutoff.
fn gap(i: usize) -> f64 {
    let r_m = Model::paper().force.r_m;
    2f64.powf(1.0 / 6.0) * r_m * (1.0 - 0.01 * i as f64)
}

/// The first gap of the scan at which the first step runs away at dt and at every division
/// coarser than dt/2^k, and runs through in 2^k sub-steps of dt/2^k.
fn first_gap_needing_halvings(deformable: bool, k: u32) -> usize {
    (1..100)
        .find(|&i| {
            let mut sim = bead_near_node(deformable, gap(i));
            sim.step().is_ok() && sim.counters.max_substep_halvings == k
        })
        .unwrap_or_else(|| panic!("no gap needs exactly {k} halvings"))
}

fn bits(v: &[DVec3]) -> Vec<[u64; 3]> {
    v.iter().map(|p| p.to_array().map(f64::to_bits)).collect()
}

/// A step that runs away at dt but not at dt/2 gives, bit for bit, the state of two steps of
/// dt/2 from the same start (beads and, on a deformable axon, every node); its recorded velocity
/// is the displacement over the step / dt, and the counters record one retried step of two
/// sub-steps. The gap is then widened a little: at dt the step runs through without a retry.
#[test]
fn a_retried_step_equals_two_steps_of_half_dt() {
    for deformable in [false, true] {
        let i = first_gap_needing_halvings(deformable, 1);
        let mut full = bead_near_node(deformable, gap(i));
        let mut half = full.clone();
        let dt = full.model.run.dt;
        half.model.run.dt = dt / 2.0;
        let start = full.mito.pos[0];
        full.step().unwrap();
        half.step().unwrap();
        half.step().unwrap();
        let c = full.counters;
        assert_eq!(
            (c.retried_steps, c.substeps, c.max_substep_halvings),
            (1, 2, 1),
            "deformable {deformable}, gap {}",
            gap(i)
        );
        assert_eq!(half.counters.retried_steps, 0, "dt/2 needed a retry");
        assert_eq!(bits(&full.mito.pos), bits(&half.mito.pos));
        assert_eq!(bits(&full.mesh.nodes), bits(&half.mesh.nodes));
        assert_eq!((full.step, full.time), (1, dt));
        let moved = full.mito.pos[0] - start;
        assert_eq!(full.velocity[0], moved / dt);
        // The bead really would have moved farther than r_m in one Euler step of dt.
        let mut at_start = bead_near_node(deformable, gap(i));
        at_start.compute_forces();
        let p = &at_start.model.force;
        let euler = (at_start.forces.total(0) / p.gamma_m + DVec3::X * p.v_a) * dt;
        assert!(euler.length() > p.r_m, "{}", euler.length());
        // The previous, wider gap of the scan needs no retry.
        let mut wide = bead_near_node(deformable, gap(i - 1));
        wide.step().unwrap();
        assert_eq!(wide.counters.retried_steps, 0);
        // Continuing at dt after the retried step stays finite and retry-free once the bead is out.
        for _ in 0..50 {
            full.step().unwrap();
        }
        assert_eq!(full.counters.retried_steps, 1);
        assert!(full.mito.pos[0].is_finite());
    }
}

/// Finer divisions (the attempts at coarser ones moved the state and were undone): a step that
/// needs dt/2^k gives, bit for bit, the state of 2^k steps of dt/2^k, beads and nodes, for
/// k = 2 and 3.
#[test]
fn a_step_divided_k_times_equals_2_to_the_k_steps() {
    for deformable in [false, true] {
        for k in [2u32, 3] {
            let i = first_gap_needing_halvings(deformable, k);
            let mut full = bead_near_node(deformable, gap(i));
            let mut fine = full.clone();
            let n = 1u64 << k;
            fine.model.run.dt = full.model.run.dt / n as f64;
            full.step().unwrap();
            for _ in 0..n {
                fine.step().unwrap();
            }
            let c = full.counters;
            assert_eq!(
                (c.retried_steps, c.substeps, c.max_substep_halvings),
                (1, n, k)
            );
            assert_eq!(fine.counters.retried_steps, 0);
            assert_eq!(bits(&full.mito.pos), bits(&fine.mito.pos), "k = {k}");
            assert_eq!(bits(&full.mesh.nodes), bits(&fine.mesh.nodes), "k = {k}");
        }
    }
}

/// A bead 1 % of r_m from a node: the WCA pushes it farther than r_m even in a sub-step of
/// dt/256. The run stops at the floor, blaming the WCA on bead 0 in the first of 256 sub-steps,
/// and the state is the one that sub-step was evaluated at (the start of the step).
#[test]
fn a_hopeless_step_fails_at_the_floor_and_blames_the_wca() {
    for deformable in [false, true] {
        let r_m = Model::paper().force.r_m;
        let mut sim = bead_near_node(deformable, 0.01 * r_m);
        let (beads, nodes) = (sim.mito.pos.clone(), sim.mesh.nodes.clone());
        let dt = sim.model.run.dt;
        let floor = 1u64 << MAX_SUBSTEP_HALVINGS;
        match sim.step() {
            Err(e @ SimError::Runaway { .. }) => {
                let SimError::Runaway {
                    object,
                    index,
                    term,
                    step,
                    substep,
                    substeps,
                    time_s,
                    magnitude,
                    moved,
                    ..
                } = e.clone()
                else {
                    unreachable!()
                };
                assert_eq!(
                    (object, index, term, step, substep, substeps),
                    ("bead", 0, "wca", 1, 1, floor)
                );
                assert_eq!(time_s, dt / floor as f64);
                assert!(moved > r_m, "{moved}");
                assert_eq!(
                    moved,
                    magnitude / sim.model.force.gamma_m * dt / floor as f64
                );
                let text = e.to_string();
                assert!(
                    text.contains("sub-step 1 of 256") && text.contains("wca force on bead 0"),
                    "{text}"
                );
            }
            other => panic!("expected a runaway, got {other:?}"),
        }
        assert!(sim.mito.pos == beads, "the failed step moved the bead");
        assert!(
            sim.mesh.nodes == nodes,
            "the failed step moved the membrane"
        );
        assert_eq!(sim.counters.retried_steps, 0);
        assert_eq!(sim.step, 0);
    }
}

/// A bead whose own propulsion moves it farther than r_m even in a sub-step of dt/256, next to a
/// slightly stretched spring (a small force, the only force there is): the blame is the
/// propulsion, with |v| = v_a, not the spring.
#[test]
fn a_runaway_by_propulsion_blames_the_propulsion() {
    let mut model = Model::paper();
    model.protocol.density_fraction = 0.01;
    let floor = (1u64 << MAX_SUBSTEP_HALVINGS) as f64;
    // v_a·dt/256 = 2 r_m (the paper's v_a is 1: 0.5 µm/s).
    model.force.v_a = 2.0 * model.force.r_m * floor / model.run.dt;
    let mut sim = Simulation::new(model).unwrap();
    sim.mito = Mitochondria::new();
    let r_m = sim.model.force.r_m;
    let chain = [
        DVec3::new(3.0, 0.0, 0.0),
        DVec3::new(3.0 + 2.0 * r_m * 1.001, 0.0, 0.0),
    ];
    sim.mito.add_chain(&chain, Direction::Anterograde);
    sim.velocity = vec![DVec3::ZERO; 2];
    sim.injector.done = true;
    sim.lists.invalidate();
    match sim.step() {
        Err(SimError::Runaway {
            object,
            term,
            magnitude,
            moved,
            substeps,
            ..
        }) => {
            assert_eq!((object, term, substeps), ("bead", PROPULSION, floor as u64));
            assert_eq!(magnitude, sim.model.force.v_a);
            assert!((moved / r_m - 2.0).abs() < 1e-12, "{moved}");
            let spring = sim.forces.spring[0].length();
            assert!(spring > 0.0 && spring / sim.model.force.gamma_m * sim.model.run.dt < r_m);
        }
        other => panic!("expected a runaway, got {other:?}"),
    }
}

/// At v_a·dt = 3.6 r_m (a velocity of 900 reduced, 450 µm/s) every step needs sub-steps of dt/4
/// and the run goes on: each step is retried once with 4 sub-steps, and the bead moves v_a·dt
/// per step (to rounding).
#[test]
fn a_fast_bead_runs_in_sub_steps() {
    let mut model = Model::paper();
    model.protocol.density_fraction = 0.01;
    model.force.v_a = 900.0;
    let mut sim = Simulation::new(model).unwrap();
    sim.mito = Mitochondria::new();
    sim.mito
        .add_chain(&[DVec3::new(0.5, 0.0, 0.0)], Direction::Anterograde);
    sim.velocity = vec![DVec3::ZERO; 1];
    sim.injector.done = true;
    sim.lists.invalidate();
    let x0 = sim.mito.pos[0].x;
    for _ in 0..5 {
        sim.step().unwrap();
    }
    let c = sim.counters;
    assert_eq!(
        (c.retried_steps, c.substeps, c.max_substep_halvings),
        (5, 20, 2)
    );
    let dt = sim.model.run.dt;
    assert!((sim.mito.pos[0].x - x0 - 5.0 * 900.0 * dt).abs() < 1e-12);
    assert!(
        (sim.velocity[0].x - 900.0).abs() < 1e-9,
        "{}",
        sim.velocity[0]
    );
}
