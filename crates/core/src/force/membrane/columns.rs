//! The column path of [`MembraneEvaluator`](super::MembraneEvaluator): the four membrane terms
//! (bending, area gradient, spectrin, actin) with the block path's per-element formulas, evaluated
//! as a stencil on a mesh made of rings (the paper's cylinder: 201 rings of 48 nodes). Every
//! element type repeats around each ring, so the n elements of one type anchored on one ring are
//! computed side by side in SIMD lanes ([`super::lanes`]) and every node collects its
//! contributions from fixed lane offsets instead of element lists.
//!
//! - Types. Node `c·n + k` is node `k` of ring (column) `c`. An element with nodes
//!   `q_0 … q_{M−1}` is anchored at the ring and lane of `q_0`; its *type* is the parity of the
//!   anchor ring and the offsets (Δc, Δk mod n) of every node from `q_0`.
//!   [`ColumnEvaluator::new`] classifies every element and accepts the mesh only if each type
//!   fills whole rings (all n lanes of an anchor ring, once each); otherwise it returns `None`
//!   and the evaluator keeps the block path.
//! - Kernels. Per anchor ring and type, a lane kernel computes all n elements, reading its inputs
//!   in place from a window of node rings stored one array per coordinate, each ring's lanes
//!   repeated, so that the rotation by Δk of any slot is one contiguous slice. The kernels repeat
//!   the scalar functions operation for operation: every element contribution has the block
//!   path's bits. A spectrin bond on a hinge's edge (on the paper mesh every one but those of the
//!   two end rings) is computed by that hinge's kernel, which already has the edge and its length.
//! - Node sums. Every node sum has a fixed *recipe*, a list of (type, slot) entries; a node's sum
//!   starts from zero and adds the entries in recipe order (types in order, slots in order, the
//!   subtracted second nodes of bonds last). So each node's force has one summation order,
//!   whatever the number of threads or the split of rings among them. That order differs from
//!   the block path's (ascending element index): the two paths agree to rounding, not bitwise.
//!   [`Sums::PerTerm`] has one recipe per term; [`Sums::ElasticAndArea`], what a time step uses,
//!   has two: bending + spectrin + actin, and the unscaled area gradient. A kernel output that
//!   some node reads with a lane shift is stored with its lanes doubled, so that the gather reads
//!   every entry with one contiguous load.
//! - Order of work. Anchor rings are processed in increasing order with a sliding window of the
//!   node rings an anchor ring reads and of the anchor rings a node ring needs (Δc spans −1…2 on
//!   the paper mesh: 4 slots each, so the positions stay in the level-1 cache and the outputs in
//!   the level-2 cache); a node ring is gathered once its last anchor ring is done. Threads take
//!   contiguous ranges of node rings and recompute the few anchor rings at their edges. Energies
//!   and the total area are summed per anchor ring (lane k into partial sum k mod 8, types in
//!   order, then the 8 partial sums pairwise), then over rings in order.
//! - Instruction sets. The kernels are compiled three times, baseline, AVX2 and AVX-512F, and
//!   chosen at run time ([`Isa::detect`]). Rust never contracts a multiply and an add into an
//!   FMA, and IEEE add, multiply, divide and square root are exactly rounded in every instruction
//!   set, so all three give the same bits (tested).

use super::forces::TermSums;
use super::lanes::{
    add_partial, add_pass, bond_lanes, double_lanes, fill_window_row, hinge_lanes, lane_groups,
    sub_pass, triangle_lanes, EdgeBond, Lane, PassSums, GATHER_GROUPS, LANES, PASS,
};
use crate::mesh::Mesh;
use crate::model::ForceParams;
use glam::DVec3;
use rayon::prelude::*;
use std::collections::BTreeMap;

/// Where the node sums of one recipe go: one vector per node, or one array per coordinate.
pub(super) enum NodeOut<'a> {
    Vectors(&'a mut [DVec3]),
    Coordinates([&'a mut [f64]; 3]),
}

impl<'a> NodeOut<'a> {
    /// The first `nodes` nodes and the rest.
    fn split_at(self, nodes: usize) -> (Self, Self) {
        match self {
            NodeOut::Vectors(v) => {
                let (a, b) = v.split_at_mut(nodes);
                (NodeOut::Vectors(a), NodeOut::Vectors(b))
            }
            NodeOut::Coordinates([x, y, z]) => {
                let (x1, x2) = x.split_at_mut(nodes);
                let (y1, y2) = y.split_at_mut(nodes);
                let (z1, z2) = z.split_at_mut(nodes);
                (
                    NodeOut::Coordinates([x1, y1, z1]),
                    NodeOut::Coordinates([x2, y2, z2]),
                )
            }
        }
    }

    fn len(&self) -> usize {
        match self {
            NodeOut::Vectors(v) => v.len(),
            NodeOut::Coordinates(c) => c[0].len(),
        }
    }
}

/// Which node sums an evaluation produces.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Sums {
    /// Four: bending, area gradient, spectrin, actin (for `axonjam forces` and the tests).
    PerTerm,
    /// Two: bending + spectrin + actin in one sum, the area gradient in the other (what the
    /// integrator needs: the area gradient is scaled by a factor known only once every triangle
    /// is done).
    ElasticAndArea,
}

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
    /// All three, from the narrowest to the widest.
    pub const ALL: [Isa; 3] = [Isa::Baseline, Isa::Avx2, Isa::Avx512];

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
        Self::ALL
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
    parity: usize,
    offsets: Vec<(isize, usize)>,
    /// A hinge type: the spectrin type on its edge (same parity, nodes i, j), computed by the
    /// hinge kernel where both are present (it shares |r_j − r_i| and skips the bond's loads
    /// and square root). A spectrin type: the hinge type that computes it there.
    edge_partner: Option<usize>,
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
    /// (n − Δk) mod n: node lane k reads the element stored at lane k + shift.
    shift: usize,
    negate: bool,
}

/// The gather's sources, precomputed per recipe and node ring: offsets into `Scratch::ring`, the
/// added ones then the subtracted ones. They depend on the node ring only (ring c's window slot
/// is `c & slot_mask` whatever range a thread has); computed per evaluation, they would cost
/// ≈ 1,000 instructions per ring.
#[derive(Clone, Debug, Default)]
struct GatherSources {
    offsets: Vec<u32>,
    /// `[start, end of the added, end]` into `offsets`, at `recipe · rings + m`.
    ranges: Vec<[u32; 3]>,
}

impl GatherSources {
    fn of(&self, recipe: usize, rings: usize, m: usize) -> (&[u32], &[u32]) {
        let [a, b, c] = self.ranges[recipe * rings + m].map(|x| x as usize);
        (&self.offsets[a..b], &self.offsets[b..c])
    }
}

/// Work arrays of one thread's range of rings.
#[derive(Clone, Debug, Default)]
struct Scratch {
    /// Positions of the node rings the current anchor ring reads, structure of arrays, each
    /// ring's lanes repeated: `window[d][(c & slot_mask)·(2n + n_pad) + j]` is coordinate d of
    /// node (c, j mod n).
    window: [Vec<f64>; 3],
    /// Kernel outputs of the window's anchor rings, one array per coordinate: output o of type
    /// `ty` in window slot `slot` is the block of `stride` lanes at `slot·slot_len +
    /// type_base[ty] + o·stride`. The kernel writes lanes 0..n_pad; an output some node reads
    /// with a lane shift also has lanes n..n + n_pad, a copy of 0..n_pad, so that a rotated read
    /// of any n lanes is one contiguous slice.
    ring: [Vec<f64>; 3],
    /// The anchor ring each window slot holds.
    ring_anchor: Vec<isize>,
    energy: Vec<f64>,
    /// The energies of the spectrin bonds a hinge kernel computes alongside.
    bond_energy: Vec<f64>,
    sums: Vec<TermSums>,
}

/// The column fast path (see the module doc).
#[derive(Clone, Debug)]
pub(super) struct ColumnEvaluator {
    n: usize,
    n_pad: usize,
    rings: usize,
    types: Vec<ElementType>,
    /// The recipes of [`Sums::PerTerm`] (4) and of [`Sums::ElasticAndArea`] (2).
    per_term: Vec<Vec<RecipeEntry>>,
    elastic_and_area: Vec<Vec<RecipeEntry>>,
    /// Their gather sources.
    per_term_sources: GatherSources,
    elastic_and_area_sources: GatherSources,
    /// Lanes of one output block in `Scratch::ring` (n + n_gather), `n_gather` being n_pad
    /// rounded up to whole gather passes.
    stride: usize,
    n_gather: usize,
    /// Offset of each type's outputs within a slot, and the length of a slot.
    type_base: Vec<usize>,
    slot_len: usize,
    /// Per type and output: read with a lane shift by some recipe (so its lanes are doubled).
    doubled: Vec<Vec<bool>>,
    dc_lo: isize,
    dc_hi: isize,
    /// Window slots − 1: the anchor rings a node ring needs (dc_hi − dc_lo + 1) rounded up to
    /// a power of two, so that ring c's slot is `c & slot_mask` (`rem_euclid` is an integer
    /// division, and the gather needs a slot for every recipe entry of every ring).
    slot_mask: isize,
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
    pub(super) fn new(mesh: &Mesh) -> Option<Self> {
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
        for ((term, parity, offsets), per_ring) in builders {
            let mut ty = ElementType {
                term,
                parity,
                offsets,
                edge_partner: None,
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
        for h in 0..types.len() {
            if types[h].term != Term::Bending {
                continue;
            }
            let edge = &types[h].offsets[..2];
            let partner = (0..types.len()).find(|&b| {
                types[b].term == Term::Spectrin
                    && types[b].edge_partner.is_none()
                    && types[b].parity == types[h].parity
                    && types[b].offsets == edge
            });
            if let Some(b) = partner {
                types[h].edge_partner = Some(b);
                types[b].edge_partner = Some(h);
            }
        }
        let (mut dc_lo, mut dc_hi) = (0isize, 0isize);
        for ty in &types {
            for &(dc, _) in &ty.offsets {
                dc_lo = dc_lo.min(dc);
                dc_hi = dc_hi.max(dc);
            }
        }
        // A node's sum runs over its recipe in this order: types in order, slots in order, the
        // subtracted entries (second nodes of bonds) after the added ones.
        let entries_of = |term: Term| -> Vec<RecipeEntry> {
            let mut r = Vec::new();
            for (t, ty) in types.iter().enumerate().filter(|(_, ty)| ty.term == term) {
                for (slot, &(dc, dk)) in ty.offsets.iter().enumerate() {
                    let bond = term.outputs() == 1;
                    r.push(RecipeEntry {
                        ty: t,
                        output: if bond { 0 } else { slot },
                        dc,
                        shift: (n - dk) % n,
                        negate: bond && slot == 1,
                    });
                }
            }
            r
        };
        let per_term: Vec<Vec<RecipeEntry>> = TERMS.iter().map(|&t| entries_of(t)).collect();
        let elastic_and_area = vec![
            [Term::Bending, Term::Spectrin, Term::Actin]
                .into_iter()
                .flat_map(entries_of)
                .collect(),
            entries_of(Term::Area),
        ];
        let mut doubled: Vec<Vec<bool>> = types
            .iter()
            .map(|t| vec![false; t.term.outputs()])
            .collect();
        for e in per_term.iter().chain(&elastic_and_area).flatten() {
            doubled[e.ty][e.output] |= e.shift != 0;
        }
        let n_gather = n_pad.div_ceil(GATHER_GROUPS * LANES) * GATHER_GROUPS * LANES;
        let stride = n + n_gather;
        let mut type_base = Vec::with_capacity(types.len());
        let mut slot_len = 0;
        for t in &types {
            type_base.push(slot_len);
            slot_len += t.term.outputs() * stride;
        }
        let mut ev = Self {
            n,
            n_pad,
            rings,
            types,
            per_term,
            elastic_and_area,
            per_term_sources: GatherSources::default(),
            elastic_and_area_sources: GatherSources::default(),
            stride,
            n_gather,
            type_base,
            slot_len,
            doubled,
            dc_lo,
            dc_hi,
            slot_mask: ((dc_hi - dc_lo + 1) as usize).next_power_of_two() as isize - 1,
            isa: Isa::detect(),
            scratch: Vec::new(),
        };
        ev.per_term_sources = ev.gather_sources(&ev.per_term);
        ev.elastic_and_area_sources = ev.gather_sources(&ev.elastic_and_area);
        Some(ev)
    }

    /// The gather sources of `recipes` for every node ring (see [`GatherSources`]).
    fn gather_sources(&self, recipes: &[Vec<RecipeEntry>]) -> GatherSources {
        let mut g = GatherSources::default();
        let offset = |e: &RecipeEntry, c: isize| -> u32 {
            let slot = (c & self.slot_mask) as usize;
            // Node lane k takes the element of lane (k − dk) mod n, stored at lane k + shift.
            let o = slot * self.slot_len + self.type_base[e.ty] + e.output * self.stride + e.shift;
            u32::try_from(o).expect("ring buffer offsets fit in 32 bits")
        };
        for recipe in recipes {
            for m in 0..self.rings as isize {
                let present = |e: &&RecipeEntry| {
                    let c = m - e.dc;
                    (0..self.rings as isize).contains(&c)
                        && self.types[e.ty].block_of_ring[c as usize] != ABSENT
                };
                let start = g.offsets.len() as u32;
                for negate in [false, true] {
                    let entries = recipe.iter().filter(|e| e.negate == negate).filter(present);
                    g.offsets.extend(entries.map(|e| offset(e, m - e.dc)));
                    if !negate {
                        g.ranges.push([start, g.offsets.len() as u32, 0]);
                    }
                }
                g.ranges.last_mut().expect("just pushed")[2] = g.offsets.len() as u32;
            }
        }
        g
    }

    fn recipes(&self, sums: Sums) -> &[Vec<RecipeEntry>] {
        match sums {
            Sums::PerTerm => &self.per_term,
            Sums::ElasticAndArea => &self.elastic_and_area,
        }
    }

    fn sources(&self, sums: Sums) -> &GatherSources {
        match sums {
            Sums::PerTerm => &self.per_term_sources,
            Sums::ElasticAndArea => &self.elastic_and_area_sources,
        }
    }

    pub(super) fn set_isa(&mut self, isa: Isa) {
        self.isa = isa;
    }

    /// Evaluates every term at `pos` into `out`, one destination per sum of `sums` ([`Sums`];
    /// the area sum is Σ_f ∇A_f, unscaled); returns the sums of the energies and areas over all
    /// rings. `parallel` splits the rings among rayon's threads (same bits).
    pub(super) fn evaluate(
        &mut self,
        pos: &[DVec3],
        params: &ForceParams,
        parallel: bool,
        sums: Sums,
        out: Vec<NodeOut<'_>>,
    ) -> TermSums {
        assert_eq!(
            out.len(),
            self.recipes(sums).len(),
            "one destination per sum"
        );
        assert!(out.iter().all(|o| o.len() == pos.len()), "node count");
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
        let mut rest = out;
        for (p, sc) in scratch.iter_mut().enumerate() {
            let len = (bounds[p + 1] - bounds[p]) * self.n;
            let (mine, others): (Vec<_>, Vec<_>) =
                rest.into_iter().map(|o| o.split_at(len)).unzip();
            rest = others;
            jobs.push((bounds[p], bounds[p + 1], sc, mine));
        }
        let this = &*self;
        let run = |(m0, m1, sc, mut out): (usize, usize, &mut Scratch, Vec<NodeOut<'_>>)| {
            this.dispatch(pos, params, m0, m1, sums, sc, &mut out);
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

    // `rings` and its per-instruction-set wrappers take the same arguments, passed through.
    #[allow(clippy::too_many_arguments)]
    #[allow(unsafe_code)]
    fn dispatch(
        &self,
        pos: &[DVec3],
        params: &ForceParams,
        m0: usize,
        m1: usize,
        sums: Sums,
        sc: &mut Scratch,
        out: &mut [NodeOut<'_>],
    ) {
        match self.isa {
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => {
                // SAFETY: `Isa::Avx512` is only set when `Isa::detect` found AVX-512F on this
                // CPU (or by a test that checked `Isa::available`).
                unsafe { self.rings_avx512(pos, params, m0, m1, sums, sc, out) }
            }
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => {
                // SAFETY: as above, for AVX2.
                unsafe { self.rings_avx2(pos, params, m0, m1, sums, sc, out) }
            }
            _ => self.rings(pos, params, m0, m1, sums, sc, out),
        }
    }

    // `rings` and its per-instruction-set wrappers take the same arguments, passed through.
    #[allow(clippy::too_many_arguments)]
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    fn rings_avx512(
        &self,
        pos: &[DVec3],
        params: &ForceParams,
        m0: usize,
        m1: usize,
        sums: Sums,
        sc: &mut Scratch,
        out: &mut [NodeOut<'_>],
    ) {
        self.rings(pos, params, m0, m1, sums, sc, out)
    }

    // `rings` and its per-instruction-set wrappers take the same arguments, passed through.
    #[allow(clippy::too_many_arguments)]
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn rings_avx2(
        &self,
        pos: &[DVec3],
        params: &ForceParams,
        m0: usize,
        m1: usize,
        sums: Sums,
        sc: &mut Scratch,
        out: &mut [NodeOut<'_>],
    ) {
        self.rings(pos, params, m0, m1, sums, sc, out)
    }

    /// Node rings `m0..m1`: their forces into `out` (indexed from node `m0·n`), and the sums of
    /// anchor rings `m0..m1` into `sc.sums`.
    // `rings` and its per-instruction-set wrappers take the same arguments, passed through.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn rings(
        &self,
        pos: &[DVec3],
        params: &ForceParams,
        m0: usize,
        m1: usize,
        sums: Sums,
        sc: &mut Scratch,
        out: &mut [NodeOut<'_>],
    ) {
        let (n, n_pad) = (self.n, self.n_pad);
        let rings = self.rings as isize;
        let (m0i, m1i) = (m0 as isize, m1 as isize);
        let recipes = self.recipes(sums);
        let sources = self.sources(sums);
        // A step needs the total area but no energy: its kernels skip them (the hinge energy
        // costs a division).
        let energies = sums == Sums::PerTerm;
        // Each ring's lanes repeated (stride 2n + n_pad), so that a rotation by any Δk ∈ [0, n)
        // is one contiguous slice of n_pad lanes, read by the kernels in place. A sliding window:
        // anchor ring c reads node rings c + dc_lo ..= c + dc_hi, ring r in slot r & slot_mask
        // (as many slots as a node ring has anchor rings), so the window stays in the level-1
        // cache (a copy of a thread's whole range, 3 × 231 kB for the paper mesh, would stream
        // through the level-2 cache and be read back from it four times).
        let wstride = 2 * n + n_pad;
        let slots = (self.slot_mask + 1) as usize;
        for w in &mut sc.window {
            w.resize(slots * wstride, 0.0);
        }
        // The rings the first anchor ring reads but its own iteration does not load.
        let c_first = m0i - self.dc_hi;
        for r in c_first + self.dc_lo..c_first + self.dc_hi {
            self.load_window_row(&mut sc.window, pos, r);
        }
        for r in &mut sc.ring {
            r.resize(slots * self.slot_len, 0.0);
        }
        sc.ring_anchor.clear();
        sc.ring_anchor.resize(slots, isize::MIN);
        sc.energy.resize(n_pad, 0.0);
        sc.bond_energy.resize(n_pad, 0.0);
        sc.sums.clear();
        let (k_b, k_s, k_a) = (params.k_b, params.k_s, params.k_a);
        // Anchor ring c, then node ring c + dc_lo once every anchor it needs is done.
        for c in (m0i - self.dc_hi)..=(m1i - 1 - self.dc_lo) {
            self.load_window_row(&mut sc.window, pos, c + self.dc_hi);
            let slot = (c & self.slot_mask) as usize;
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
                    // The spectrin bond on a hinge's edge, where both are present, is computed by
                    // the hinge kernel (`edge_partner`).
                    let partner_block = |other: usize| {
                        let b = self.types[other].block_of_ring[c as usize];
                        (b != ABSENT).then_some(b as usize)
                    };
                    let fused = match (ty.term, ty.edge_partner) {
                        (Term::Bending, Some(b)) => partner_block(b).map(|block_b| (b, block_b)),
                        (Term::Spectrin, Some(h)) if partner_block(h).is_some() => continue,
                        _ => None,
                    };
                    // Lane k of slot q is node (c + dc, (k + dk) mod n).
                    let window = &sc.window;
                    let x: [&[Lane]; 12] = std::array::from_fn(|i| {
                        let (q, d) = (i / 3, i % 3);
                        let (dc, dk) = ty.offsets.get(q).copied().unwrap_or((0, 0));
                        let base = ((c + dc) & self.slot_mask) as usize * wstride + dk;
                        lane_groups(&window[d][base..base + n_pad])
                    });
                    let p = |i: usize| &ty.params[i][block * n_pad..(block + 1) * n_pad];
                    let base = slot * self.slot_len + self.type_base[t];
                    let (ring, e) = (&mut sc.ring, &mut sc.energy);
                    let stride = self.stride;
                    match (ty.term, fused) {
                        (Term::Bending, Some((b, block_b))) => {
                            let base_b = slot * self.slot_len + self.type_base[b];
                            let (out, bond_out) =
                                hinge_and_bond_arrays(ring, base, base_b, stride, n_pad);
                            let rest = &self.types[b].params[0][block_b * n_pad..][..n_pad];
                            let bond = EdgeBond {
                                k: k_s,
                                rest,
                                outs: bond_out,
                                e: &mut sc.bond_energy,
                            };
                            let p = [p(0), p(1), p(2)];
                            if energies {
                                hinge_lanes::<true, true>(k_b, p, &x, out, e, bond)
                            } else {
                                hinge_lanes::<false, true>(k_b, p, &x, out, e, bond)
                            }
                        }
                        (Term::Bending, _) => {
                            let out = output_arrays(ring, base, stride, n_pad);
                            let p = [p(0), p(1), p(2)];
                            let bond = EdgeBond::none();
                            if energies {
                                hinge_lanes::<true, false>(k_b, p, &x, out, e, bond)
                            } else {
                                hinge_lanes::<false, false>(k_b, p, &x, out, e, bond)
                            }
                        }
                        (Term::Area, _) => {
                            triangle_lanes(&x, output_arrays(ring, base, stride, n_pad), e)
                        }
                        (Term::Spectrin | Term::Actin, _) => {
                            let k = if ty.term == Term::Spectrin { k_s } else { k_a };
                            let out = output_arrays(ring, base, stride, n_pad);
                            if energies {
                                bond_lanes::<true>(k, p(0), &x, out, e)
                            } else {
                                bond_lanes::<false>(k, p(0), &x, out, e)
                            }
                        }
                    }
                    let mut computed = [(t, base), (t, base)];
                    if let Some((b, _)) = fused {
                        computed[1] = (b, slot * self.slot_len + self.type_base[b]);
                    }
                    for &(u, start_u) in &computed[..1 + fused.is_some() as usize] {
                        for (o, _) in self.doubled[u].iter().enumerate().filter(|d| *d.1) {
                            let start = start_u + o * stride;
                            for r in ring.iter_mut() {
                                double_lanes(&mut r[start..start + n + n_pad], n);
                            }
                        }
                    }
                    if !energies && ty.term != Term::Area {
                        continue;
                    }
                    if fused.is_some() {
                        add_partial(&mut partial[Term::Spectrin as usize], &sc.bond_energy[..n]);
                    }
                    add_partial(&mut partial[ty.term as usize], &sc.energy[..n]);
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
                // The sources assume every anchor ring m needs sits in its slot.
                debug_assert!((self.dc_lo..=self.dc_hi).all(|dc| {
                    let c = m - dc;
                    !(0..rings).contains(&c) || sc.ring_anchor[(c & self.slot_mask) as usize] == c
                }));
                for (r, o) in out.iter_mut().enumerate().take(recipes.len()) {
                    let (plus, minus) = sources.of(r, self.rings, m as usize);
                    self.gather_ring(plus, minus, &sc.ring, o, (m - m0i) as usize * n);
                }
            }
        }
    }

    /// Node ring `r`'s positions into its window slot (`r & slot_mask`), if the mesh has it.
    /// A method, not a closure in `rings`: as a closure it scalarises two kernels.
    #[inline(always)]
    fn load_window_row(&self, window: &mut [Vec<f64>; 3], pos: &[DVec3], r: isize) {
        if !(0..self.rings as isize).contains(&r) {
            return;
        }
        let (n, n_pad) = (self.n, self.n_pad);
        let at = (r & self.slot_mask) as usize * (2 * n + n_pad);
        fill_window_row(window, at, &pos[r as usize * n..][..n], n_pad);
    }

    /// Sums the recipe's contributions for node ring `m` into nodes `at..at + n` of `out`. Each
    /// node's sum starts from zero and runs over the recipe in its order (the subtracted entries
    /// last), so it is the same bits whatever the split of rings among threads. A pass sums
    /// GATHER_GROUPS lane groups of all three coordinates in registers: one load and one add per
    /// entry and lane group, the rotation by Δk folded into the load offset (the doubled lanes of
    /// `Scratch::ring`).
    #[inline(always)]
    fn gather_ring(
        &self,
        plus: &[u32],
        minus: &[u32],
        ring: &[Vec<f64>; 3],
        out: &mut NodeOut<'_>,
        at: usize,
    ) {
        let n = self.n;
        // Three slices of one length, so that the three bounds checks of a pass's loads are
        // one comparison.
        let [rx, ry, rz] = ring;
        let len = rx.len();
        let ring = [&rx[..], &ry[..len], &rz[..len]];
        for j in (0..self.n_gather).step_by(PASS) {
            let mut acc: PassSums = [[0.0; LANES]; 3 * GATHER_GROUPS];
            for &s in plus {
                add_pass(&mut acc, ring, s as usize + j);
            }
            for &s in minus {
                sub_pass(&mut acc, ring, s as usize + j);
            }
            let lanes = n.saturating_sub(j).min(PASS);
            let coordinate = |d: usize| -> [f64; PASS] {
                std::array::from_fn(|l| acc[d * GATHER_GROUPS + l / LANES][l % LANES])
            };
            let (x, y, z) = (coordinate(0), coordinate(1), coordinate(2));
            let (x, y, z) = (&x[..lanes], &y[..lanes], &z[..lanes]);
            match out {
                NodeOut::Vectors(v) => {
                    for (l, o) in v[at + j..at + j + lanes].iter_mut().enumerate() {
                        *o = DVec3::new(x[l], y[l], z[l]);
                    }
                }
                // Whole passes as fixed-size copies (vector stores; a copy of a run-time length
                // is a call to memmove).
                NodeOut::Coordinates([ox, oy, oz]) if lanes == PASS => {
                    ox[at + j..][..PASS].copy_from_slice(x);
                    oy[at + j..][..PASS].copy_from_slice(y);
                    oz[at + j..][..PASS].copy_from_slice(z);
                }
                NodeOut::Coordinates([ox, oy, oz]) => {
                    ox[at + j..at + j + lanes].copy_from_slice(x);
                    oy[at + j..at + j + lanes].copy_from_slice(y);
                    oz[at + j..at + j + lanes].copy_from_slice(z);
                }
            }
        }
    }
}

/// The 12 output arrays of a hinge type's block at `base` and the 3 of its edge's spectrin
/// type's block at `base_b` (after it: types are ordered by term, bending first).
#[inline(always)]
fn hinge_and_bond_arrays(
    ring: &mut [Vec<f64>; 3],
    base: usize,
    base_b: usize,
    stride: usize,
    len: usize,
) -> ([&mut [f64]; 12], [&mut [f64]; 3]) {
    assert!(
        base + 4 * stride <= base_b,
        "spectrin block after the hinge block"
    );
    let [rx, ry, rz] = ring;
    let (lx, hx) = rx.split_at_mut(base_b);
    let (ly, hy) = ry.split_at_mut(base_b);
    let (lz, hz) = rz.split_at_mut(base_b);
    let mut hinge = [lx, ly, lz].map(|r| r[base..base + 4 * stride].chunks_mut(stride));
    let mut bond = [hx, hy, hz].map(|r| r[..stride].chunks_mut(stride));
    (
        std::array::from_fn(|i| &mut hinge[i % 3].next().expect("hinge block")[..len]),
        std::array::from_fn(|i| &mut bond[i % 3].next().expect("bond block")[..len]),
    )
}

/// The K = 3·outputs kernel output arrays of one type's block at `base` in `ring`: array
/// `o·3 + d` is lanes 0..len of output o's block in coordinate d.
#[inline(always)]
fn output_arrays<const K: usize>(
    ring: &mut [Vec<f64>; 3],
    base: usize,
    stride: usize,
    len: usize,
) -> [&mut [f64]; K] {
    let mut blocks = ring
        .each_mut()
        .map(|r| r[base..base + K / 3 * stride].chunks_mut(stride));
    std::array::from_fn(|i| &mut blocks[i % 3].next().expect("output block")[..len])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On the paper mesh every spectrin bond lies on a hinge's edge (except at the two end
    /// rings, which have no hinge): all six spectrin types have a hinge partner of their
    /// parity, and the pairs are mutual. (That the paired evaluation gives the right forces is
    /// `column_path_agrees_with_the_block_path`.)
    #[test]
    fn every_spectrin_type_of_the_paper_mesh_rides_on_a_hinge() {
        let mesh = Mesh::cylinder(&crate::model::AxonSpec::paper());
        let ev = ColumnEvaluator::new(&mesh).expect("the cylinder is made of rings");
        let spectrin: Vec<usize> = (0..ev.types.len())
            .filter(|&t| ev.types[t].term == Term::Spectrin)
            .collect();
        assert_eq!(spectrin.len(), 6);
        for &b in &spectrin {
            let h = ev.types[b].edge_partner.expect("a hinge partner");
            assert_eq!(ev.types[h].term, Term::Bending);
            assert_eq!(ev.types[h].edge_partner, Some(b));
            assert_eq!(ev.types[h].offsets[..2], ev.types[b].offsets[..]);
        }
    }
}
