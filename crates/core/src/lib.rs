//! # axonjam-core
//!
//! The model of Noerr et al., "Mitochondrial mechanics nucleates axonal jamming and swelling":
//! self-propelled bead-spring mitochondria (Module 1) with fission and fusion (Module 2) in a
//! triangulated, optionally deformable axon with its periodic skeleton (Module 3).
//!
//! No I/O lives here. Data flows one way: [`model::Model`] (reduced, validated parameters) →
//! [`sim::Simulation`] (state + step loop) → [`observe`] (observables) → writers in `axonjam-io`.
//! Units: see [`units`]. Every force term lives in [`force`] next to its energy and its
//! finite-difference test.

pub mod check;
pub mod force;
pub mod lifecycle;
pub mod mesh;
pub mod model;
pub mod motility;
pub mod neighbor;
pub mod observe;
pub mod protocol;
pub mod rng;
pub mod sim;
pub mod state;
pub mod traffic;
pub mod units;

pub use glam::DVec3;
