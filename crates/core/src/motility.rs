//! Stationary mitochondria and motor switching (docs/biology.md): each mitochondrion is running,
//! paused or docked ([`Motion`]), and changes state by per-mitochondrion Markov chains, one step
//! of each per time step.
//!
//! # Model
//!
//! - **Docking.** A motile (running or paused) mitochondrion docks with probability k_dock·Δt per
//!   step: its self-propulsion stops and each bead is tethered where it is
//!   ([`crate::force::tether`]). A docked one undocks with probability k_undock·Δt per step and
//!   runs again in the direction it had. Docked mitochondria still feel every other force.
//! - **Motor switching.** A motile mitochondrion is in one of the states anterograde run, pause
//!   and retrograde run ([`MotorState`]); from state i it goes to state j ≠ i with probability
//!   k_ij·Δt per step. A run moves at v_a or v_r along its direction; a pause at the pause speed
//!   along the direction of the last run. With every k_ij = 0 (the paper) nothing switches.
//! - **The filled start.** Of the N_mito mitochondria placed at t = 0, round(f·N_mito) start
//!   docked (f the initial stationary fraction), chosen uniformly.
//!
//! Dwell times are geometric in steps, the first-order (Δt → 0) form of the exponential of
//! rate Σ_j k_ij, as fission's are; the validator keeps every probability per step ≤ 1.
//!
//! # Draw sequence (part of reproducibility)
//!
//! After fission and fusion, every step:
//! 1. If k_dock or k_undock is positive, the chains in index order each draw one `uniform()` u
//!    from the [`Purpose::Anchoring`] stream: a docked chain undocks iff u < k_undock·Δt, a motile
//!    one docks iff u < k_dock·Δt.
//! 2. If any k_ij is positive, the chains not docked after step 1, in index order, each draw one
//!    `uniform()` u from the [`Purpose::Motors`] stream. With the exit rates of its state in the
//!    order of [`MotorState::ALL`] (the state itself skipped), k_a then k_b: it goes to the first
//!    iff u < k_a·Δt, to the second iff k_a·Δt ≤ u < (k_a + k_b)·Δt, else it stays.
//!
//! The filled start's choice is a [`Stream::shuffle`] of the chain indices from the
//! [`Purpose::InitialAnchoring`] stream; the first round(f·N_mito) are docked. Nothing is drawn
//! when f = 0. Each process has its own stream, so switching one on never shifts the draws of
//! another.
//!
//! [`Purpose::Anchoring`]: crate::rng::Purpose::Anchoring
//! [`Purpose::Motors`]: crate::rng::Purpose::Motors
//! [`Purpose::InitialAnchoring`]: crate::rng::Purpose::InitialAnchoring

use crate::model::{Motility, MotorState};
use crate::rng::Stream;
use crate::state::{Direction, Mitochondria, Motion};

/// The motor state of a motile chain (None for a docked one).
pub fn motor_state(motion: Motion, direction: Direction) -> Option<MotorState> {
    match (motion, direction) {
        (Motion::Docked, _) => None,
        (Motion::Paused, _) => Some(MotorState::Pause),
        (Motion::Running, Direction::Anterograde) => Some(MotorState::Anterograde),
        (Motion::Running, Direction::Retrograde) => Some(MotorState::Retrograde),
    }
}

/// Puts chain `ci` in motor state `s` (a pause keeps the chain's direction).
fn enter(m: &mut Mitochondria, ci: usize, s: MotorState) {
    match s {
        MotorState::Pause => m.set_motion(ci, Motion::Paused),
        MotorState::Anterograde | MotorState::Retrograde => {
            let d = if s == MotorState::Anterograde {
                Direction::Anterograde
            } else {
                Direction::Retrograde
            };
            m.set_direction(ci, d);
            m.set_motion(ci, Motion::Running);
        }
    }
}

/// Counts of one step's transitions.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Transitions {
    pub docked: u64,
    pub undocked: u64,
    pub switched: u64,
}

/// One step of docking/undocking (from `anchoring`) and motor switching (from `motors`), in
/// the order of the module's draw sequence.
pub fn step(
    m: &mut Mitochondria,
    spec: &Motility,
    dt: f64,
    anchoring: &mut Stream,
    motors: &mut Stream,
) -> Transitions {
    let mut out = Transitions::default();
    if spec.anchoring() {
        let (p_dock, p_undock) = (spec.docking_rate * dt, spec.undocking_rate * dt);
        for ci in 0..m.chains.len() {
            let u = anchoring.uniform();
            if m.chains[ci].motion == Motion::Docked {
                if u < p_undock {
                    m.set_motion(ci, Motion::Running);
                    out.undocked += 1;
                }
            } else if u < p_dock {
                m.set_motion(ci, Motion::Docked);
                out.docked += 1;
            }
        }
    }
    if spec.switches() {
        // Per state, its two targets with the cumulative probabilities k_a·dt, (k_a + k_b)·dt.
        let exits = MotorState::ALL.map(|from| {
            let mut to = MotorState::ALL.into_iter().filter(|&s| s != from);
            let (a, b) = (to.next().unwrap(), to.next().unwrap());
            let k = |to: MotorState| spec.switching[from.index()][to.index()] * dt;
            let pa = k(a);
            [(a, pa), (b, pa + k(b))]
        });
        for ci in 0..m.chains.len() {
            let c = &m.chains[ci];
            let Some(from) = motor_state(c.motion, c.direction) else {
                continue;
            };
            let u = motors.uniform();
            if let Some(&(to, _)) = exits[from.index()].iter().find(|(_, edge)| u < *edge) {
                enter(m, ci, to);
                out.switched += 1;
            }
        }
    }
    out
}

/// Docks round(`fraction`·chains) of the chains, chosen by a shuffle of `rng` (nothing drawn
/// for a zero fraction). Returns how many.
pub fn dock_initial(m: &mut Mitochondria, fraction: f64, rng: &mut Stream) -> usize {
    if fraction <= 0.0 {
        return 0;
    }
    let n = (fraction * m.chains.len() as f64).round() as usize;
    let mut order: Vec<usize> = (0..m.chains.len()).collect();
    rng.shuffle(&mut order);
    for &ci in &order[..n] {
        m.set_motion(ci, Motion::Docked);
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Purpose;
    use glam::DVec3;

    fn chains(n: usize) -> Mitochondria {
        let mut m = Mitochondria::new();
        for i in 0..n {
            let p = DVec3::new(0.0, i as f64, 0.0);
            m.add_chain(&[p, p + DVec3::X * 0.5], Direction::Anterograde);
        }
        m
    }

    /// Steps `m` for `steps` steps and collects every completed dwell (in steps) per state,
    /// with the state entered at its end. State of a chain: `key`.
    fn dwells<K: Copy + Eq + std::hash::Hash>(
        m: &mut Mitochondria,
        spec: &Motility,
        dt: f64,
        steps: usize,
        key: impl Fn(&crate::state::Chain) -> K,
    ) -> std::collections::HashMap<K, Vec<(u64, K)>> {
        let mut a = Stream::new(11, Purpose::Anchoring);
        let mut b = Stream::new(11, Purpose::Motors);
        let mut since: Vec<(u64, K)> = m.chains.iter().map(|c| (0, key(c))).collect();
        let mut out: std::collections::HashMap<K, Vec<(u64, K)>> = Default::default();
        for t in 1..=steps as u64 {
            step(m, spec, dt, &mut a, &mut b);
            for (ci, c) in m.chains.iter().enumerate() {
                let k = key(c);
                if k != since[ci].1 {
                    // The first dwell of each chain started at t = 0, so it is complete too.
                    out.entry(since[ci].1)
                        .or_default()
                        .push((t - since[ci].0, k));
                    since[ci] = (t, k);
                }
            }
        }
        m.check_invariants().unwrap();
        out
    }

    /// Mean and standard error of dwell times in seconds.
    fn mean_se(d: &[(u64, impl Copy)], dt: f64) -> (f64, f64) {
        let n = d.len() as f64;
        let mean = d.iter().map(|x| x.0 as f64 * dt).sum::<f64>() / n;
        let var = d
            .iter()
            .map(|x| (x.0 as f64 * dt - mean).powi(2))
            .sum::<f64>()
            / (n - 1.0);
        (mean, (var / n).sqrt())
    }

    /// Docking at 2/s and undocking at 0.5/s: the docked and motile dwell times have means 2 s
    /// and 0.5 s (geometric: mean Δt/p = 1/k exactly) within 4 standard errors, and a docked
    /// chain's beads are tethered at the place it docked.
    #[test]
    fn docking_dwell_times_match_their_rates() {
        let spec = Motility {
            docking_rate: 2.0,
            undocking_rate: 0.5,
            ..Motility::paper()
        };
        let dt = 1e-3;
        let mut m = chains(40);
        let d = dwells(&mut m, &spec, dt, 200_000, |c| c.motion == Motion::Docked);
        for (docked, rate) in [(false, 2.0), (true, 0.5)] {
            let (mean, se) = mean_se(&d[&docked], dt);
            let n = d[&docked].len();
            assert!(n > 1000, "{n} dwells");
            assert!(
                (mean - 1.0 / rate).abs() < 4.0 * se,
                "docked {docked}: {mean} ± {se}"
            );
        }
        // The stationary fraction of the stationary state is k_dock/(k_dock + k_undock) = 0.8.
        let frac = m.count_in(Motion::Docked) as f64 / m.chains.len() as f64;
        assert!((frac - 0.8).abs() < 0.2, "{frac}");
        for (b, &p) in m.pos.iter().enumerate() {
            if m.motion[b] == Motion::Docked {
                assert_eq!(m.anchor[b], p, "bead {b}: nothing moved it since it docked");
            }
        }
    }

    /// A three-state chain with unequal rates: each state's mean dwell is 1/Σ_j k_ij within 4
    /// standard errors, and the share of exits to each target is k_ij/Σ_j k_ij within 4
    /// binomial standard errors. A pause keeps the direction of the run before it.
    #[test]
    fn switching_dwell_times_and_branching_match_the_rates() {
        let mut switching = [[0.0; 3]; 3];
        switching[0][1] = 1.5; // antero → pause
        switching[0][2] = 0.5; // antero → retro
        switching[1][0] = 2.0; // pause → antero
        switching[1][2] = 1.0; // pause → retro
        switching[2][1] = 0.8; // retro → pause
        switching[2][0] = 0.2; // retro → antero
        let spec = Motility {
            switching,
            ..Motility::paper()
        };
        let dt = 1e-3;
        let mut m = chains(40);
        let key = |c: &crate::state::Chain| motor_state(c.motion, c.direction).unwrap();
        let d = dwells(&mut m, &spec, dt, 150_000, key);
        for from in MotorState::ALL {
            let total = spec.exit_rate(from);
            let (mean, se) = mean_se(&d[&from], dt);
            assert!(
                (mean - 1.0 / total).abs() < 4.0 * se,
                "{from:?}: {mean} ± {se}"
            );
            let n = d[&from].len() as f64;
            for to in MotorState::ALL.into_iter().filter(|&s| s != from) {
                let share = d[&from].iter().filter(|x| x.1 == to).count() as f64 / n;
                let p = spec.switching[from.index()][to.index()] / total;
                let se = (p * (1.0 - p) / n).sqrt();
                assert!(
                    (share - p).abs() < 4.0 * se,
                    "{from:?} → {to:?}: {share} vs {p}"
                );
            }
        }
        // Pauses keep the direction: step on and check each pause against the run before it
        // (a chain paused now paused after a run in its present direction).
        let mut last_run: Vec<Direction> = m.chains.iter().map(|c| c.direction).collect();
        let mut a = Stream::new(3, Purpose::Anchoring);
        let mut b = Stream::new(3, Purpose::Motors);
        for _ in 0..20_000 {
            step(&mut m, &spec, dt, &mut a, &mut b);
            for (ci, c) in m.chains.iter().enumerate() {
                match c.motion {
                    Motion::Running => last_run[ci] = c.direction,
                    Motion::Paused => assert_eq!(c.direction, last_run[ci]),
                    Motion::Docked => unreachable!("no docking rate"),
                }
            }
        }
    }

    /// Rates of zero draw nothing: the streams are where they started.
    #[test]
    fn the_paper_draws_nothing() {
        let mut m = chains(5);
        let mut a = Stream::new(1, Purpose::Anchoring);
        let mut b = Stream::new(1, Purpose::Motors);
        for _ in 0..100 {
            assert_eq!(
                step(&mut m, &Motility::paper(), 1e-3, &mut a, &mut b),
                Transitions::default()
            );
        }
        assert_eq!(a.uniform(), Stream::new(1, Purpose::Anchoring).uniform());
        assert_eq!(b.uniform(), Stream::new(1, Purpose::Motors).uniform());
        let mut r = Stream::new(1, Purpose::InitialAnchoring);
        assert_eq!(dock_initial(&mut m, 0.0, &mut r), 0);
        assert_eq!(
            r.uniform(),
            Stream::new(1, Purpose::InitialAnchoring).uniform()
        );
    }

    /// The filled start docks round(f·N) chains: 0.3 of 49 is 15; a docked chain undocks into
    /// a run in the direction it kept.
    #[test]
    fn the_initial_fraction_is_exact_and_undocking_keeps_the_direction() {
        let mut m = chains(49);
        m.set_direction(3, Direction::Retrograde);
        let mut r = Stream::new(5, Purpose::InitialAnchoring);
        assert_eq!(dock_initial(&mut m, 0.3, &mut r), 15);
        assert_eq!(m.count_in(Motion::Docked), 15);
        assert_eq!(m.tethered.len(), 30);
        m.check_invariants().unwrap();
        m.set_motion(3, Motion::Docked);
        let spec = Motility {
            undocking_rate: 1000.0,
            ..Motility::paper()
        };
        let mut a = Stream::new(1, Purpose::Anchoring);
        let mut b = Stream::new(1, Purpose::Motors);
        step(&mut m, &spec, 1e-3, &mut a, &mut b);
        assert_eq!(m.count_in(Motion::Docked), 0);
        assert_eq!(m.chains[3].direction, Direction::Retrograde);
        assert_eq!(m.chains[3].motion, Motion::Running);
        m.check_invariants().unwrap();
    }
}
