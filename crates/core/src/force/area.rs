//! Global area elasticity of the membrane (Module 3):
//!
//! E = k_AE/2 · (A/A0 − 1)²,  A = Σ_f A_f,  A_f = ½ |(r_j − r_i)×(r_k − r_i)| for triangle (i, j, k),
//!
//! A0 the initial total area. The force on node q is
//! F_q = −(k_AE/A0)(A/A0 − 1) Σ_{f∋q} ∇_q A_f, with, for triangle (i, j, k) and its unit normal
//! n̂_f = (r_j − r_i)×(r_k − r_i)/|…| (outward for the mesh's orientation),
//!
//! ```text
//! ∇_i A_f = ½ n̂_f × (r_k − r_j),  ∇_j A_f = ½ n̂_f × (r_i − r_k),  ∇_k A_f = ½ n̂_f × (r_j − r_i)
//! ```
//!
//! (each is half the opposite edge turned by +90° about n̂_f, pointing away from that edge in the
//! triangle's plane; the gradient does not depend on the orientation, as flipping the triangle
//! flips both n̂_f and the cyclic edge order). A degenerate (zero-area) triangle contributes zero
//! gradient; A0 ≤ 0 (no triangles) gives zero force and energy.

use glam::DVec3;

/// Area of triangle (i, j, k): ½ |(r_j − r_i)×(r_k − r_i)|.
#[inline]
pub fn triangle_area(ri: DVec3, rj: DVec3, rk: DVec3) -> f64 {
    0.5 * (rj - ri).cross(rk - ri).length()
}

/// (∇_i A_f, ∇_j A_f, ∇_k A_f) and A_f of triangle (i, j, k) (formulas in the module doc; ∇_k A_f
/// is evaluated as −(∇_i A_f + ∇_j A_f)); zero gradient for a degenerate triangle.
#[inline(always)]
pub fn triangle_area_gradient(ri: DVec3, rj: DVec3, rk: DVec3) -> ([DVec3; 3], f64) {
    // Branch-free (a degenerate triangle's NaNs are discarded by the final select), so that the
    // lane kernel of `membrane::lanes` vectorises it.
    let n = (rj - ri).cross(rk - ri);
    let len = n.length();
    let half_nhat = n * (0.5 / len);
    let gi = half_nhat.cross(rk - rj);
    let gj = half_nhat.cross(ri - rk);
    if len == 0.0 {
        ([DVec3::ZERO; 3], 0.0)
    } else {
        ([gi, gj, -(gi + gj)], 0.5 * len)
    }
}

/// Total area A = Σ_f A_f (serial, in triangle order).
pub fn total_area(triangles: &[[u32; 3]], pos: &[DVec3]) -> f64 {
    triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| pos[i as usize]);
            triangle_area(a, b, c)
        })
        .sum()
}

/// E = k_AE/2 · (A/A0 − 1)² (0 when A0 ≤ 0).
#[inline]
pub fn energy_of_area(k_ae: f64, area0: f64, area: f64) -> f64 {
    if area0 <= 0.0 {
        return 0.0;
    }
    let s = area / area0 - 1.0;
    0.5 * k_ae * s * s
}

/// The factor c = −(k_AE/A0)(A/A0 − 1) of F_q = c Σ_{f∋q} ∇_q A_f (0 when A0 ≤ 0).
#[inline]
pub fn force_factor(k_ae: f64, area0: f64, area: f64) -> f64 {
    if area0 <= 0.0 {
        return 0.0;
    }
    -(k_ae / area0) * (area / area0 - 1.0)
}

/// Area energy of positions `pos`: E = k_AE/2 · (A/A0 − 1)².
pub fn energy(k_ae: f64, area0: f64, triangles: &[[u32; 3]], pos: &[DVec3]) -> f64 {
    energy_of_area(k_ae, area0, total_area(triangles, pos))
}

/// Adds the area-elasticity forces to `out` (serial scatter; the fast, thread-count-independent
/// path is [`crate::force::membrane::MembraneEvaluator`]); returns the energy.
pub fn add_forces(
    k_ae: f64,
    area0: f64,
    triangles: &[[u32; 3]],
    pos: &[DVec3],
    out: &mut [DVec3],
) -> f64 {
    let area = total_area(triangles, pos);
    let c = force_factor(k_ae, area0, area);
    for t in triangles {
        let [a, b, cc] = t.map(|i| pos[i as usize]);
        let (g, _) = triangle_area_gradient(a, b, cc);
        for (slot, &n) in t.iter().enumerate() {
            out[n as usize] += g[slot] * c;
        }
    }
    energy_of_area(k_ae, area0, area)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::force::membrane::perturbed_cylinder;
    use crate::force::testing::{assert_gradient, random_points};
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn triangle_gradient_matches_finite_differences(seed in 0u64..100_000) {
            let pos = random_points(seed, 3, 1.0);
            assert_gradient(
                &pos,
                |p| -triangle_area(p[0], p[1], p[2]),
                |p| triangle_area_gradient(p[0], p[1], p[2]).0.to_vec(),
            );
        }

        #[test]
        fn area_force_is_minus_gradient_on_a_perturbed_cylinder(
            seed in 0u64..100_000, ratio in 0.8f64..1.2
        ) {
            let m = perturbed_cylinder(seed, 0.05, false);
            // A0 away from the current area so that the force is not tiny.
            let area0 = m.area0 * ratio;
            assert_gradient(
                &m.nodes,
                |p| energy(1.0, area0, &m.triangles, p),
                |p| {
                    let mut f = vec![DVec3::ZERO; p.len()];
                    add_forces(1.0, area0, &m.triangles, p, &mut f);
                    f
                },
            );
        }
    }

    #[test]
    fn gradient_points_away_from_the_opposite_edge() {
        let (g, a) = triangle_area_gradient(DVec3::ZERO, DVec3::X, DVec3::Y);
        assert_eq!(a, 0.5);
        assert!((g[0] - DVec3::new(-0.5, -0.5, 0.0)).length() < 1e-15);
        assert!((g[1] - DVec3::new(0.5, 0.0, 0.0)).length() < 1e-15);
        assert!((g[2] - DVec3::new(0.0, 0.5, 0.0)).length() < 1e-15);
    }

    #[test]
    fn no_triangles_no_force() {
        let mut f = vec![DVec3::ZERO; 2];
        let e = add_forces(1.0, 0.0, &[], &[DVec3::ZERO, DVec3::X], &mut f);
        assert_eq!((e, f[0], f[1]), (0.0, DVec3::ZERO, DVec3::ZERO));
    }
}
