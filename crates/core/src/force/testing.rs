//! Test helpers shared by the force terms: central finite differences of an energy, and the bits
//! of a force array (for kernels that must agree bit for bit).

use glam::DVec3;

/// Points uniform in a cube of side `size`, from a fixed seed.
pub fn random_points(seed: u64, n: usize, size: f64) -> Vec<DVec3> {
    let mut r = crate::rng::Stream::new(seed, crate::rng::Purpose::Injection);
    (0..n)
        .map(|_| DVec3::new(r.uniform(), r.uniform(), r.uniform()) * size)
        .collect()
}

/// −∂U/∂r_i by central differences with step h, for every coordinate.
pub fn numeric_forces(pos: &[DVec3], h: f64, energy: impl Fn(&[DVec3]) -> f64) -> Vec<DVec3> {
    let mut p = pos.to_vec();
    let mut out = vec![DVec3::ZERO; pos.len()];
    for i in 0..pos.len() {
        for a in 0..3 {
            let x0 = p[i][a];
            p[i][a] = x0 + h;
            let up = energy(&p);
            p[i][a] = x0 - h;
            let down = energy(&p);
            p[i][a] = x0;
            out[i][a] = -(up - down) / (2.0 * h);
        }
    }
    out
}

/// Asserts analytic forces equal −∇U to 1e-6 relative to the largest force component (or 1e-9
/// absolute when every force is tiny). The tolerance covers the O(h²) error of central differences
/// with h = 1e-6 for energies whose third derivatives are O(1e3) or less.
pub fn assert_gradient(
    pos: &[DVec3],
    energy: impl Fn(&[DVec3]) -> f64,
    forces: impl Fn(&[DVec3]) -> Vec<DVec3>,
) {
    let analytic = forces(pos);
    let numeric = numeric_forces(pos, 1e-6, energy);
    let scale = analytic
        .iter()
        .chain(&numeric)
        .map(|f| f.abs().max_element())
        .fold(0.0, f64::max);
    let tol = (1e-6 * scale).max(1e-9);
    for (i, (a, n)) in analytic.iter().zip(&numeric).enumerate() {
        assert!(
            (*a - *n).abs().max_element() <= tol,
            "point {i}: analytic {a} vs numeric {n} (tol {tol})"
        );
    }
}

/// The bits of every component of `v`, for bit-for-bit comparisons of force arrays.
pub fn force_bits(v: &[DVec3]) -> Vec<u64> {
    v.iter()
        .flat_map(|f| f.to_array())
        .map(f64::to_bits)
        .collect()
}
