//! The column fast path of [`MembraneEvaluator`](super::membrane::MembraneEvaluator): the same
//! four membrane terms (bending, area gradient, spectrin, actin) and the same per-element
//! formulas, evaluated as a stencil on a mesh made of rings.
//!
//! Why: on the paper mesh (201 rings of 48 nodes) every element type repeats around each ring, so
//! the 48 elements of one type anchored on one ring read 48 consecutive nodes of a few rings and
//! can be computed side by side in SIMD lanes, and every node collects its contributions from
//! fixed lane offsets instead of element lists. The generic block path spends most of its time
//! gathering four positions per hinge and scattering four forces; here those become contiguous
//! loads. Serial evaluation of the paper mesh on the development VM: 1,132 µs (block path) →
//! ≈ 950 µs (baseline SSE2), ≈ 700 µs (AVX2), ≈ 570 µs (AVX-512).
//!
//! How:
//! - Node `c·n + k` is node `k` of ring (column) `c`. An element with nodes `q_0 … q_{M−1}` is
//!   anchored at the ring and lane of `q_0`; its *type* is the parity of the anchor ring and the
//!   offsets (Δc, Δk mod n) of every node from `q_0`. `ColumnEvaluator::new` classifies every
//!   element and accepts the mesh only if each type fills whole rings (all n lanes of an anchor
//!   ring, once each); otherwise the caller keeps the block path.
//! - Per anchor ring and type, a lane kernel computes all n elements, reading its inputs in place
//!   from a structure-of-arrays copy of the window's positions in which each ring's lanes are
//!   repeated (so the rotation by Δk of any slot is one contiguous slice). The kernels repeat,
//!   operation for operation, [`membrane_bending::hinge_forces_energy`],
//!   [`crate::force::area::triangle_area_gradient`] and `membrane::bond_force_energy`,
//!   so every element contribution is the same bits as the block path's (tested lane by lane).
//! - Node forces: for every term a fixed *recipe* lists (type, slot) pairs, sorted by lane
//!   shift; a node's sum runs over the recipe in order, starting from zero (the entries of one
//!   shift summed first, then each shift's sum added). So each node's force has one fixed
//!   summation order, independent of the number of threads or of how the rings are split among
//!   them. The order differs from the block path's (ascending element index), so the two agree
//!   to rounding, not bitwise.
//! - Rings are processed in increasing order with a sliding window of the anchor rings a node ring
//!   needs (Δc spans −1…2 on the paper mesh: 4 rings, ~100 kB, cache resident); threads take
//!   contiguous ranges of node rings and recompute the few anchor rings at their edges.
//! - Energies and the total area are summed per anchor ring (lane k into partial sum k mod 8,
//!   types in order; the 8 partial sums pairwise), then over rings in order.
//! - The lane kernels are compiled three times: baseline, AVX2 and AVX-512F, chosen at run time
//!   ([`Isa::detect`]). Rust never contracts a multiply and an add into an FMA, and IEEE add,
//!   multiply, divide and square root are exactly rounded in every instruction set, so all three
//!   give the same bits (tested).
//!
//! Maintenance: that LLVM vectorises the lane kernels is not guaranteed by anything but their
//! shape, and small changes have silently turned one back into scalar code (reading lane groups
//! through `[..].map`, building the input slice array with a loop instead of
//! `std::array::from_fn`, the bond kernel as one loop). After touching this file, check the
//! square roots of the AVX-512 path, `objdump -d target/release/axonjam | awk
//! '/rings_avx512.*>:$/{f=1} f&&/^$/{f=0} f' | grep -E 'vsqrt[ps]d' | awk '{print $2}' | sort |
//! uniq -c`: packed `vsqrtpd` 5 times (hinge 2, triangle 1, spectrin and actin bonds 1 each)
//! and no scalar `vsqrtsd` (a scalarised kernel shows 8 or 16 of those), and compare the ignored
//! test `membrane_timing` (≈ 550 µs serial with AVX-512 on the development VM).

use crate::force::membrane::TermSums;
use crate::force::membrane_bending;
use crate::mesh::Mesh;
use crate::model::ForceParams;
use glam::DVec3;
use rayon::prelude::*;
use std::collections::BTreeMap;

/// Lane arrays are padded to a multiple of this (one AVX-512 register of f64). The energy
/// reduction below is written for 8.
const LANES: usize = 8;
/// One group of lanes.
type Lane = [f64; LANES];

/// The instruction set the lane kernels run with, from the narrowest to the widest (the order
/// [`Isa::available`] relies on).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Isa {
    /// Whatever the compile target has (x86-64: SSE2).
    Baseline,
    /// x86-64 AVX2 (no FMA: the bits stay the baseline's).
    Avx2,
    /// x86-64 AVX-512F.
    Avx512,
}

impl Isa {
    /// The widest of the three this CPU supports.
    pub fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                return Isa::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                return Isa::Avx2;
            }
        }
        Isa::Baseline
    }

    /// Every level this CPU can run (for tests and benchmarks).
    pub fn available() -> Vec<Self> {
        let best = Self::detect();
        [Isa::Baseline, Isa::Avx2, Isa::Avx512]
            .into_iter()
            .filter(|&i| i as u8 <= best as u8)
            .collect()
    }
}

/// The four output terms, in the order of their force arrays.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Term {
    Bending,
    Area,
    Spectrin,
    Actin,
}

const TERMS: [Term; 4] = [Term::Bending, Term::Area, Term::Spectrin, Term::Actin];

impl Term {
    /// Force vectors the kernel writes per element (a bond writes the force on its first node
    /// only; the second gets its negative).
    fn outputs(self) -> usize {
        match self {
            Term::Bending => 4,
            Term::Area => 3,
            Term::Spectrin | Term::Actin => 1,
        }
    }

    /// Per-element parameters: hinge (weight, cos φ0, sin φ0), bond rest length.
    fn params(self) -> usize {
        match self {
            Term::Bending => 3,
            Term::Area => 0,
            Term::Spectrin | Term::Actin => 1,
        }
    }
}

/// One element type: a term, the parity of its anchor rings, the ring/lane offsets of its nodes
/// from node 0, the anchor rings it fills, and its per-element parameters there.
#[derive(Clone, Debug)]
struct ElementType {
    term: Term,
    offsets: Vec<(isize, usize)>,
    /// For each ring: the index of its block in `params`, or `ABSENT`.
    block_of_ring: Vec<u32>,
    /// `params[p][block · n_pad + k]`; padded lanes k ≥ n hold lane k − n's (they compute a copy
    /// of that element, which no node reads).
    params: Vec<Vec<f64>>,
}

const ABSENT: u32 = u32::MAX;

/// One node slot's contribution to a term: type, slot, and whether it is subtracted (the second
/// node of a bond).
#[derive(Clone, Copy, Debug)]
struct RecipeEntry {
    ty: usize,
    output: usize,
    dc: isize,
    dk: usize,
    negate: bool,
}

/// Work arrays of one thread's range of rings.
#[derive(Clone, Debug, Default)]
struct Scratch {
    /// Positions of the window's rings, structure of arrays, each ring's lanes repeated:
    /// `window[d][(c − lo)·(2n + n_pad) + j]` is coordinate d of node (c, j mod n).
    window: [Vec<f64>; 3],
    /// Kernel outputs per window slot and type: `ring[slot][ty][(o·3 + d)·n_pad + k]`.
    ring: Vec<Vec<Vec<f64>>>,
    /// The anchor ring each window slot holds.
    ring_anchor: Vec<isize>,
    energy: Vec<f64>,
    acc: [Vec<f64>; 3],
    /// One lane shift's unrotated sum, `shifted[d·n_pad + k]`.
    shifted: Vec<f64>,
    sums: Vec<TermSums>,
}

/// The column fast path (see the module doc).
#[derive(Clone, Debug)]
pub(crate) struct ColumnEvaluator {
    n: usize,
    n_pad: usize,
    rings: usize,
    types: Vec<ElementType>,
    recipes: [Vec<RecipeEntry>; 4],
    dc_lo: isize,
    dc_hi: isize,
    isa: Isa,
    scratch: Vec<Scratch>,
}

/// Ring/lane of node `id`.
fn ring_lane(id: u32, n: usize) -> (usize, usize) {
    (id as usize / n, id as usize % n)
}

/// A type: term, anchor-ring parity, node offsets.
type TypeKey = (Term, usize, Vec<(isize, usize)>);
/// While classifying: per anchor ring (`None` if no element there yet), per lane, the element's
/// parameters (`None` until one is seen).
type RingLanes = Vec<Option<Vec<Option<Vec<f64>>>>>;

impl ColumnEvaluator {
    /// Classifies the elements of `mesh`; `None` when the mesh is not made of complete rings.
    pub(crate) fn new(mesh: &Mesh) -> Option<Self> {
        let rings = mesh.column_x.len();
        let n_nodes = mesh.nodes.len();
        if rings == 0 || n_nodes == 0 || !n_nodes.is_multiple_of(rings) {
            return None;
        }
        let n = n_nodes / rings;
        if mesh.column_of.len() != n_nodes
            || mesh
                .column_of
                .iter()
                .enumerate()
                .any(|(i, &c)| c as usize != i / n)
        {
            return None;
        }
        let n_pad = n.div_ceil(LANES) * LANES;
        let mut builders: BTreeMap<TypeKey, RingLanes> = BTreeMap::new();
        let mut add = |term: Term, nodes: &[u32], params: Vec<f64>| -> bool {
            let (c0, k0) = ring_lane(nodes[0], n);
            let offsets: Vec<(isize, usize)> = nodes
                .iter()
                .map(|&q| {
                    let (c, k) = ring_lane(q, n);
                    (c as isize - c0 as isize, (k + n - k0) % n)
                })
                .collect();
            let per_ring = builders
                .entry((term, c0 % 2, offsets))
                .or_insert_with(|| vec![None; rings]);
            let lanes = per_ring[c0].get_or_insert_with(|| vec![None; n]);
            if lanes[k0].is_some() {
                return false; // two elements of one type on one lane
            }
            lanes[k0] = Some(params);
            true
        };
        let mut ok = true;
        for h in &mesh.hinges {
            ok &= add(
                Term::Bending,
                &[h.i, h.j, h.k, h.l],
                vec![h.weight, h.phi0.cos(), h.phi0.sin()],
            );
        }
        for t in &mesh.triangles {
            ok &= add(Term::Area, t, Vec::new());
        }
        for b in &mesh.spectrin {
            ok &= add(Term::Spectrin, &[b.i, b.j], vec![b.rest]);
        }
        for b in &mesh.actin {
            ok &= add(Term::Actin, &[b.i, b.j], vec![b.rest]);
        }
        if !ok {
            return None;
        }
        let mut types = Vec::new();
        for ((term, _parity, offsets), per_ring) in builders {
            let mut ty = ElementType {
                term,
                offsets,
                block_of_ring: vec![ABSENT; rings],
                params: vec![Vec::new(); term.params()],
            };
            let mut blocks = 0u32;
            for (c, lanes) in per_ring.into_iter().enumerate() {
                let Some(lanes) = lanes else { continue };
                let mut full = Vec::with_capacity(n);
                for l in lanes {
                    full.push(l?); // a ring filled only in part
                }
                ty.block_of_ring[c] = blocks;
                blocks += 1;
                for (p, values) in ty.params.iter_mut().enumerate() {
                    values.extend((0..n_pad).map(|k| full[k % n][p]));
                }
            }
            types.push(ty);
        }
        let (mut dc_lo, mut dc_hi) = (0isize, 0isize);
        for ty in &types {
            for &(dc, _) in &ty.offsets {
                dc_lo = dc_lo.min(dc);
                dc_hi = dc_hi.max(dc);
            }
        }
        let recipes = TERMS.map(|term| {
            let mut r = Vec::new();
            for (t, ty) in types.iter().enumerate().filter(|(_, ty)| ty.term == term) {
                for (slot, &(dc, dk)) in ty.offsets.iter().enumerate() {
                    let bond = term.outputs() == 1;
                    r.push(RecipeEntry {
                        ty: t,
                        output: if bond { 0 } else { slot },
                        dc,
                        dk,
                        negate: bond && slot == 1,
                    });
                }
            }
            r.sort_by_key(|e: &RecipeEntry| e.dk);
            r
        });
        Some(Self {
            n,
            n_pad,
            rings,
            types,
            recipes,
            dc_lo,
            dc_hi,
            isa: Isa::detect(),
            scratch: Vec::new(),
        })
    }

    pub(crate) fn set_isa(&mut self, isa: Isa) {
        self.isa = isa;
    }

    /// Evaluates every term at `pos` into the four arrays bending, area (Σ_f ∇A_f, unscaled),
    /// spectrin, actin; returns the sums over all rings. `parallel` splits the rings among rayon's
    /// threads (same bits).
    pub(crate) fn evaluate(
        &mut self,
        pos: &[DVec3],
        params: &ForceParams,
        parallel: bool,
        [bending, area_grad, spectrin, actin]: [&mut [DVec3]; 4],
    ) -> TermSums {
        // Two ranges per thread (one thread may start late, busy with the beads); one range on a
        // single thread, as in a sweep, where a split would only recompute its edge rings.
        let threads = rayon::current_num_threads();
        let parts = if parallel && threads > 1 {
            (2 * threads).min(self.rings)
        } else {
            1
        };
        let mut scratch = std::mem::take(&mut self.scratch);
        scratch.resize_with(parts, Scratch::default);
        // Node-ring ranges of equal size (the last ones one ring shorter).
        let bounds: Vec<usize> = (0..=parts).map(|p| p * self.rings / parts).collect();
        let mut jobs = Vec::with_capacity(parts);
        let n = self.n;
        let (mut b, mut a, mut s, mut ac) = (bending, area_grad, spectrin, actin);
        for (p, sc) in scratch.iter_mut().enumerate() {
            let len = (bounds[p + 1] - bounds[p]) * n;
            let (b1, b2) = std::mem::take(&mut b).split_at_mut(len);
            let (a1, a2) = std::mem::take(&mut a).split_at_mut(len);
            let (s1, s2) = std::mem::take(&mut s).split_at_mut(len);
            let (c1, c2) = std::mem::take(&mut ac).split_at_mut(len);
            (b, a, s, ac) = (b2, a2, s2, c2);
            jobs.push((bounds[p], bounds[p + 1], sc, [b1, a1, s1, c1]));
        }
        let this = &*self;
        let run = |(m0, m1, sc, out): (usize, usize, &mut Scratch, [&mut [DVec3]; 4])| {
            this.dispatch(pos, params, m0, m1, sc, out);
        };
        if parallel {
            jobs.into_par_iter().for_each(run);
        } else {
            jobs.into_iter().for_each(run);
        }
        // Anchor ring sums in ring order (the ranges are in order).
        let total = scratch
            .iter()
            .flat_map(|sc| &sc.sums)
            .fold(TermSums::default(), |a, r| a.plus(*r));
        self.scratch = scratch;
        total
    }

    #[allow(unsafe_code)]
    fn dispatch(
        &self,
        pos: &[DVec3],
        params: &ForceParams,
        m0: usize,
        m1: usize,
        sc: &mut Scratch,
        out: [&mut [DVec3]; 4],
    ) {
        match self.isa {
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => {
                // SAFETY: `Isa::Avx512` is only set when `Isa::detect` found AVX-512F on this
                // CPU (or by a test that checked `Isa::available`).
                unsafe { self.rings_avx512(pos, params, m0, m1, sc, out) }
            }
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => {
                // SAFETY: as above, for AVX2.
                unsafe { self.rings_avx2(pos, params, m0, m1, sc, out) }
            }
            _ => self.rings(pos, params, m0, m1, sc, out),
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    fn rings_avx512(
        &self,
        pos: &[DVec3],
        params: &ForceParams,
        m0: usize,
        m1: usize,
        sc: &mut Scratch,
        out: [&mut [DVec3]; 4],
    ) {
        self.rings(pos, params, m0, m1, sc, out)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn rings_avx2(
        &self,
        pos: &[DVec3],
        params: &ForceParams,
        m0: usize,
        m1: usize,
        sc: &mut Scratch,
        out: [&mut [DVec3]; 4],
    ) {
        self.rings(pos, params, m0, m1, sc, out)
    }

    /// Node rings `m0..m1`: their forces into `out` (indexed from node `m0·n`), and the sums of
    /// anchor rings `m0..m1` into `sc.sums`.
    #[inline(always)]
    fn rings(
        &self,
        pos: &[DVec3],
        params: &ForceParams,
        m0: usize,
        m1: usize,
        sc: &mut Scratch,
        out: [&mut [DVec3]; 4],
    ) {
        let (n, n_pad) = (self.n, self.n_pad);
        let rings = self.rings as isize;
        let (m0i, m1i) = (m0 as isize, m1 as isize);
        // Anchor rings whose elements touch node rings m0..m1, and the node rings they read.
        let a_lo = (m0i - self.dc_hi).max(0);
        let a_hi = (m1i - 1 - self.dc_lo).min(rings - 1);
        let w_lo = (a_lo + self.dc_lo).max(0);
        let w_hi = (a_hi + self.dc_hi).min(rings - 1);
        // Each ring's lanes repeated (stride 2n + n_pad), so that a rotation by any Δk ∈ [0, n)
        // is one contiguous slice of n_pad lanes, read by the kernels in place.
        let stride = 2 * n + n_pad;
        let window_rings = (w_hi - w_lo + 1) as usize;
        for (d, w) in sc.window.iter_mut().enumerate() {
            w.clear();
            for r in 0..window_rings {
                let ring = &pos[(w_lo as usize + r) * n..][..n];
                w.extend(ring.iter().map(|p| p.to_array()[d]));
                let start = r * stride;
                w.extend_from_within(start..start + n);
                w.extend_from_within(start..start + n_pad);
            }
        }
        let slots = (self.dc_hi - self.dc_lo + 1) as usize;
        if sc.ring.len() != slots || sc.ring.first().is_some_and(|r| r.len() != self.types.len()) {
            sc.ring = vec![
                self.types
                    .iter()
                    .map(|t| vec![0.0; t.term.outputs() * 3 * n_pad])
                    .collect();
                slots
            ];
        }
        sc.ring_anchor.clear();
        sc.ring_anchor.resize(slots, isize::MIN);
        sc.energy.resize(n_pad, 0.0);
        for acc in &mut sc.acc {
            acc.resize(n_pad, 0.0);
        }
        sc.sums.clear();
        let (k_b, k_s, k_a) = (params.k_b, params.k_s, params.k_a);
        // Anchor ring c, then node ring c + dc_lo once every anchor it needs is done.
        for c in (m0i - self.dc_hi)..=(m1i - 1 - self.dc_lo) {
            let slot = c.rem_euclid(slots as isize) as usize;
            sc.ring_anchor[slot] = c;
            // Per term, LANES partial sums (lane k into k mod LANES, in type order), reduced
            // pairwise at the end of the ring: a fixed order that vectorises, unlike one
            // sequential sum whose every add waits for the previous one.
            let mut partial = [[0.0; LANES]; 4];
            if (0..rings).contains(&c) {
                for (t, ty) in self.types.iter().enumerate() {
                    let block = ty.block_of_ring[c as usize];
                    if block == ABSENT {
                        continue;
                    }
                    let block = block as usize;
                    // Lane k of slot q is node (c + dc, (k + dk) mod n).
                    let window = &sc.window;
                    let x: [&[Lane]; 12] = std::array::from_fn(|i| {
                        let (q, d) = (i / 3, i % 3);
                        let (dc, dk) = ty.offsets.get(q).copied().unwrap_or((0, 0));
                        let base = ((c + dc - w_lo) as usize) * stride + dk;
                        lane_groups(&window[d][base..base + n_pad])
                    });
                    let p = |i: usize| &ty.params[i][block * n_pad..(block + 1) * n_pad];
                    let outbuf = &mut sc.ring[slot][t];
                    let e = &mut sc.energy;
                    match ty.term {
                        Term::Bending => hinge_lanes(k_b, [p(0), p(1), p(2)], &x, outbuf, e),
                        Term::Area => triangle_lanes(&x, outbuf, e),
                        Term::Spectrin => bond_lanes(k_s, p(0), &x, outbuf, e),
                        Term::Actin => bond_lanes(k_a, p(0), &x, outbuf, e),
                    }
                    let acc = &mut partial[ty.term as usize];
                    let (whole, rest) = e[..n].as_chunks::<LANES>();
                    for g in whole {
                        for (a, x) in acc.iter_mut().zip(g) {
                            *a += x;
                        }
                    }
                    for (a, x) in acc.iter_mut().zip(rest) {
                        *a += x;
                    }
                }
            }
            let reduce = |l: &[f64; LANES]| {
                ((l[0] + l[1]) + (l[2] + l[3])) + ((l[4] + l[5]) + (l[6] + l[7]))
            };
            let sums = TermSums {
                bending: reduce(&partial[Term::Bending as usize]),
                area: reduce(&partial[Term::Area as usize]),
                spectrin: reduce(&partial[Term::Spectrin as usize]),
                actin: reduce(&partial[Term::Actin as usize]),
            };
            if (m0i..m1i).contains(&c) {
                sc.sums.push(sums);
            }
            let m = c + self.dc_lo;
            if (m0i..m1i).contains(&m) {
                for (term_index, recipe) in self.recipes.iter().enumerate() {
                    let o = &mut out[term_index][(m - m0i) as usize * n..][..n];
                    self.gather_ring(m, recipe, sc, o);
                }
            }
        }
    }

    /// Sums the recipe's contributions for node ring `m` into `out` (n nodes). The recipe is
    /// sorted by lane shift; the entries of one shift are summed unrotated (one contiguous loop
    /// over the three coordinates each), and each shift's sum is then rotated onto the node
    /// lanes once. The order is fixed by the recipe, so every node's sum is the same whatever the
    /// split of rings among threads.
    #[inline(always)]
    fn gather_ring(&self, m: isize, recipe: &[RecipeEntry], sc: &mut Scratch, out: &mut [DVec3]) {
        let (n, n_pad) = (self.n, self.n_pad);
        let slots = sc.ring.len() as isize;
        let Scratch {
            ring,
            ring_anchor,
            acc,
            shifted,
            ..
        } = sc;
        let [ax, ay, az] = acc;
        ax[..n].fill(0.0);
        ay[..n].fill(0.0);
        az[..n].fill(0.0);
        shifted.resize(3 * n_pad, 0.0);
        let mut i = 0;
        while i < recipe.len() {
            let dk = recipe[i].dk;
            let group_end = recipe[i..]
                .iter()
                .position(|e| e.dk != dk)
                .map_or(recipe.len(), |p| i + p);
            shifted.fill(0.0);
            let mut any = false;
            for e in &recipe[i..group_end] {
                let c = m - e.dc;
                if !(0..self.rings as isize).contains(&c)
                    || self.types[e.ty].block_of_ring[c as usize] == ABSENT
                {
                    continue;
                }
                let slot = c.rem_euclid(slots) as usize;
                debug_assert_eq!(ring_anchor[slot], c);
                let src = &ring[slot][e.ty][e.output * 3 * n_pad..][..3 * n_pad];
                if e.negate {
                    sub_assign(shifted, src);
                } else {
                    add_assign(shifted, src);
                }
                any = true;
            }
            i = group_end;
            if !any {
                continue;
            }
            // Node lane k takes the element of lane (k − dk) mod n = (k + sh) mod n.
            let sh = (n - dk) % n;
            for (d, a) in [&mut *ax, &mut *ay, &mut *az].into_iter().enumerate() {
                let src = &shifted[d * n_pad..d * n_pad + n];
                let (a1, a2) = a[..n].split_at_mut(n - sh);
                add_assign(a1, &src[sh..]);
                add_assign(a2, &src[..sh]);
            }
        }
        for (k, o) in out.iter_mut().enumerate() {
            *o = DVec3::new(ax[k], ay[k], az[k]);
        }
    }
}

/// `a[i] += s[i]`. A function of its own so that its `&mut`/`&` arguments tell LLVM that the two
/// do not overlap (inlined, the guarantee stays as alias metadata), and the loop vectorises
/// without run-time overlap checks; written inline in `gather_ring`, where both come from one
/// scratch struct, it did not.
#[inline(always)]
fn add_assign(a: &mut [f64], s: &[f64]) {
    for (x, y) in a.iter_mut().zip(s) {
        *x += *y;
    }
}

/// `a[i] -= s[i]` (see [`add_assign`]).
#[inline(always)]
fn sub_assign(a: &mut [f64], s: &[f64]) {
    for (x, y) in a.iter_mut().zip(s) {
        *x -= *y;
    }
}

/// `v` as groups of LANES lanes (its length is a multiple of LANES). The kernels read inputs
/// through these and compute into local arrays, which LLVM vectorises without alias checks
/// between a dozen input and output slices.
#[inline(always)]
fn lane_groups(v: &[f64]) -> &[Lane] {
    v.as_chunks::<LANES>().0
}

/// Writes lane group g of a kernel's K outputs and of its energies.
#[inline(always)]
fn store_group<const K: usize>(
    outs: &mut [&mut [f64]; K],
    o: &[Lane; K],
    e: &mut [f64],
    en: &Lane,
    g: usize,
) {
    let lanes = g * LANES..(g + 1) * LANES;
    for (dst, src) in outs.iter_mut().zip(o) {
        dst[lanes.clone()].copy_from_slice(src);
    }
    e[lanes].copy_from_slice(en);
}

/// The first K arrays of `len` lanes of `out`.
#[inline(always)]
fn split_arrays<const K: usize>(out: &mut [f64], len: usize) -> [&mut [f64]; K] {
    let mut arrays = out.chunks_mut(len);
    std::array::from_fn(|_| &mut arrays.next().expect("output array")[..len])
}

// The lane kernels spell out, component by component, the glam expressions of the scalar
// functions they copy (dot = (x·x + y·y) + z·z; cross = (a_y b_z − b_y a_z, …); vector times
// scalar per component), so that each lane is the same bits as the scalar function (tested by
// `lane_kernels_are_the_scalar_functions_bit_for_bit`). Each reads its inputs as lane groups
// (`x[i][g]`), computes a group into local arrays and stores it with `store_group`: with no
// aliasing between a dozen inputs and outputs to prove, LLVM vectorises the loop over the lanes.

/// [`membrane_bending::hinge_forces_energy`] in lanes: `x[q·3 + d]` is coordinate d of slot q
/// (i, j, k, l); writes the force on slot q to `out[(q·3 + d)·len + h]` and the energy to `e[h]`.
#[inline(always)]
fn hinge_lanes(k_b: f64, p: [&[f64]; 3], x: &[&[Lane]; 12], out: &mut [f64], e: &mut [f64]) {
    let len = e.len();
    let mut outs = split_arrays::<12>(out, len);
    let (w, cp0, sp0) = (lane_groups(p[0]), lane_groups(p[1]), lane_groups(p[2]));
    let [ix, iy, iz, jx, jy, jz, kx, ky, kz, lx, ly, lz] = *x;
    for g in 0..len / LANES {
        let mut o = [[0.0; LANES]; 12];
        let mut en = [0.0; LANES];
        let [fix, fiy, fiz, fjx, fjy, fjz, fkx, fky, fkz, flx, fly, flz] = &mut o;
        for h in 0..LANES {
            let c = k_b * w[g][h];
            // e = rj − ri, n1 = e × (rk − ri), n2 = (ri − rj) × (rl − rj)
            let (ex, ey, ez) = (
                jx[g][h] - ix[g][h],
                jy[g][h] - iy[g][h],
                jz[g][h] - iz[g][h],
            );
            let (ax, ay, az) = (
                kx[g][h] - ix[g][h],
                ky[g][h] - iy[g][h],
                kz[g][h] - iz[g][h],
            );
            let (n1x, n1y, n1z) = (ey * az - ay * ez, ez * ax - az * ex, ex * ay - ax * ey);
            let (bx, by, bz) = (
                ix[g][h] - jx[g][h],
                iy[g][h] - jy[g][h],
                iz[g][h] - jz[g][h],
            );
            let (dx, dy, dz) = (
                lx[g][h] - jx[g][h],
                ly[g][h] - jy[g][h],
                lz[g][h] - jz[g][h],
            );
            let (n2x, n2y, n2z) = (by * dz - dy * bz, bz * dx - dz * bx, bx * dy - dx * by);
            let e2 = ex * ex + ey * ey + ez * ez;
            let n1sq = n1x * n1x + n1y * n1y + n1z * n1z;
            let n2sq = n2x * n2x + n2y * n2y + n2z * n2z;
            let pp = n1sq * n2sq;
            let degenerate = e2 == 0.0 || pp == 0.0;
            let inv_e2 = 1.0 / e2;
            let elen = e2.sqrt();
            let inv_n1n2 = 1.0 / pp.sqrt();
            let inv_p = inv_n1n2 * inv_n1n2;
            let (cx, cy, cz) = (
                n1y * n2z - n2y * n1z,
                n1z * n2x - n2z * n1x,
                n1x * n2y - n2x * n1y,
            );
            let s = (cx * ex + cy * ey + cz * ez) * (elen * inv_e2) * inv_n1n2;
            let co = (n1x * n2x + n1y * n2y + n1z * n2z) * inv_n1n2;
            let ck = elen * n2sq * inv_p;
            let cl = elen * n1sq * inv_p;
            let ak = (ax * ex + ay * ey + az * ez) * inv_e2;
            let (gx, gy, gz) = (
                lx[g][h] - ix[g][h],
                ly[g][h] - iy[g][h],
                lz[g][h] - iz[g][h],
            );
            let al = (gx * ex + gy * ey + gz * ez) * inv_e2;
            let sin_d = s * cp0[g][h] - co * sp0[g][h];
            let cos_d = co * cp0[g][h] + s * sp0[g][h];
            let a = c * sin_d;
            let (ack, acl) = (a * ck, a * cl);
            let (kfx, kfy, kfz) = (n1x * ack, n1y * ack, n1z * ack);
            let (lfx, lfy, lfz) = (n2x * acl, n2y * acl, n2z * acl);
            let (jfx, jfy, jfz) = (
                -(kfx * ak + lfx * al),
                -(kfy * ak + lfy * al),
                -(kfz * ak + lfz * al),
            );
            let (ifx, ify, ifz) = (-(kfx + lfx + jfx), -(kfy + lfy + jfy), -(kfz + lfz + jfz));
            let energy = c * membrane_bending::one_minus_cos(sin_d, cos_d);
            let keep = |v: f64| if degenerate { 0.0 } else { v };
            (fix[h], fiy[h], fiz[h]) = (keep(ifx), keep(ify), keep(ifz));
            (fjx[h], fjy[h], fjz[h]) = (keep(jfx), keep(jfy), keep(jfz));
            (fkx[h], fky[h], fkz[h]) = (keep(kfx), keep(kfy), keep(kfz));
            (flx[h], fly[h], flz[h]) = (keep(lfx), keep(lfy), keep(lfz));
            en[h] = keep(energy);
        }
        store_group(&mut outs, &o, e, &en, g);
    }
}

/// [`crate::force::area::triangle_area_gradient`] in lanes: gradients on slots 0–2 and the areas.
#[inline(always)]
fn triangle_lanes(x: &[&[Lane]; 12], out: &mut [f64], e: &mut [f64]) {
    let len = e.len();
    let mut outs = split_arrays::<9>(out, len);
    let [ix, iy, iz, jx, jy, jz, kx, ky, kz, ..] = *x;
    for g in 0..len / LANES {
        let mut o = [[0.0; LANES]; 9];
        let mut en = [0.0; LANES];
        let [gix, giy, giz, gjx, gjy, gjz, gkx, gky, gkz] = &mut o;
        for h in 0..LANES {
            // n = (rj − ri) × (rk − ri)
            let (ax, ay, az) = (
                jx[g][h] - ix[g][h],
                jy[g][h] - iy[g][h],
                jz[g][h] - iz[g][h],
            );
            let (bx, by, bz) = (
                kx[g][h] - ix[g][h],
                ky[g][h] - iy[g][h],
                kz[g][h] - iz[g][h],
            );
            let (nx, ny, nz) = (ay * bz - by * az, az * bx - bz * ax, ax * by - bx * ay);
            let l = (nx * nx + ny * ny + nz * nz).sqrt();
            let f = 0.5 / l;
            let (hx, hy, hz) = (nx * f, ny * f, nz * f);
            // gi = ½n̂ × (rk − rj), gj = ½n̂ × (ri − rk), gk = −(gi + gj)
            let (ux, uy, uz) = (
                kx[g][h] - jx[g][h],
                ky[g][h] - jy[g][h],
                kz[g][h] - jz[g][h],
            );
            let (ix_, iy_, iz_) = (hy * uz - uy * hz, hz * ux - uz * hx, hx * uy - ux * hy);
            let (vx, vy, vz) = (
                ix[g][h] - kx[g][h],
                iy[g][h] - ky[g][h],
                iz[g][h] - kz[g][h],
            );
            let (jx_, jy_, jz_) = (hy * vz - vy * hz, hz * vx - vz * hx, hx * vy - vx * hy);
            let degenerate = l == 0.0;
            let keep = |v: f64| if degenerate { 0.0 } else { v };
            (gix[h], giy[h], giz[h]) = (keep(ix_), keep(iy_), keep(iz_));
            (gjx[h], gjy[h], gjz[h]) = (keep(jx_), keep(jy_), keep(jz_));
            (gkx[h], gky[h], gkz[h]) = (keep(-(ix_ + jx_)), keep(-(iy_ + jy_)), keep(-(iz_ + jz_)));
            en[h] = keep(0.5 * l);
        }
        store_group(&mut outs, &o, e, &en, g);
    }
}

/// [`super::membrane::bond_force_energy`] in lanes: the force on node 0 and the energy.
#[inline(always)]
fn bond_lanes(k: f64, rest: &[f64], x: &[&[Lane]; 12], out: &mut [f64], e: &mut [f64]) {
    let len = e.len();
    let mut outs = split_arrays::<3>(out, len);
    let rest = lane_groups(rest);
    let [ix, iy, iz, jx, jy, jz, ..] = *x;
    for g in 0..len / LANES {
        let mut o = [[0.0; LANES]; 3];
        let mut en = [0.0; LANES];
        let [fx, fy, fz] = &mut o;
        let mut rr = [0.0; LANES];
        let mut s = [0.0; LANES];
        for h in 0..LANES {
            let (rx, ry, rz) = (
                ix[g][h] - jx[g][h],
                iy[g][h] - jy[g][h],
                iz[g][h] - jz[g][h],
            );
            rr[h] = (rx * rx + ry * ry + rz * rz).sqrt();
        }
        for h in 0..LANES {
            let d = rr[h] - rest[g][h];
            s[h] = -k * d / rr[h];
            en[h] = 0.5 * k * d * d;
        }
        for h in 0..LANES {
            let (rx, ry, rz) = (
                ix[g][h] - jx[g][h],
                iy[g][h] - jy[g][h],
                iz[g][h] - jz[g][h],
            );
            let keep = |v: f64| if rr[h] == 0.0 { 0.0 } else { v };
            (fx[h], fy[h], fz[h]) = (keep(rx * s[h]), keep(ry * s[h]), keep(rz * s[h]));
        }
        store_group(&mut outs, &o, e, &en, g);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::force::area;
    use crate::force::testing::random_points;

    /// Bits of the lane kernels against the scalar functions, including degenerate elements
    /// (coincident nodes) in some lanes.
    #[test]
    fn lane_kernels_are_the_scalar_functions_bit_for_bit() {
        let len = 24;
        let pts = random_points(7, 4 * len, 2.0);
        let mut coords: Vec<Vec<f64>> = (0..12)
            .map(|i| {
                (0..len)
                    .map(|h| pts[(i / 3) * len + h].to_array()[i % 3])
                    .collect()
            })
            .collect();
        // Lane 3: i = j (zero-length edge); lane 5: k on the edge (flat wing).
        for d in 0..3 {
            coords[3 + d][3] = coords[d][3];
            coords[6 + d][5] = 0.5 * (coords[d][5] + coords[3 + d][5]);
        }
        let x: [&[Lane]; 12] = std::array::from_fn(|i| lane_groups(&coords[i]));
        let c = |i: usize, h: usize| coords[i][h];
        let node = |q: usize, h: usize| DVec3::new(c(q * 3, h), c(q * 3 + 1, h), c(q * 3 + 2, h));
        let w: Vec<f64> = (0..len).map(|h| 0.5 + h as f64 * 0.1).collect();
        let phi0: Vec<f64> = (0..len).map(|h| 0.3 - h as f64 * 0.05).collect();
        let (cp, sp): (Vec<f64>, Vec<f64>) = phi0.iter().map(|p| (p.cos(), p.sin())).unzip();
        let mut out = vec![f64::NAN; 12 * len];
        let mut e = vec![f64::NAN; len];
        hinge_lanes(1.7, [&w, &cp, &sp], &x, &mut out, &mut e);
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits();
        for h in 0..len {
            let (f, en) = membrane_bending::hinge_forces_energy(
                1.7 * w[h],
                cp[h],
                sp[h],
                node(0, h),
                node(1, h),
                node(2, h),
                node(3, h),
            );
            assert!(same(e[h], en), "hinge energy, lane {h}");
            for q in 0..4 {
                for d in 0..3 {
                    assert!(
                        same(out[(q * 3 + d) * len + h], f[q].to_array()[d]),
                        "hinge {h} {q} {d}"
                    );
                }
            }
        }
        triangle_lanes(&x, &mut out, &mut e);
        for h in 0..len {
            let (g, a) = area::triangle_area_gradient(node(0, h), node(1, h), node(2, h));
            assert!(same(e[h], a), "triangle area, lane {h}");
            for q in 0..3 {
                for d in 0..3 {
                    assert!(
                        same(out[(q * 3 + d) * len + h], g[q].to_array()[d]),
                        "triangle {h}"
                    );
                }
            }
        }
        bond_lanes(2.3, &w, &x, &mut out, &mut e);
        for h in 0..len {
            let (f, en) =
                super::super::membrane::bond_force_energy(2.3, w[h], node(0, h), node(1, h));
            assert!(same(e[h], en), "bond energy, lane {h}");
            for d in 0..3 {
                assert!(same(out[d * len + h], f.to_array()[d]), "bond {h}");
            }
        }
        assert!(e.iter().all(|x| x.is_finite()));
    }
}
