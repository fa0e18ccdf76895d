//! Mitochondrial spring between consecutive beads of a chain:
//! U = k_s,mito/2 · (|r_ij| − 2 r_m)² (docs/design.md "Forces"; paper Eq. 5).

use super::bond;
use crate::model::ForceParams;
use glam::DVec3;

/// Adds the spring forces of `bonds` to `out`; returns the energy.
pub fn add(p: &ForceParams, pos: &[DVec3], bonds: &[[u32; 2]], out: &mut [DVec3]) -> f64 {
    bond::add_uniform(p.k_s_mito, 2.0 * p.r_m, pos, bonds, out)
}

/// Energy of `bonds`.
pub fn energy(p: &ForceParams, pos: &[DVec3], bonds: &[[u32; 2]]) -> f64 {
    bonds
        .iter()
        .map(|&[a, b]| bond::energy(p.k_s_mito, 2.0 * p.r_m, pos[a as usize], pos[b as usize]))
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::force::testing::{assert_gradient, random_points};
    use proptest::prelude::*;

    proptest! {
        /// A random 6-bead chain: F = −∇U.
        #[test]
        fn force_is_minus_gradient(seed in 0u64..10_000) {
            let p = ForceParams::paper();
            let pos = random_points(seed, 6, 1.5);
            let bonds: Vec<[u32; 2]> = (0..5).map(|i| [i, i + 1]).collect();
            assert_gradient(&pos, |x| energy(&p, x, &bonds), |x| {
                let mut f = vec![DVec3::ZERO; x.len()];
                add(&p, x, &bonds, &mut f);
                f
            });
        }
    }
}
