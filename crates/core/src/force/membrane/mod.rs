//! All membrane force terms of Module 3 at once: bending, area elasticity, spectrin and actin.
//!
//! F_q = F_q^bending + F_q^area + F_q^spectrin + F_q^actin (the WCA bead–node term lives with the
//! bead terms), each −∇ of its energy:
//!
//! - bending ([`bending`]): E = Σ_e k_b w_e (1 − cos(φ_e − φ0_e));
//! - area ([`area`](crate::force::area)): E = k_AE/2 · (A/A0 − 1)²;
//! - spectrin: E = Σ_{(i,j) ∈ spectrin} k_S/2 · (|r_ij| − ℓ0_ij)²;
//! - actin: E = Σ_{(i,j) ∈ actin} k_A/2 · (|r_ij| − ℓ0_ij)² (the Hookean bond of
//!   [`bond`](crate::force::bond), evaluated as in `bonds`).
//!
//! [`MembraneEvaluator`] computes them with one of two methods ([`Method`]), each giving the same
//! bits whatever the number of threads: on a mesh made of complete rings (the paper's cylinder)
//! the column path, a per-ring stencil in SIMD lanes, about twice as fast; on any other mesh the
//! block path, per-node-block element lists, which is also the reference the tests compare the
//! column path with. Both call the same per-element formulas (same bits per element) and differ
//! only in the fixed order in which a node adds up its contributions. The area forces need the
//! total area, so both return the unscaled area gradient Σ_{f∋q} ∇_q A_f and its factor is
//! applied once every triangle is done. Clamped nodes get their forces like any other; the
//! integrator decides to ignore them.
//!
//! Files, from the bottom up: `forces` (the result types), `bending` and `bonds` (the scalar
//! element formulas), `blocks` (the block path), `lanes` (the column path's vectorised loops),
//! `columns` (the column path), `evaluator` (the choice between the paths).

pub mod bending;
mod blocks;
mod bonds;
mod columns;
mod evaluator;
mod forces;
mod lanes;

pub use bonds::{bonds_energy, ring_dilation};
pub use columns::Isa;
pub use evaluator::{membrane_forces, MembraneEvaluator, Method};
pub use forces::{MembraneEnergies, MembraneForces, StepForces, StepForcesOf};

#[cfg(test)]
mod test_meshes;
#[cfg(test)]
pub(crate) use test_meshes::perturbed_cylinder;
#[cfg(test)]
mod tests;
