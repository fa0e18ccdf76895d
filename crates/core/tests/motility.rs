//! Stationary mitochondria and motor switching in the whole engine (docs/biology.md): an
//! anchored bead under a known push settles at F/k_t, docked mitochondria stay put, paused ones
//! move at the pause speed, and a run with rates set is reproducible while the paper's model is
//! untouched.

use axonjam_core::model::{InitialState, Model};
use axonjam_core::sim::Simulation;
use axonjam_core::state::{Direction, Mitochondria, Motion};
use axonjam_core::DVec3;

/// A run holding only `chains` (positions, direction, motion), with no injection.
fn with_chains(model: Model, chains: &[(Vec<DVec3>, Direction, Motion)]) -> Simulation {
    let mut model = model;
    model.protocol.density_fraction = 0.01;
    let mut sim = Simulation::new(model).unwrap();
    sim.mito = Mitochondria::new();
    for (ci, (pos, d, motion)) in chains.iter().enumerate() {
        sim.mito.add_chain(pos, *d);
        sim.mito.set_motion(ci, *motion);
    }
    sim.velocity = vec![DVec3::ZERO; sim.mito.n_beads()];
    sim.injector.done = true;
    sim.lists.invalidate();
    sim
}

/// A running chain of n beads on the axis pushes a docked single bead ahead of it. At rest the
/// pusher's beads do not move, so the steric force on the docked bead balances their summed
/// propulsion n·γ_m·v_a; the docked bead then sits F/k_t = n·γ_m·v_a/k_t ahead of its anchor
/// (to 1e-9 of that displacement), and the chain has stopped.
#[test]
fn an_anchored_bead_settles_at_the_push_over_the_tether_stiffness() {
    for (n, k_t) in [(1usize, 100.0), (3, 100.0), (2, 40.0)] {
        let mut model = Model::paper();
        model.force.k_tether = k_t;
        let anchor = DVec3::new(4.0, 0.0, 0.0);
        let pusher: Vec<DVec3> = (0..n)
            .map(|i| anchor - DVec3::X * (0.52 + 0.5 * (n - 1 - i) as f64))
            .collect();
        let mut sim = with_chains(
            model,
            &[
                (vec![anchor], Direction::Retrograde, Motion::Docked),
                (pusher, Direction::Anterograde, Motion::Running),
            ],
        );
        for _ in 0..20_000 {
            sim.step().unwrap();
        }
        let p = &sim.model.force;
        let want = n as f64 * p.gamma_m * p.v_a / k_t;
        let shift = sim.mito.pos[0] - anchor;
        assert!(
            (shift.x - want).abs() < 1e-9 * want,
            "n = {n}, k_t = {k_t}: shift {} vs F/k_t = {want}",
            shift.x
        );
        assert!(shift.y.abs() + shift.z.abs() < 1e-12, "{shift}");
        for v in &sim.velocity {
            assert!(v.length() < 1e-9, "not at rest: {v}");
        }
        // The tether force is the reported term.
        let f = sim.forces.tether[0];
        assert!((f.x + want * k_t).abs() < 1e-9 * want * k_t, "{f}");
    }
}

/// A docked chain alone has no propulsion and no force: it stays exactly where it docked, and
/// undocking gives it back its own direction at full speed.
#[test]
fn a_docked_chain_stays_put_and_undocks_in_its_direction() {
    let start: Vec<DVec3> = (0..3)
        .map(|i| DVec3::new(3.0 + 0.5 * i as f64, 0.1, 0.0))
        .collect();
    let mut sim = with_chains(
        Model::paper(),
        &[(start.clone(), Direction::Retrograde, Motion::Docked)],
    );
    for _ in 0..500 {
        sim.step().unwrap();
    }
    assert_eq!(sim.mito.pos, start);
    sim.mito.set_motion(0, Motion::Running);
    for _ in 0..100 {
        sim.step().unwrap();
    }
    let moved = sim.mito.pos[0].x - start[0].x;
    assert!((moved + 0.1).abs() < 1e-9, "{moved}");
}

/// A paused chain moves at the pause speed along its direction.
#[test]
fn a_paused_chain_moves_at_the_pause_speed() {
    let mut model = Model::paper();
    model.motility.pause_speed = 0.25;
    let start: Vec<DVec3> = (0..2)
        .map(|i| DVec3::new(3.0 + 0.5 * i as f64, 0.0, 0.0))
        .collect();
    let mut sim = with_chains(
        model,
        &[(start.clone(), Direction::Retrograde, Motion::Paused)],
    );
    for _ in 0..1000 {
        sim.step().unwrap();
    }
    let moved = sim.mito.pos[0].x - start[0].x;
    assert!((moved + 0.25).abs() < 1e-9, "{moved}");
}

/// The filled start with a stationary fraction and docking, undocking and switching on: the
/// counts of docked chains at t = 0 are exact, the run is the same bits twice, and its
/// transitions happen.
#[test]
fn a_run_with_every_process_is_reproducible() {
    let mut model = Model::paper();
    model.protocol.initial = InitialState::Filled;
    model.protocol.density_fraction = 0.5;
    model.motility.initial_stationary_fraction = 0.4;
    model.motility.docking_rate = 0.5;
    model.motility.undocking_rate = 0.5;
    model.motility.switching[0][1] = 1.0;
    model.motility.switching[1][0] = 2.0;
    model.motility.switching[1][2] = 0.5;
    model.motility.switching[2][1] = 1.0;
    model.motility.pause_speed = 0.1;
    let run = |model: Model| {
        let mut sim = Simulation::new(model).unwrap();
        let n_mito = sim.mito.chains.len();
        let docked0 = sim.mito.count_in(Motion::Docked);
        assert_eq!(docked0, (0.4 * n_mito as f64).round() as usize);
        for _ in 0..3000 {
            sim.step().unwrap();
        }
        sim.mito.check_invariants().unwrap();
        (sim.mito.pos.clone(), sim.counters)
    };
    let (a, ca) = run(model.clone());
    let (b, cb) = run(model);
    assert_eq!(a, b);
    assert_eq!(ca, cb);
    assert!(
        ca.dockings > 0 && ca.undockings > 0 && ca.motor_switches > 0,
        "{ca:?}"
    );
}
