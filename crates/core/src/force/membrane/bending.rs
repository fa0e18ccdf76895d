//! Membrane bending (Module 3), one term per interior edge ("hinge"):
//!
//! E_e = k_b · w_e · (1 − cos(φ_e − φ0_e)),
//!
//! with, for edge i–j shared by triangles (i, j, k) and (j, i, l) (both oriented like the mesh),
//! n1 = (r_j − r_i)×(r_k − r_i), n2 = (r_i − r_j)×(r_l − r_j), e = r_j − r_i, ê = e/|e|, and
//! φ = atan2((n1×n2)·ê, n1·n2) (exactly [`crate::mesh::dihedral`]). w_e = 2|e|²/(A1 + A2) is the
//! constant weight held by the hinge (evaluated once on the rest mesh), φ0_e its rest angle.
//!
//! The force on node q ∈ {i, j, k, l} is F_q = −k_b w_e sin(φ − φ0) ∂φ/∂r_q with the exact
//! dihedral gradient (Bridson, Marino & Fedkiw 2003, written out for this sign convention, where
//! φ grows when the two wings fold *away* from the normals, i.e. φ > 0 for a convex fold of an
//! outward-oriented surface):
//!
//! ```text
//! ∂φ/∂r_k = −|e| n1/|n1|²
//! ∂φ/∂r_l = −|e| n2/|n2|²
//! ∂φ/∂r_i = ((r_j − r_k)·ê) n1/|n1|² + ((r_j − r_l)·ê) n2/|n2|²
//! ∂φ/∂r_j = ((r_k − r_i)·ê) n1/|n1|² + ((r_l − r_i)·ê) n2/|n2|²
//! ```
//!
//! (derivation: moving k by δ along n̂1 turns n1 by +δ/h_k about ê, h_k = |n1|/|e| the height of k
//! over the edge, which decreases φ, the angle from n1 to n2 about ê; likewise for l; the i, j terms
//! split each wing's term according to where the wing vertex projects onto the edge, which makes
//! Σ_q ∂φ/∂r_q = 0 and Σ_q r_q × ∂φ/∂r_q = 0.) The finite-difference tests below check every sign.
//!
//! sin(φ − φ0) and cos(φ − φ0) are evaluated from sin φ = (n1×n2)·ê/(|n1||n2|),
//! cos φ = n1·n2/(|n1||n2|) and precomputed (cos φ0, sin φ0), so no trigonometric call is needed in
//! the force loop; 1 − cos δ is evaluated as sin²δ/(1 + cos δ) when cos δ > 0 (no cancellation for
//! small angles). A degenerate hinge (zero-length edge or zero-area wing) gives zero force and
//! energy.

use crate::mesh::{dihedral, Hinge};
use glam::DVec3;

/// 1 − cos δ from (sin δ, cos δ) without cancellation near δ = 0: sin²δ/(1 + cos δ) for cos δ > 0,
/// else 1 − cos δ.
#[inline]
pub fn one_minus_cos(sin_d: f64, cos_d: f64) -> f64 {
    // Both branches computed, then selected: a branch-free form that vectorises in the lane
    // kernels of the column path (same bits as an if/else).
    let small = sin_d * sin_d / (1.0 + cos_d);
    let large = 1.0 - cos_d;
    if cos_d > 0.0 {
        small
    } else {
        large
    }
}

/// Energy of one hinge, E = k_b · w · (1 − cos(φ − φ0)), φ = [`dihedral`]`(r_i, r_j, r_k, r_l)`.
/// This is the reference definition (through `atan2`); 1 − cos x is evaluated as 2 sin²(x/2).
pub fn hinge_energy(
    k_b: f64,
    weight: f64,
    phi0: f64,
    ri: DVec3,
    rj: DVec3,
    rk: DVec3,
    rl: DVec3,
) -> f64 {
    let phi = dihedral(ri, rj, rk, rl);
    if !phi.is_finite() {
        return 0.0;
    }
    let s = (0.5 * (phi - phi0)).sin();
    k_b * weight * 2.0 * s * s
}

/// The scalars every hinge quantity is built from: n1, n2, (sin φ, cos φ), |e|/|n1|², |e|/|n2|²
/// and the edge fractions α_k = ((r_k − r_i)·e)/|e|², α_l = ((r_l − r_i)·e)/|e|². Two square roots
/// and two divisions. Computed without an early return (a degenerate hinge, |e| = 0 or a wing of
/// zero area, gives NaNs and `degenerate = true`), so that a caller can select instead of branch.
#[inline(always)]
fn hinge_geometry(ri: DVec3, rj: DVec3, rk: DVec3, rl: DVec3) -> HingeGeometry {
    let e = rj - ri;
    let n1 = e.cross(rk - ri);
    let n2 = (ri - rj).cross(rl - rj);
    let e2 = e.dot(e);
    let n1sq = n1.dot(n1);
    let n2sq = n2.dot(n2);
    let p = n1sq * n2sq;
    let elen = e2.sqrt();
    // |n1||n2|, then one division for the three reciprocals (a packed division costs as much
    // as a dozen multiplications, and the hinges are most of the membrane's arithmetic).
    let n1n2 = p.sqrt();
    let r = 1.0 / (elen * n1n2); // 1/(|e||n1||n2|)
    let inv_n1n2 = r * elen;
    let inv_elen = r * n1n2;
    let inv_e2 = inv_elen * inv_elen;
    let inv_p = inv_n1n2 * inv_n1n2;
    // sin φ = (n1×n2)·ê/(|n1||n2|), cos φ = n1·n2/(|n1||n2|).
    let sin_phi = n1.cross(n2).dot(e) * r;
    let cos_phi = n1.dot(n2) * inv_n1n2;
    let ck = elen * n2sq * inv_p; // |e|/|n1|²
    let cl = elen * n1sq * inv_p; // |e|/|n2|²
    let ak = (rk - ri).dot(e) * inv_e2;
    let al = (rl - ri).dot(e) * inv_e2;
    HingeGeometry {
        degenerate: e2 == 0.0 || p == 0.0,
        n1,
        n2,
        sin_phi,
        cos_phi,
        ck,
        cl,
        ak,
        al,
    }
}

/// See [`hinge_geometry`].
struct HingeGeometry {
    degenerate: bool,
    n1: DVec3,
    n2: DVec3,
    sin_phi: f64,
    cos_phi: f64,
    ck: f64,
    cl: f64,
    ak: f64,
    al: f64,
}

/// Exact gradient ∂φ/∂r_q of the dihedral φ of [`dihedral`] for q = i, j, k, l (formulas in the
/// module doc, evaluated as g_k = −|e| n1/|n1|², g_l = −|e| n2/|n2|², g_j = −(α_k g_k + α_l g_l),
/// g_i = −(g_k + g_l + g_j), α_k = ((r_k − r_i)·e)/|e|², α_l = ((r_l − r_i)·e)/|e|², which is the
/// same: ((r_k − r_i)·ê) n1/|n1|² = α_k |e| n1/|n1|²), together with (sin φ, cos φ). `None` for a
/// degenerate hinge (|e| = 0 or a wing of zero area).
#[inline]
pub fn dihedral_gradient(
    ri: DVec3,
    rj: DVec3,
    rk: DVec3,
    rl: DVec3,
) -> Option<([DVec3; 4], f64, f64)> {
    let HingeGeometry {
        degenerate,
        n1,
        n2,
        sin_phi,
        cos_phi,
        ck,
        cl,
        ak,
        al,
    } = hinge_geometry(ri, rj, rk, rl);
    if degenerate {
        return None;
    }
    let gk = n1 * -ck;
    let gl = n2 * -cl;
    let gj = -(gk * ak + gl * al);
    let gi = -(gk + gl + gj);
    Some(([gi, gj, gk, gl], sin_phi, cos_phi))
}

/// Forces on (i, j, k, l) of one hinge and its energy, given c = k_b·w and the precomputed
/// (cos φ0, sin φ0): F_q = −c sin(φ − φ0) ∂φ/∂r_q, E = c (1 − cos(φ − φ0)). The fast path used by
/// the membrane evaluator (F_i = −(F_j + F_k + F_l), so the hinge's net force is zero to rounding).
/// Zero for a degenerate hinge.
#[inline(always)]
pub fn hinge_forces_energy(
    c: f64,
    cos_phi0: f64,
    sin_phi0: f64,
    ri: DVec3,
    rj: DVec3,
    rk: DVec3,
    rl: DVec3,
) -> ([DVec3; 4], f64) {
    // Branch-free: the degenerate case computes NaNs that the final select discards (the lane
    // kernel of the column path spells the same operations out per component).
    let HingeGeometry {
        degenerate,
        n1,
        n2,
        sin_phi: s,
        cos_phi: co,
        ck,
        cl,
        ak,
        al,
    } = hinge_geometry(ri, rj, rk, rl);
    let sin_d = s * cos_phi0 - co * sin_phi0;
    let cos_d = co * cos_phi0 + s * sin_phi0;
    let a = c * sin_d;
    let fk = n1 * (a * ck);
    let fl = n2 * (a * cl);
    let fj = -(fk * ak + fl * al);
    let fi = -(fk + fl + fj);
    let energy = c * one_minus_cos(sin_d, cos_d);
    if degenerate {
        ([DVec3::ZERO; 4], 0.0)
    } else {
        ([fi, fj, fk, fl], energy)
    }
}

/// Forces of one hinge on its four nodes (i, j, k, l): F_q = −k_b w sin(φ − φ0) ∂φ/∂r_q.
pub fn hinge_forces(k_b: f64, h: &Hinge, pos: &[DVec3]) -> [DVec3; 4] {
    let p = |n: u32| pos[n as usize];
    hinge_forces_energy(
        k_b * h.weight,
        h.phi0.cos(),
        h.phi0.sin(),
        p(h.i),
        p(h.j),
        p(h.k),
        p(h.l),
    )
    .0
}

/// Total bending energy Σ_e E_e (reference definition, see [`hinge_energy`]).
pub fn energy(k_b: f64, hinges: &[Hinge], pos: &[DVec3]) -> f64 {
    let p = |n: u32| pos[n as usize];
    hinges
        .iter()
        .map(|h| hinge_energy(k_b, h.weight, h.phi0, p(h.i), p(h.j), p(h.k), p(h.l)))
        .sum()
}

/// Adds the bending forces of all `hinges` to `out` (serial, simple scatter; the fast,
/// thread-count-independent path is [`crate::force::membrane::MembraneEvaluator`]); returns the
/// energy.
pub fn add_forces(k_b: f64, hinges: &[Hinge], pos: &[DVec3], out: &mut [DVec3]) -> f64 {
    let mut total = 0.0;
    for h in hinges {
        let p = |n: u32| pos[n as usize];
        let (f, e) = hinge_forces_energy(
            k_b * h.weight,
            h.phi0.cos(),
            h.phi0.sin(),
            p(h.i),
            p(h.j),
            p(h.k),
            p(h.l),
        );
        for (slot, n) in [h.i, h.j, h.k, h.l].into_iter().enumerate() {
            out[n as usize] += f[slot];
        }
        total += e;
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::force::membrane::test_meshes::perturbed_cylinder;
    use crate::force::testing::{assert_gradient, random_points};
    use proptest::prelude::*;

    fn single_hinge(seed: u64) -> Vec<DVec3> {
        // A random quad around a flat-ish hinge: i, j on the x axis, k above (+y), l below (−y).
        let d = random_points(seed, 4, 0.6);
        vec![
            DVec3::new(0.0, 0.0, 0.0) + d[0],
            DVec3::new(1.0, 0.0, 0.0) + d[1],
            DVec3::new(0.5, 1.0, 0.0) + d[2],
            DVec3::new(0.5, -1.0, 0.0) + d[3],
        ]
    }

    #[test]
    fn gradient_signs_on_a_simple_fold() {
        // Lifting k along n1 (+z for this quad) decreases φ: ∂φ/∂r_k = −|e| n1/|n1|².
        let (i, j, k, l) = (
            DVec3::ZERO,
            DVec3::X,
            DVec3::new(0.5, 1.0, 0.0),
            DVec3::new(0.5, -1.0, 0.0),
        );
        let (g, s, c) = dihedral_gradient(i, j, k, l).unwrap();
        assert!(s.abs() < 1e-15 && (c - 1.0).abs() < 1e-15);
        assert!((g[2] - DVec3::new(0.0, 0.0, -1.0)).length() < 1e-15);
        assert!((g[3] - DVec3::new(0.0, 0.0, -1.0)).length() < 1e-15);
        assert!((g[0] - DVec3::new(0.0, 0.0, 1.0)).length() < 1e-15);
        assert!((g[1] - DVec3::new(0.0, 0.0, 1.0)).length() < 1e-15);
        let h = 1e-7;
        let up = dihedral(i, j, k + DVec3::Z * h, l);
        assert!((up / h + 1.0).abs() < 1e-6, "{}", up / h);
    }

    proptest! {
        #[test]
        fn dihedral_gradient_matches_finite_differences(seed in 0u64..100_000) {
            let pos = single_hinge(seed);
            assert_gradient(
                &pos,
                |p| -dihedral(p[0], p[1], p[2], p[3]),
                |p| {
                    let g = dihedral_gradient(p[0], p[1], p[2], p[3]).unwrap().0;
                    g.to_vec()
                },
            );
        }

        #[test]
        fn hinge_force_is_minus_gradient(
            seed in 0u64..100_000, phi0 in -2.5f64..2.5, w in 0.1f64..5.0
        ) {
            let pos = single_hinge(seed);
            let h = Hinge { i: 0, j: 1, k: 2, l: 3, weight: w, phi0 };
            assert_gradient(
                &pos,
                |p| hinge_energy(1.0, w, phi0, p[0], p[1], p[2], p[3]),
                |p| hinge_forces(1.0, &h, p).to_vec(),
            );
        }

        #[test]
        fn total_bending_force_is_minus_gradient_on_a_perturbed_cylinder(
            seed in 0u64..100_000, rest in proptest::bool::ANY
        ) {
            let m = perturbed_cylinder(seed, 0.05, rest);
            if rest {
                prop_assert!(m.hinges.iter().any(|h| h.phi0.abs() > 0.1));
            }
            assert_gradient(
                &m.nodes,
                |p| energy(1.0, &m.hinges, p),
                |p| {
                    let mut f = vec![DVec3::ZERO; p.len()];
                    add_forces(1.0, &m.hinges, p, &mut f);
                    f
                },
            );
        }
    }

    #[test]
    fn fast_energy_equals_reference_energy() {
        let m = perturbed_cylinder(7, 0.05, true);
        let mut f = vec![DVec3::ZERO; m.nodes.len()];
        let fast = add_forces(2.0, &m.hinges, &m.nodes, &mut f);
        let reference = energy(2.0, &m.hinges, &m.nodes);
        assert!(
            (fast - reference).abs() <= 1e-12 * reference,
            "{fast} vs {reference}"
        );
    }

    #[test]
    fn degenerate_hinge_gives_zero() {
        let (f, e) = hinge_forces_energy(1.0, 1.0, 0.0, DVec3::ZERO, DVec3::X, DVec3::X, DVec3::Y);
        assert_eq!((f, e), ([DVec3::ZERO; 4], 0.0));
    }
}
