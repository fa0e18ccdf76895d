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
//! ≈ 950 µs (baseline SSE2), ≈ 700 µs (AVX2), ≈ 570 µs (AVX-512) for the four per-term sums
//! (session 3); a step's two sums with AVX-512, 446–484 µs (session 4).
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
//! - Node forces: every node sum has a fixed *recipe*, a list of (type, slot) pairs; a node's
//!   sum starts from zero and adds the entries in recipe order (types in order, slots in order,
//!   the subtracted second nodes of bonds last). So each node's force has one fixed summation
//!   order, independent of the number of threads or of how the rings are split among them. The
//!   order differs from the block path's (ascending element index), so the two agree to
//!   rounding, not bitwise. [`Sums::PerTerm`] has one recipe per term (for `axonjam forces`);
//!   [`Sums::ElasticAndArea`], what a time step uses, has two: bending + spectrin + actin, and
//!   the area gradient, whose factor is known only once every triangle is done.
//! - The gather reads the kernels' outputs in place: an output some node reads with a lane shift
//!   Δk is stored with its lanes doubled, so the rotated read is a contiguous load, and one pass
//!   sums 16 lanes of all three coordinates in six vector registers, one load and one add per
//!   recipe entry (the earlier version summed each shift into a temporary array and rotated it:
//!   ≈ 40 % more memory traffic, and its `+=` into memory waited on the previous store).
//! - A spectrin bond on a hinge's edge (every one on the paper mesh but those of the two end
//!   rings) is computed by that hinge's kernel, which already has r_i − r_j and |r_j − r_i|:
//!   the bond's loads and square root are saved (≈ 7 % of a step's evaluation), and its bits are
//!   still those of `bond_force_energy` (tested lane by lane).
//! - Rings are processed in increasing order with a sliding window of the anchor rings a node ring
//!   needs (Δc spans −1…2 on the paper mesh: 4 rings, ~200 kB of outputs, in the level-2 cache)
//!   and one of the node rings an anchor ring reads (4 rings, 14 kB, in the level-1 cache; until
//!   session 5 the positions of a thread's whole range were copied up front, 3 × 231 kB for the
//!   paper mesh, read back four times: −5 % of a step's serial evaluation, same bits); threads
//!   take contiguous ranges of node rings and recompute the few anchor rings at their edges.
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
//! `std::array::from_fn`, the bond kernel as one loop, a helper indexing the 12 inputs for the
//! coordinate differences instead of the spelled-out `jx[g][h] - ix[g][h]`: every kernel went
//! scalar, 24 `vsqrtsd`; even a closure for the doubling after the kernels in `rings`, which
//! scalarised the bond kernel, and one for filling a window row, which scalarised two kernels,
//! 4 `vsqrtsd`, 5 `vdivsd`, and made the evaluation 2.7 times slower). After touching this
//! file, check the
//! square roots and divisions of the AVX-512 path, `objdump -d target/release/axonjam | awk
//! '/rings_avx512.*>:$/{f=1} f&&/^$/{f=0} f' | grep -cE 'vsqrtpd'` (and `vdivpd`): packed
//! `vsqrtpd` 11 times and packed `vdivpd` 11 times (the four hinge kernels, with and without
//! energy and with and without their edge's bond, 2 square roots each and 2, 1, 3, 2
//! divisions; triangle 1 and 1; the bond kernel with and without energy 1 and 1 each), no
//! scalar `vsqrtsd`/`vdivsd` (a scalarised kernel shows 8 or 16 of those), and no scalar
//! `vaddsd` but the 14 of the energy sums' remainder lanes (which do not run on the paper mesh;
//! the gather's adds are packed, and written as an in-place `+=` on an array they were
//! scalarised, 48 `vaddsd` and as many stack stores). Then
//! compare the ignored test `membrane_timing` (serial AVX-512 evaluation for a step, session 4:
//! 446–484 µs best of 40 on the development VM, whose speed varied by ±30 % that day; session 5,
//! with the sliding position window: 425–437 µs against 451–466 µs for session 4's code,
//! interleaved).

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
/// Lane groups one gather pass sums at once: 2 groups × 3 coordinates = 6 independent chains of
/// adds, enough to hide the add latency, few enough to stay in registers with AVX2.
const GATHER_GROUPS: usize = 2;

/// Where the node sums of one recipe go: one vector per node, or one array per coordinate.
pub(crate) enum NodeOut<'a> {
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
pub(crate) enum Sums {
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
/// is `c & slot_mask` whatever range a thread has), and computing them per ring and evaluation
/// cost ≈ 1,000 instructions per ring.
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
pub(crate) struct ColumnEvaluator {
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

    pub(crate) fn set_isa(&mut self, isa: Isa) {
        self.isa = isa;
    }

    /// Evaluates every term at `pos` into `out`, one destination per sum of `sums` ([`Sums`];
    /// the area sum is Σ_f ∇A_f, unscaled); returns the sums of the energies and areas over all
    /// rings. `parallel` splits the rings among rayon's threads (same bits).
    pub(crate) fn evaluate(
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
        // cache (a copy of the whole range, 3 × 231 kB for the paper mesh, streamed through
        // the level-2 cache and was read back from it four times).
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
    /// A method, not a closure in `rings`: as a closure it scalarised two kernels.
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

/// Writes node ring `ring` (n nodes) into the window row at `at` of each coordinate: its lanes
/// three times (lanes 0..n, n..2n, 2n..2n + n_pad), so that every rotation is one contiguous
/// slice. Every coordinate goes to its three places in one loop (extending the rows and copying
/// within them took two memmove calls per ring and coordinate).
#[inline(always)]
fn fill_window_row(window: &mut [Vec<f64>; 3], at: usize, ring: &[DVec3], n_pad: usize) {
    let n = ring.len();
    for (d, w) in window.iter_mut().enumerate() {
        let row = &mut w[at..at + 2 * n + n_pad];
        let (first, rest) = row.split_at_mut(n);
        let (second, third) = rest.split_at_mut(n);
        for (((a, b), c), p) in first
            .iter_mut()
            .zip(&mut *second)
            .zip(&mut *third)
            .zip(ring)
        {
            let v = p[d];
            (*a, *b, *c) = (v, v, v);
        }
        // Padded lanes (none on the paper mesh, whose n = 48 is whole groups).
        third[n..n_pad].copy_from_slice(&first[..n_pad - n]);
    }
}

/// `block[n + i] = block[i]` for i < block.len() − n, one lane group at a time (a copy of a
/// run-time length is a call to memmove, and this runs for every shifted output of every ring).
/// Where the two ranges overlap (n < n_pad) the lanes written are the values already there:
/// padded lane n + i holds element i mod n too.
#[inline(always)]
fn double_lanes(block: &mut [f64], n: usize) {
    let len = block.len() - n;
    for g in 0..len / LANES {
        let v: Lane = block[g * LANES..][..LANES].try_into().expect("lane group");
        block[n + g * LANES..][..LANES].copy_from_slice(&v);
    }
    for i in len / LANES * LANES..len {
        block[n + i] = block[i];
    }
}

/// Lanes one gather pass sums.
const PASS: usize = GATHER_GROUPS * LANES;

/// The PASS lanes at `s` of each coordinate. All bounds are checked before any add, which is
/// what lets LLVM keep the accumulators in vector registers (checked between the adds, it kept
/// them in memory, one scalar add at a time, for the panic path's sake).
#[inline(always)]
fn pass_sources<'r>(ring: [&'r [f64]; 3], s: usize) -> [&'r [f64; PASS]; 3] {
    let [x, y, z] = ring;
    let get = |r: &'r [f64]| -> &'r [f64; PASS] { r[s..s + PASS].try_into().expect("gather pass") };
    [get(x), get(y), get(z)]
}

/// One gather pass's accumulators: lane group g of coordinate d is `acc[d·GATHER_GROUPS + g]`.
type PassSums = [Lane; 3 * GATHER_GROUPS];

/// `acc += ring[.][s ..]` for one gather pass. Each group is a value (`a + b` lane by lane, a
/// new array) rather than an in-place `+=` on an array the caller later slices: that shape keeps
/// the accumulators in vector registers across the loop over sources; the in-place one was
/// scalarised, with every lane stored to the stack after every add.
#[inline(always)]
fn add_pass(acc: &mut PassSums, ring: [&[f64]; 3], s: usize) {
    let src = pass_sources(ring, s);
    for (i, a) in acc.iter_mut().enumerate() {
        let b = lane_group(src[i / GATHER_GROUPS], i % GATHER_GROUPS);
        *a = std::array::from_fn(|h| a[h] + b[h]);
    }
}

/// `acc −= ring[.][s ..]` (see [`add_pass`]).
#[inline(always)]
fn sub_pass(acc: &mut PassSums, ring: [&[f64]; 3], s: usize) {
    let src = pass_sources(ring, s);
    for (i, a) in acc.iter_mut().enumerate() {
        let b = lane_group(src[i / GATHER_GROUPS], i % GATHER_GROUPS);
        *a = std::array::from_fn(|h| a[h] - b[h]);
    }
}

/// Lane group g of a pass's lanes.
#[inline(always)]
fn lane_group(pass: &[f64; PASS], g: usize) -> &Lane {
    pass[g * LANES..(g + 1) * LANES]
        .try_into()
        .expect("lane group")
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

/// Lane k of `e` into partial sum k mod LANES.
#[inline(always)]
fn add_partial(acc: &mut Lane, e: &[f64]) {
    let (whole, rest) = e.as_chunks::<LANES>();
    for g in whole {
        for (a, x) in acc.iter_mut().zip(g) {
            *a += x;
        }
    }
    for (a, x) in acc.iter_mut().zip(rest) {
        *a += x;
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

/// The spectrin bond on a hinge's edge, for [`hinge_lanes`] with `BOND`: its constant, rest
/// lengths, force on node i (the hinge's i; j gets the negative) and energies.
struct EdgeBond<'a> {
    k: f64,
    rest: &'a [f64],
    outs: [&'a mut [f64]; 3],
    e: &'a mut [f64],
}

impl EdgeBond<'_> {
    /// For a hinge kernel without its bond (never read).
    fn none() -> Self {
        EdgeBond {
            k: 0.0,
            rest: &[],
            outs: [&mut [], &mut [], &mut []],
            e: &mut [],
        }
    }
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

// The lane kernels spell out, component by component, the glam expressions of the scalar
// functions they copy (dot = (x·x + y·y) + z·z; cross = (a_y b_z − b_y a_z, …); vector times
// scalar per component), so that each lane is the same bits as the scalar function (tested by
// `lane_kernels_are_the_scalar_functions_bit_for_bit`). Each reads its inputs as lane groups
// (`x[i][g]`), computes a group into local arrays and stores it with `store_group`: with no
// aliasing between a dozen inputs and outputs to prove, LLVM vectorises the loop over the lanes.

/// [`membrane_bending::hinge_forces_energy`] in lanes: `x[q·3 + d]` is coordinate d of slot q
/// (i, j, k, l); writes the force on slot q to `out[(q·3 + d)·len + h]` and the energy to `e[h]`.
#[inline(always)]
fn hinge_lanes<const ENERGY: bool, const BOND: bool>(
    k_b: f64,
    p: [&[f64]; 3],
    x: &[&[Lane]; 12],
    mut outs: [&mut [f64]; 12],
    e: &mut [f64],
    bond: EdgeBond<'_>,
) {
    let len = e.len();
    let (w, cp0, sp0) = (lane_groups(p[0]), lane_groups(p[1]), lane_groups(p[2]));
    let [ix, iy, iz, jx, jy, jz, kx, ky, kz, lx, ly, lz] = *x;
    let EdgeBond {
        k: k_s,
        rest,
        outs: mut bond_outs,
        e: bond_e,
    } = bond;
    let rest = lane_groups(rest);
    // Initialised once, overwritten by every group (zeroed per group, they cost a memset call
    // each).
    let mut o = [[0.0; LANES]; 12];
    let mut en = [0.0; LANES];
    let mut bo = [[0.0; LANES]; 3];
    let mut ben = [0.0; LANES];
    for g in 0..len / LANES {
        let [fix, fiy, fiz, fjx, fjy, fjz, fkx, fky, fkz, flx, fly, flz] = &mut o;
        let [bfx, bfy, bfz] = &mut bo;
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
            let elen = e2.sqrt();
            let n1n2 = pp.sqrt();
            let r = 1.0 / (elen * n1n2);
            let inv_n1n2 = r * elen;
            let inv_elen = r * n1n2;
            let inv_e2 = inv_elen * inv_elen;
            let inv_p = inv_n1n2 * inv_n1n2;
            let (cx, cy, cz) = (
                n1y * n2z - n2y * n1z,
                n1z * n2x - n2z * n1x,
                n1x * n2y - n2x * n1y,
            );
            let s = (cx * ex + cy * ey + cz * ez) * r;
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
            let keep = |v: f64| if degenerate { 0.0 } else { v };
            (fix[h], fiy[h], fiz[h]) = (keep(ifx), keep(ify), keep(ifz));
            (fjx[h], fjy[h], fjz[h]) = (keep(jfx), keep(jfy), keep(jfz));
            (fkx[h], fky[h], fkz[h]) = (keep(kfx), keep(kfy), keep(kfz));
            (flx[h], fly[h], flz[h]) = (keep(lfx), keep(lfy), keep(lfz));
            if ENERGY {
                en[h] = keep(c * membrane_bending::one_minus_cos(sin_d, cos_d));
            }
            if BOND {
                // `bond_force_energy` on (i, j): r = ri − rj = b, |r| = √e2 = elen (the same
                // bits: (ri − rj)² = (rj − ri)² exactly), so only its division is left.
                let d = elen - rest[g][h];
                let sb = -k_s * d / elen;
                let keep_b = |v: f64| if elen == 0.0 { 0.0 } else { v };
                (bfx[h], bfy[h], bfz[h]) = (keep_b(bx * sb), keep_b(by * sb), keep_b(bz * sb));
                if ENERGY {
                    ben[h] = 0.5 * k_s * d * d;
                }
            }
        }
        store_group(&mut outs, &o, e, &en, g);
        if BOND {
            store_group(&mut bond_outs, &bo, bond_e, &ben, g);
        }
    }
}

/// [`crate::force::area::triangle_area_gradient`] in lanes: gradients on slots 0–2 and the areas.
#[inline(always)]
fn triangle_lanes(x: &[&[Lane]; 12], mut outs: [&mut [f64]; 9], e: &mut [f64]) {
    let len = e.len();
    let [ix, iy, iz, jx, jy, jz, kx, ky, kz, ..] = *x;
    // Initialised once, overwritten by every group (zeroed per group, they cost a memset call
    // each).
    let mut o = [[0.0; LANES]; 9];
    let mut en = [0.0; LANES];
    for g in 0..len / LANES {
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
fn bond_lanes<const ENERGY: bool>(
    k: f64,
    rest: &[f64],
    x: &[&[Lane]; 12],
    mut outs: [&mut [f64]; 3],
    e: &mut [f64],
) {
    let len = e.len();
    let rest = lane_groups(rest);
    let [ix, iy, iz, jx, jy, jz, ..] = *x;
    // Initialised once, overwritten by every group (zeroed per group, they cost a memset call
    // each).
    let mut o = [[0.0; LANES]; 3];
    let mut en = [0.0; LANES];
    let mut rr = [0.0; LANES];
    let mut s = [0.0; LANES];
    for g in 0..len / LANES {
        let [fx, fy, fz] = &mut o;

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
            if ENERGY {
                en[h] = 0.5 * k * d * d;
            }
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

    /// The first K arrays of `len` lanes of `out`.
    fn arrays<const K: usize>(out: &mut [f64], len: usize) -> [&mut [f64]; K] {
        let mut chunks = out.chunks_mut(len);
        std::array::from_fn(|_| chunks.next().unwrap())
    }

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
        hinge_lanes::<true, false>(
            1.7,
            [&w, &cp, &sp],
            &x,
            arrays(&mut out, len),
            &mut e,
            EdgeBond::none(),
        );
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
        // With the edge's spectrin bond: the same hinge bits, and the bond's bits are
        // `bond_force_energy`'s on (i, j).
        let (mut hinge_out, mut bond_out) = (vec![f64::NAN; 12 * len], vec![f64::NAN; 3 * len]);
        let (mut hinge_e, mut bond_e) = (vec![f64::NAN; len], vec![f64::NAN; len]);
        let bond = EdgeBond {
            k: 2.3,
            rest: &w,
            outs: arrays(&mut bond_out, len),
            e: &mut bond_e,
        };
        let hinge_arrays = arrays(&mut hinge_out, len);
        hinge_lanes::<true, true>(1.7, [&w, &cp, &sp], &x, hinge_arrays, &mut hinge_e, bond);
        assert!(hinge_out.iter().zip(&out).all(|(a, b)| same(*a, *b)));
        assert!(hinge_e.iter().zip(&e).all(|(a, b)| same(*a, *b)));
        for h in 0..len {
            let (f, en) =
                super::super::membrane::bond_force_energy(2.3, w[h], node(0, h), node(1, h));
            assert!(same(bond_e[h], en), "edge bond energy, lane {h}");
            for d in 0..3 {
                assert!(
                    same(bond_out[d * len + h], f.to_array()[d]),
                    "edge bond {h}"
                );
            }
        }
        triangle_lanes(&x, arrays(&mut out, len), &mut e);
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
        bond_lanes::<true>(2.3, &w, &x, arrays(&mut out, len), &mut e);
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
