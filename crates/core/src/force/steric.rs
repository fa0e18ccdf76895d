//! Steric repulsion between beads that are not consecutive in one chain:
//! U = k_M/2 · (|r_ij| − 2 r_m)² for |r_ij| < 2 r_m, else 0 (paper Eq. 6).

use super::pair::PairPotential;
use crate::model::ForceParams;

#[derive(Clone, Copy, Debug)]
pub struct Steric {
    pub k: f64,
    pub sigma: f64,
}

impl Steric {
    pub fn new(p: &ForceParams) -> Self {
        Self {
            k: p.k_m,
            sigma: 2.0 * p.r_m,
        }
    }
}

impl PairPotential for Steric {
    fn cutoff(&self) -> f64 {
        self.sigma
    }
    #[inline]
    fn energy(&self, r2: f64) -> f64 {
        let d = r2.sqrt() - self.sigma;
        0.5 * self.k * d * d
    }
    /// −(dU/dr)/r = k (σ − r)/r; at r = 0 the direction is undefined and the force is zero.
    #[inline]
    fn force_over_r(&self, r2: f64) -> f64 {
        let r = r2.sqrt();
        if r == 0.0 {
            0.0
        } else {
            self.k * (self.sigma - r) / r
        }
    }
    #[inline]
    fn eval(&self, r2: f64) -> (f64, f64) {
        let r = r2.sqrt();
        let d = self.sigma - r;
        let f = if r == 0.0 { 0.0 } else { self.k * d / r };
        (0.5 * self.k * d * d, f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::force::pair::add_pairs;
    use crate::force::testing::{assert_gradient, random_points};
    use crate::neighbor::brute_force_pairs;
    use glam::DVec3;
    use proptest::prelude::*;

    fn energy(pot: &Steric, pos: &[DVec3], excluded: &dyn Fn(usize, usize) -> bool) -> f64 {
        let mut e = 0.0;
        for i in 0..pos.len() {
            for j in i + 1..pos.len() {
                let r2 = pos[i].distance_squared(pos[j]);
                if r2 < pot.sigma * pot.sigma && !excluded(i, j) {
                    e += pot.energy(r2);
                }
            }
        }
        e
    }

    proptest! {
        /// Random overlapping clusters, with consecutive beads (i, i+1) excluded.
        #[test]
        fn force_is_minus_gradient(seed in 0u64..10_000) {
            let pot = Steric::new(&ForceParams::paper());
            let pos = random_points(seed, 8, 0.8);
            // Central differences are not accurate across the contact distance, where U'' jumps.
            for i in 0..pos.len() {
                for j in i + 1..pos.len() {
                    prop_assume!((pos[i].distance(pos[j]) - pot.sigma).abs() > 1e-4);
                }
            }
            let excl = |i: usize, j: usize| j == i + 1;
            let pairs = brute_force_pairs(&pos, 10.0);
            assert_gradient(&pos, |x| energy(&pot, x, &excl), |x| {
                let mut f = vec![DVec3::ZERO; x.len()];
                add_pairs::<true, _>(&pot, x, &pairs, excl, &mut f);
                f
            });
        }
    }

    #[test]
    fn newtons_third_law_and_contact_value() {
        let pot = Steric::new(&ForceParams::paper());
        let pos = vec![DVec3::ZERO, DVec3::new(0.4, 0.0, 0.0)];
        let mut f = vec![DVec3::ZERO; 2];
        let e = add_pairs::<true, _>(&pot, &pos, &[[0, 1]], |_, _| false, &mut f);
        assert!((e - 0.5 * 40.0 * 0.01).abs() < 1e-12);
        assert!((f[0].x + 40.0 * 0.1).abs() < 1e-12 && f[0] + f[1] == DVec3::ZERO);
    }
}
