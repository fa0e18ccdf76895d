//! Fusion: two mitochondria whose ends meet join into one.
//!
//! # Model
//!
//! An *end bead* is a bead with at most one bonded neighbour: the first or last bead of its chain
//! (a single-bead chain's bead is an end). Once per step, every pair (a, b) of end beads of
//! **different** chains is a candidate if
//!
//! - `|r_a − r_b| ≤ r_fusion`, with `r_fusion = fusion_distance_factor · 2 r_m`, and
//! - the orientation difference `arccos |u_A · u_B| ≤ fusion_angle`.
//!
//! The *orientation* `u_C` of a chain C is the unit vector along its end-to-end axis,
//! `(r_last − r_first) / |r_last − r_first|`; for a single bead (or a chain whose two ends
//! coincide, |r_last − r_first| < 1e-12) it is x̂. The absolute value makes the test blind to the
//! sense of the axis (a chain is the same object read from either end), so the orientation
//! difference lies in [0, π/2]. It is the chains' axes that are compared, not the bonds at the
//! fusing ends.
//!
//! Each candidate fuses with probability
//!
//! ```text
//! p_fuse = k_fusion · Δt        (per candidate end pair, per step)
//! ```
//!
//! (the paper's rule "fuse if k_fusion·Δt ≥ p_i", p_i uniform in [0, 1); the first-order form of
//! 1 − exp(−k_fusion·Δt); p_fuse ≥ 1 fuses every candidate that is still eligible), subject to:
//!
//! - an end bead takes part in at most one fusion per step (so a single bead fuses at most once
//!   per step, even though it remains an end of the merged chain);
//! - a chain never fuses with itself: after a fusion the two former chains are one, and a later
//!   candidate joining the two remaining ends of the merged chain is rejected (no rings).
//!
//! All geometry (distances, orientations, which beads are ends) is evaluated once, on the state at
//! the start of the pass: the events of one step are simultaneous. Only the two bookkeeping rules
//! above are re-checked as fusions happen.
//!
//! The order the candidates are tried in must not bias the outcome (which of two competing
//! candidates wins). The candidates are therefore sorted by their bead index pair (a < b,
//! lexicographic) — a deterministic list that does not depend on hash order — and then tried in
//! the order of a uniformly random permutation.
//!
//! A fusion adds one bond between the two end beads (its rest length 2 r_m is the spring term's).
//! The merged chain lists the first chain's beads so that its fused end is last, then the second
//! chain's beads so that its fused end is first (each list reversed if needed). Its direction is
//! the shared one, or, if the two differed ("mixed" fusion), anterograde or retrograde with
//! probability 1/2 each. Its motion is docked if either part was docked (the beads of the other
//! part anchored where they are), paused if both were paused, else running. It gets a new chain
//! id, and takes the lower of the two chain indices; the other chain is removed and the
//! remaining chains keep their relative order.
//!
//! # Draw sequence (part of reproducibility; all from the [`Purpose::Fusion`] stream)
//!
//! 1. If `k_fusion·Δt <= 0`, return at once: nothing is drawn (so switching fusion off or on never
//!    changes what this stream would give; other processes use other streams anyway).
//! 2. Build the sorted candidate list (C candidates) and shuffle it with [`Stream::shuffle`]
//!    (Fisher–Yates: `below(i + 1)` for i = C − 1 down to 1; nothing for C ≤ 1).
//! 3. For each candidate in shuffled order that is still eligible (both end beads unused this step,
//!    the two beads currently in different chains): one `uniform()` u, fusion iff `u < p_fuse`;
//!    if it fuses and the directions differ, one more `uniform()` v: anterograde iff `v < 0.5`.
//!    Candidates no longer eligible draw nothing.
//!
//! [`Purpose::Fusion`]: crate::rng::Purpose::Fusion

use crate::model::Lifecycle;
use crate::rng::Stream;
use crate::state::{Chain, Direction, LineageEvent, LineageKind, Mitochondria, Motion};
use glam::DVec3;

/// What one fusion pass did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FusionOutcome {
    /// Number of fusion events (each joins two chains into one).
    pub events: usize,
    /// Of which between an anterograde and a retrograde chain.
    pub mixed_events: usize,
}

/// Orientation of a chain (see the module docs): unit end-to-end axis, x̂ for a single bead or
/// coincident ends.
pub fn orientation(pos: &[DVec3], beads: &[u32]) -> DVec3 {
    let first = pos[beads[0] as usize];
    let last = pos[beads[beads.len() - 1] as usize];
    let d = last - first;
    let len = d.length();
    if len < 1e-12 {
        DVec3::X
    } else {
        d / len
    }
}

/// Orientation difference arccos|u1·u2| in [0, π/2] of two unit axes.
pub fn orientation_difference(u1: DVec3, u2: DVec3) -> f64 {
    u1.dot(u2).abs().min(1.0).acos()
}

/// The candidate end-bead pairs (a, b), a < b, sorted, of the current state (see module docs).
/// `chains` must be consistent with `pos` (any bead index in range).
///
/// The ends are swept in order of x, each tested only against the ends within the fusion distance
/// along x (the axon is long and thin, so that is a few neighbours, not all of them): the same
/// pairs and the same tests as [`candidates_all_pairs`], which the tests hold it to.
pub fn candidates(m: &Mitochondria, lc: &Lifecycle, r_m: f64) -> Vec<(u32, u32)> {
    let r_fusion = lc.fusion_distance_factor * 2.0 * r_m;
    let ends = chain_ends(m);
    let x = |e: &(u32, usize, DVec3)| m.pos[e.0 as usize].x;
    // Sorted by (x in f64::total_cmp's order, index), as one integer key each.
    let mut keyed: Vec<(i64, usize)> = ends
        .iter()
        .enumerate()
        .map(|(i, e)| (total_order_key(x(e)), i))
        .collect();
    keyed.sort_unstable();
    let order: Vec<usize> = keyed.into_iter().map(|(_, i)| i).collect();
    // A pair farther apart than this along x is farther than r_fusion: the margin keeps a pair
    // at exactly r_fusion (whose rounded x gap may exceed it by an ulp) in the test below.
    let window = r_fusion * (1.0 + 1e-9);
    let mut out = Vec::new();
    for (k, &i) in order.iter().enumerate() {
        let xa = x(&ends[i]);
        for &j in &order[k + 1..] {
            // Not `!(… <= window)`: a NaN gap goes on scanning, as the all-pairs test does.
            if x(&ends[j]) - xa > window {
                break;
            }
            if let Some((a, b)) = candidate_pair(m, lc, r_fusion, ends[i], ends[j]) {
                out.push((a as u64) << 32 | b as u64);
            }
        }
    }
    // (a, b) in lexicographic order is a·2³² + b in integer order.
    out.sort_unstable();
    out.into_iter()
        .map(|k| ((k >> 32) as u32, k as u32))
        .collect()
}

/// An integer whose order is `f64::total_cmp`'s.
fn total_order_key(x: f64) -> i64 {
    let bits = x.to_bits() as i64;
    bits ^ (((bits >> 63) as u64) >> 1) as i64
}

/// [`candidates`] by testing every pair of ends: the reference it is tested against.
pub fn candidates_all_pairs(m: &Mitochondria, lc: &Lifecycle, r_m: f64) -> Vec<(u32, u32)> {
    let r_fusion = lc.fusion_distance_factor * 2.0 * r_m;
    let ends = chain_ends(m);
    let mut out = Vec::new();
    for i in 0..ends.len() {
        for &e in &ends[i + 1..] {
            if let Some(pair) = candidate_pair(m, lc, r_fusion, ends[i], e) {
                out.push(pair);
            }
        }
    }
    out.sort_unstable();
    out
}

/// (bead, chain index, axis) of every end bead: both ends of a chain, one for a single bead.
fn chain_ends(m: &Mitochondria) -> Vec<(u32, usize, DVec3)> {
    let mut ends = Vec::new();
    for (ci, c) in m.chains.iter().enumerate() {
        if c.beads.is_empty() {
            continue;
        }
        let u = orientation(&m.pos, &c.beads);
        ends.push((c.beads[0], ci, u));
        if c.beads.len() > 1 {
            ends.push((c.beads[c.beads.len() - 1], ci, u));
        }
    }
    ends
}

/// The pair (min, max) of two ends of different chains within `r_fusion` and the fusion angle.
/// Symmetric in its two ends, bit for bit (the distance and |u1·u2| do not depend on the order).
#[inline]
fn candidate_pair(
    m: &Mitochondria,
    lc: &Lifecycle,
    r_fusion: f64,
    (a, ca, ua): (u32, usize, DVec3),
    (b, cb, ub): (u32, usize, DVec3),
) -> Option<(u32, u32)> {
    if ca == cb {
        return None;
    }
    if m.pos[a as usize].distance_squared(m.pos[b as usize]) > r_fusion * r_fusion {
        return None;
    }
    if orientation_difference(ua, ub) > lc.fusion_angle {
        return None;
    }
    Some((a.min(b), a.max(b)))
}

/// One fusion pass with probability `p_fuse = lc.fusion_rate · dt` per candidate end pair (see
/// the module docs for the candidate rule, the meaning of orientation and the order of the
/// draws). Calls [`Mitochondria::rebuild_topology`] once at the end if anything changed.
pub fn step(
    m: &mut Mitochondria,
    lc: &Lifecycle,
    r_m: f64,
    dt: f64,
    rng: &mut Stream,
) -> FusionOutcome {
    let p_fuse = lc.fusion_rate * dt;
    debug_assert!(!p_fuse.is_nan(), "fusion probability is NaN");
    let mut outcome = FusionOutcome::default();
    if lc.fusion_rate == 0.0 || p_fuse.is_nan() || p_fuse <= 0.0 {
        return outcome;
    }
    let mut cand = candidates(m, lc, r_m);
    if cand.is_empty() {
        return outcome;
    }
    rng.shuffle(&mut cand);
    // Until the first fusion no candidate is passed over (each joins two different chains and no
    // bead has fused yet), so each is drawn in turn; most steps end here with nothing to change.
    let Some(first) = cand.iter().position(|_| rng.chance(p_fuse)) else {
        return outcome;
    };

    let n = m.pos.len();
    // Current chain slot of each bead, and whether the bead has fused this step.
    let mut owner = vec![usize::MAX; n];
    for (ci, c) in m.chains.iter().enumerate() {
        for &b in &c.beads {
            owner[b as usize] = ci;
        }
    }
    let mut used = vec![false; n];
    let mut slots: Vec<Option<Chain>> = std::mem::take(&mut m.chains)
        .into_iter()
        .map(Some)
        .collect();

    for (k, &(a, b)) in cand[first..].iter().enumerate() {
        let (a, b) = (a as usize, b as usize);
        // The first was drawn above, and fuses.
        if k > 0 && (used[a] || used[b] || owner[a] == owner[b] || !rng.chance(p_fuse)) {
            continue;
        }
        let (sa, sb) = (owner[a], owner[b]);
        let ca = slots[sa].take().expect("live chain slot");
        let cb = slots[sb].take().expect("live chain slot");
        let direction = if ca.direction == cb.direction {
            ca.direction
        } else {
            outcome.mixed_events += 1;
            if rng.chance(0.5) {
                Direction::Anterograde
            } else {
                Direction::Retrograde
            }
        };
        let motion = fused_motion(ca.motion, cb.motion);
        if motion == Motion::Docked {
            // The beads of a parent that was not docked are anchored where they are.
            for c in [&ca, &cb]
                .into_iter()
                .filter(|c| c.motion != Motion::Docked)
            {
                for &bead in &c.beads {
                    m.anchor[bead as usize] = m.pos[bead as usize];
                }
            }
        }
        let beads = join(ca.beads, a as u32, cb.beads, b as u32);
        let (keep, gone) = if sa < sb { (sa, sb) } else { (sb, sa) };
        for &bead in &beads {
            owner[bead as usize] = keep;
        }
        debug_assert!(slots[gone].is_none());
        let id = m.new_chain_id();
        m.events.push(LineageEvent {
            kind: LineageKind::Fusion,
            parents: vec![ca.id, cb.id],
            children: vec![id],
        });
        slots[keep] = Some(Chain {
            id,
            direction,
            beads,
            motion,
        });
        used[a] = true;
        used[b] = true;
        outcome.events += 1;
    }

    m.chains = slots.into_iter().flatten().collect();
    if outcome.events > 0 {
        m.rebuild_topology();
    }
    outcome
}

/// The motion of a fused mitochondrion: docked if either part was (its anchors hold the
/// whole), paused if both were, else running.
fn fused_motion(a: Motion, b: Motion) -> Motion {
    match (a, b) {
        (Motion::Docked, _) | (_, Motion::Docked) => Motion::Docked,
        (Motion::Paused, Motion::Paused) => Motion::Paused,
        _ => Motion::Running,
    }
}

/// Concatenates two bead lists so that end `a` of `first` and end `b` of `second` are adjacent.
fn join(mut first: Vec<u32>, a: u32, mut second: Vec<u32>, b: u32) -> Vec<u32> {
    if *first.last().expect("non-empty chain") != a {
        debug_assert_eq!(first[0], a, "fusing bead is not an end");
        first.reverse();
    }
    if second[0] != b {
        debug_assert_eq!(*second.last().unwrap(), b, "fusing bead is not an end");
        second.reverse();
    }
    first.extend(second);
    first
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Purpose;

    const R_M: f64 = 0.25;
    const DT: f64 = 1e-3;

    /// Paper geometry, with fusion certain (p = k·Δt = 1) for candidates.
    fn certain() -> Lifecycle {
        Lifecycle {
            fusion_rate: 1.0 / DT,
            ..Lifecycle::paper()
        }
    }

    fn rng() -> Stream {
        Stream::new(9, Purpose::Fusion)
    }

    fn chain_at(start: DVec3, dir: DVec3, n: usize) -> Vec<DVec3> {
        (0..n)
            .map(|i| start + dir * (2.0 * R_M * i as f64))
            .collect()
    }

    /// A scripted fission then fusion: the lineage records parent and child ids of each, and
    /// the children are the chains present after.
    #[test]
    fn lineage_follows_a_scripted_fission_and_fusion() {
        use crate::state::{LineageEvent, LineageKind};
        let mut m = Mitochondria::new();
        m.add_chain(
            &chain_at(DVec3::new(-0.5, 0.0, 0.0), DVec3::X, 2),
            Direction::Anterograde,
        );
        let parent = m.chains[0].id;
        let mut frng = crate::rng::Stream::new(3, crate::rng::Purpose::Fission);
        assert_eq!(crate::lifecycle::fission::step(&mut m, 1.0, &mut frng), 1);
        let (front, rear) = (m.chains[0].id, m.chains[1].id);
        assert_eq!(
            m.drain_events(),
            [LineageEvent {
                kind: LineageKind::Fission,
                parents: vec![parent],
                children: vec![front, rear],
            }]
        );
        assert!(m.events.is_empty(), "drained");
        // The two halves are aligned and touching: they fuse back, under a new id.
        let out = step(&mut m, &certain(), R_M, DT, &mut rng());
        assert_eq!(out.events, 1);
        let events = m.drain_events();
        assert_eq!(events.len(), 1);
        assert_eq!(events[0].kind, LineageKind::Fusion);
        let mut parents = events[0].parents.clone();
        parents.sort_unstable();
        assert_eq!(parents, [front, rear]);
        assert_eq!(events[0].children, [m.chains[0].id]);
        assert_eq!(m.chains.len(), 1);
    }

    #[test]
    fn p_is_one_for_the_test_rate() {
        let lc = certain();
        assert!(lc.fusion_rate * DT >= 1.0);
    }

    #[test]
    fn single_beads_fuse_within_r_fusion_only() {
        for (factor, fuses) in [(1.09, true), (1.11, false)] {
            for _ in 0..20 {
                let mut m = Mitochondria::new();
                m.add_chain(&[DVec3::ZERO], Direction::Anterograde);
                m.add_chain(
                    &[DVec3::new(factor * 2.0 * R_M, 0.0, 0.0)],
                    Direction::Anterograde,
                );
                let out = step(&mut m, &certain(), R_M, DT, &mut rng());
                m.check_invariants().unwrap();
                assert_eq!(out.events == 1, fuses, "factor {factor}");
                assert_eq!(m.chains.len(), if fuses { 1 } else { 2 });
            }
        }
        // Single beads have orientation x̂: the distance test does not depend on where the
        // partner sits.
        let mut m = Mitochondria::new();
        m.add_chain(&[DVec3::ZERO], Direction::Anterograde);
        m.add_chain(
            &[DVec3::new(0.0, 0.0, 1.09 * 2.0 * R_M)],
            Direction::Anterograde,
        );
        assert_eq!(step(&mut m, &certain(), R_M, DT, &mut rng()).events, 1);
    }

    #[test]
    fn two_bead_chains_fuse_within_the_angle_only() {
        for (deg, fuses) in [(29.0f64, true), (31.0, false)] {
            let mut m = Mitochondria::new();
            // Chain A along x ending at the origin; chain B starts 0.5 further, tilted by deg.
            m.add_chain(
                &chain_at(DVec3::new(-0.5, 0.0, 0.0), DVec3::X, 2),
                Direction::Anterograde,
            );
            let t = deg.to_radians();
            let u = DVec3::new(t.cos(), t.sin(), 0.0);
            m.add_chain(
                &chain_at(DVec3::new(0.5, 0.0, 0.0), u, 2),
                Direction::Anterograde,
            );
            let out = step(&mut m, &certain(), R_M, DT, &mut rng());
            m.check_invariants().unwrap();
            assert_eq!(out.events == 1, fuses, "{deg}°");
            if fuses {
                assert_eq!(m.chains[0].beads, vec![0, 1, 2, 3]);
            }
        }
    }

    #[test]
    fn antiparallel_axes_count_as_aligned() {
        let mut m = Mitochondria::new();
        m.add_chain(
            &chain_at(DVec3::new(-0.5, 0.0, 0.0), DVec3::X, 2),
            Direction::Anterograde,
        );
        // B listed from its far end: its axis is −x̂.
        m.add_chain(
            &chain_at(DVec3::new(1.0, 0.0, 0.0), -DVec3::X, 2),
            Direction::Anterograde,
        );
        let out = step(&mut m, &certain(), R_M, DT, &mut rng());
        assert_eq!(out.events, 1);
        // Fused ends (1 and 3) adjacent: B reversed.
        assert_eq!(m.chains[0].beads, vec![0, 1, 3, 2]);
    }

    #[test]
    fn interior_bead_never_fuses() {
        // A 3-bead chain along x; a single bead touching its middle bead, far from its ends.
        let mut m = Mitochondria::new();
        m.add_chain(
            &chain_at(DVec3::new(-0.5, 0.0, 0.0), DVec3::X, 3),
            Direction::Anterograde,
        );
        m.add_chain(&[DVec3::new(0.0, 0.5, 0.0)], Direction::Anterograde);
        assert!(candidates(&m, &certain(), R_M).is_empty());
        for seed in 0..20 {
            let mut r = Stream::new(seed, Purpose::Fusion);
            assert_eq!(step(&mut m, &certain(), R_M, DT, &mut r).events, 0);
        }
        assert_eq!(m.chains.len(), 2);
    }

    #[test]
    fn a_chain_never_fuses_with_itself() {
        // Bent 3-bead chain: ends 0.3 apart (< r_fusion = 0.55), axis and itself aligned.
        let mut m = Mitochondria::new();
        let h = (0.5f64 * 0.5 - 0.15 * 0.15).sqrt();
        m.add_chain(
            &[
                DVec3::new(-0.15, 0.0, 0.0),
                DVec3::new(0.0, h, 0.0),
                DVec3::new(0.15, 0.0, 0.0),
            ],
            Direction::Anterograde,
        );
        assert!(candidates(&m, &certain(), R_M).is_empty());
        assert_eq!(step(&mut m, &certain(), R_M, DT, &mut rng()).events, 0);
        assert_eq!(m.chains.len(), 1);
    }

    /// Two antiparallel 2-bead chains side by side: both end pairs are candidates, but after the
    /// first fusion the second would close a ring and must be rejected.
    #[test]
    fn no_ring_from_two_chains() {
        for seed in 0..20 {
            let mut m = Mitochondria::new();
            m.add_chain(
                &[DVec3::ZERO, DVec3::new(0.5, 0.0, 0.0)],
                Direction::Anterograde,
            );
            m.add_chain(
                &[DVec3::new(0.5, 0.5, 0.0), DVec3::new(0.0, 0.5, 0.0)],
                Direction::Anterograde,
            );
            assert_eq!(candidates(&m, &certain(), R_M), vec![(0, 3), (1, 2)]);
            let mut r = Stream::new(seed, Purpose::Fusion);
            let out = step(&mut m, &certain(), R_M, DT, &mut r);
            m.check_invariants().unwrap();
            assert_eq!(out.events, 1);
            assert_eq!(m.chains.len(), 1);
            assert_eq!(m.bonds.len(), 3);
        }
    }

    /// Three 2-bead chains along the sides of a triangle, meeting at the corners: three
    /// candidates, at most two fusions (the third would close a ring).
    #[test]
    fn no_ring_from_three_chains() {
        let lc = Lifecycle {
            fusion_angle: 70f64.to_radians(),
            ..certain()
        };
        let v = [
            DVec3::ZERO,
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.5, 3f64.sqrt() / 2.0, 0.0),
        ];
        for seed in 0..20 {
            let mut m = Mitochondria::new();
            for i in 0..3 {
                let e = (v[(i + 1) % 3] - v[i]).normalize();
                m.add_chain(&chain_at(v[i] + 0.25 * e, e, 2), Direction::Anterograde);
            }
            assert_eq!(candidates(&m, &lc, R_M).len(), 3);
            let mut r = Stream::new(seed, Purpose::Fusion);
            let out = step(&mut m, &lc, R_M, DT, &mut r);
            m.check_invariants().unwrap();
            assert_eq!(out.events, 2);
            assert_eq!(m.chains.len(), 1);
            assert_eq!(m.chains[0].beads.len(), 6);
            assert_eq!(m.bonds.len(), 5);
        }
    }

    #[test]
    fn a_single_bead_fuses_at_most_once_per_step() {
        // A single bead between two others, all within range: one fusion only.
        for seed in 0..20 {
            let mut m = Mitochondria::new();
            for x in [-0.5, 0.0, 0.5] {
                m.add_chain(&[DVec3::new(x, 0.0, 0.0)], Direction::Anterograde);
            }
            let mut r = Stream::new(seed, Purpose::Fusion);
            assert_eq!(step(&mut m, &certain(), R_M, DT, &mut r).events, 1);
            m.check_invariants().unwrap();
            assert_eq!(m.chains.len(), 2);
        }
    }

    #[test]
    fn merged_chain_gets_new_id_and_keeps_the_shared_direction() {
        let mut m = Mitochondria::new();
        m.add_chain(&[DVec3::ZERO], Direction::Retrograde);
        m.add_chain(&[DVec3::new(3.0, 0.0, 0.0)], Direction::Anterograde);
        m.add_chain(&[DVec3::new(0.5, 0.0, 0.0)], Direction::Retrograde);
        let ids: Vec<u64> = m.chains.iter().map(|c| c.id).collect();
        let out = step(&mut m, &certain(), R_M, DT, &mut rng());
        m.check_invariants().unwrap();
        assert_eq!(
            out,
            FusionOutcome {
                events: 1,
                mixed_events: 0
            }
        );
        // Merged chain at the lower index, the untouched one keeps its id and place.
        assert_eq!(m.chains.len(), 2);
        assert_eq!(m.chains[0].beads, vec![0, 2]);
        assert_eq!(m.chains[0].direction, Direction::Retrograde);
        assert!(!ids.contains(&m.chains[0].id));
        assert_eq!(m.chains[1].id, ids[1]);
    }

    #[test]
    fn all_four_end_combinations_join_the_fused_ends() {
        // A: beads 0,1 along x at x = 0, 0.5; B: beads 2,3. Place B so that the chosen end of B
        // is near the chosen end of A, on the axis.
        for (a_end, b_end) in [(0u32, 2u32), (0, 3), (1, 2), (1, 3)] {
            let mut m = Mitochondria::new();
            m.add_chain(
                &[DVec3::ZERO, DVec3::new(0.5, 0.0, 0.0)],
                Direction::Anterograde,
            );
            let s = if a_end == 0 { -1.0 } else { 1.0 };
            let pa = m.pos[a_end as usize];
            let near = pa + DVec3::new(s * 0.5, 0.0, 0.0);
            let far = pa + DVec3::new(s * 1.0, 0.0, 0.0);
            let pos = if b_end == 2 { [near, far] } else { [far, near] };
            m.add_chain(&pos, Direction::Anterograde);
            let out = step(&mut m, &certain(), R_M, DT, &mut rng());
            m.check_invariants().unwrap();
            assert_eq!(out.events, 1);
            assert!(m.are_bonded(a_end as usize, b_end as usize));
            assert_eq!(m.bonds.len(), 3);
        }
    }

    #[test]
    fn zero_rate_draws_nothing() {
        let mut m = Mitochondria::new();
        m.add_chain(&[DVec3::ZERO], Direction::Anterograde);
        m.add_chain(&[DVec3::new(0.5, 0.0, 0.0)], Direction::Retrograde);
        let before = m.clone();
        let lc = Lifecycle::paper();
        assert_eq!(lc.fusion_rate, 0.0);
        let mut r = rng();
        let mut untouched = r.clone();
        assert_eq!(step(&mut m, &lc, R_M, DT, &mut r), FusionOutcome::default());
        assert_eq!(m, before);
        assert_eq!(r.next_u64(), untouched.next_u64());
    }

    /// The documented draw sequence, replayed by hand for one candidate of mixed direction.
    #[test]
    fn draw_sequence_is_as_documented() {
        let lc = Lifecycle {
            fusion_rate: 500.0,
            ..Lifecycle::paper()
        };
        for seed in 0..50 {
            let mut m = Mitochondria::new();
            m.add_chain(&[DVec3::ZERO], Direction::Anterograde);
            m.add_chain(&[DVec3::new(0.5, 0.0, 0.0)], Direction::Retrograde);
            let mut r = Stream::new(seed, Purpose::Fusion);
            let mut replay = r.clone();
            let out = step(&mut m, &lc, R_M, DT, &mut r);
            // One candidate: no shuffle draws; one uniform; one more if it fused (mixed).
            let fused = replay.uniform() < 0.5;
            assert_eq!(out.events == 1, fused);
            if fused {
                let ante = replay.uniform() < 0.5;
                assert_eq!(out.mixed_events, 1);
                let d = if ante {
                    Direction::Anterograde
                } else {
                    Direction::Retrograde
                };
                assert_eq!(m.chains[0].direction, d);
            }
            assert_eq!(r.next_u64(), replay.next_u64());
        }
    }
}
