//! The anchor of a docked (stationary) mitochondrion: each of its beads is held by a harmonic
//! tether to its anchor point, U = k_t/2 · |r_i − a_i|² (docs/biology.md "Stationary
//! mitochondria"; not in the paper). The anchor a_i is where the bead was when its mitochondrion
//! docked ([`crate::state::Mitochondria::anchor`]).

use glam::DVec3;

/// Adds the tether forces F_i = −k_t (r_i − a_i) of the `tethered` beads to `out`; returns the
/// energy.
pub fn add(k: f64, pos: &[DVec3], anchor: &[DVec3], tethered: &[u32], out: &mut [DVec3]) -> f64 {
    let mut e = 0.0;
    for &i in tethered {
        let i = i as usize;
        let d = pos[i] - anchor[i];
        e += 0.5 * k * d.length_squared();
        out[i] += d * -k;
    }
    e
}

/// Energy of the `tethered` beads' tethers.
pub fn energy(k: f64, pos: &[DVec3], anchor: &[DVec3], tethered: &[u32]) -> f64 {
    tethered
        .iter()
        .map(|&i| 0.5 * k * (pos[i as usize] - anchor[i as usize]).length_squared())
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::force::testing::{assert_gradient, random_points};
    use proptest::prelude::*;

    proptest! {
        /// Random beads, anchors and a random subset tethered: F = −∇U, and the untethered
        /// beads feel nothing.
        #[test]
        fn force_is_minus_gradient(seed in 0u64..10_000, k in 0.1f64..500.0) {
            let pos = random_points(seed, 8, 1.5);
            let anchor = random_points(seed + 1, 8, 1.5);
            let tethered: Vec<u32> = (0..8).filter(|i| (seed >> i) & 1 == 1).collect();
            assert_gradient(&pos, |x| energy(k, x, &anchor, &tethered), |x| {
                let mut f = vec![DVec3::ZERO; x.len()];
                add(k, x, &anchor, &tethered, &mut f);
                f
            });
            let mut f = vec![DVec3::ZERO; 8];
            let e = add(k, &pos, &anchor, &tethered, &mut f);
            prop_assert_eq!(e, energy(k, &pos, &anchor, &tethered));
            for i in (0..8).filter(|i| !tethered.contains(i)) {
                prop_assert_eq!(f[i as usize], DVec3::ZERO);
            }
        }
    }

    /// A bead 0.3 from its anchor along y with k_t = 100: U = 4.5, F = (0, −30, 0).
    #[test]
    fn known_values() {
        let pos = [DVec3::new(1.0, 0.3, 0.0)];
        let anchor = [DVec3::new(1.0, 0.0, 0.0)];
        let mut f = [DVec3::ZERO];
        let e = add(100.0, &pos, &anchor, &[0], &mut f);
        assert!((e - 4.5).abs() < 1e-12, "{e}");
        assert!(
            (f[0] - DVec3::new(0.0, -30.0, 0.0)).length() < 1e-12,
            "{:?}",
            f[0]
        );
    }
}
