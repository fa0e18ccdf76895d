//! Physical ↔ reduced units, in one place.
//!
//! The engine works in reduced units built from the paper's scales:
//! length `r0` = initial axon radius (500 nm), velocity `v0` = mean mitochondrial speed
//! (0.5 µm/s), hence time `r0/v0` = 1 s, force `γ_m·v0` = 5e-7 N, energy `γ_m·v0·r0` = 2.5e-13 J.
//! The scales are fixed constants (not derived from the configured values) so that reduced time is
//! always seconds and a changed velocity or drag changes the physics, not the unit system.

/// Length unit: the paper's axon radius, in metres.
pub const LENGTH_M: f64 = 500e-9;
/// Velocity unit: the paper's mean mitochondrial speed v0, in m/s.
pub const VELOCITY_M_PER_S: f64 = 0.5e-6;
/// Drag unit: the paper's mitochondrial drag γ_m, in kg/s.
pub const DRAG_KG_PER_S: f64 = 1.0;
/// Time unit r0/v0 in seconds (= 1 s).
pub const TIME_S: f64 = LENGTH_M / VELOCITY_M_PER_S;
/// Force unit γ_m·v0 in newtons (= 5e-7 N).
pub const FORCE_N: f64 = DRAG_KG_PER_S * VELOCITY_M_PER_S;
/// Energy unit γ_m·v0·r0 in joules (= 2.5e-13 J).
pub const ENERGY_J: f64 = FORCE_N * LENGTH_M;
/// Spring-constant unit in N/m (= 1 N/m).
pub const STIFFNESS_N_PER_M: f64 = FORCE_N / LENGTH_M;
/// Bending-rigidity unit (energy × length) in N·m² (= 1.25e-19 N·m²).
pub const RIGIDITY_N_M2: f64 = ENERGY_J * LENGTH_M;

pub fn length_from_nm(nm: f64) -> f64 {
    nm * 1e-9 / LENGTH_M
}
pub fn length_from_um(um: f64) -> f64 {
    um * 1e-6 / LENGTH_M
}
pub fn length_to_um(reduced: f64) -> f64 {
    reduced * LENGTH_M * 1e6
}
pub fn velocity_from_um_per_s(um_per_s: f64) -> f64 {
    um_per_s * 1e-6 / VELOCITY_M_PER_S
}
pub fn time_from_s(s: f64) -> f64 {
    s / TIME_S
}
pub fn time_to_s(reduced: f64) -> f64 {
    reduced * TIME_S
}
pub fn rate_from_per_s(per_s: f64) -> f64 {
    per_s * TIME_S
}
pub fn stiffness_from_n_per_m(n_per_m: f64) -> f64 {
    n_per_m / STIFFNESS_N_PER_M
}
pub fn energy_from_j(j: f64) -> f64 {
    j / ENERGY_J
}
pub fn rigidity_from_n_m2(n_m2: f64) -> f64 {
    n_m2 / RIGIDITY_N_M2
}
pub fn drag_from_kg_per_s(kg_per_s: f64) -> f64 {
    kg_per_s / DRAG_KG_PER_S
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reduced defaults docs/design.md lists follow from the paper's table.
    #[test]
    fn paper_defaults_in_reduced_units() {
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1.0);
        assert!(close(length_from_nm(125.0), 0.25));
        assert!(close(length_from_um(3.8), 7.6));
        assert!(close(velocity_from_um_per_s(0.5), 1.0));
        assert!(close(stiffness_from_n_per_m(100.0), 100.0));
        assert!(close(stiffness_from_n_per_m(2.06e-4), 2.06e-4));
        assert!(close(energy_from_j(5e-15), 0.02));
        assert!(close(energy_from_j(5e-19), 2e-6));
        assert!(close(energy_from_j(1e-15), 4e-3));
        assert!(close(rigidity_from_n_m2(1e-19), 0.8));
        assert!(close(rigidity_from_n_m2(1e-21), 0.008));
        assert!(close(time_from_s(1e-3), 1e-3));
    }
}
