//! The simulation protocol (docs/design.md "Protocol"): injection from both ends, removal at the ends.
//!
//! Injection events happen at t = n·Δ, Δ = injection_interval_per_bead · N_chain (the paper's
//! 10·N_chain steps at dt = 1e-3). Each event generates one anterograde mitochondrion (rear bead at
//! x = 0, the others at +2r_m, +4r_m, …) and then one retrograde (rear bead at x = L, the others at
//! −2r_m, …), both with one (y, z) per chain drawn uniformly over the injection disc, until the stop
//! rule says otherwise. With an odd N_mito the last event generates only the anterograde one.
//!
//! Draws (injection stream): per chain, u1 then u2, (y, z) = r·(cos 2πu2, sin 2πu2), r = R_inj·√u1.
//! R_inj = 0 puts every chain on the axis (the draws are still made).
//!
//! The cleared-entrance rule (`protocol.cleared_entrance`): an event draws its pair as above and
//! each chain of the pair goes in at the first step (the event's own step on) at which its place
//! is clear: no bead present within 2 r_m (the steric contact distance) of any bead of the new
//! chain. A pair whose chains wait holds the event clock: the next event is due Δ after the step
//! at which the pair's last chain went in, so waiting delays the rest of the schedule and never
//! bunches events up. With nothing to wait for, the rule injects exactly as without it.
//!
//! A pre-filled start ([`Injector::fill`], `protocol.initial = "filled"`) instead places all
//! N_mito chains at t = 0 on the rows of a hexagonal close packing of spheres of radius r_m
//! ([`fill_slots`]), so that no two beads overlap, and injects nothing.

use crate::model::{AxonShape, AxonSpec, ExitRule, ForceParams, Model, Protocol, StopGeneration};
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
    /// Set once the stop rule is met (and, under the cleared-entrance rule, nothing waits);
    /// never re-opened.
    pub done: bool,
    /// Cleared-entrance rule: the chains of the current event that wait for their place, in
    /// draw order, and the time the event was due.
    pub pending: Vec<(Vec<DVec3>, Direction)>,
    pub pending_since: f64,
    /// Cleared-entrance rule: the time added to the event schedule by waiting pairs (0 without
    /// the rule).
    pub delay: f64,
    /// Cleared-entrance rule: chains that had to wait at least one step, and the chain-steps
    /// waited in total.
    pub waited_chains: u64,
    pub wait_steps: u64,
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
            pending: Vec::new(),
            pending_since: 0.0,
            delay: 0.0,
            waited_chains: 0,
            wait_steps: 0,
        }
    }

    /// Interval between events Δ.
    pub fn interval(protocol: &Protocol) -> f64 {
        protocol.injection_interval_per_bead * protocol.beads_per_mitochondrion as f64
    }

    /// Runs every event due at time `t` (events at n·Δ ≤ t + dt/2, dt the model's time step;
    /// under the cleared-entrance rule, n·Δ plus the delay of the pairs that waited, and the
    /// waiting chains first); returns chains injected.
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
        let cleared = protocol.cleared_entrance;
        let mut injected = 0;
        if !self.pending.is_empty() {
            injected += self.inject_pending(t, force.r_m, m, true);
        }
        while !self.done
            && self.pending.is_empty()
            && self.next_event as f64 * interval + self.delay <= t + 0.5 * dt
        {
            let due = self.next_event as f64 * interval + self.delay;
            self.next_event += 1;
            if protocol.stop_generation == StopGeneration::Present
                && m.n_beads() >= self.target_beads
            {
                self.done = true;
                break;
            }
            for direction in [Direction::Anterograde, Direction::Retrograde] {
                if protocol.stop_generation == StopGeneration::Generated
                    && self.generated_mitochondria + self.pending.len() >= self.target_mitochondria
                {
                    break;
                }
                let positions = self.draw_chain(direction, protocol, force, axon, rng);
                if cleared {
                    self.pending.push((positions, direction));
                } else {
                    self.add(&positions, direction, m);
                    injected += 1;
                }
            }
            if cleared {
                self.pending_since = due;
                injected += self.inject_pending(t, force.r_m, m, false);
            }
            if protocol.stop_generation == StopGeneration::Generated
                && self.pending.is_empty()
                && self.generated_mitochondria >= self.target_mitochondria
            {
                self.done = true;
            }
        }
        injected
    }

    /// Cleared-entrance rule: injects each waiting chain whose place is clear ([`place_is_clear`])
    /// against the beads present, in draw order, and counts the ones that still wait. When the
    /// last one goes in on a later step than its event (`waited`), the schedule is delayed by
    /// the wait. Returns chains injected.
    fn inject_pending(&mut self, t: f64, r_m: f64, m: &mut Mitochondria, waited: bool) -> usize {
        let mut injected = 0;
        let mut still = Vec::new();
        for (positions, direction) in std::mem::take(&mut self.pending) {
            if place_is_clear(&positions, &m.pos, r_m) {
                self.add(&positions, direction, m);
                injected += 1;
            } else {
                if !waited {
                    self.waited_chains += 1;
                }
                self.wait_steps += 1;
                still.push((positions, direction));
            }
        }
        self.pending = still;
        if self.pending.is_empty() && waited {
            self.delay += t - self.pending_since;
            if self.generated_mitochondria >= self.target_mitochondria {
                // The stop rule "present" never leaves a pair waiting (it stops before drawing),
                // so reaching the target here is the rule "generated".
                self.done = true;
            }
        }
        injected
    }

    /// The pre-filled start: N_mito straight chains of N_chain beads on `N_mito` of the slots
    /// of [`fill_slots`], drawn without replacement from the injection stream (slot k of the
    /// draw: index k + below(slots − k), a partial Fisher–Yates shuffle); the k-th chain drawn is
    /// anterograde for even k and retrograde for odd k, as injection alternates them (an odd
    /// N_mito has one more anterograde). Each chain is listed front first, as injected. Marks
    /// generation done (every mitochondrion is generated). Returns the chains placed, or the
    /// number of slots when N_mito does not fit.
    pub fn fill(
        &mut self,
        model: &Model,
        m: &mut Mitochondria,
        rng: &mut Stream,
    ) -> Result<usize, usize> {
        let (protocol, force, axon) = (&model.protocol, &model.force, &model.axon);
        let mut slots = fill_slots(protocol, force, axon);
        let n_mito = self.target_mitochondria;
        if n_mito > slots.len() {
            return Err(slots.len());
        }
        for k in 0..n_mito {
            let j = k + rng.below(slots.len() - k);
            slots.swap(k, j);
        }
        let n = protocol.beads_per_mitochondrion;
        let d = 2.0 * force.r_m;
        let chains: Vec<(Vec<DVec3>, Direction)> = slots[..n_mito]
            .iter()
            .enumerate()
            .map(|(k, &(x0, y, z))| {
                let direction = if k % 2 == 0 {
                    Direction::Anterograde
                } else {
                    Direction::Retrograde
                };
                let at = |i: usize| DVec3::new(x0 + d * i as f64, y, z);
                let positions = match direction {
                    Direction::Anterograde => (0..n).rev().map(at).collect(),
                    Direction::Retrograde => (0..n).map(at).collect(),
                };
                (positions, direction)
            })
            .collect();
        m.add_chains(chains.iter().map(|(p, d)| (p.as_slice(), *d)));
        self.generated_mitochondria += n_mito;
        self.generated_beads += n_mito * n;
        self.done = true;
        Ok(n_mito)
    }

    /// The positions of a new chain (front first) from two draws of the injection stream.
    fn draw_chain(
        &self,
        direction: Direction,
        protocol: &Protocol,
        force: &ForceParams,
        axon: &AxonSpec,
        rng: &mut Stream,
    ) -> Vec<DVec3> {
        let (u1, u2) = (rng.uniform(), rng.uniform());
        chain_from_draws(direction, u1, u2, protocol, force, axon)
    }

    fn add(&mut self, positions: &[DVec3], direction: Direction, m: &mut Mitochondria) {
        m.add_chain(positions, direction);
        self.generated_mitochondria += 1;
        self.generated_beads += positions.len();
    }
}

/// The positions of a new chain (front first) from the draws u1, u2: its rear bead at its
/// entrance (x = 0 anterograde, x = L retrograde), (y, z) = r·(cos 2πu2, sin 2πu2) with
/// r = R_inj·√u1.
pub fn chain_at(direction: Direction, u1: f64, u2: f64, model: &Model) -> Vec<DVec3> {
    chain_from_draws(
        direction,
        u1,
        u2,
        &model.protocol,
        &model.force,
        &model.axon,
    )
}

fn chain_from_draws(
    direction: Direction,
    u1: f64,
    u2: f64,
    protocol: &Protocol,
    force: &ForceParams,
    axon: &AxonSpec,
) -> Vec<DVec3> {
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
    (0..n)
        .rev()
        .map(|k| DVec3::new(x0 + step * k as f64, y, z))
        .collect()
}

/// Whether a new chain's place is clear: no bead of `present` closer than 2 r_m (the steric
/// contact distance, where the Hookean repulsion starts) to any bead of `chain`.
pub fn place_is_clear(chain: &[DVec3], present: &[DVec3], r_m: f64) -> bool {
    let contact2 = 4.0 * r_m * r_m;
    present
        .iter()
        .all(|p| chain.iter().all(|q| p.distance_squared(*q) >= contact2))
}

/// Where a pre-filled start may put a chain: the x of its first (lowest-x) bead and its (y, z).
///
/// The beads sit on a hexagonal close packing of spheres of diameter d = 2r_m (layers A and B
/// of close-packed planes z = l·h, h = d·√(2/3), layer B shifted by (d/2, d/(2√3))), whose rows
/// of touching beads run along x: row j of layer l lies at y = j·(√3/2)·d (+ d/(2√3) in layer
/// B), its beads at x = φ + i·d with phase φ = d/2 on odd rows and on layer B (both: 0). Every
/// pair of lattice beads is at least d apart. Rows whose axis lies within the injection disc
/// (ρ ≤ `protocol.injection_disc_radius`, outside the membrane's WCA range by default; on a
/// shaped axon, `axon.shape`, also within R_min − 2^(1/6) r_m, R_min the narrowest radius, so
/// that the straight rows stay outside the WCA range all along, necks included) each hold
/// ⌊m/N_chain⌋ chains of consecutive beads, m the beads with 0 ≤ x ≤ L. Of the two lattice
/// origins (0, 0) and (d√3/4, h/2) in (y, z) the one with more slots is used (the first on a
/// tie). The order is rows by layer then row, chains by x.
pub fn fill_slots(
    protocol: &Protocol,
    force: &ForceParams,
    axon: &AxonSpec,
) -> Vec<(f64, f64, f64)> {
    let d = 2.0 * force.r_m;
    let h = d * (2.0f64 / 3.0).sqrt();
    let dy = d * 3f64.sqrt() / 2.0;
    let shift_b = d / (2.0 * 3f64.sqrt());
    let rho_max = fill_radius(protocol, force, axon);
    let n_chain = protocol.beads_per_mitochondrion.max(1);
    let slots_from = |y0: f64, z0: f64| {
        let mut out = Vec::new();
        let layers = (rho_max / h).ceil() as i64 + 1;
        let rows = (rho_max / dy).ceil() as i64 + 1;
        for l in -layers..=layers {
            let layer_b = l.rem_euclid(2) == 1;
            let z = z0 + l as f64 * h;
            for j in -rows..=rows {
                let y = y0 + j as f64 * dy + if layer_b { shift_b } else { 0.0 };
                if y.hypot(z) > rho_max {
                    continue;
                }
                let phase = (j.rem_euclid(2) == 1) != layer_b;
                let x_first = if phase { 0.5 * d } else { 0.0 };
                if x_first > axon.length {
                    continue;
                }
                let beads = ((axon.length - x_first) / d).floor() as usize + 1;
                for c in 0..beads / n_chain {
                    out.push((x_first + (c * n_chain) as f64 * d, y, z));
                }
            }
        }
        out
    };
    let a = slots_from(0.0, 0.0);
    let b = slots_from(0.25 * 3f64.sqrt() * d, 0.5 * h);
    if b.len() > a.len() {
        b
    } else {
        a
    }
}

/// How far from the axis the rows of a pre-filled start may lie ([`fill_slots`]): the injection
/// disc's radius, on a shaped axon (`axon.shape`) at most R_min − 2^(1/6) r_m, R_min the
/// narrowest radius.
pub fn fill_radius(protocol: &Protocol, force: &ForceParams, axon: &AxonSpec) -> f64 {
    match axon.shape {
        AxonShape::Cylinder => protocol.injection_disc_radius,
        _ => protocol
            .injection_disc_radius
            .min(axon.min_radius() - force.wca_cutoff()),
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

    /// Steps a simulation and, after each step, checks every bead injected in it (bead ids from
    /// the generated count before the step on) against every bead of another chain; returns the
    /// closest such distance over the run and the simulation.
    fn closest_at_injection(model: Model, steps: usize) -> (f64, crate::sim::Simulation) {
        let mut sim = crate::sim::Simulation::new(model).unwrap();
        let mut closest = f64::INFINITY;
        for _ in 0..steps {
            let first_new = sim.injector.generated_beads as u64;
            sim.step().unwrap();
            let m = &sim.mito;
            for i in (0..m.n_beads()).filter(|&i| m.bead_id[i] >= first_new) {
                for j in (0..m.n_beads()).filter(|&j| m.chain_of[j] != m.chain_of[i]) {
                    closest = closest.min(m.pos[i].distance(m.pos[j]));
                }
            }
        }
        (closest, sim)
    }

    #[test]
    fn cleared_entrance_injects_only_where_no_bead_overlaps() {
        let mut model = Model::paper();
        let contact = 2.0 * model.force.r_m;
        let (closest, plain) = closest_at_injection(model.clone(), 3000);
        assert!(closest < 0.5 * contact, "the default overlaps: {closest}");
        model.protocol.cleared_entrance = true;
        let (closest, sim) = closest_at_injection(model, 3000);
        assert!(closest >= contact, "{closest} < {contact}");
        let inj = &sim.injector;
        assert!(inj.waited_chains > 0 && inj.wait_steps > inj.waited_chains);
        assert!(inj.generated_mitochondria < plain.injector.generated_mitochondria);
        // Every drawn chain is either in or waiting, at most one pair waits, and nothing is lost.
        assert!(inj.pending.len() <= 2);
        let drawn = inj.generated_mitochondria + inj.pending.len();
        assert!(
            drawn <= 2 * inj.next_event as usize,
            "{drawn} {}",
            inj.next_event
        );
        assert!(drawn + 1 >= 2 * inj.next_event as usize);
    }

    #[test]
    fn a_waiting_pair_holds_the_schedule() {
        let mut model = Model::paper();
        model.protocol.cleared_entrance = true;
        let (dt, r_m) = (model.run.dt, model.force.r_m);
        let mut inj = Injector::new(&model.protocol, &model.force, &model.axon);
        let mut m = Mitochondria::new();
        let mut rng = Stream::new(1, Purpose::Injection);
        // Chains on the axis; a blocker there at the anterograde entrance, none at the
        // retrograde end.
        model.protocol.injection_disc_radius = 0.0;
        m.add_chain(&[DVec3::new(0.5 * r_m, 0.0, 0.0)], Direction::Retrograde);
        let mut log = Vec::new();
        for step in 0..=400u64 {
            let t = step as f64 * dt;
            if step == 300 {
                // The blocker leaves (and, from here on, every chain as soon as it is in).
                m = Mitochondria::new();
            }
            let k = inj.inject_due(t, &model, &mut m, &mut rng);
            if k > 0 {
                log.push((step, k));
                if step >= 300 {
                    m = Mitochondria::new();
                }
            }
        }
        // t = 0: the retrograde chain goes in, the anterograde waits until the blocker leaves
        // at step 300; no other event in between; the next is due 0.05 later, at step 350.
        assert_eq!(log, vec![(0, 1), (300, 1), (350, 2), (400, 2)]);
        assert_eq!((inj.waited_chains, inj.wait_steps), (1, 300));
        assert!((inj.delay - 0.3).abs() < 1e-12, "{}", inj.delay);
        assert!(inj.pending.is_empty());
    }

    #[test]
    fn cleared_entrance_with_nothing_present_injects_on_time() {
        let run = |cleared: bool| {
            let mut model = Model::paper();
            model.protocol.cleared_entrance = cleared;
            let mut inj = Injector::new(&model.protocol, &model.force, &model.axon);
            let mut rng = Stream::new(4, Purpose::Injection);
            let mut placed = Vec::new();
            for step in 0..2000u64 {
                // An empty axon at every event: each pair is clear (its two chains are 7.6 − 2
                // apart).
                let mut m = Mitochondria::new();
                if inj.inject_due(step as f64 * model.run.dt, &model, &mut m, &mut rng) > 0 {
                    placed.push((step, m.pos.clone()));
                }
            }
            (
                placed,
                inj.generated_mitochondria,
                inj.done,
                inj.waited_chains,
            )
        };
        let (with, without) = (run(true), run(false));
        assert_eq!(with, without);
        assert_eq!((with.1, with.2, with.3), (49, true, 0));
    }

    #[test]
    fn a_zero_disc_puts_every_chain_on_the_axis_and_keeps_it_there() {
        let mut model = Model::paper();
        model.protocol.injection_disc_radius = 0.0;
        let (_, m, events) = run_injection(&model);
        assert_eq!((m.chains.len(), events.len()), (49, 25));
        assert!(m.pos.iter().all(|p| p.y == 0.0 && p.z == 0.0));
        // Nothing breaks the symmetry: forces along the axis only, so the beads stay on it.
        let mut sim = crate::sim::Simulation::new(model).unwrap();
        for _ in 0..3000 {
            sim.step().unwrap();
        }
        assert!(sim.mito.n_beads() > 50);
        assert!(sim.mito.pos.iter().all(|p| p.y.hypot(p.z) == 0.0));
        // A filled start on the axis: one row of chains.
        let mut model = Model::paper();
        model.protocol.injection_disc_radius = 0.0;
        let slots = fill_slots(&model.protocol, &model.force, &model.axon);
        assert_eq!(slots.len(), 3);
        assert!(slots.iter().all(|&(_, y, z)| y == 0.0 && z == 0.0));
    }

    /// A filled paper axon at 0.4 φmax (the densest the lattice holds is about 0.5) through the
    /// simulation's start.
    fn filled(density: f64, seed: u64) -> crate::sim::Simulation {
        let mut model = Model::paper();
        model.seed = seed;
        model.protocol.initial = crate::model::InitialState::Filled;
        model.protocol.density_fraction = density;
        crate::sim::Simulation::new(model).unwrap()
    }

    #[test]
    fn filled_start_places_the_chains_without_overlap() {
        let sim = filled(0.4, 3);
        let (m, model) = (&sim.mito, &sim.model);
        let (r_m, n_chain) = (model.force.r_m, model.protocol.beads_per_mitochondrion);
        let n_mito = model
            .protocol
            .target_mitochondria(&model.force, &model.axon);
        assert_eq!(n_mito, 22);
        assert_eq!(m.chains.len(), n_mito);
        assert_eq!(m.n_beads(), n_mito * n_chain);
        assert_eq!(sim.velocity.len(), m.n_beads());
        assert!(sim.injector.done && sim.injector.generated_mitochondria == n_mito);
        m.check_invariants().unwrap();
        // Bead–bead: never closer than the steric contact 2 r_m (to rounding); inside the axon
        // and within the injection disc, outside the membrane's WCA range.
        for i in 0..m.n_beads() {
            let p = m.pos[i];
            assert!((0.0..=model.axon.length).contains(&p.x), "{p}");
            assert!(p.y.hypot(p.z) <= model.protocol.injection_disc_radius + 1e-12);
            assert!(model.axon.radius - p.y.hypot(p.z) >= model.force.wca_cutoff() - 1e-12);
            for j in 0..i {
                let dist = p.distance(m.pos[j]);
                assert!(
                    dist >= 2.0 * r_m * (1.0 - 1e-12),
                    "beads {i} and {j}: {dist}"
                );
            }
        }
        // Chains as injection makes them: straight along x, bonded 2 r_m apart, front first,
        // anterograde and retrograde alternating in the order drawn.
        for (k, c) in m.chains.iter().enumerate() {
            assert_eq!(c.beads.len(), n_chain);
            let want = if k % 2 == 0 {
                Direction::Anterograde
            } else {
                Direction::Retrograde
            };
            assert_eq!(c.direction, want);
            for w in c.beads.windows(2) {
                let (front, back) = (m.pos[w[0] as usize], m.pos[w[1] as usize]);
                assert!(m.are_bonded(w[0] as usize, w[1] as usize));
                let step = (front - back).x * c.direction.sign();
                assert!((step - 2.0 * r_m).abs() < 1e-12);
                assert_eq!((front.y, front.z), (back.y, back.z));
            }
        }
        assert_eq!(m.bonds.len(), n_mito * (n_chain - 1));
        let antero = m
            .chains
            .iter()
            .filter(|c| c.direction == Direction::Anterograde)
            .count();
        assert_eq!(antero, n_mito.div_ceil(2));
    }

    /// A filled pearled axon (a = 0.3, necks at 0.7 R0): every row stays outside the WCA
    /// range of the narrowest radius, so of the cylinder's rows only the inner ones are left.
    #[test]
    fn filled_rows_of_a_pearled_axon_fit_its_necks() {
        let mut model = Model::paper();
        model.axon.shape = crate::model::AxonShape::Pearled {
            amplitude: 0.3,
            wavelength: 3.8,
        };
        let cutoff = model.force.wca_cutoff();
        let slots = fill_slots(&model.protocol, &model.force, &model.axon);
        let cylinder = fill_slots(&model.protocol, &model.force, &Model::paper().axon);
        assert!(!slots.is_empty() && slots.len() < cylinder.len());
        for &(_, y, z) in &slots {
            assert!(y.hypot(z) <= 0.7 - cutoff + 1e-12, "{y} {z}");
        }
        // The injection disc: R(0) = R(L) = R0, but a chain of 5 beads spans 1 µm (2 reduced)
        // from either end; the anterograde one enters into a pearl (down to R(2) = 0.95 at its
        // front), the retrograde one into a neck (0.7 R0 at 7λ/4 = 6.65, 0.95 from the far end):
        // the narrowest under either is the neck's.
        let disc =
            |n| crate::model::Protocol::default_injection_disc_radius(&model.force, &model.axon, n);
        let r = |x: f64| 1.0 + 0.3 * (std::f64::consts::TAU * x / 3.8).sin();
        assert!(r(2.0) > 0.94 && r(2.0) < 0.96);
        assert!((disc(5) - (0.7 - cutoff)).abs() < 1e-12, "{}", disc(5));
        // Single beads enter at R(0) = R(L) = R0; pairs (0.25 µm) reach down to R(L − 0.5).
        assert!((disc(1) - (1.0 - cutoff)).abs() < 1e-15);
        assert!((disc(2) - (r(7.1) - cutoff)).abs() < 1e-12 && r(7.1) < 0.8);
        // On the cylinder every chain enters at R0.
        let cylinder = Model::paper();
        assert_eq!(
            crate::model::Protocol::default_injection_disc_radius(
                &cylinder.force,
                &cylinder.axon,
                5
            ),
            1.0 - cutoff
        );
    }

    #[test]
    fn filled_start_is_deterministic_from_the_seed() {
        let (a, b, c) = (filled(0.3, 5), filled(0.3, 5), filled(0.3, 6));
        assert_eq!(a.mito, b.mito);
        assert_ne!(a.mito.pos, c.mito.pos);
        assert_eq!(a.mito.n_beads(), c.mito.n_beads());
    }

    #[test]
    fn filled_start_refuses_what_does_not_fit() {
        let model = Model::paper();
        let slots = fill_slots(&model.protocol, &model.force, &model.axon);
        // The dense default (49 chains) does not fit the paper's axon; every slot is used by
        // the largest N_mito that fits.
        assert!(slots.len() < 49 && slots.len() > 20, "{}", slots.len());
        let mut inj = Injector::new(&model.protocol, &model.force, &model.axon);
        let mut m = Mitochondria::new();
        let mut rng = Stream::new(1, Purpose::Injection);
        assert_eq!(inj.fill(&model, &mut m, &mut rng), Err(slots.len()));
        assert_eq!(m.n_beads(), 0);
        inj.target_mitochondria = slots.len();
        assert_eq!(inj.fill(&model, &mut m, &mut rng), Ok(slots.len()));
        for i in 0..m.n_beads() {
            for j in 0..i {
                assert!(m.pos[i].distance(m.pos[j]) >= 0.5 * (1.0 - 1e-12));
            }
        }
        // A long axon holds proportionally more.
        let long = AxonSpec {
            length: 16.0 * model.axon.length,
            ..model.axon.clone()
        };
        let long_slots = fill_slots(&model.protocol, &model.force, &long).len();
        assert!(long_slots > 15 * slots.len(), "{long_slots}");
    }

    /// A 60.8 µm axon meshed at the paper's spacing (3201 columns 19 nm apart), filled at
    /// 0.4 φmax: its 1,730 colliding beads stay inside the membrane.
    #[test]
    fn a_long_axon_at_the_paper_spacing_keeps_its_beads() {
        use crate::model::{InitialState, PAPER_COLUMN_SPACING};
        let mut model = Model::paper();
        model.axon.length *= 16.0;
        model.axon.columns =
            AxonSpec::columns_for_spacing(model.axon.length, PAPER_COLUMN_SPACING) as usize;
        assert_eq!(model.axon.columns, 3201);
        model.protocol.initial = InitialState::Filled;
        model.protocol.density_fraction = 0.4;
        let mut sim = crate::sim::Simulation::new(model).unwrap();
        assert_eq!(sim.mito.n_beads(), 1730);
        for _ in 0..10 {
            for _ in 0..50 {
                sim.step().unwrap();
            }
            assert_eq!(sim.sample().leaked_beads, 0, "t = {}", sim.time);
        }
        assert!(sim.sample().speeds.mean_abs_vx.unwrap() < 0.99);
    }
}
