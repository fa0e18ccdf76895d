//! WCA repulsion between a bead and a membrane node (paper Eq. 7, docs/design.md "Forces"):
//! U = 4φ0[(σ/r)¹² − (σ/r)⁶] + φ0 for r < 2^(1/6) σ, σ = r_m; the node feels the exact opposite
//! of the force on the bead.

use super::pair::PairPotential;
use crate::model::ForceParams;

#[derive(Clone, Copy, Debug)]
pub struct Wca {
    pub phi0: f64,
    pub sigma2: f64,
    pub cutoff: f64,
}

impl Wca {
    pub fn new(p: &ForceParams) -> Self {
        Self {
            phi0: p.phi0,
            sigma2: p.r_m * p.r_m,
            cutoff: p.wca_cutoff(),
        }
    }
}

impl PairPotential for Wca {
    fn cutoff(&self) -> f64 {
        self.cutoff
    }
    #[inline]
    fn energy(&self, r2: f64) -> f64 {
        let s6 = (self.sigma2 / r2).powi(3);
        4.0 * self.phi0 * (s6 * s6 - s6) + self.phi0
    }
    /// −(dU/dr)/r = 24φ0 [2(σ/r)¹² − (σ/r)⁶] / r².
    #[inline]
    fn force_over_r(&self, r2: f64) -> f64 {
        let s6 = (self.sigma2 / r2).powi(3);
        24.0 * self.phi0 * (2.0 * s6 * s6 - s6) / r2
    }
    #[inline]
    fn eval(&self, r2: f64) -> (f64, f64) {
        // One division per pair: it dominates the cost of this loop.
        let inv_r2 = 1.0 / r2;
        let s2 = self.sigma2 * inv_r2;
        let s6 = s2 * s2 * s2;
        let e = 4.0 * self.phi0 * (s6 * s6 - s6) + self.phi0;
        (e, 24.0 * self.phi0 * (2.0 * s6 * s6 - s6) * inv_r2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::force::pair::add_cross;
    use crate::force::testing::{assert_gradient, numeric_forces, random_points};
    use crate::neighbor::brute_force_cross;
    use glam::DVec3;
    use proptest::prelude::*;

    fn energy(pot: &Wca, beads: &[DVec3], nodes: &[DVec3]) -> f64 {
        let rc2 = pot.cutoff * pot.cutoff;
        let mut e = 0.0;
        for b in beads {
            for n in nodes {
                let r2 = b.distance_squared(*n);
                if r2 < rc2 {
                    e += pot.energy(r2);
                }
            }
        }
        e
    }

    proptest! {
        /// Beads among nodes at distances 0.9σ..cutoff: gradient on beads and on nodes.
        #[test]
        fn force_is_minus_gradient_on_beads_and_nodes(seed in 0u64..10_000) {
            let pot = Wca::new(&ForceParams::paper());
            let beads = random_points(seed, 3, 0.6);
            // Keep nodes at r ≥ 0.9σ from every bead so the energy scale stays O(1).
            // Central differences are not accurate across the cutoff, where U'' jumps: keep
            // nodes 1e-4 away from it (h = 1e-6).
            let nodes: Vec<DVec3> = random_points(seed + 7, 12, 0.9)
                .into_iter()
                .filter(|n| beads.iter().all(|b| b.distance(*n) > 0.9 * 0.25))
                .filter(|n| beads.iter().all(|b| (b.distance(*n) - pot.cutoff).abs() > 1e-4))
                .collect();
            let list = brute_force_cross(&beads, &nodes, 1.0);
            assert_gradient(&beads, |x| energy(&pot, x, &nodes), |x| {
                let mut f = vec![DVec3::ZERO; x.len()];
                add_cross(&pot, x, &nodes, &list, &mut f, None);
                f
            });
            let mut fb = vec![DVec3::ZERO; beads.len()];
            let mut fn_ = vec![DVec3::ZERO; nodes.len()];
            add_cross(&pot, &beads, &nodes, &list, &mut fb, Some(&mut fn_));
            let numeric = numeric_forces(&nodes, 1e-6, |x| energy(&pot, &beads, x));
            let scale = fn_.iter().map(|f| f.abs().max_element()).fold(1e-3, f64::max);
            for (a, n) in fn_.iter().zip(&numeric) {
                prop_assert!((*a - *n).abs().max_element() <= 1e-6 * scale);
            }
            // Newton's third law: the reaction on the nodes is exactly opposite.
            let total: DVec3 = fb.iter().chain(&fn_).sum();
            prop_assert!(total.abs().max_element() <= 1e-12 * scale);
        }
    }

    #[test]
    fn continuous_at_the_cutoff() {
        let pot = Wca::new(&ForceParams::paper());
        let rc2 = pot.cutoff * pot.cutoff;
        assert!(pot.energy(rc2).abs() < 1e-15);
        assert!(pot.force_over_r(rc2).abs() < 1e-12);
    }
}
