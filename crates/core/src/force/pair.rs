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
    // The force on i is summed in a register over its run of pairs (i, ·), loaded from and
    // stored back to `out` at the run's ends: the same additions in the same order as adding to
    // `out[i]` pair by pair, without a store-to-load chain through memory.
    let mut run = usize::MAX;
    let mut f_run = DVec3::ZERO;
    for &[i, j] in pairs {
        let (i, j) = (i as usize, j as usize);
        let rij = pos[i] - pos[j];
        let r2 = rij.length_squared();
        if r2 >= rc2 || excluded(i, j) {
            continue;
        }
        let (u, f_over_r) = pot.eval(r2);
        let f = rij * f_over_r;
        if i != run {
            if run != usize::MAX {
                out[run] = f_run;
            }
            (run, f_run) = (i, out[i]);
        }
        f_run += f;
        out[j] -= f;
        if ENERGY {
            e += u;
        }
    }
    if run != usize::MAX {
        out[run] = f_run;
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
