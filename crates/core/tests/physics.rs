//! Whole-engine physics checks on the fixed axon.

use axonjam_core::check::{evaluate, CheckState};
use axonjam_core::model::Model;
use axonjam_core::neighbor::{brute_force_cross, brute_force_pairs, VerletLists};
use axonjam_core::sim::{bead_forces, BeadForces, BeadTerm, Simulation};
use axonjam_core::state::{Direction, Mitochondria, Motion};
use axonjam_core::DVec3;

/// A lone straight chain on the axis, away from the membrane, has zero internal force and moves
/// at exactly v0 (anterograde +x, retrograde −x).
#[test]
fn lone_straight_chain_moves_at_v0() {
    for dir in [Direction::Anterograde, Direction::Retrograde] {
        let mut model = Model::paper();
        model.protocol.density_fraction = 0.01; // N = 2 beads: one 5-chain is never injected
        let mut sim = Simulation::new(model).unwrap();
        sim.mito = Mitochondria::new();
        let start: Vec<DVec3> = (0..5)
            .map(|i| DVec3::new(2.0 + 0.5 * i as f64, 0.0, 0.0))
            .collect();
        sim.mito.add_chain(&start, dir);
        sim.velocity = vec![DVec3::ZERO; 5];
        sim.injector.done = true;
        sim.lists.invalidate();
        for _ in 0..1000 {
            sim.step().unwrap();
            // Zero up to the rounding of positions advanced by dt each step (~1e-16 relative).
            for term in BeadForces::TERMS {
                assert!(
                    sim.forces.term(term).iter().all(|f| f.length() < 1e-10),
                    "{term}"
                );
            }
        }
        let v = dir.sign();
        for (p, p0) in sim.mito.pos.iter().zip(&start) {
            let moved = *p - *p0;
            assert!((moved.x - v * 1.0).abs() < 1e-9, "{moved}");
            assert_eq!((moved.y, moved.z), (0.0, 0.0));
        }
        assert!(sim
            .velocity
            .iter()
            .all(|u| (u.x - v).abs() < 1e-10 && u.y == 0.0));
    }
}

/// A dense, jammed state: every bead term obeys Newton's third law (internal forces sum to zero;
/// the WCA sums to minus the reaction on the nodes), and the Verlet lists give the same forces
/// as brute-force neighbour search.
#[test]
fn dense_state_third_law_and_lists_equal_brute_force() {
    let mut sim = Simulation::new(Model::paper()).unwrap();
    while sim.time < 3.0 {
        sim.step().unwrap();
    }
    // Two chains docked, their beads a little off their anchors: every term is active.
    let mut docked = sim.mito.clone();
    for ci in [0, 3] {
        docked.set_motion(ci, Motion::Docked);
        for &b in &docked.chains[ci].beads.clone() {
            docked.anchor[b as usize] += DVec3::new(0.02, -0.01, 0.005 * b as f64);
        }
    }
    let m = &docked;
    let nodes = &sim.mesh.nodes;
    let p = &sim.model.force;
    // Brute-force lists (exact cutoffs, no skin).
    let mut brute = VerletLists::new(0.0, 0.0);
    brute.bead_pairs = brute_force_pairs(&m.pos, 2.0 * p.r_m);
    brute.bead_nodes = brute_force_cross(&m.pos, nodes, p.wca_cutoff());
    // Without node reactions (the fixed axon's path, the WCA in lanes) for the comparison with
    // the lists; with them (the deformable's pair loop) for the third law below.
    let mut fb = BeadForces::default();
    bead_forces(&sim.model, m, nodes, &brute, &mut fb, None);
    let mut fb_reaction = BeadForces::default();
    let mut node_wca = vec![DVec3::ZERO; nodes.len()];
    bead_forces(
        &sim.model,
        m,
        nodes,
        &brute,
        &mut fb_reaction,
        Some(&mut node_wca),
    );
    let mut fv = BeadForces::default();
    sim.lists
        .update(&m.pos, nodes, None, 2.0 * p.r_m, p.wca_cutoff());
    bead_forces(&sim.model, m, nodes, &sim.lists, &mut fv, None);
    for term in BeadForces::TERMS {
        let a = fb.term(term);
        let b = fv.term(term);
        assert!(
            a.iter().any(|f| f.length() > 1e-6),
            "{term} inactive in the test state"
        );
        for i in 0..a.len() {
            // Same contributing pairs in the same order: bitwise equal.
            assert_eq!(a[i], b[i], "{term} on bead {i}");
        }
    }
    // Internal terms sum to zero (the tether is external: it sums to the anchors' pull).
    for term in [BeadTerm::Spring, BeadTerm::Bend, BeadTerm::Steric] {
        let total: DVec3 = fb.term(term).iter().sum();
        let scale: f64 = fb.term(term).iter().map(|f| f.length()).sum();
        assert!(total.length() <= 1e-12 * scale, "{term}: net {total}");
    }
    let net: DVec3 = fb_reaction.wca.iter().chain(&node_wca).sum();
    assert!(net.length() < 1e-12 * fb_reaction.wca.iter().map(|f| f.length()).sum::<f64>());
    // The two WCA sums differ by rounding only.
    for (a, b) in fb.wca.iter().zip(&fb_reaction.wca) {
        assert!(
            (*a - *b).length() <= 1e-13 * a.length().max(1e-6),
            "{a} vs {b}"
        );
    }
    // And the force check evaluates the same state to the same forces.
    let report = evaluate(&CheckState {
        params: p.clone(),
        mito: m.clone(),
        membrane: Some(sim.mesh.clone()),
        contact: axonjam_core::model::MembraneContact::Nodes,
    });
    for term in BeadForces::TERMS {
        for i in 0..m.n_beads() {
            let (a, b) = (report.beads.term(term)[i], fb.term(term)[i]);
            assert!((a - b).length() <= 1e-12 * (1.0 + b.length()), "{term} {i}");
        }
    }
}

/// The antero–retro collision produces a dip in ⟨|v_x|⟩: free flow (≈ v0) while the first chains
/// travel, then a drop well below v0 once the populations meet mid-axon.
#[test]
fn collision_produces_a_dip_in_mean_abs_vx() {
    let mut model = Model::paper();
    model.run.t_max = 6.0;
    let mut sim = Simulation::new(model).unwrap();
    let mut series = Vec::new();
    while !sim.finished() {
        sim.step().unwrap();
        if sim.step.is_multiple_of(50) {
            series.push((
                sim.time,
                sim.sample().speeds.mean_abs_vx.expect("beads present"),
            ));
        }
    }
    let early = series
        .iter()
        .find(|(t, _)| (*t - 0.5).abs() < 1e-9)
        .unwrap()
        .1;
    let late_min = series
        .iter()
        .filter(|(t, _)| *t > 2.0)
        .map(|(_, v)| *v)
        .fold(f64::INFINITY, f64::min);
    assert!(early > 0.9, "free flow at 0.5 s: {early}");
    assert!(late_min < 0.5, "no dip: min after 2 s is {late_min}");
}

/// A bead placed almost on a membrane node runs away in one step: the run stops with a Runaway
/// that names the bead and the WCA (its force diverges at contact), before anything moves.
#[test]
fn bead_on_a_wall_node_runs_away_and_is_named() {
    use axonjam_core::sim::SimError;
    let mut model = Model::paper();
    model.protocol.density_fraction = 0.01;
    let mut sim = Simulation::new(model).unwrap();
    sim.mito = Mitochondria::new();
    let node = sim.mesh.nodes[2000];
    // 1 % of r_m inside the node, towards the axis.
    let inward = -DVec3::new(0.0, node.y, node.z).normalize() * (0.01 * sim.model.force.r_m);
    sim.mito.add_chain(&[node + inward], Direction::Anterograde);
    sim.velocity = vec![DVec3::ZERO; 1];
    sim.injector.done = true;
    sim.lists.invalidate();
    let before = sim.mito.pos[0];
    match sim.step() {
        Err(SimError::Runaway {
            object,
            index,
            term,
            step,
            magnitude,
            ..
        }) => {
            assert_eq!((object, index, term, step), ("bead", 0, "wca", 1));
            assert!(magnitude > 1e3, "{magnitude}");
        }
        other => panic!("expected a runaway, got {other:?}"),
    }
    assert_eq!(sim.mito.pos[0], before, "the runaway step moved the bead");
}
