//! Short-range pair potentials and the one neighbour loop that evaluates them.
//!
//! A pair potential is a tiny evaluator of U(r) and of −(dU/dr)/r, the factor that turns the
//! separation vector r_ij = r_i − r_j into the force on i. [`add_pairs`] (one set of particles) and
//! [`add_cross`] (beads against membrane nodes) are the loops, written once.

use crate::neighbor::CrossList;
use glam::DVec3;

pub trait PairPotential {
    /// Beyond this distance U = 0 and the force vanishes.
    fn cutoff(&self) -> f64;
    /// U(r) for r < cutoff.
    fn energy(&self, r2: f64) -> f64;
    /// −(dU/dr)/r for r < cutoff: F_i = this · r_ij.
    fn force_over_r(&self, r2: f64) -> f64;
    /// (U, −(dU/dr)/r) together, sharing the work; the hot loops call this.
    #[inline]
    fn eval(&self, r2: f64) -> (f64, f64) {
        (self.energy(r2), self.force_over_r(r2))
    }
}

/// Adds the forces of `pairs` (each i ≠ j, within or beyond the cutoff) to `out`, skipping pairs
/// for which `excluded(i, j)` holds; returns the energy (0 unless `ENERGY`: a step needs the
/// forces only, and the energy's arithmetic then compiles away).
pub fn add_pairs<const ENERGY: bool, P: PairPotential>(
    pot: &P,
    pos: &[DVec3],
    pairs: &[[u32; 2]],
    excluded: impl Fn(usize, usize) -> bool,
    out: &mut [DVec3],
) -> f64 {
    let rc2 = pot.cutoff() * pot.cutoff();
    let mut e = 0.0;
    // The pairs run by run of one i (a sorted list has one run per i): r_i and the force on i
    // stay in registers over the run, the force loaded from and stored back to `out` at the
    // run's ends. The same additions in the same order as adding to `out[i]` pair by pair (no
    // pair of the run touches out[i], as j ≠ i), without a store-to-load chain through memory.
    let mut k = 0;
    while let Some(&[i, _]) = pairs.get(k) {
        let i = i as usize;
        let pi = pos[i];
        let mut f_run = out[i];
        for &[_, j] in pairs[k..].iter().take_while(|p| p[0] as usize == i) {
            k += 1;
            let j = j as usize;
            let rij = pi - pos[j];
            let r2 = rij.length_squared();
            if r2 >= rc2 || excluded(i, j) {
                continue;
            }
            let (u, f_over_r) = pot.eval(r2);
            let f = rij * f_over_r;
            f_run += f;
            out[j] -= f;
            if ENERGY {
                e += u;
            }
        }
        out[i] = f_run;
    }
    e
}

/// Adds the forces between each query point q and its listed targets: on the queries into
/// `out_q`, and the exact opposite into `out_t` when given; returns the energy (0 unless
/// `ENERGY`, as for [`add_pairs`]).
pub fn add_cross<const ENERGY: bool, P: PairPotential>(
    pot: &P,
    queries: &[DVec3],
    targets: &[DVec3],
    list: &CrossList,
    out_q: &mut [DVec3],
    mut out_t: Option<&mut [DVec3]>,
) -> f64 {
    let rc2 = pot.cutoff() * pot.cutoff();
    let mut e = 0.0;
    for (q, &pq) in queries.iter().enumerate() {
        let mut fq = DVec3::ZERO;
        // The energy of q's pairs, then of all: a short chain of additions per query instead of
        // one through every pair.
        let mut eq = 0.0;
        for &t in list.of(q) {
            let rij = pq - targets[t as usize];
            let r2 = rij.length_squared();
            if r2 >= rc2 {
                continue;
            }
            let (u, f_over_r) = pot.eval(r2);
            let f = rij * f_over_r;
            fq += f;
            if let Some(out_t) = out_t.as_deref_mut() {
                out_t[t as usize] -= f;
            }
            if ENERGY {
                eq += u;
            }
        }
        out_q[q] += fq;
        if ENERGY {
            e += eq;
        }
    }
    e
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::force::steric::Steric;
    use crate::force::testing::random_points;
    use crate::model::ForceParams;
    use crate::neighbor::brute_force_pairs;

    /// The run-by-run loop gives the bits of adding each pair to `out` in list order, for a
    /// sorted list and for one out of order (runs of one i split up, j < i), with exclusions.
    #[test]
    fn runs_give_the_bits_of_pair_by_pair() {
        let pot = Steric::new(&ForceParams::paper());
        let pos = random_points(11, 40, 0.9);
        let sorted = brute_force_pairs(&pos, 0.7);
        let mut shuffled = sorted.clone();
        let n = shuffled.len();
        for k in 0..n {
            shuffled.swap(k, (k * 7919 + 13) % n);
            if k % 5 == 0 {
                shuffled[k].swap(0, 1);
            }
        }
        let excluded = |i: usize, j: usize| (i + j).is_multiple_of(7);
        assert!(sorted.len() > 100);
        for pairs in [&sorted, &shuffled] {
            let rc2 = pot.sigma * pot.sigma;
            let mut want = vec![DVec3::ONE; pos.len()];
            let mut e_want = 0.0;
            for &[i, j] in pairs.iter() {
                let (i, j) = (i as usize, j as usize);
                let rij = pos[i] - pos[j];
                let r2 = rij.length_squared();
                if r2 >= rc2 || excluded(i, j) {
                    continue;
                }
                let (u, f) = pot.eval(r2);
                want[i] += rij * f;
                want[j] -= rij * f;
                e_want += u;
            }
            let mut got = vec![DVec3::ONE; pos.len()];
            let e = add_pairs::<true, _>(&pot, &pos, pairs, excluded, &mut got);
            let bits = crate::force::testing::force_bits;
            assert_eq!(bits(&got), bits(&want));
            assert_eq!(e.to_bits(), e_want.to_bits());
        }
    }
}
