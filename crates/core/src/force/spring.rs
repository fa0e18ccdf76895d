//! Mitochondrial spring between consecutive beads of a chain:
//! U = k_s,mito/2 · (|r_ij| − 2 r_m)² (docs/design.md "Forces"; paper Eq. 5).

use super::bond;
use crate::model::ForceParams;
use glam::DVec3;

/// Adds the spring forces of `bonds` to `out`; returns the energy.
pub fn add(p: &ForceParams, pos: &[DVec3], bonds: &[[u32; 2]], out: &mut [DVec3]) -> f64 {
    bond::add_uniform(p.k_s_mito, 2.0 * p.r_m, pos, bonds, out)
}

/// [`add`]'s forces without the energy (a step needs the forces alone), the same bits. Along a
/// chain bond [a, b] is followed by [b, c]: the force on b is summed on from the value the bond
/// before stored, kept in a register, instead of loaded back from `out` (a chain of stores and
/// loads through the whole chain).
pub fn add_forces(p: &ForceParams, pos: &[DVec3], bonds: &[[u32; 2]], out: &mut [DVec3]) {
    let (k, rest) = (p.k_s_mito, 2.0 * p.r_m);
    // `last` is the second bead of the last bond that moved a bead, `at_last` its force (out's
    // value), or no bead.
    let mut last = usize::MAX;
    let mut at_last = DVec3::ZERO;
    for &[a, b] in bonds {
        let (a, b) = (a as usize, b as usize);
        let rij = pos[a] - pos[b];
        let r = rij.length();
        let d = r - rest;
        // `bond::add_uniform`'s force; no force for coincident (or NaN) points.
        if r > 0.0 {
            let f = rij * (-k * d / r);
            let on_a = if a == last { at_last } else { out[a] } + f;
            out[a] = on_a;
            let on_b = out[b] - f;
            out[b] = on_b;
            (last, at_last) = (b, on_b);
        }
    }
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

    /// The forces without the energy: the bits of [`add`], on chains (a bond's second bead the
    /// next one's first), chains in any order, a zero-length bond and a bond repeated.
    #[test]
    fn forces_alone_have_the_bits_of_add() {
        let p = ForceParams::paper();
        let mut pos = random_points(4, 40, 1.5);
        pos[7] = pos[6];
        let mut bonds: Vec<[u32; 2]> = (0..39).filter(|i| i % 9 != 8).map(|i| [i, i + 1]).collect();
        bonds.extend([[30, 2], [2, 30], [5, 5], [12, 3], [3, 20]]);
        bonds.swap(3, 17);
        let mut want = vec![DVec3::ZERO; pos.len()];
        add(&p, &pos, &bonds, &mut want);
        let mut got = vec![DVec3::ZERO; pos.len()];
        add_forces(&p, &pos, &bonds, &mut got);
        let bits = crate::force::testing::force_bits;
        assert_eq!(bits(&got), bits(&want));
    }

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
