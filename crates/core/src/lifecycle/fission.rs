//! Fission: a mitochondrion splits in two at one of its bonds.
//!
//! # Model
//!
//! Once per step, each mitochondrion of n ≥ 2 beads splits with probability
//!
//! ```text
//! p_split = k_fission · Δt        (per mitochondrion, per step)
//! ```
//!
//! at one of its n − 1 bonds chosen uniformly (probability 1/(n − 1) each). This is the paper's
//! rule ("fission occurs if k_fission·Δt ≥ p_i", p_i uniform in [0, 1)), with the split point
//! chosen among bonds as docs/design.md settles. It is the first-order (Δt → 0) form of the Poisson
//! probability 1 − exp(−k_fission·Δt); for p_split ≥ 1 every eligible mitochondrion splits every
//! step. Both parts keep the direction and the motion (running, paused or docked, with the
//! anchors) of the parent and get new, distinct chain ids.
//!
//! # Draw sequence (part of reproducibility; all from the [`Purpose::Fission`] stream)
//!
//! If `p_split <= 0`, nothing is drawn. Otherwise the chains present at the start of the step are
//! visited in index order `0..n_chains`; for each chain of ≥ 2 beads:
//!
//! 1. one `uniform()` u; the chain splits iff `u < p_split`;
//! 2. only if it splits, one `below(n_bonds)` k (n_bonds = beads − 1): the bond between
//!    `beads[k]` and `beads[k + 1]` is cut.
//!
//! Single-bead chains draw nothing.
//!
//! # Resulting chain order
//!
//! The front part `beads[..=k]` stays at the parent's index (with a new id), the rear part
//! `beads[k + 1..]` is appended at the end of `chains`. Chains appended this step are not visited
//! again in this step, so a product of fission never splits twice in one step, and the front part
//! is not revisited either because the visit has moved past its index.
//!
//! [`Purpose::Fission`]: crate::rng::Purpose::Fission

use crate::rng::Stream;
use crate::state::{Chain, LineageEvent, LineageKind, Mitochondria};

/// One fission pass. `p_split = k_fission·Δt` is the probability per mitochondrion per step (see
/// the module docs for the rule, the order of the draws and the order of the resulting chains).
/// Returns the number of fission events. Calls [`Mitochondria::rebuild_topology`] once at the end
/// if anything changed.
pub fn step(m: &mut Mitochondria, p_split: f64, rng: &mut Stream) -> usize {
    debug_assert!(!p_split.is_nan(), "fission probability is NaN");
    if p_split.is_nan() || p_split <= 0.0 {
        return 0;
    }
    let n_chains = m.chains.len();
    let mut events = 0;
    for ci in 0..n_chains {
        let n = m.chains[ci].beads.len();
        if n < 2 {
            continue;
        }
        if !rng.chance(p_split) {
            continue;
        }
        let k = rng.below(n - 1);
        let rear = m.chains[ci].beads.split_off(k + 1);
        let (direction, motion) = (m.chains[ci].direction, m.chains[ci].motion);
        let front_id = m.new_chain_id();
        let rear_id = m.new_chain_id();
        m.events.push(LineageEvent {
            kind: LineageKind::Fission,
            parents: vec![m.chains[ci].id],
            children: vec![front_id, rear_id],
        });
        m.chains[ci].id = front_id;
        m.chains.push(Chain {
            id: rear_id,
            direction,
            beads: rear,
            motion,
        });
        events += 1;
    }
    if events > 0 {
        m.rebuild_topology();
    }
    events
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Purpose;
    use crate::state::Direction;
    use glam::DVec3;

    fn line(n: usize, y: f64) -> Vec<DVec3> {
        (0..n).map(|i| DVec3::new(i as f64 * 0.5, y, 0.0)).collect()
    }

    #[test]
    fn p_one_splits_every_eligible_chain_once() {
        let mut m = Mitochondria::new();
        m.add_chain(&line(5, 0.0), Direction::Anterograde);
        m.add_chain(&line(1, 1.0), Direction::Retrograde);
        m.add_chain(&line(2, 2.0), Direction::Retrograde);
        let old_ids: Vec<u64> = m.chains.iter().map(|c| c.id).collect();
        let mut rng = Stream::new(3, Purpose::Fission);
        assert_eq!(step(&mut m, 1.0, &mut rng), 2);
        m.check_invariants().unwrap();
        assert_eq!(m.n_beads(), 8);
        assert_eq!(m.chains.len(), 5);
        // The single bead keeps its id; the split ones get new ids, all distinct.
        assert_eq!(m.chains[1].id, old_ids[1]);
        let mut ids: Vec<u64> = m.chains.iter().map(|c| c.id).collect();
        ids.sort_unstable();
        ids.dedup();
        assert_eq!(ids.len(), 5);
        assert!(!ids.contains(&old_ids[0]) && !ids.contains(&old_ids[2]));
        // The 2-bead chain splits into two singles that keep the direction.
        assert_eq!(m.chains[2].beads, vec![6]);
        assert_eq!(m.chains[4].beads, vec![7]);
        assert_eq!(m.chains[2].direction, Direction::Retrograde);
        assert_eq!(m.chains[4].direction, Direction::Retrograde);
        // Front part stays in place, rear part appended, together they are the parent in order.
        let mut joined = m.chains[0].beads.clone();
        joined.extend(&m.chains[3].beads);
        assert_eq!(joined, vec![0, 1, 2, 3, 4]);
        assert_eq!(m.chains[3].direction, Direction::Anterograde);
    }

    #[test]
    fn zero_probability_draws_nothing_and_changes_nothing() {
        let mut m = Mitochondria::new();
        m.add_chain(&line(5, 0.0), Direction::Anterograde);
        let before = m.clone();
        let mut rng = Stream::new(3, Purpose::Fission);
        let mut untouched = rng.clone();
        assert_eq!(step(&mut m, 0.0, &mut rng), 0);
        assert_eq!(m, before);
        assert_eq!(rng.next_u64(), untouched.next_u64());
    }

    /// The documented draw sequence: one uniform per eligible chain, one `below` per split.
    #[test]
    fn draw_sequence_is_as_documented() {
        let mut m = Mitochondria::new();
        m.add_chain(&line(1, 0.0), Direction::Anterograde);
        m.add_chain(&line(4, 1.0), Direction::Anterograde);
        m.add_chain(&line(3, 2.0), Direction::Retrograde);
        let p = 0.5;
        let mut rng = Stream::new(11, Purpose::Fission);
        let mut replay = rng.clone();
        let events = step(&mut m, p, &mut rng);
        // Replay by hand: chain 1 (3 bonds), then chain 2 (2 bonds); chain 0 draws nothing.
        let mut expected = 0;
        for n_bonds in [3, 2] {
            if replay.uniform() < p {
                replay.below(n_bonds);
                expected += 1;
            }
        }
        assert_eq!(events, expected);
        assert_eq!(rng.next_u64(), replay.next_u64());
    }

    #[test]
    fn same_seed_same_result() {
        let mut a = Mitochondria::new();
        for i in 0..20 {
            a.add_chain(&line(6, i as f64), Direction::Anterograde);
        }
        let mut b = a.clone();
        let mut ra = Stream::new(5, Purpose::Fission);
        let mut rb = Stream::new(5, Purpose::Fission);
        for _ in 0..10 {
            step(&mut a, 0.2, &mut ra);
            step(&mut b, 0.2, &mut rb);
        }
        assert_eq!(a, b);
        a.check_invariants().unwrap();
    }
}
