//! The simulation protocol (docs/design.md "Protocol"): injection from both ends, removal at the ends.
//!
//! Injection events happen at t = n·Δ, Δ = injection_interval_per_bead · N_chain (the paper's
//! 10·N_chain steps at dt = 1e-3). Each event generates one anterograde mitochondrion (rear bead at
//! x = 0, the others at +2r_m, +4r_m, …) and then one retrograde (rear bead at x = L, the others at
//! −2r_m, …), both with one (y, z) per chain drawn uniformly over the injection disc, until the stop
//! rule says otherwise. With an odd N_mito the last event generates only the anterograde one.
//!
//! Draws (injection stream): per chain, u1 then u2, (y, z) = r·(cos 2πu2, sin 2πu2), r = R_inj·√u1.

use crate::model::{AxonSpec, ExitRule, ForceParams, Model, Protocol, StopGeneration};
use crate::rng::Stream;
use crate::state::{Direction, Mitochondria};
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// Injection bookkeeping.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Injector {
    /// Index of the next injection event.
    pub next_event: u64,
    pub generated_mitochondria: usize,
    pub generated_beads: usize,
    pub target_mitochondria: usize,
    pub target_beads: usize,
    /// Set once the stop rule is met; never re-opened.
    pub done: bool,
}

impl Injector {
    pub fn new(protocol: &Protocol, force: &ForceParams, axon: &AxonSpec) -> Self {
        Self {
            next_event: 0,
            generated_mitochondria: 0,
            generated_beads: 0,
            target_mitochondria: protocol.target_mitochondria(force, axon),
            target_beads: protocol.target_beads(force, axon),
            done: false,
        }
    }

    /// Interval between events Δ.
    pub fn interval(protocol: &Protocol) -> f64 {
        protocol.injection_interval_per_bead * protocol.beads_per_mitochondrion as f64
    }

    /// Runs every event due at time `t` (events at n·Δ ≤ t + dt/2, dt the model's time step);
    /// returns chains injected.
    pub fn inject_due(
        &mut self,
        t: f64,
        model: &Model,
        m: &mut Mitochondria,
        rng: &mut Stream,
    ) -> usize {
        let (dt, protocol, force, axon) =
            (model.run.dt, &model.protocol, &model.force, &model.axon);
        let interval = Self::interval(protocol);
        let mut injected = 0;
        while !self.done && self.next_event as f64 * interval <= t + 0.5 * dt {
            self.next_event += 1;
            if protocol.stop_generation == StopGeneration::Present
                && m.n_beads() >= self.target_beads
            {
                self.done = true;
                break;
            }
            for direction in [Direction::Anterograde, Direction::Retrograde] {
                if protocol.stop_generation == StopGeneration::Generated
                    && self.generated_mitochondria >= self.target_mitochondria
                {
                    break;
                }
                self.inject_one(direction, protocol, force, axon, m, rng);
                injected += 1;
            }
            if protocol.stop_generation == StopGeneration::Generated
                && self.generated_mitochondria >= self.target_mitochondria
            {
                self.done = true;
            }
        }
        injected
    }

    fn inject_one(
        &mut self,
        direction: Direction,
        protocol: &Protocol,
        force: &ForceParams,
        axon: &AxonSpec,
        m: &mut Mitochondria,
        rng: &mut Stream,
    ) {
        let (u1, u2) = (rng.uniform(), rng.uniform());
        let r = protocol.injection_disc_radius * u1.sqrt();
        let phi = std::f64::consts::TAU * u2;
        let (y, z) = (r * phi.cos(), r * phi.sin());
        let n = protocol.beads_per_mitochondrion;
        let (x0, step) = match direction {
            Direction::Anterograde => (0.0, 2.0 * force.r_m),
            Direction::Retrograde => (axon.length, -2.0 * force.r_m),
        };
        // Beads listed front first so that the chain order follows the motion (the rear bead,
        // at the end, is the one that entered first).
        let positions: Vec<DVec3> = (0..n)
            .rev()
            .map(|k| DVec3::new(x0 + step * k as f64, y, z))
            .collect();
        m.add_chain(&positions, direction);
        self.generated_mitochondria += 1;
        self.generated_beads += n;
    }
}

/// Exit counts: far = through the end a bead moves towards; back = through its own entrance.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Exits {
    pub far_antero: u64,
    pub far_retro: u64,
    pub back_antero: u64,
    pub back_retro: u64,
    /// Beads stopped by the wall at their entrance (exit rule "far" only), counted per step.
    pub wall_contacts: u64,
}

impl Exits {
    pub fn far(&self) -> u64 {
        self.far_antero + self.far_retro
    }
    pub fn back(&self) -> u64 {
        self.back_antero + self.back_retro
    }
    pub fn total(&self) -> u64 {
        self.far() + self.back()
    }
}

/// Applies the exit rule to every bead: marks leaving beads in `leave` (cleared first), counts
/// them, and with rule `Far` puts beads that crossed their own entrance back onto it.
pub fn mark_exits(
    rule: ExitRule,
    length: f64,
    pos: &mut [DVec3],
    direction: &[Direction],
    leave: &mut Vec<bool>,
    exits: &mut Exits,
) -> usize {
    leave.clear();
    leave.resize(pos.len(), false);
    let mut n = 0;
    for (i, p) in pos.iter_mut().enumerate() {
        let (at_start, at_end) = (p.x < 0.0, p.x > length);
        if !(at_start || at_end) {
            continue;
        }
        let antero = direction[i] == Direction::Anterograde;
        let far = (antero && at_end) || (!antero && at_start);
        if !far && rule == ExitRule::Far {
            p.x = p.x.clamp(0.0, length);
            exits.wall_contacts += 1;
            continue;
        }
        leave[i] = true;
        n += 1;
        match (antero, far) {
            (true, true) => exits.far_antero += 1,
            (false, true) => exits.far_retro += 1,
            (true, false) => exits.back_antero += 1,
            (false, false) => exits.back_retro += 1,
        }
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Model;
    use crate::rng::Purpose;

    fn run_injection(model: &Model) -> (Injector, Mitochondria, Vec<(f64, usize)>) {
        let mut inj = Injector::new(&model.protocol, &model.force, &model.axon);
        let mut m = Mitochondria::new();
        let mut rng = Stream::new(1, Purpose::Injection);
        let mut events = Vec::new();
        let dt = model.run.dt;
        for step in 0..5000u64 {
            let t = step as f64 * dt;
            let k = inj.inject_due(t, model, &mut m, &mut rng);
            if k > 0 {
                events.push((t, k));
            }
        }
        (inj, m, events)
    }

    #[test]
    fn dense_default_generates_49_chains_every_50_steps() {
        let model = Model::paper();
        let (inj, m, events) = run_injection(&model);
        assert_eq!(inj.generated_mitochondria, 49);
        assert_eq!(m.n_beads(), 245);
        assert_eq!(events.len(), 25);
        assert!(events[..24].iter().all(|&(_, k)| k == 2) && events[24].1 == 1);
        for (n, &(t, _)) in events.iter().enumerate() {
            assert!((t - 0.05 * n as f64).abs() < 1e-9, "event {n} at {t}");
        }
        m.check_invariants().unwrap();
        let antero = m
            .chains
            .iter()
            .filter(|c| c.direction == Direction::Anterograde)
            .count();
        assert_eq!(antero, 25);
    }

    #[test]
    fn injected_chains_are_straight_inside_the_disc_and_start_at_the_ends() {
        let model = Model::paper();
        let (_, m, _) = run_injection(&model);
        let r_inj = model.protocol.injection_disc_radius;
        for c in &m.chains {
            let p: Vec<DVec3> = c.beads.iter().map(|&b| m.pos[b as usize]).collect();
            let rear = *p.last().unwrap();
            match c.direction {
                Direction::Anterograde => assert_eq!(rear.x, 0.0),
                Direction::Retrograde => assert_eq!(rear.x, model.axon.length),
            }
            for w in p.windows(2) {
                assert!((w[0].distance(w[1]) - 0.5).abs() < 1e-12);
                assert_eq!((w[0].y, w[0].z), (w[1].y, w[1].z));
            }
            assert!((p[0].y.hypot(p[0].z)) <= r_inj);
        }
    }

    #[test]
    fn stop_rule_present_stops_when_beads_reach_n() {
        let mut model = Model::paper();
        model.protocol.stop_generation = StopGeneration::Present;
        let (inj, m, _) = run_injection(&model);
        // Nothing leaves here, so the count first reaches 243 after 25 events (250 beads).
        assert!(inj.done && m.n_beads() >= 243 && m.n_beads() < 243 + 10);
    }

    #[test]
    fn exits_are_counted_per_end_and_direction() {
        let mut pos = vec![
            DVec3::new(-0.1, 0.0, 0.0), // antero out of its entrance: back
            DVec3::new(8.0, 0.0, 0.0),  // antero out of the far end
            DVec3::new(-0.1, 0.0, 0.0), // retro out of the far end (x < 0)
            DVec3::new(7.7, 0.0, 0.0),  // retro out of its entrance: back
            DVec3::new(3.0, 0.0, 0.0),  // stays
        ];
        use Direction::*;
        let dirs = [
            Anterograde,
            Anterograde,
            Retrograde,
            Retrograde,
            Anterograde,
        ];
        let mut leave = Vec::new();
        let mut exits = Exits::default();
        let n = mark_exits(
            ExitRule::Any,
            7.6,
            &mut pos.clone(),
            &dirs,
            &mut leave,
            &mut exits,
        );
        assert_eq!(n, 4);
        assert_eq!(leave, vec![true, true, true, true, false]);
        assert_eq!(
            (
                exits.far_antero,
                exits.far_retro,
                exits.back_antero,
                exits.back_retro
            ),
            (1, 1, 1, 1)
        );
        let mut exits = Exits::default();
        let n = mark_exits(ExitRule::Far, 7.6, &mut pos, &dirs, &mut leave, &mut exits);
        assert_eq!(n, 2);
        assert_eq!(exits.back(), 0);
        assert_eq!(exits.wall_contacts, 2);
        assert_eq!(pos[0].x, 0.0);
        assert_eq!(pos[3].x, 7.6);
    }
}
