//! Force terms. Each file holds one term: its energy, its force (= −∇U), and its
//! finite-difference test.

pub mod area;
pub mod bend;
pub mod bond;
pub mod faces;
pub mod membrane;
pub mod pair;
pub mod spring;
pub mod steric;
pub mod tether;
pub mod wca;

#[cfg(test)]
pub mod testing;
