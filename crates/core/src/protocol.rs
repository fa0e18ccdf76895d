//! The simulation protocol (docs/design.md "Protocol"): injection from both ends, removal at the ends.
//!
//! Injection events happen at t = n·Δ, Δ = injection_interval_per_bead · N_chain (the paper's
//! 10·N_chain steps at dt = 1e-3). Each event generates one anterograde mitochondrion (rear bead at
//! x = 0, the others at +2r_m, +4r_m, …) and then one retrograde (rear bead at x = L, the others at
//! −2r_m, …), both with one (y, z) per chain drawn uniformly over the injection disc, until the stop
//! rule says otherwise. With an odd N_mito the last event generates only the anterograde one.
//!
//! Draws (injection stream): per chain, u1 then u2, (y, z) = r·(cos 2πu2, sin 2πu2), r = R_inj·√u1.
//!
//! A pre-filled start ([`Injector::fill`], `protocol.initial = "filled"`) instead places all
//! N_mito chains at t = 0 on the rows of a hexagonal close packing of spheres of radius r_m
//! ([`fill_slots`]), so that no two beads overlap, and injects nothing.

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

/// Where a pre-filled start may put a chain: the x of its first (lowest-x) bead and its (y, z).
///
/// The beads sit on a hexagonal close packing of spheres of diameter d = 2r_m (layers A and B
/// of close-packed planes z = l·h, h = d·√(2/3), layer B shifted by (d/2, d/(2√3))), whose rows
/// of touching beads run along x: row j of layer l lies at y = j·(√3/2)·d (+ d/(2√3) in layer
/// B), its beads at x = φ + i·d with phase φ = d/2 on odd rows and on layer B (both: 0). Every
/// pair of lattice beads is at least d apart. Rows whose axis lies within the injection disc
/// (ρ ≤ `protocol.injection_disc_radius`, outside the membrane's WCA range by default) each hold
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
    let rho_max = protocol.injection_disc_radius;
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
