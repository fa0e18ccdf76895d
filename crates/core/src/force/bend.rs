//! Mitochondrial bending at each interior bead i with chain neighbours j (before) and k (after):
//! U = K θ²/2, K = k_b,mito/(4 r_m), θ the angle between t1 = r_i − r_j and t2 = r_k − r_i
//! (docs/design.md "Forces"; paper Eq. 4 with its prefactor and the restoring sign).
//!
//! θ = atan2(|t1×t2|, t1·t2) is accurate at every angle. With s = |t1×t2|, d = t1·t2,
//! ∂θ/∂t1 = (d t1/|t1|² − t2)/s and symmetrically for t2; the factor θ/s = (θ/sinθ)/(|t1||t2|)
//! stays finite as θ → 0 (θ/sinθ → 1), so a straight chain has exactly zero force, never NaN.
//! At θ = π (a chain folded back on itself, reachable only through steric overlap) the gradient
//! direction is undefined; the force is set to zero there.
//!
//! [`add`] evaluates all triples side by side in SIMD lanes ([`Isa`], chosen at run time), with
//! θ from [`atan2_nonneg`] (basic operations only, within 2 ulp of libm's atan2) instead of a
//! libm call per triple. The lanes are element-wise, so every instruction set gives the bits of
//! the scalar formula, [`eval_one`]; the forces are then added to the beads in triple order.

pub use crate::force::membrane::Isa;
use crate::model::ForceParams;
use glam::DVec3;
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

/// Cephes' atan(x) = x + x·z·P(z)/Q(z), z = x², on |x| ≤ 0.66 (relative error ≈ 1e-16); the
/// coefficients as Cephes prints them (the nearest f64 is what counts).
#[allow(clippy::excessive_precision)]
const ATAN_P: [f64; 5] = [
    -8.750_608_600_031_904_122_785e-1,
    -1.615_753_718_733_365_076_637e1,
    -7.500_855_792_314_704_667_340e1,
    -1.228_866_684_490_136_173_410e2,
    -6.485_021_904_942_025_371_773e1,
];
/// Q(z) = z⁵ + Σ ATAN_Q[i] z^(4−i).
#[allow(clippy::excessive_precision)]
const ATAN_Q: [f64; 5] = [
    2.485_846_490_142_306_297_962e1,
    1.650_270_098_316_988_542_046e2,
    4.328_810_604_912_902_668_951e2,
    4.853_903_996_359_136_964_868e2,
    1.945_506_571_482_613_964_425e2,
];
/// π/2 − fl(π/2), the bits the constant misses.
const PI_2_LO: f64 = 6.123_233_995_736_766e-17;
/// tan(3π/8) = 1 + √2.
const TAN_3PI_8: f64 = 2.414_213_562_373_095;

/// atan2(s, d) ∈ [0, π] for s ≥ 0 (here a length, |t1×t2|), from basic operations only and
/// without branches (selects), so that it runs in SIMD lanes with the same bits on every
/// instruction set: Cephes' atan of x = s/|d| (reduced to |x| ≤ 0.66 through π/2 − atan(1/x) above
/// tan 3π/8 and π/4 + atan((x−1)/(x+1)) between, each argument one division of s and |d|), and
/// π − that for d < 0. Within 2 ulp of libm's
/// atan2 (a test checks it); NaN in gives NaN out.
#[inline(always)]
pub fn atan2_nonneg(s: f64, d: f64) -> f64 {
    // x = s/|d| picks the reduction; its argument r is one division of s and |d|.
    let ad = d.abs();
    let big = s > TAN_3PI_8 * ad;
    let small = s <= 0.66 * ad;
    let num = if big {
        -ad
    } else if small {
        s
    } else {
        s - ad
    };
    let den = if big {
        s
    } else if small {
        ad
    } else {
        s + ad
    };
    let (base, lo) = if big {
        (FRAC_PI_2, PI_2_LO)
    } else if small {
        (0.0, 0.0)
    } else {
        (FRAC_PI_4, 0.5 * PI_2_LO)
    };
    let r = num / den;
    let z = r * r;
    let [p0, p1, p2, p3, p4] = ATAN_P;
    let [q0, q1, q2, q3, q4] = ATAN_Q;
    let p = (((p0 * z + p1) * z + p2) * z + p3) * z + p4;
    let q = ((((z + q0) * z + q1) * z + q2) * z + q3) * z + q4;
    let a = base + (r * (z * p / q) + r + lo);
    // 0/0 (s = d = 0) is NaN above; atan2(0, ±0) is 0 (or π), which only a zero-length bond
    // reaches, and that has no force.
    let a = if s == 0.0 { 0.0 } else { a };
    if d < 0.0 {
        PI - a
    } else {
        a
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

/// Energy and forces (on j, i, k) of one triple: the formula the lanes of [`add`] compute
/// (branch-free, selects only).
#[inline(always)]
pub fn eval_one(kappa: f64, rj: DVec3, ri: DVec3, rk: DVec3) -> (f64, [DVec3; 3]) {
    let (u, fj, fk) = eval_tangents(kappa, ri - rj, rk - ri);
    (u, [fj, -fj - fk, fk])
}

/// Energy and the forces on j and k of one triple from its tangents t1 = r_i − r_j and
/// t2 = r_k − r_i (the force on i is −F_j − F_k).
#[inline(always)]
fn eval_tangents(kappa: f64, t1: DVec3, t2: DVec3) -> (f64, DVec3, DVec3) {
    let (l1, l2) = (t1.length(), t2.length());
    let s = t1.cross(t2).length();
    let d = t1.dot(t2);
    let theta = atan2_nonneg(s, d);
    let degenerate = l1 == 0.0 || l2 == 0.0;
    let energy = if degenerate {
        0.0
    } else {
        0.5 * kappa * theta * theta
    };
    let l12 = l1 * l2;
    // ∂U/∂t = K θ ∂θ/∂t = K (θ/sinθ)/(|t1||t2|) · (d t/|t|² − t_other), and
    // (θ/sinθ)/(|t1||t2|) = θ/s; below θ = 1e-4 its series (1 + θ²/6)/(|t1||t2|). No force for a
    // zero-length bond or a chain folded back onto itself (sin θ < 1e-12 at θ near π: the
    // direction is undefined).
    let tiny = theta < 1e-4;
    let c = if tiny {
        kappa * (1.0 + theta * theta / 6.0)
    } else {
        kappa * theta
    } / if tiny { l12 } else { s };
    let folded = s < 1e-12 * l12 && theta > 1.0;
    let du_dt1 = (t1 * (d / (l1 * l1)) - t2) * c;
    let du_dt2 = (t2 * (d / (l2 * l2)) - t1) * c;
    if degenerate || folded {
        (energy, DVec3::ZERO, DVec3::ZERO)
    } else {
        // t1 = r_i − r_j, t2 = r_k − r_i; F = −∂U/∂r.
        (energy, du_dt1, -du_dt2)
    }
}

/// Adds the bending forces of `triples` ([j, i, k]) to `out`; returns the energy.
pub fn add(p: &ForceParams, pos: &[DVec3], triples: &[[u32; 3]], out: &mut [DVec3]) -> f64 {
    add_with(
        p,
        pos,
        triples,
        out,
        &mut BendScratch::default(),
        Isa::detect(),
    )
}

/// Working arrays of [`add_with`]: per triple t1 and t2 (structure of arrays), then F_j, F_k
/// and U.
#[derive(Clone, Debug, Default)]
pub struct BendScratch {
    v: [Vec<f64>; 7],
}

/// [`add`] with the caller's scratch and instruction set.
#[allow(unsafe_code)]
pub fn add_with(
    p: &ForceParams,
    pos: &[DVec3],
    triples: &[[u32; 3]],
    out: &mut [DVec3],
    sc: &mut BendScratch,
    isa: Isa,
) -> f64 {
    let kappa = p.bend_constant();
    let n = triples.len();
    for v in &mut sc.v {
        v.clear();
        v.resize(n, 0.0);
    }
    {
        let [ax, ay, az, bx, by, bz, _] = &mut sc.v;
        for (t, &[j, i, k]) in triples.iter().enumerate() {
            let (rj, ri, rk) = (pos[j as usize], pos[i as usize], pos[k as usize]);
            let (t1, t2) = (ri - rj, rk - ri);
            (ax[t], ay[t], az[t]) = (t1.x, t1.y, t1.z);
            (bx[t], by[t], bz[t]) = (t2.x, t2.y, t2.z);
        }
    }
    match isa {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `Isa::Avx512` comes from `Isa::detect` on this CPU (or a test that checked
        // `Isa::available`).
        Isa::Avx512 => unsafe { lanes_avx512(kappa, &mut sc.v) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as above, for AVX2.
        Isa::Avx2 => unsafe { lanes_avx2(kappa, &mut sc.v) },
        _ => lanes(kappa, &mut sc.v),
    }
    let [fjx, fjy, fjz, fkx, fky, fkz, u] = &sc.v;
    let mut e = 0.0;
    for (t, &[j, i, k]) in triples.iter().enumerate() {
        let fj = DVec3::new(fjx[t], fjy[t], fjz[t]);
        let fk = DVec3::new(fkx[t], fky[t], fkz[t]);
        out[j as usize] += fj;
        out[i as usize] += -fj - fk;
        out[k as usize] += fk;
        e += u[t];
    }
    e
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn lanes_avx512(kappa: f64, v: &mut [Vec<f64>; 7]) {
    lanes(kappa, v)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn lanes_avx2(kappa: f64, v: &mut [Vec<f64>; 7]) {
    lanes(kappa, v)
}

/// (t1, t2) → (F_j, F_k, U) in place, triple by triple ([`eval_tangents`]).
#[inline(always)]
fn lanes(kappa: f64, v: &mut [Vec<f64>; 7]) {
    let [ax, ay, az, bx, by, bz, u] = v;
    let n = u.len();
    let (ax, ay, az) = (&mut ax[..n], &mut ay[..n], &mut az[..n]);
    let (bx, by, bz) = (&mut bx[..n], &mut by[..n], &mut bz[..n]);
    for t in 0..n {
        let t1 = DVec3::new(ax[t], ay[t], az[t]);
        let t2 = DVec3::new(bx[t], by[t], bz[t]);
        let (e, fj, fk) = eval_tangents(kappa, t1, t2);
        (ax[t], ay[t], az[t]) = (fj.x, fj.y, fj.z);
        (bx[t], by[t], bz[t]) = (fk.x, fk.y, fk.z);
        u[t] = e;
    }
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

    /// θ/sin θ, with its Taylor series near 0.
    #[inline]
    fn theta_over_sin(theta: f64, sin: f64) -> f64 {
        if theta < 1e-4 {
            1.0 + theta * theta / 6.0
        } else {
            theta / sin
        }
    }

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

    /// atan2_nonneg is within 2 ulp of libm's atan2 over every branch of its reduction, at
    /// both signs of d, down to tiny and up to huge ratios.
    #[test]
    fn atan2_nonneg_matches_libm() {
        let mut r = crate::rng::Stream::new(5, crate::rng::Purpose::Injection);
        let mut worst = 0.0f64;
        for i in 0..200_000 {
            let s = 10f64.powf(12.0 * r.uniform() - 6.0);
            let d = 10f64.powf(12.0 * r.uniform() - 6.0) * if i % 2 == 0 { 1.0 } else { -1.0 };
            let (mine, libm) = (atan2_nonneg(s, d), s.atan2(d));
            worst = worst.max((mine - libm).abs() / libm);
        }
        assert!(
            worst <= 2.0 * f64::EPSILON,
            "worst relative error {worst:e}"
        );
        assert_eq!(atan2_nonneg(0.0, 1.0), 0.0);
        assert_eq!(atan2_nonneg(0.0, -1.0), std::f64::consts::PI);
        assert_eq!(atan2_nonneg(1.0, 0.0), std::f64::consts::FRAC_PI_2);
        assert!(atan2_nonneg(f64::NAN, 1.0).is_nan());
    }

    /// Every instruction set gives the bits of the scalar formula, and the forces agree with
    /// libm's θ to 1e-13 relative, on random, nearly straight, right-angled and folded chains.
    #[test]
    fn lanes_give_the_scalar_bits_on_every_instruction_set() {
        let p = ForceParams::paper();
        let kappa = p.bend_constant();
        let mut pos = random_points(3, 60, 1.0);
        // Nearly straight, exactly straight, folded back, a zero-length bond.
        let line = |k: f64| DVec3::new(0.5 * k, 0.1, 0.2);
        pos.extend([line(0.0), line(1.0) + DVec3::splat(1e-7), line(2.0)]);
        pos.extend([line(0.0), line(1.0), line(2.0)]);
        pos.extend([line(0.0), line(1.0), line(0.0)]);
        pos.extend([line(0.0), line(0.0), line(1.0)]);
        let triples: Vec<[u32; 3]> = (0..pos.len() as u32 - 2)
            .map(|i| [i, i + 1, i + 2])
            .collect();
        let mut want = vec![DVec3::ZERO; pos.len()];
        let mut e_want = 0.0;
        for &[j, i, k] in &triples {
            let (u, f) = eval_one(kappa, pos[j as usize], pos[i as usize], pos[k as usize]);
            want[j as usize] += f[0];
            want[i as usize] += f[1];
            want[k as usize] += f[2];
            e_want += u;
        }
        for isa in Isa::available() {
            let mut got = vec![DVec3::ZERO; pos.len()];
            let e = add_with(
                &p,
                &pos,
                &triples,
                &mut got,
                &mut BendScratch::default(),
                isa,
            );
            let bits = crate::force::testing::force_bits;
            assert_eq!(bits(&got), bits(&want), "{isa:?}");
            assert_eq!(e.to_bits(), e_want.to_bits(), "{isa:?}");
        }
        // Against the atan2 of libm: the old formula.
        for &[j, i, k] in &triples {
            let (rj, ri, rk) = (pos[j as usize], pos[i as usize], pos[k as usize]);
            let (_, f) = eval_one(kappa, rj, ri, rk);
            let (t1, t2) = (ri - rj, rk - ri);
            let (l1, l2) = (t1.length(), t2.length());
            if l1 == 0.0 || l2 == 0.0 {
                assert!(f.iter().all(|v| *v == DVec3::ZERO));
                continue;
            }
            let (s, d) = (t1.cross(t2).length(), t1.dot(t2));
            let theta = s.atan2(d);
            let sin = s / (l1 * l2);
            if sin < 1e-12 && theta > 1.0 {
                assert!(f.iter().all(|v| *v == DVec3::ZERO));
                continue;
            }
            let c = kappa * theta_over_sin(theta, sin) / (l1 * l2);
            let fj = (t1 * (d / (l1 * l1)) - t2) * c;
            let fk = -((t2 * (d / (l2 * l2)) - t1) * c);
            let scale = fj.length().max(fk.length()).max(1e-300);
            assert!((f[0] - fj).length() <= 1e-13 * scale && (f[2] - fk).length() <= 1e-13 * scale);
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
