//! The relief-time sigmoid fit (`axonjam_analysis::fit`) on known inputs.

use axonjam_analysis::fit::fit_sigmoid;

/// Deterministic uniform noise in [−0.5, 0.5) (an LCG; no rand dependency).
struct Noise(u64);

impl Noise {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
    /// Approximately normal, unit variance (sum of 12 uniforms).
    fn normal(&mut self) -> f64 {
        (0..12).map(|_| self.next()).sum()
    }
}

fn logistic(lo: f64, hi: f64, x0: f64, w: f64, x: f64) -> f64 {
    lo + (hi - lo) / (1.0 + (-(x - x0) / w).exp())
}

#[test]
fn sigmoid_fit_recovers_known_parameters() {
    // Rising (fission-like) and falling (fusion-like), 10 replicates at 5 rates, small noise.
    for (lo, hi, x0, w) in [(3.0, 12.0, 0.3, 0.4), (9.0, 2.5, -0.7, 0.25)] {
        let mut x = Vec::new();
        let mut y = Vec::new();
        let mut noise = Noise(12345);
        for &k in &[0.01f64, 0.1, 1.0, 10.0, 100.0] {
            for _ in 0..10 {
                let xi = k.log10();
                x.push(xi);
                y.push(logistic(lo, hi, x0, w, xi) + 0.1 * noise.next());
            }
        }
        let f = fit_sigmoid(&x, &y).expect("fit");
        assert!((f.tau_lo - lo).abs() < 0.1, "{f:?}");
        assert!((f.tau_hi - hi).abs() < 0.1, "{f:?}");
        assert!((f.x0 - x0).abs() < 0.05, "{f:?}");
        assert!((f.w - w).abs() < 0.05, "{f:?}");
        assert!(f.rms() < 0.05, "{f:?}");
        assert!(f.r_squared(&x, &y).unwrap() > 0.999);
    }
    // Exact data on a finer grid: recovery to high precision.
    let x: Vec<f64> = (0..25).map(|i| -2.0 + 0.17 * i as f64).collect();
    let y: Vec<f64> = x
        .iter()
        .map(|&v| logistic(4.0, 10.0, 0.5, 0.3, v))
        .collect();
    let f = fit_sigmoid(&x, &y).unwrap();
    assert!(
        (f.tau_lo - 4.0).abs() < 1e-6 && (f.tau_hi - 10.0).abs() < 1e-6,
        "{f:?}"
    );
    assert!(
        (f.x0 - 0.5).abs() < 1e-6 && (f.w - 0.3).abs() < 1e-6,
        "{f:?}"
    );
    assert!((f.r_squared(&x, &y).unwrap() - 1.0).abs() < 1e-12);
    assert!(fit_sigmoid(&x[..3], &y[..3]).is_none());
}

/// The stated tolerance: relief times of 10 replicates at 9 rates (0.01 … 100 s⁻¹, half
/// decades) with normal noise of σ = 1 s on a 10 s step (the scale of the paper's Fig 5G) give
/// the midpoint within 0.15 decades and the midpoint slope within 20 %, for several noise draws.
#[test]
fn noisy_sigmoid_recovers_midpoint_and_slope() {
    let (lo, hi, x0, w) = (15.0, 25.0, 0.2, 0.35);
    let slope = (hi - lo) / (4.0 * w);
    for seed in 1..=5u64 {
        let mut noise = Noise(seed * 7919);
        let mut x = Vec::new();
        let mut y = Vec::new();
        for i in 0..9 {
            let xi = -2.0 + 0.5 * i as f64;
            for _ in 0..10 {
                x.push(xi);
                y.push(logistic(lo, hi, x0, w, xi) + noise.normal());
            }
        }
        let f = fit_sigmoid(&x, &y).expect("fit");
        assert!((f.x0 - x0).abs() < 0.15, "seed {seed}: {f:?}");
        assert!(
            (f.midpoint_slope() - slope).abs() < 0.2 * slope,
            "seed {seed}: slope {} vs {slope}: {f:?}",
            f.midpoint_slope()
        );
        assert!((f.midpoint_rate() - 10f64.powf(f.x0)).abs() < 1e-12);
        assert!(!f.w_at_upper_bound(4.0));
    }
}

#[test]
fn flat_and_straight_data_are_not_sigmoids() {
    let x: Vec<f64> = (0..5).map(|i| -2.0 + i as f64).collect();
    // A flat line: a finite fit with no step, and no R² (0/0), never a NaN.
    let flat = vec![12.5; 5];
    let f = fit_sigmoid(&x, &flat).expect("a fit of a flat line");
    for v in [f.tau_lo, f.tau_hi, f.x0, f.w, f.sse] {
        assert!(v.is_finite(), "{f:?}");
    }
    assert!((f.tau_hi - f.tau_lo).abs() < 1e-9, "{f:?}");
    assert_eq!(f.r_squared(&x, &flat), None);
    // A straight line in log k: the width goes to its upper bound (the x range).
    let line: Vec<f64> = x.iter().map(|v| 10.0 + 2.0 * v).collect();
    let f = fit_sigmoid(&x, &line).unwrap();
    assert!(f.w_at_upper_bound(4.0), "{f:?}");
    // A step between x = 0 and 1: a width far below the spacing (unresolved), the midpoint
    // between them.
    let step = [10.0, 10.0, 10.0, 20.0, 20.0];
    let f = fit_sigmoid(&x, &step).unwrap();
    assert!(f.w < 0.1, "{f:?}");
    assert!(f.x0 > 0.0 && f.x0 < 1.0, "{f:?}");
    assert!(f.r_squared(&x, &step).unwrap() > 0.999_999, "{f:?}");
}
