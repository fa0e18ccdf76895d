//! Random streams, all listed here.
//!
//! Every random draw of a run comes from a stream keyed by (run seed, purpose). A sweep derives the
//! run seed from (master seed, sweep point, replicate) with [`derive_seed`], so a replicate's result
//! never depends on which other runs or how many threads ran beside it, and switching a process on
//! (fusion, say) never shifts the draws of another (injection).
//!
//! The generator (xoshiro256++) and the two draws the model needs are written out here rather than
//! taken from a crate, so that no dependency update can change a result.

use serde::{Deserialize, Serialize};

/// What a stream is used for. Adding a purpose never changes the streams of the others.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u64)]
pub enum Purpose {
    /// Lateral (y, z) positions of injected mitochondria.
    Injection = 1,
    /// Fission: which chains split, and at which bond.
    Fission = 2,
    /// Fusion: which candidate pairs fuse, the order they are tried in, the direction of mixed pairs.
    Fusion = 3,
    /// Steady traffic: arrival times and (y, z) of the anterograde entries at x = 0.
    EntryAnterograde = 4,
    /// Steady traffic: arrival times and (y, z) of the retrograde entries at x = L.
    EntryRetrograde = 5,
    /// Which mitochondria of the filled start are docked at t = 0.
    InitialAnchoring = 6,
    /// Docking and undocking, one draw per mitochondrion per step.
    Anchoring = 7,
    /// Motor switching (run, pause, reverse), one draw per motile mitochondrion per step.
    Motors = 8,
}

/// SplitMix64 step: a bijective 64-bit mixer (Steele, Lea & Flood 2014).
pub fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Mixes a list of words into one 64-bit key; order matters.
pub fn mix_words(words: &[u64]) -> u64 {
    let mut state = 0x6A09_E667_F3BC_C908_u64;
    let mut acc = 0u64;
    for &w in words {
        state ^= w;
        acc = splitmix64(&mut state) ^ acc.rotate_left(17);
    }
    acc
}

/// Seed of one run of a sweep: a function of (master seed, sweep point, replicate) only.
pub fn derive_seed(master_seed: u64, point: u64, replicate: u64) -> u64 {
    mix_words(&[0x5EED, master_seed, point, replicate])
}

/// xoshiro256++ (Blackman & Vigna 2019).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Stream {
    s: [u64; 4],
}

impl Stream {
    /// The stream of `purpose` for a run with seed `seed`.
    pub fn new(seed: u64, purpose: Purpose) -> Self {
        let mut sm = mix_words(&[seed, purpose as u64]);
        let s = [
            splitmix64(&mut sm),
            splitmix64(&mut sm),
            splitmix64(&mut sm),
            splitmix64(&mut sm),
        ];
        Self::from_state(s)
    }

    /// A stream from a raw state (must not be all zero).
    pub fn from_state(s: [u64; 4]) -> Self {
        assert!(s.iter().any(|&w| w != 0), "xoshiro state must not be zero");
        Self { s }
    }

    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform in [0, 1) from the top 53 bits.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform index in 0..n (n > 0), unbiased (Lemire's multiply-and-reject).
    pub fn below(&mut self, n: usize) -> usize {
        assert!(n > 0, "below(0)");
        let n = n as u64;
        loop {
            let m = (self.next_u64() as u128) * (n as u128);
            let low = m as u64;
            if low >= n.wrapping_neg() % n {
                return (m >> 64) as usize;
            }
        }
    }

    /// Exponential with the given rate (inversion of 1 − U, U in [0, 1): finite, > 0 unless U = 0
    /// gives 0). A zero rate gives infinity.
    pub fn exponential(&mut self, rate: f64) -> f64 {
        if rate <= 0.0 {
            return f64::INFINITY;
        }
        -(1.0 - self.uniform()).ln() / rate
    }

    /// Bernoulli trial with probability p.
    pub fn chance(&mut self, p: f64) -> bool {
        self.uniform() < p
    }

    /// Fisher–Yates shuffle.
    pub fn shuffle<T>(&mut self, items: &mut [T]) {
        for i in (1..items.len()).rev() {
            let j = self.below(i + 1);
            items.swap(i, j);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference output of xoshiro256++ from the state {1, 2, 3, 4} (the authors' C code).
    #[test]
    fn xoshiro256pp_reference_vector() {
        let mut r = Stream::from_state([1, 2, 3, 4]);
        let expected = [
            41943041u64,
            58720359,
            3588806011781223,
            3591011842654386,
            9228616714210784205,
            9973669472204895162,
            14011001112246962877,
            12406186145184390807,
            15849039046786891736,
            10450023813501588000,
        ];
        for e in expected {
            assert_eq!(r.next_u64(), e);
        }
    }

    #[test]
    fn purposes_give_different_streams() {
        let a = Stream::new(7, Purpose::Injection).next_u64();
        let b = Stream::new(7, Purpose::Fission).next_u64();
        let c = Stream::new(8, Purpose::Injection).next_u64();
        assert_ne!(a, b);
        assert_ne!(a, c);
    }

    #[test]
    fn derived_seeds_differ_by_point_and_replicate() {
        let s = derive_seed(1, 0, 0);
        assert_ne!(s, derive_seed(1, 0, 1));
        assert_ne!(s, derive_seed(1, 1, 0));
        assert_ne!(derive_seed(1, 0, 1), derive_seed(1, 1, 0));
    }

    /// Uniform mean 1/2 within 4σ (σ = 1/sqrt(12 n)), and `below` hits every bin within 4σ.
    #[test]
    fn draws_are_uniform() {
        let mut r = Stream::new(42, Purpose::Injection);
        let n = 200_000;
        let mean: f64 = (0..n).map(|_| r.uniform()).sum::<f64>() / n as f64;
        assert!((mean - 0.5).abs() < 4.0 / (12.0 * n as f64).sqrt());
        let mut bins = [0usize; 7];
        for _ in 0..n {
            bins[r.below(7)] += 1;
        }
        let p = 1.0 / 7.0;
        let sigma = (n as f64 * p * (1.0 - p)).sqrt();
        for b in bins {
            assert!((b as f64 - n as f64 * p).abs() < 4.0 * sigma, "{bins:?}");
        }
    }
}
