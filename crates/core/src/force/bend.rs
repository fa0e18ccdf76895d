//! Mitochondrial bending at each interior bead i with chain neighbours j (before) and k (after):
//! U = K θ²/2, K = k_b,mito/(4 r_m), θ the angle between t1 = r_i − r_j and t2 = r_k − r_i
//! (docs/design.md "Forces"; paper Eq. 4 with its prefactor and the restoring sign).
//!
//! θ = atan2(|t1×t2|, t1·t2) is accurate at every angle. With s = |t1×t2|, d = t1·t2,
//! ∂θ/∂t1 = (d t1/|t1|² − t2)/s and symmetrically for t2; the factor θ/s = (θ/sinθ)/(|t1||t2|)
//! stays finite as θ → 0 (θ/sinθ → 1), so a straight chain has exactly zero force, never NaN.
//! At θ = π (a chain folded back on itself, reachable only through steric overlap) the gradient
//! direction is undefined; the force is set to zero there.

use crate::model::ForceParams;
use glam::DVec3;

/// θ/sin θ, with its Taylor series near 0.
#[inline]
fn theta_over_sin(theta: f64, sin: f64) -> f64 {
    if theta < 1e-4 {
        1.0 + theta * theta / 6.0
    } else {
        theta / sin
    }
}

/// Bending angle of one triple.
#[inline]
pub fn angle(rj: DVec3, ri: DVec3, rk: DVec3) -> f64 {
    let (t1, t2) = (ri - rj, rk - ri);
    t1.cross(t2).length().atan2(t1.dot(t2))
}

/// Energy of one triple (j, i, k).
#[inline]
pub fn energy_one(kappa: f64, rj: DVec3, ri: DVec3, rk: DVec3) -> f64 {
    let th = angle(rj, ri, rk);
    0.5 * kappa * th * th
}

/// Energy and forces (on j, i, k) of one triple, sharing one atan2.
#[inline]
pub fn eval_one(kappa: f64, rj: DVec3, ri: DVec3, rk: DVec3) -> (f64, [DVec3; 3]) {
    let (t1, t2) = (ri - rj, rk - ri);
    let (l1, l2) = (t1.length(), t2.length());
    if l1 == 0.0 || l2 == 0.0 {
        return (0.0, [DVec3::ZERO; 3]);
    }
    let s = t1.cross(t2).length();
    let d = t1.dot(t2);
    let theta = s.atan2(d);
    let energy = 0.5 * kappa * theta * theta;
    let sin = s / (l1 * l2);
    if sin < 1e-12 && theta > 1.0 {
        return (energy, [DVec3::ZERO; 3]);
    }
    // ∂U/∂t = K θ ∂θ/∂t = K (θ/sinθ)/(|t1||t2|) · (d t/|t|² − t_other).
    let c = kappa * theta_over_sin(theta, sin) / (l1 * l2);
    let du_dt1 = (t1 * (d / (l1 * l1)) - t2) * c;
    let du_dt2 = (t2 * (d / (l2 * l2)) - t1) * c;
    // t1 = r_i − r_j, t2 = r_k − r_i; F = −∂U/∂r.
    let fj = du_dt1;
    let fk = -du_dt2;
    let fi = -du_dt1 + du_dt2;
    (energy, [fj, fi, fk])
}

/// Adds the bending forces of `triples` ([j, i, k]) to `out`; returns the energy.
pub fn add(p: &ForceParams, pos: &[DVec3], triples: &[[u32; 3]], out: &mut [DVec3]) -> f64 {
    let kappa = p.bend_constant();
    let mut e = 0.0;
    for &[j, i, k] in triples {
        let (j, i, k) = (j as usize, i as usize, k as usize);
        let (u, [fj, fi, fk]) = eval_one(kappa, pos[j], pos[i], pos[k]);
        out[j] += fj;
        out[i] += fi;
        out[k] += fk;
        e += u;
    }
    e
}

pub fn energy(p: &ForceParams, pos: &[DVec3], triples: &[[u32; 3]]) -> f64 {
    let kappa = p.bend_constant();
    triples
        .iter()
        .map(|&[j, i, k]| energy_one(kappa, pos[j as usize], pos[i as usize], pos[k as usize]))
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::force::testing::{assert_gradient, random_points};
    use proptest::prelude::*;

    proptest! {
        /// Random 5-bead chains (angles anywhere in (0, π)): F = −∇U.
        #[test]
        fn force_is_minus_gradient(seed in 0u64..10_000) {
            let p = ForceParams::paper();
            let pos = random_points(seed, 5, 1.0);
            let triples: Vec<[u32; 3]> = (0..3).map(|i| [i, i + 1, i + 2]).collect();
            assert_gradient(&pos, |x| energy(&p, x, &triples), |x| {
                let mut f = vec![DVec3::ZERO; x.len()];
                add(&p, x, &triples, &mut f);
                f
            });
        }

        /// Nearly straight chains (θ ~ 1e-3): still the exact gradient.
        #[test]
        fn gradient_near_straight(seed in 0u64..1000) {
            let p = ForceParams::paper();
            let noise = random_points(seed, 3, 1e-3);
            let pos: Vec<DVec3> = (0..3).map(|i| DVec3::new(0.5 * i as f64, 0.0, 0.0) + noise[i]).collect();
            assert_gradient(&pos, |x| energy(&p, x, &[[0, 1, 2]]), |x| {
                let mut f = vec![DVec3::ZERO; 3];
                add(&p, x, &[[0, 1, 2]], &mut f);
                f
            });
        }
    }

    #[test]
    fn straight_chain_has_exactly_zero_force() {
        let p = ForceParams::paper();
        let pos: Vec<DVec3> = (0..5)
            .map(|i| DVec3::new(0.5 * i as f64, 0.3, -0.2))
            .collect();
        let triples: Vec<[u32; 3]> = (0..3).map(|i| [i, i + 1, i + 2]).collect();
        let mut f = vec![DVec3::ZERO; 5];
        let e = add(&p, &pos, &triples, &mut f);
        assert_eq!(e, 0.0);
        assert!(f.iter().all(|v| *v == DVec3::ZERO), "{f:?}");
    }

    #[test]
    fn right_angle_energy() {
        let p = ForceParams::paper();
        let e = energy_one(
            p.bend_constant(),
            DVec3::ZERO,
            DVec3::X,
            DVec3::new(1.0, 1.0, 0.0),
        );
        let th = std::f64::consts::FRAC_PI_2;
        assert!((e - 0.5 * p.bend_constant() * th * th).abs() < 1e-15);
    }
}
