//! WCA repulsion between a bead and a membrane node (paper Eq. 7, docs/design.md "Forces"):
//! U = 4φ0[(σ/r)¹² − (σ/r)⁶] + φ0 for r < 2^(1/6) σ, σ = r_m; the node feels the exact opposite
//! of the force on the bead.

use super::pair::PairPotential;
pub use crate::force::membrane::Isa;
use crate::model::ForceParams;
use crate::neighbor::{CrossList, NodeChunk, LANES};
use glam::DVec3;

#[derive(Clone, Copy, Debug)]
pub struct Wca {
    pub phi0: f64,
    pub sigma2: f64,
    pub cutoff: f64,
}

impl Wca {
    pub fn new(p: &ForceParams) -> Self {
        Self {
            phi0: p.phi0,
            sigma2: p.r_m * p.r_m,
            cutoff: p.wca_cutoff(),
        }
    }
}

impl PairPotential for Wca {
    fn cutoff(&self) -> f64 {
        self.cutoff
    }
    #[inline]
    fn energy(&self, r2: f64) -> f64 {
        let s6 = (self.sigma2 / r2).powi(3);
        4.0 * self.phi0 * (s6 * s6 - s6) + self.phi0
    }
    /// −(dU/dr)/r = 24φ0 [2(σ/r)¹² − (σ/r)⁶] / r².
    #[inline]
    fn force_over_r(&self, r2: f64) -> f64 {
        let s6 = (self.sigma2 / r2).powi(3);
        24.0 * self.phi0 * (2.0 * s6 * s6 - s6) / r2
    }
    #[inline]
    fn eval(&self, r2: f64) -> (f64, f64) {
        // One division per pair: it dominates the cost of this loop.
        let inv_r2 = 1.0 / r2;
        let s2 = self.sigma2 * inv_r2;
        let s6 = s2 * s2 * s2;
        let e = 4.0 * self.phi0 * (s6 * s6 - s6) + self.phi0;
        (e, 24.0 * self.phi0 * (2.0 * s6 * s6 - s6) * inv_r2)
    }
}

/// The WCA force of each bead against its listed nodes into `out`, summed in [`LANES`] lanes
/// ([`NodeChunk`]: node t in lane `lane_of(t)`), the lanes then added in a fixed tree; returns
/// the energy (0 unless `ENERGY`, as for [`super::pair::add_pairs`]). Each pair's force has the bits of [`super::pair::add_cross`]'s; the sum differs
/// from its ascending-node order by rounding only. Pairs at or beyond the cutoff add zero (a
/// lane is ±0 until its first contribution), so the result depends only on the nodes within
/// the cutoff, not on the rest of the list. `chunks`: the lists' own ([`crate::neighbor::VerletLists::node_chunks`]);
/// `None` derives them from `list` into `scratch`. The lanes run with the widest SIMD of
/// `isa`, element by element, so every instruction set gives the same bits.
#[allow(unsafe_code, clippy::too_many_arguments)]
pub fn add_lanes<const ENERGY: bool>(
    pot: &Wca,
    beads: &[DVec3],
    nodes: &[DVec3],
    list: &CrossList,
    chunks: Option<&[Vec<NodeChunk>]>,
    out: &mut [DVec3],
    scratch: &mut Vec<NodeChunk>,
    isa: Isa,
) -> f64 {
    match isa {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `Isa::Avx512` comes from `Isa::detect` on this CPU (or a test that
        // checked `Isa::available`).
        Isa::Avx512 => unsafe {
            beads_avx512::<ENERGY>(pot, beads, nodes, list, chunks, out, scratch)
        },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as above, for AVX2.
        Isa::Avx2 => unsafe { beads_avx2::<ENERGY>(pot, beads, nodes, list, chunks, out, scratch) },
        _ => each_bead::<ENERGY>(pot, beads, nodes, list, chunks, out, scratch, lane_sum),
    }
}

/// The beads one by one, in one call per instruction set (so that the constants and the
/// loop stay in registers): each bead's lanes over its chunks, added with `sum`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn each_bead<const ENERGY: bool>(
    pot: &Wca,
    beads: &[DVec3],
    nodes: &[DVec3],
    list: &CrossList,
    chunks: Option<&[Vec<NodeChunk>]>,
    out: &mut [DVec3],
    scratch: &mut Vec<NodeChunk>,
    sum: impl Fn(&[f64; LANES]) -> f64,
) -> f64 {
    let mut e = 0.0;
    for (q, (&p, o)) in beads.iter().zip(out.iter_mut()).enumerate() {
        let c = match chunks {
            Some(c) => &c[q][..],
            None => {
                NodeChunk::of(list.of(q), nodes, scratch);
                &scratch[..]
            }
        };
        if c.is_empty() {
            continue;
        }
        let [fx, fy, fz, u] = lanes::<ENERGY>(pot, p, c);
        let eq = if ENERGY { sum(&u) } else { 0.0 };
        *o += DVec3::new(sum(&fx), sum(&fy), sum(&fz));
        e += eq;
    }
    e
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn beads_avx512<const ENERGY: bool>(
    pot: &Wca,
    beads: &[DVec3],
    nodes: &[DVec3],
    list: &CrossList,
    chunks: Option<&[Vec<NodeChunk>]>,
    out: &mut [DVec3],
    scratch: &mut Vec<NodeChunk>,
) -> f64 {
    each_bead::<ENERGY>(pot, beads, nodes, list, chunks, out, scratch, |a| {
        sum_avx512(a)
    })
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn beads_avx2<const ENERGY: bool>(
    pot: &Wca,
    beads: &[DVec3],
    nodes: &[DVec3],
    list: &CrossList,
    chunks: Option<&[Vec<NodeChunk>]>,
    out: &mut [DVec3],
    scratch: &mut Vec<NodeChunk>,
) -> f64 {
    each_bead::<ENERGY>(pot, beads, nodes, list, chunks, out, scratch, |a| {
        sum_avx2(a)
    })
}

/// [`lane_sum`]'s tree in AVX-512 registers: the 256-bit halves, then the 128-bit halves, then
/// the pair (the compiler's own reduction of the four sums took three times the instructions).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
#[allow(unsafe_code)]
fn sum_avx512(a: &[f64; LANES]) -> f64 {
    use std::arch::x86_64::*;
    // SAFETY: `a` holds 8 f64, the width of the unaligned load.
    let v = unsafe { _mm512_loadu_pd(a.as_ptr()) };
    let s = _mm256_add_pd(_mm512_castpd512_pd256(v), _mm512_extractf64x4_pd::<1>(v));
    let t = _mm_add_pd(_mm256_castpd256_pd128(s), _mm256_extractf128_pd::<1>(s));
    _mm_cvtsd_f64(_mm_add_sd(t, _mm_unpackhi_pd(t, t)))
}

/// [`sum_avx512`] in AVX2 registers.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
#[allow(unsafe_code)]
fn sum_avx2(a: &[f64; LANES]) -> f64 {
    use std::arch::x86_64::*;
    // SAFETY: `a` holds 8 f64: two unaligned loads of 4.
    let (lo, hi) = unsafe {
        (
            _mm256_loadu_pd(a.as_ptr()),
            _mm256_loadu_pd(a.as_ptr().add(4)),
        )
    };
    let s = _mm256_add_pd(lo, hi);
    let t = _mm_add_pd(_mm256_castpd256_pd128(s), _mm256_extractf128_pd::<1>(s));
    _mm_cvtsd_f64(_mm_add_sd(t, _mm_unpackhi_pd(t, t)))
}

/// One bead's lanes of F_x, F_y, F_z and U (U only if `ENERGY`) over its chunks.
#[inline(always)]
fn lanes<const ENERGY: bool>(pot: &Wca, p: DVec3, chunks: &[NodeChunk]) -> [[f64; LANES]; 4] {
    let rc2 = pot.cutoff * pot.cutoff;
    let (mut fx, mut fy, mut fz, mut u) = ([0.0; LANES], [0.0; LANES], [0.0; LANES], [0.0; LANES]);
    for c in chunks {
        for l in 0..LANES {
            // r_ij = bead − node, r² as `DVec3::length_squared`, F = r_ij · (−U'/r).
            let (dx, dy, dz) = (p.x - c.x[l], p.y - c.y[l], p.z - c.z[l]);
            let r2 = dx * dx + dy * dy + dz * dz;
            let (e, f) = pot.eval(r2);
            let inside = r2 < rc2;
            let f = if inside { f } else { 0.0 };
            fx[l] += dx * f;
            fy[l] += dy * f;
            fz[l] += dz * f;
            if ENERGY {
                u[l] += if inside { e } else { 0.0 };
            }
        }
    }
    [fx, fy, fz, u]
}

/// The lanes added in a fixed tree.
#[inline(always)]
fn lane_sum(a: &[f64; LANES]) -> f64 {
    ((a[0] + a[4]) + (a[2] + a[6])) + ((a[1] + a[5]) + (a[3] + a[7]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::force::pair::add_cross;
    use crate::force::testing::{assert_gradient, numeric_forces, random_points};
    use crate::neighbor::brute_force_cross;
    use proptest::prelude::*;

    fn energy(pot: &Wca, beads: &[DVec3], nodes: &[DVec3]) -> f64 {
        let rc2 = pot.cutoff * pot.cutoff;
        let mut e = 0.0;
        for b in beads {
            for n in nodes {
                let r2 = b.distance_squared(*n);
                if r2 < rc2 {
                    e += pot.energy(r2);
                }
            }
        }
        e
    }

    proptest! {
        /// Beads among nodes at distances 0.9σ..cutoff: gradient on beads and on nodes.
        #[test]
        fn force_is_minus_gradient_on_beads_and_nodes(seed in 0u64..10_000) {
            let pot = Wca::new(&ForceParams::paper());
            let beads = random_points(seed, 3, 0.6);
            // Keep nodes at r ≥ 0.9σ from every bead so the energy scale stays O(1).
            // Central differences are not accurate across the cutoff, where U'' jumps: keep
            // nodes 1e-4 away from it (h = 1e-6).
            let nodes: Vec<DVec3> = random_points(seed + 7, 12, 0.9)
                .into_iter()
                .filter(|n| beads.iter().all(|b| b.distance(*n) > 0.9 * 0.25))
                .filter(|n| beads.iter().all(|b| (b.distance(*n) - pot.cutoff).abs() > 1e-4))
                .collect();
            let list = brute_force_cross(&beads, &nodes, 1.0);
            assert_gradient(&beads, |x| energy(&pot, x, &nodes), |x| {
                let mut f = vec![DVec3::ZERO; x.len()];
                add_cross::<true, _>(&pot, x, &nodes, &list, &mut f, None);
                f
            });
            let mut fb = vec![DVec3::ZERO; beads.len()];
            let mut fn_ = vec![DVec3::ZERO; nodes.len()];
            add_cross::<true, _>(&pot, &beads, &nodes, &list, &mut fb, Some(&mut fn_));
            let numeric = numeric_forces(&nodes, 1e-6, |x| energy(&pot, &beads, x));
            let scale = fn_.iter().map(|f| f.abs().max_element()).fold(1e-3, f64::max);
            for (a, n) in fn_.iter().zip(&numeric) {
                prop_assert!((*a - *n).abs().max_element() <= 1e-6 * scale);
            }
            // Newton's third law: the reaction on the nodes is exactly opposite.
            let total: DVec3 = fb.iter().chain(&fn_).sum();
            prop_assert!(total.abs().max_element() <= 1e-12 * scale);
        }
    }

    /// The lanes: the same bits on every instruction set and from the lists' own chunks; the
    /// same bits from a list with more (non-contributing) nodes; within 1e-13 of the pair loop.
    #[test]
    fn lanes_are_exact_and_independent_of_the_list() {
        let pot = Wca::new(&ForceParams::paper());
        let nodes = crate::mesh::Mesh::cylinder(&crate::model::Model::paper().axon).nodes;
        let mut r = crate::rng::Stream::new(9, crate::rng::Purpose::Injection);
        let beads: Vec<DVec3> = (0..300)
            .map(|_| {
                let (x, rho, th) = (
                    7.8 * r.uniform() - 0.1,
                    0.72 + 0.08 * r.uniform(),
                    7.0 * r.uniform(),
                );
                DVec3::new(x, rho * th.cos(), rho * th.sin())
            })
            .collect();
        let tight = brute_force_cross(&beads, &nodes, pot.cutoff);
        let loose = brute_force_cross(&beads, &nodes, pot.cutoff + 0.05);
        assert!(tight.pairs() > 1000 && loose.pairs() > tight.pairs());
        let run = |list: &CrossList, isa: Isa, own: bool| {
            let mut f = vec![DVec3::ZERO; beads.len()];
            let chunks: Vec<Vec<NodeChunk>> = list
                .lists
                .iter()
                .map(|l| {
                    let mut c = Vec::new();
                    NodeChunk::of(l, &nodes, &mut c);
                    c
                })
                .collect();
            let own = own.then_some(&chunks[..]);
            let e = add_lanes::<true>(
                &pot,
                &beads,
                &nodes,
                list,
                own,
                &mut f,
                &mut Vec::new(),
                isa,
            );
            (f, e)
        };
        let bits = |(f, e): &(Vec<DVec3>, f64)| {
            let mut b: Vec<u64> = f
                .iter()
                .flat_map(|v| v.to_array())
                .map(f64::to_bits)
                .collect();
            b.push(e.to_bits());
            b
        };
        let want = run(&tight, Isa::Baseline, false);
        for isa in Isa::available() {
            for own in [false, true] {
                assert_eq!(
                    bits(&run(&tight, isa, own)),
                    bits(&want),
                    "{isa:?}, own {own}"
                );
                assert_eq!(
                    bits(&run(&loose, isa, own)),
                    bits(&want),
                    "{isa:?}, loose list"
                );
            }
        }
        let mut pairwise = vec![DVec3::ZERO; beads.len()];
        let e = add_cross::<true, _>(&pot, &beads, &nodes, &loose, &mut pairwise, None);
        assert!((e - want.1).abs() <= 1e-13 * e.abs());
        for (a, b) in pairwise.iter().zip(&want.0) {
            assert!(
                (*a - *b).length() <= 1e-13 * a.length().max(1e-3),
                "{a} vs {b}"
            );
        }
    }

    #[test]
    fn continuous_at_the_cutoff() {
        let pot = Wca::new(&ForceParams::paper());
        let rc2 = pot.cutoff * pot.cutoff;
        assert!(pot.energy(rc2).abs() < 1e-15);
        assert!(pot.force_over_r(rc2).abs() < 1e-12);
    }
}
