//! The membrane clock (`run.membrane_interval_steps` = k > 1): the nodes stand still within a
//! block of k steps and then make one step of (k·F_membrane + J)·dt/γ_a, J the WCA impulse of
//! the block; a step of the block retried in sub-steps weighs each sub-step's reaction by h/dt.

use axonjam_core::model::Model;
use axonjam_core::sim::Simulation;
use axonjam_core::state::{Direction, Mitochondria};
use glam::DVec3;

fn bits(v: &[DVec3]) -> Vec<[u64; 3]> {
    v.iter().map(|p| p.to_array().map(f64::to_bits)).collect()
}

/// The dense deformable default with the nodes moving every 4 steps: still for three steps, then
/// exactly the block step from the impulse and the membrane forces at the block's nodes.
#[test]
fn nodes_stand_still_within_a_block_and_then_take_its_impulse() {
    let mut model = Model::paper();
    model.axon.deformable = true;
    model.run.membrane_interval = 4;
    let mut sim = Simulation::new(model).unwrap();
    for _ in 0..800 {
        sim.step().unwrap();
    }
    let before = sim.mesh.nodes.clone();
    for _ in 0..3 {
        sim.step().unwrap();
        assert!(sim.mesh.nodes == before, "a node moved within the block");
    }
    let clock = sim.clock.as_ref().expect("a clock at k = 4");
    assert!(
        clock.impulse.iter().any(|j| j.length() > 1e-6),
        "no impulse"
    );
    // The block's last step, by hand: its forces (the step's reactions join the impulse), then
    // the Euler step of the nodes over 4 dt.
    let mut by_hand = sim.clone();
    by_hand.compute_forces();
    let m = by_hand.membrane.as_ref().unwrap();
    let n = by_hand.mesh.nodes.len();
    let impulse = &by_hand.clock.as_ref().unwrap().impulse;
    let c = by_hand.model.run.dt / by_hand.model.force.gamma_a;
    let expected: Vec<DVec3> = (m.forces.nodes(0..n).iter())
        .zip(impulse)
        .zip(&before)
        .zip(&by_hand.mesh.clamped)
        .map(|(((f, j), p), &clamped)| if clamped { *p } else { *p + (f * 4.0 + *j) * c })
        .collect();
    sim.step().unwrap();
    assert_eq!(sim.counters.retried_steps, 0);
    assert!(
        sim.mesh.nodes != before,
        "the nodes did not move at the block's end"
    );
    assert_eq!(bits(&sim.mesh.nodes), bits(&expected));
    let clock = sim.clock.as_ref().unwrap();
    assert!(
        clock.impulse.iter().all(|j| *j == DVec3::ZERO),
        "impulse not reset"
    );
}

/// One bead close to a node (only its WCA acts on it), at k = 2: its first step runs away at dt
/// and is redone in sub-steps. The impulse the nodes receive is what the bead got in total, by
/// Newton's third law: Σ_nodes J = −Σ_sub-steps (h/dt)·F_WCA,bead = −γ_m (Δb/dt − v) — it would
/// be 2^k times too large if every sub-step counted as a whole step.
#[test]
fn a_retried_step_adds_the_impulse_of_its_sub_steps() {
    let mut model = Model::paper();
    model.axon.deformable = true;
    model.run.membrane_interval = 2;
    model.protocol.density_fraction = 0.01;
    let r_m = model.force.r_m;
    let mut checked = 0;
    for i in 1..60 {
        let mut sim = Simulation::new(model.clone()).unwrap();
        sim.mito = Mitochondria::new();
        let node = sim.mesh.nodes[2000];
        let inward = -DVec3::new(0.0, node.y, node.z).normalize();
        let gap = 2f64.powf(1.0 / 6.0) * r_m * (1.0 - 0.01 * i as f64);
        let start = node + inward * gap;
        sim.mito.add_chain(&[start], Direction::Anterograde);
        sim.velocity = vec![DVec3::ZERO; 1];
        sim.injector.done = true;
        sim.lists.invalidate();
        if sim.step().is_err() || sim.counters.max_substep_halvings < 2 {
            continue;
        }
        let dt = sim.model.run.dt;
        let v = DVec3::X * sim.model.force.v_a;
        let bead_impulse = (sim.mito.pos[0] - start - v * dt) / dt * sim.model.force.gamma_m;
        let j: DVec3 = sim.clock.as_ref().unwrap().impulse.iter().sum();
        assert!(bead_impulse.length() > 1.0, "{bead_impulse}");
        assert!(
            (j + bead_impulse).length() < 1e-9 * bead_impulse.length(),
            "gap {i}: Σ J = {j}, bead {bead_impulse}"
        );
        // The nodes move at the block's end and the run goes on.
        let before = sim.mesh.nodes.clone();
        sim.step().unwrap();
        assert!(sim.mesh.nodes != before);
        checked += 1;
    }
    assert!(
        checked >= 3,
        "only {checked} gaps needed two or more halvings"
    );
}

/// A node pulled far out, at k = 2: the first step moves only beads; the second (the block's
/// last) runs away on the node step, is redone in sub-steps down to the floor and stops with the
/// node, naming the membrane step, with the nodes where they were.
#[test]
fn a_runaway_node_step_stops_cleanly_at_the_floor() {
    use axonjam_core::sim::{SimError, MAX_SUBSTEP_HALVINGS};
    let mut model = Model::paper();
    model.axon.deformable = true;
    model.run.membrane_interval = 2;
    model.protocol.density_fraction = 0.01;
    let mut sim = Simulation::new(model).unwrap();
    sim.mito = Mitochondria::new();
    sim.velocity.clear();
    sim.injector.done = true;
    let p = sim.mesh.nodes[5000];
    sim.mesh.nodes[5000] = p + DVec3::new(0.0, p.y, p.z) * 5e9;
    sim.lists.invalidate();
    sim.step()
        .expect("the first step of the block moves no node");
    let before = sim.mesh.nodes.clone();
    match sim.step() {
        Err(SimError::Runaway {
            object,
            step,
            substep,
            substeps,
            what,
            ..
        }) => {
            assert_eq!(object, "membrane node");
            assert_eq!(step, 2);
            let n = 1 << MAX_SUBSTEP_HALVINGS;
            assert_eq!((substep, substeps), (n, n));
            assert!(what.contains("membrane step"), "{what}");
        }
        other => panic!("expected a runaway, got {other:?}"),
    }
    assert!(sim.mesh.nodes == before, "a failed step moved the membrane");
}
