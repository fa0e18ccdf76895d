//! The spectrin and actin bonds: E = Σ_{(i,j)} k/2 · (|r_ij| − ℓ0_ij)² per network (the Hookean
//! bond of [`bond`]), in the branch-free form both paths evaluate, and the ring-dilation formula
//! the tests check the actin network against.

use crate::force::bond;
use crate::mesh::MeshBond;
use glam::DVec3;

/// One Hookean bond: the force −k (|r_ij| − ℓ0) r̂_ij on node i (−that on j) and the energy
/// k/2 (|r_ij| − ℓ0)². Zero force for coincident nodes. Branch-free, the form the lane kernels
/// repeat ([`super::lanes`]); same bits as [`bond::force_on_i`] and [`bond::energy`].
#[inline(always)]
pub(super) fn bond_force_energy(k: f64, rest: f64, ri: DVec3, rj: DVec3) -> (DVec3, f64) {
    let rij = ri - rj;
    let r = rij.length();
    let d = r - rest;
    let f = rij * (-k * d / r);
    let f = if r == 0.0 { DVec3::ZERO } else { f };
    (f, 0.5 * k * d * d)
}

/// Energy Σ k/2 (|r_ij| − ℓ0)² of a list of bonds (reference definition, through [`bond::energy`]).
pub fn bonds_energy(k: f64, bonds: &[MeshBond], pos: &[DVec3]) -> f64 {
    bonds
        .iter()
        .map(|b| bond::energy(k, b.rest, pos[b.i as usize], pos[b.j as usize]))
        .sum()
}

/// Equilibrium radial growth of one isolated regular ring of `n` nodes joined by `n` Hookean
/// chords (stiffness `k_a`, rest length the chord of the undeformed ring), under a uniform radial
/// outward force `f` on every node.
///
/// The ring stays a regular n-gon: at radius R = R0 + δR each chord is ℓ = 2R sin(π/n), its
/// tension T = k_A (ℓ − ℓ0) = 2 k_A sin(π/n) δR, and the two chords at a node, each at angle π/n to
/// the tangent, pull it inwards with 2T sin(π/n). Balance f = 2T sin(π/n) gives, exactly (no
/// linearisation: ℓ is linear in R),
///
/// δR = f / (4 k_A sin²(π/n)) = f / (2 k_A (1 − cos(2π/n))).
pub fn ring_dilation(f: f64, k_a: f64, n: usize) -> f64 {
    let s = (std::f64::consts::PI / n as f64).sin();
    f / (4.0 * k_a * s * s)
}
