//! The stratified percentile bootstrap over replicates: each condition's replicates are
//! resampled with replacement (the same number as it has), the statistic is recomputed on the
//! resampled conditions, and the 95 % interval is the 2.5 % and 97.5 % quantiles of the
//! [`RESAMPLES`] recomputed values. Seeded ([`SEED`]) and so deterministic: the same data give
//! the same interval.
//!
//! Percentile rather than BCa: the statistics are small-sample means, differences, spreads and
//! rank correlations of condition means, for which the jackknife acceleration of BCa is itself
//! noisy at 10 replicates; the coverage test (`tests/statistics.rs`) measures what the
//! percentile interval gives.

use axonjam_core::rng::{splitmix64, Stream};
use statrs::distribution::{ContinuousCDF, Normal, StudentsT};

/// Resamples per interval.
pub const RESAMPLES: usize = 2000;
/// The seed of every bootstrap of the report.
pub const SEED: u64 = 0x000b_0075_77a9;

/// An estimate with its 95 % interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    pub estimate: f64,
    pub lo: f64,
    pub hi: f64,
}

impl Interval {
    /// An estimate ± z·se (a normal interval).
    pub fn normal(estimate: f64, se: f64) -> Interval {
        let h = crate::survival::Z95 * se;
        Interval {
            estimate,
            lo: estimate - h,
            hi: estimate + h,
        }
    }
    /// Both ends and the estimate are finite.
    pub fn is_finite(&self) -> bool {
        self.estimate.is_finite() && self.lo.is_finite() && self.hi.is_finite()
    }
}

/// A seeded random stream for the bootstrap.
pub fn stream(seed: u64) -> Stream {
    let mut sm = seed;
    Stream::from_state([
        splitmix64(&mut sm),
        splitmix64(&mut sm),
        splitmix64(&mut sm),
        splitmix64(&mut sm),
    ])
}

/// The `q`-quantile of sorted values, linear between order statistics (type 7).
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    let h = (sorted.len() - 1) as f64 * q;
    let (i, f) = (h.floor() as usize, h - h.floor());
    if i + 1 < sorted.len() {
        sorted[i] + f * (sorted[i + 1] - sorted[i])
    } else {
        sorted[i]
    }
}

/// The percentile bootstrap interval of `stat` over the conditions `groups` (each resampled
/// within itself), `resamples` times from `seed`. `None` when the statistic has no value on the
/// data, any group is empty, or fewer than 95 % of the resamples give a value.
pub fn percentile<T: Clone>(
    groups: &[Vec<T>],
    stat: impl Fn(&[Vec<T>]) -> Option<f64>,
    resamples: usize,
    seed: u64,
) -> Option<Interval> {
    let estimate = stat(groups).filter(|x| x.is_finite())?;
    if groups.iter().any(|g| g.is_empty()) {
        return None;
    }
    let mut rng = stream(seed);
    let mut vals = Vec::with_capacity(resamples);
    let mut buf: Vec<Vec<T>> = groups.to_vec();
    for _ in 0..resamples {
        for (g, b) in groups.iter().zip(buf.iter_mut()) {
            for x in b.iter_mut() {
                *x = g[rng.below(g.len())].clone();
            }
        }
        if let Some(v) = stat(&buf).filter(|x| x.is_finite()) {
            vals.push(v);
        }
    }
    if (vals.len() as f64) < 0.95 * resamples as f64 {
        return None;
    }
    vals.sort_by(f64::total_cmp);
    let n = groups.iter().map(|g| g.len()).min().unwrap_or(0);
    let a = expanded_level(n);
    Some(Interval {
        estimate,
        lo: quantile(&vals, a),
        hi: quantile(&vals, 1.0 - a),
    })
}

/// The lower quantile level of the expanded percentile interval at n replicates:
/// Φ(−√(n/(n−1))·t_{0.975, n−1}); 0 (the whole range) below 2.
pub fn expanded_level(n: usize) -> f64 {
    if n < 2 {
        return 0.0;
    }
    let df = (n - 1) as f64;
    let (Ok(t), Ok(z)) = (StudentsT::new(0.0, 1.0, df), Normal::new(0.0, 1.0)) else {
        return 0.0;
    };
    z.cdf(-(n as f64 / df).sqrt() * t.inverse_cdf(0.975))
}

/// The mean of values (`None` for none).
pub fn mean(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}
