//! All membrane force terms of Module 3 at once: bending, area elasticity, spectrin and actin.
//!
//! F_q = F_q^bending + F_q^area + F_q^spectrin + F_q^actin (the WCA bead–node term lives with the
//! bead terms), each −∇ of its energy:
//!
//! - bending (see [`membrane_bending`]): E = Σ_e k_b w_e (1 − cos(φ_e − φ0_e));
//! - area (see [`area`]): E = k_AE/2 · (A/A0 − 1)²;
//! - spectrin: E = Σ_{(i,j) ∈ spectrin} k_S/2 · (|r_ij| − ℓ0_ij)²;
//! - actin: E = Σ_{(i,j) ∈ actin} k_A/2 · (|r_ij| − ℓ0_ij)² (the Hookean bond of [`bond`]).
//!
//! [`MembraneEvaluator`] computes them with one of two methods ([`Method`]), each giving the same
//! bits whatever the number of threads. On a mesh made of complete rings (the paper's cylinder)
//! the column path of [`super::membrane_columns`] runs: a per-ring stencil in SIMD lanes, about
//! twice as fast. Any other mesh takes the block path described here, which the tests also use
//! as the reference (its node sums are the serial scatter loops' bits). The nodes are cut into fixed blocks of `NODE_BLOCK` consecutive indices;
//! each block is handled by one thread, which evaluates every hinge, triangle and bond touching
//! one of its nodes and adds the contributions to its own nodes only, in ascending element order
//! and then position within the element. So every node's sum has one fixed order (the order of
//! the serial scatter loop, independent of the blocking), no thread writes another's nodes, and
//! nothing is stored per element; the price is that elements straddling two blocks are evaluated
//! twice (≈ 5 % of them on the paper mesh, numbered column by column). Energies and the total
//! area are summed per block over the elements whose lowest node the block holds, then over the
//! blocks in order. The area forces need the total area, so the block pass sums Σ_{f∋q} ∇_q A_f
//! and one serial sweep scales it. One parallel region per evaluation (earlier versions used five
//! passes through an element-major array of 5.5 MB; the thread wake-ups and the memory traffic
//! cost more than the arithmetic).
//!
//! Clamped nodes get their forces like any other; the integrator decides to ignore them.

use crate::force::membrane_columns::{ColumnEvaluator, Isa, NodeOut, Sums};
use crate::force::{area, bond, membrane_bending};
use crate::mesh::{Mesh, MeshBond};
use crate::model::ForceParams;
use glam::DVec3;
use rayon::prelude::*;

/// Energies of the membrane terms (reduced units).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MembraneEnergies {
    /// Σ_e k_b w_e (1 − cos(φ_e − φ0_e)).
    pub bending: f64,
    /// k_AE/2 · (A/A0 − 1)².
    pub area: f64,
    /// Σ k_S/2 · (|r_ij| − ℓ0)² over spectrin bonds.
    pub spectrin: f64,
    /// Σ k_A/2 · (|r_ij| − ℓ0)² over actin bonds.
    pub actin: f64,
}

impl MembraneEnergies {
    /// bending + area + spectrin + actin.
    pub fn total(&self) -> f64 {
        self.bending + self.area + self.spectrin + self.actin
    }
}

/// Per-node forces of each membrane term (index = node index), their energies, and the total
/// membrane area A they were evaluated at.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MembraneForces {
    /// −∇ of the bending energy.
    pub bending: Vec<DVec3>,
    /// −∇ of the area energy: −(k_AE/A0)(A/A0 − 1) Σ_{f∋q} ∇_q A_f.
    pub area: Vec<DVec3>,
    /// −∇ of the spectrin energy: Σ_j −k_S (|r_qj| − ℓ0) r̂_qj.
    pub spectrin: Vec<DVec3>,
    /// −∇ of the actin energy: Σ_j −k_A (|r_qj| − ℓ0) r̂_qj.
    pub actin: Vec<DVec3>,
    pub energy: MembraneEnergies,
    /// Total current area A = Σ_f A_f.
    pub total_area: f64,
}

impl MembraneForces {
    /// All-zero forces for `n` nodes.
    pub fn zeros(n: usize) -> Self {
        Self {
            bending: vec![DVec3::ZERO; n],
            area: vec![DVec3::ZERO; n],
            spectrin: vec![DVec3::ZERO; n],
            actin: vec![DVec3::ZERO; n],
            energy: MembraneEnergies::default(),
            total_area: 0.0,
        }
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.bending.len()
    }

    pub fn is_empty(&self) -> bool {
        self.bending.is_empty()
    }

    /// Total membrane force on node `i`: ((bending + area) + spectrin) + actin, in that order.
    #[inline]
    pub fn total(&self, i: usize) -> DVec3 {
        self.bending[i] + self.area[i] + self.spectrin[i] + self.actin[i]
    }

    /// `out[i] += total(i)` for every node.
    pub fn add_total_to(&self, out: &mut [DVec3]) {
        assert_eq!(out.len(), self.len());
        for (i, o) in out.iter_mut().enumerate() {
            *o += self.total(i);
        }
    }

    fn resize(&mut self, n: usize) {
        for v in [
            &mut self.bending,
            &mut self.area,
            &mut self.spectrin,
            &mut self.actin,
        ] {
            v.clear();
            v.resize(n, DVec3::ZERO);
        }
    }
}

/// The membrane forces as a time step uses them ([`MembraneEvaluator::evaluate_for_step`]),
/// one array per coordinate: the force on node i is
/// `elastic(i) + area_factor · area_gradient(i)` ([`StepForces::force`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StepForces {
    /// −∇ of the bending, spectrin and actin energies, summed: `elastic[d][i]`.
    pub elastic: [Vec<f64>; 3],
    /// Σ_{f∋i} ∇_i A_f, unscaled: `area_gradient[d][i]`.
    pub area_gradient: [Vec<f64>; 3],
    /// −(k_AE/A0)(A/A0 − 1), the factor of the area gradient in the force.
    pub area_factor: f64,
    /// Total current area A = Σ_f A_f. (No energies: a step needs none, and the hinge energy
    /// costs a division per hinge; [`MembraneEvaluator::evaluate_positions`] has them.)
    pub total_area: f64,
}

impl StepForces {
    /// Total membrane force on node `i`.
    #[inline]
    pub fn force(&self, i: usize) -> DVec3 {
        self.nodes(i..i + 1).iter().next().expect("one node")
    }

    /// The forces of nodes `range`, for a loop over them ([`StepForcesOf::iter`]).
    #[inline]
    pub fn nodes(&self, range: std::ops::Range<usize>) -> StepForcesOf<'_> {
        let (start, len) = (range.start, range.len());
        fn cut(v: &[Vec<f64>; 3], start: usize, len: usize) -> [&[f64]; 3] {
            let [x, y, z] = v;
            [&x[start..][..len], &y[start..][..len], &z[start..][..len]]
        }
        StepForcesOf {
            elastic: cut(&self.elastic, start, len),
            area_gradient: cut(&self.area_gradient, start, len),
            area_factor: self.area_factor,
        }
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.elastic[0].len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn resize(&mut self, n: usize) {
        for v in self.elastic.iter_mut().chain(&mut self.area_gradient) {
            v.resize(n, 0.0);
        }
    }
}

/// The step forces of a range of nodes ([`StepForces::nodes`]).
#[derive(Clone, Copy, Debug)]
pub struct StepForcesOf<'a> {
    elastic: [&'a [f64]; 3],
    area_gradient: [&'a [f64]; 3],
    area_factor: f64,
}

impl<'a> StepForcesOf<'a> {
    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.elastic[0].len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The total membrane force on each node of the range in turn: elastic + area_factor ·
    /// area_gradient. An iterator over zipped slices, so a loop over it has no bounds checks
    /// (indexed, six slices per node, the integrator ran ≈ 30 % more instructions).
    #[inline(always)]
    pub fn iter(&self) -> impl Iterator<Item = DVec3> + 'a {
        let [ex, ey, ez] = self.elastic;
        let [ax, ay, az] = self.area_gradient;
        let c = self.area_factor;
        ex.iter()
            .zip(ey)
            .zip(ez)
            .zip(ax.iter().zip(ay).zip(az))
            .map(move |(((x, y), z), ((a, b), d))| DVec3::new(x + c * a, y + c * b, z + c * d))
    }
}

/// Nodes per block: every block is handled by one thread, which sums the forces on its own nodes.
/// A fixed constant (not derived from the thread count), so the energies, which are summed per
/// block and then over blocks in order, are the same bits whatever the number of threads. 1,024
/// nodes are 21 columns of the paper mesh: ten blocks for two cores, and only the elements that
/// straddle a block boundary (≈ 5 %) are evaluated twice.
const NODE_BLOCK: usize = 1024;
/// Flag in a block's element list: the element's lowest node lies in this block, so the block
/// counts its energy (an element touching two blocks is evaluated by both, counted by one).
const OWNED: u32 = 1 << 31;

/// A hinge with its trigonometry precomputed.
#[derive(Clone, Copy, Debug)]
struct HingeTerm {
    nodes: [u32; 4],
    weight: f64,
    cos_phi0: f64,
    sin_phi0: f64,
}

/// A bond between nodes `nodes[0]` and `nodes[1]` with its rest length.
#[derive(Clone, Copy, Debug)]
struct BondTerm {
    nodes: [u32; 2],
    rest: f64,
}

/// The elements of each term that touch one block of nodes, ascending, tagged with [`OWNED`].
#[derive(Clone, Debug, Default)]
struct Block {
    hinges: Vec<u32>,
    triangles: Vec<u32>,
    spectrin: Vec<u32>,
    actin: Vec<u32>,
}

/// Sums over a set of elements (a node block's owned elements, an anchor ring's): the bending,
/// spectrin and actin energies and the total triangle area.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct TermSums {
    pub bending: f64,
    pub area: f64,
    pub spectrin: f64,
    pub actin: f64,
}

impl TermSums {
    /// Term by term `self + other` (left to right over blocks or rings: a fixed order).
    pub fn plus(self, other: Self) -> Self {
        Self {
            bending: self.bending + other.bending,
            area: self.area + other.area,
            spectrin: self.spectrin + other.spectrin,
            actin: self.actin + other.actin,
        }
    }
}

/// For `n_blocks` blocks and the node lists of a term's elements (in element order), the tagged
/// element list of every block.
fn block_lists<const M: usize>(n_blocks: usize, elements: &[[u32; M]]) -> Vec<Vec<u32>> {
    let mut lists = vec![Vec::new(); n_blocks];
    for (e, nodes) in elements.iter().enumerate() {
        let owner = *nodes.iter().min().expect("element with no node") as usize / NODE_BLOCK;
        let mut seen = [usize::MAX; M];
        for (q, &n) in nodes.iter().enumerate() {
            let b = n as usize / NODE_BLOCK;
            if seen[..q].contains(&b) {
                continue;
            }
            seen[q] = b;
            lists[b].push(e as u32 | if b == owner { OWNED } else { 0 });
        }
    }
    lists
}

/// Evaluates all membrane terms for one mesh topology, thread-count independent (see the module
/// doc). Topology, hinge weights and rest angles, bond rest lengths and A0 are taken from the mesh
/// at construction; only positions are read at each evaluation (rebuild the evaluator if the
/// topology or the rest state changes).
#[derive(Clone, Debug)]
pub struct MembraneEvaluator {
    n_nodes: usize,
    hinges: Vec<HingeTerm>,
    triangles: Vec<[u32; 3]>,
    spectrin: Vec<BondTerm>,
    actin: Vec<BondTerm>,
    blocks: Vec<Block>,
    area0: f64,
    sums: Vec<TermSums>,
    /// Per-term forces of a step evaluation on the block path, before they are summed.
    step_terms: MembraneForces,
    parallel: bool,
    /// The column fast path, when the mesh is made of complete rings (the paper's cylinder).
    columns: Option<ColumnEvaluator>,
    method: Method,
}

/// Which of the two equivalent evaluations runs. They use the same per-element formulas (same
/// bits per element) and differ only in the order in which a node adds up its contributions, so
/// they agree to rounding (tested to 1e-12 relative).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Per-ring stencil in SIMD lanes ([`super::membrane_columns`]); needs a mesh of complete
    /// rings, otherwise the blocks run.
    Columns,
    /// Per-node-block element lists: any triangulated mesh; each node sums in ascending element
    /// order, the same bits as the serial scatter loops.
    Blocks,
}

impl MembraneEvaluator {
    /// Precomputes the block lists of `mesh`. Runs in parallel (rayon) by default.
    pub fn new(mesh: &Mesh) -> Self {
        let n = mesh.nodes.len();
        let counts = [
            mesh.hinges.len(),
            mesh.triangles.len(),
            mesh.spectrin.len(),
            mesh.actin.len(),
        ];
        assert!(
            counts.iter().all(|&c| c < OWNED as usize),
            "mesh too large for 31-bit element indices"
        );
        let hinges: Vec<HingeTerm> = mesh
            .hinges
            .iter()
            .map(|h| HingeTerm {
                nodes: [h.i, h.j, h.k, h.l],
                weight: h.weight,
                cos_phi0: h.phi0.cos(),
                sin_phi0: h.phi0.sin(),
            })
            .collect();
        let bonds = |bonds: &[MeshBond]| -> Vec<BondTerm> {
            bonds
                .iter()
                .map(|b| BondTerm {
                    nodes: [b.i, b.j],
                    rest: b.rest,
                })
                .collect()
        };
        let spectrin = bonds(&mesh.spectrin);
        let actin = bonds(&mesh.actin);
        let n_blocks = n.div_ceil(NODE_BLOCK);
        let nodes_of = |b: &[BondTerm]| b.iter().map(|b| b.nodes).collect::<Vec<_>>();
        let h = block_lists(
            n_blocks,
            &hinges.iter().map(|h| h.nodes).collect::<Vec<_>>(),
        );
        let t = block_lists(n_blocks, &mesh.triangles);
        let s = block_lists(n_blocks, &nodes_of(&spectrin));
        let a = block_lists(n_blocks, &nodes_of(&actin));
        let blocks = h
            .into_iter()
            .zip(t)
            .zip(s)
            .zip(a)
            .map(|(((hinges, triangles), spectrin), actin)| Block {
                hinges,
                triangles,
                spectrin,
                actin,
            })
            .collect();
        Self {
            n_nodes: n,
            hinges,
            triangles: mesh.triangles.clone(),
            spectrin,
            actin,
            blocks,
            area0: mesh.area0,
            sums: Vec::new(),
            step_terms: MembraneForces::default(),
            parallel: true,
            columns: ColumnEvaluator::new(mesh),
            method: Method::Columns,
        }
    }

    /// Prefer the column path (the default; falls back to blocks on a mesh that is not made of
    /// complete rings) or force the block path.
    pub fn with_method(mut self, method: Method) -> Self {
        self.method = method;
        self
    }

    /// The method evaluations actually use.
    pub fn method(&self) -> Method {
        match (self.method, &self.columns) {
            (Method::Columns, Some(_)) => Method::Columns,
            _ => Method::Blocks,
        }
    }

    /// Runs the column path's lane kernels with `isa` (which must be in [`Isa::available`]);
    /// the results are the same bits for every instruction set.
    pub fn with_isa(mut self, isa: Isa) -> Self {
        assert!(
            Isa::available().contains(&isa),
            "{isa:?} is not supported by this CPU"
        );
        if let Some(c) = self.columns.as_mut() {
            c.set_isa(isa);
        }
        self
    }

    /// Use rayon (the pool the caller installs, or the global one) or run serially. The results
    /// are bitwise identical either way.
    pub fn with_parallel(mut self, parallel: bool) -> Self {
        self.parallel = parallel;
        self
    }

    /// Switches between the rayon and the serial path (bitwise identical results).
    pub fn set_parallel(&mut self, parallel: bool) {
        self.parallel = parallel;
    }

    /// Number of nodes of the mesh it was built for.
    pub fn nodes(&self) -> usize {
        self.n_nodes
    }

    /// Evaluates all terms at `mesh.nodes` (the mesh must be the one, or have the topology of the
    /// one, the evaluator was built from) into `out`.
    pub fn evaluate(&mut self, mesh: &Mesh, params: &ForceParams, out: &mut MembraneForces) {
        assert!(
            mesh.hinges.len() == self.hinges.len()
                && mesh.triangles.len() == self.triangles.len()
                && mesh.spectrin.len() == self.spectrin.len()
                && mesh.actin.len() == self.actin.len(),
            "mesh topology differs from the one the evaluator was built for"
        );
        self.evaluate_positions(&mesh.nodes, params, out);
    }

    /// Evaluates all terms at node positions `pos` into `out` (resized to the node count).
    pub fn evaluate_positions(
        &mut self,
        pos: &[DVec3],
        params: &ForceParams,
        out: &mut MembraneForces,
    ) {
        assert_eq!(pos.len(), self.n_nodes, "node count");
        if out.len() != self.n_nodes {
            out.resize(self.n_nodes);
        }
        let MembraneForces {
            bending,
            area,
            spectrin,
            actin,
            ..
        } = out;
        let terms = [&mut bending[..], area, spectrin, actin];
        let total = match (self.method, self.columns.as_mut()) {
            (Method::Columns, Some(columns)) => {
                let out = terms.into_iter().map(NodeOut::Vectors).collect();
                columns.evaluate(pos, params, self.parallel, Sums::PerTerm, out)
            }
            _ => self.evaluate_blocks(pos, params, terms),
        };
        out.total_area = total.area;
        out.energy = MembraneEnergies {
            bending: total.bending,
            area: area::energy_of_area(params.k_ae, self.area0, total.area),
            spectrin: total.spectrin,
            actin: total.actin,
        };
        let c = area::force_factor(params.k_ae, self.area0, total.area);
        out.area.iter_mut().for_each(|g| *g *= c);
    }

    /// Evaluates the membrane at `pos` for a time step: the same terms as
    /// [`evaluate_positions`](Self::evaluate_positions), with bending, spectrin and actin summed
    /// per node and the area gradient left unscaled, so that the integrator reads two arrays
    /// instead of four and no pass scales the area term ([`StepForces`]).
    pub fn evaluate_for_step(&mut self, pos: &[DVec3], params: &ForceParams, out: &mut StepForces) {
        assert_eq!(pos.len(), self.n_nodes, "node count");
        out.resize(self.n_nodes);
        let total = match (self.method, self.columns.as_mut()) {
            (Method::Columns, Some(columns)) => {
                let StepForces {
                    elastic: [ex, ey, ez],
                    area_gradient: [ax, ay, az],
                    ..
                } = out;
                let out = vec![
                    NodeOut::Coordinates([ex, ey, ez]),
                    NodeOut::Coordinates([ax, ay, az]),
                ];
                columns.evaluate(pos, params, self.parallel, Sums::ElasticAndArea, out)
            }
            _ => {
                // Per term (any mesh), then the elastic sum ((bending + spectrin) + actin).
                let mut f = std::mem::take(&mut self.step_terms);
                f.resize(self.n_nodes);
                let MembraneForces {
                    bending,
                    area,
                    spectrin,
                    actin,
                    ..
                } = &mut f;
                let total = self.evaluate_blocks(pos, params, [bending, area, spectrin, actin]);
                for i in 0..self.n_nodes {
                    let e = f.bending[i] + f.spectrin[i] + f.actin[i];
                    for d in 0..3 {
                        out.elastic[d][i] = e[d];
                        out.area_gradient[d][i] = f.area[i][d];
                    }
                }
                self.step_terms = f;
                total
            }
        };
        out.total_area = total.area;
        out.area_factor = area::force_factor(params.k_ae, self.area0, total.area);
    }

    /// The block path: every node block in parallel (or in order), then the block sums in order.
    fn evaluate_blocks(
        &mut self,
        pos: &[DVec3],
        params: &ForceParams,
        [bending, area, spectrin, actin]: [&mut [DVec3]; 4],
    ) -> TermSums {
        let mut sums = std::mem::take(&mut self.sums);
        type Slices<'a> = (
            usize,
            (
                ((&'a mut [DVec3], &'a mut [DVec3]), &'a mut [DVec3]),
                &'a mut [DVec3],
            ),
        );
        let block_pass = |(b, (((bending, area), spectrin), actin)): Slices<'_>| {
            let forces = BlockForces {
                bending,
                area,
                spectrin,
                actin,
            };
            self.block(b, pos, params, forces)
        };
        if self.parallel {
            bending
                .par_chunks_mut(NODE_BLOCK)
                .zip(area.par_chunks_mut(NODE_BLOCK))
                .zip(spectrin.par_chunks_mut(NODE_BLOCK))
                .zip(actin.par_chunks_mut(NODE_BLOCK))
                .enumerate()
                .map(block_pass)
                .collect_into_vec(&mut sums);
        } else {
            sums.clear();
            sums.extend(
                bending
                    .chunks_mut(NODE_BLOCK)
                    .zip(area.chunks_mut(NODE_BLOCK))
                    .zip(spectrin.chunks_mut(NODE_BLOCK))
                    .zip(actin.chunks_mut(NODE_BLOCK))
                    .enumerate()
                    .map(block_pass),
            );
        }
        // Left to right over blocks: a fixed order.
        let total = sums.iter().fold(TermSums::default(), |a, s| a.plus(*s));
        self.sums = sums;
        total
    }

    /// One block: the forces on its nodes from every element touching them, each node's sum in
    /// ascending element order, then position within the element (so a node's force does not
    /// depend on the blocking either); `f.area` receives Σ ∇A_f, not yet scaled. Returns the sums
    /// over the elements the block owns.
    fn block(&self, b: usize, pos: &[DVec3], params: &ForceParams, f: BlockForces<'_>) -> TermSums {
        let base = b * NODE_BLOCK;
        let block = &self.blocks[b];
        let mut sums = TermSums::default();
        let BlockForces {
            bending,
            area,
            spectrin,
            actin,
        } = f;
        for o in [&mut *bending, &mut *area, &mut *spectrin, &mut *actin] {
            o.iter_mut().for_each(|x| *x = DVec3::ZERO);
        }
        // Adds `forces[q]` to the block's node `nodes[q]` when that node is in the block.
        fn scatter<const M: usize>(
            out: &mut [DVec3],
            base: usize,
            nodes: &[u32; M],
            forces: &[DVec3; M],
        ) {
            for (&n, &fq) in nodes.iter().zip(forces) {
                if let Some(o) = out.get_mut((n as usize).wrapping_sub(base)) {
                    *o += fq;
                }
            }
        }
        let k_b = params.k_b;
        for &tag in &block.hinges {
            let h = &self.hinges[(tag & !OWNED) as usize];
            let [i, j, k, l] = h.nodes.map(|n| pos[n as usize]);
            let (fh, e) = membrane_bending::hinge_forces_energy(
                k_b * h.weight,
                h.cos_phi0,
                h.sin_phi0,
                i,
                j,
                k,
                l,
            );
            scatter(bending, base, &h.nodes, &fh);
            if tag & OWNED != 0 {
                sums.bending += e;
            }
        }
        for &tag in &block.triangles {
            let t = &self.triangles[(tag & !OWNED) as usize];
            let [i, j, k] = t.map(|n| pos[n as usize]);
            let (g, a) = area::triangle_area_gradient(i, j, k);
            scatter(area, base, t, &g);
            if tag & OWNED != 0 {
                sums.area += a;
            }
        }
        sums.spectrin = bonds_block(
            &self.spectrin,
            &block.spectrin,
            params.k_s,
            pos,
            base,
            spectrin,
        );
        sums.actin = bonds_block(&self.actin, &block.actin, params.k_a, pos, base, actin);
        sums
    }

    /// Convenience: a fresh [`MembraneForces`] for `mesh.nodes`.
    pub fn compute(&mut self, mesh: &Mesh, params: &ForceParams) -> MembraneForces {
        let mut out = MembraneForces::zeros(self.n_nodes);
        self.evaluate(mesh, params, &mut out);
        out
    }
}

/// One block's slices of the four per-term force arrays.
struct BlockForces<'a> {
    bending: &'a mut [DVec3],
    area: &'a mut [DVec3],
    spectrin: &'a mut [DVec3],
    actin: &'a mut [DVec3],
}

/// All membrane forces and energies of `mesh` (builds a [`MembraneEvaluator`]; keep one instead
/// when evaluating repeatedly).
pub fn membrane_forces(mesh: &Mesh, params: &ForceParams) -> MembraneForces {
    MembraneEvaluator::new(mesh).compute(mesh, params)
}

/// The bonds of one block: F_i = −k (|r_ij| − ℓ0) r̂_ij on i and −F_i on j, added to the block's
/// nodes; returns the energy of the owned bonds. Same formulas (and bits) as [`bond::force_on_i`]
/// and [`bond::energy`], with one square root per bond.
fn bonds_block(
    bonds: &[BondTerm],
    list: &[u32],
    k: f64,
    pos: &[DVec3],
    base: usize,
    out: &mut [DVec3],
) -> f64 {
    let mut e = 0.0;
    for &tag in list {
        let b = &bonds[(tag & !OWNED) as usize];
        let [i, j] = b.nodes.map(|n| n as usize);
        let (f, energy) = bond_force_energy(k, b.rest, pos[i], pos[j]);
        if let Some(o) = out.get_mut(i.wrapping_sub(base)) {
            *o += f;
        }
        if let Some(o) = out.get_mut(j.wrapping_sub(base)) {
            *o -= f;
        }
        if tag & OWNED != 0 {
            e += energy;
        }
    }
    e
}

/// One Hookean bond: the force −k (|r_ij| − ℓ0) r̂_ij on node i (−that on j) and the energy
/// k/2 (|r_ij| − ℓ0)². Zero force for coincident nodes. Branch-free, for the lane kernels of
/// [`super::membrane_columns`]; same bits as [`bond::force_on_i`] and [`bond::energy`].
#[inline(always)]
pub(crate) fn bond_force_energy(k: f64, rest: f64, ri: DVec3, rj: DVec3) -> (DVec3, f64) {
    let rij = ri - rj;
    let r = rij.length();
    let d = r - rest;
    let f = rij * (-k * d / r);
    let f = if r == 0.0 { DVec3::ZERO } else { f };
    (f, 0.5 * k * d * d)
}

/// Energy Σ k/2 (|r_ij| − ℓ0)² of a list of bonds (reference definition, through [`bond::energy`]).
pub fn bonds_energy(k: f64, bonds: &[MeshBond], pos: &[DVec3]) -> f64 {
    bonds
        .iter()
        .map(|b| bond::energy(k, b.rest, pos[b.i as usize], pos[b.j as usize]))
        .sum()
}

/// Equilibrium radial growth of one isolated regular ring of `n` nodes joined by `n` Hookean
/// chords (stiffness `k_a`, rest length the chord of the undeformed ring), under a uniform radial
/// outward force `f` on every node.
///
/// The ring stays a regular n-gon: at radius R = R0 + δR each chord is ℓ = 2R sin(π/n), its
/// tension T = k_A (ℓ − ℓ0) = 2 k_A sin(π/n) δR, and the two chords at a node, each at angle π/n to
/// the tangent, pull it inwards with 2T sin(π/n). Balance f = 2T sin(π/n) gives, exactly (no
/// linearisation: ℓ is linear in R),
///
/// δR = f / (4 k_A sin²(π/n)) = f / (2 k_A (1 − cos(2π/n))).
pub fn ring_dilation(f: f64, k_a: f64, n: usize) -> f64 {
    let s = (std::f64::consts::PI / n as f64).sin();
    f / (4.0 * k_a * s * s)
}

/// A small cylinder (11 columns × 8 nodes) with every node moved by a uniform random vector of up
/// to `amp` × the mean edge length per coordinate; with `rest_dihedral`, φ0 of every hinge is the
/// dihedral of a *different* random perturbation (so φ0 ≠ 0 and φ ≠ φ0).
#[cfg(test)]
pub(crate) fn perturbed_cylinder(seed: u64, amp: f64, rest_dihedral: bool) -> Mesh {
    use crate::force::testing::random_points;
    use crate::model::AxonSpec;
    let spec = AxonSpec {
        columns: 11,
        nodes_per_column: 8,
        ..AxonSpec::paper()
    };
    let perturb = |m: &mut Mesh, seed: u64| {
        let edge = m.spectrin.iter().map(|b| b.rest).sum::<f64>() / m.spectrin.len() as f64;
        let d = random_points(seed, m.nodes.len(), 1.0);
        for (r, d) in m.nodes.iter_mut().zip(d) {
            *r += (d - DVec3::splat(0.5)) * (2.0 * amp * edge);
        }
    };
    let mut m = Mesh::cylinder(&spec);
    perturb(&mut m, seed);
    if rest_dihedral {
        let mut other = Mesh::cylinder(&spec);
        perturb(&mut other, seed ^ 0xABCD_EF01);
        m.hinges = crate::mesh::build_hinges(&other.nodes, &m.triangles, true);
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::force::testing::{assert_gradient, random_points};
    use crate::model::AxonSpec;
    use proptest::prelude::*;

    fn unit_params() -> ForceParams {
        ForceParams {
            k_b: 1.0,
            k_ae: 1.0,
            k_s: 1.0,
            k_a: 3.0,
            ..ForceParams::paper()
        }
    }

    fn eval(m: &Mesh, p: &ForceParams) -> MembraneForces {
        MembraneEvaluator::new(m).compute(m, p)
    }

    fn eval_blocks(m: &Mesh, p: &ForceParams) -> MembraneForces {
        MembraneEvaluator::new(m)
            .with_method(Method::Blocks)
            .compute(m, p)
    }

    /// Every bit of a result: forces, energies and area (PartialEq on f64 would accept
    /// −0.0 == 0.0).
    fn bits(f: &MembraneForces) -> Vec<u64> {
        [&f.bending, &f.area, &f.spectrin, &f.actin]
            .iter()
            .flat_map(|v| v.iter().flat_map(|x| x.to_array()))
            .chain([
                f.energy.bending,
                f.energy.area,
                f.energy.spectrin,
                f.energy.actin,
                f.total_area,
            ])
            .map(f64::to_bits)
            .collect()
    }

    #[test]
    fn the_cylinder_takes_the_column_path_and_other_meshes_the_blocks() {
        let m = perturbed_paper_mesh(true);
        assert_eq!(MembraneEvaluator::new(&m).method(), Method::Columns);
        assert_eq!(
            MembraneEvaluator::new(&m)
                .with_method(Method::Blocks)
                .method(),
            Method::Blocks
        );
        // One triangle fewer: its type no longer fills its ring.
        let mut broken = m.clone();
        broken.triangles.pop();
        assert_eq!(MembraneEvaluator::new(&broken).method(), Method::Blocks);
        // Nodes numbered across rings (swap two nodes of different rings everywhere).
        let mut shuffled = m.clone();
        let (a, b) = (5u32, 5000u32);
        let swap = |i: u32| {
            if i == a {
                b
            } else if i == b {
                a
            } else {
                i
            }
        };
        shuffled.nodes.swap(a as usize, b as usize);
        for t in &mut shuffled.triangles {
            *t = t.map(swap);
        }
        for h in &mut shuffled.hinges {
            (h.i, h.j, h.k, h.l) = (swap(h.i), swap(h.j), swap(h.k), swap(h.l));
        }
        for bd in shuffled
            .spectrin
            .iter_mut()
            .chain(shuffled.actin.iter_mut())
        {
            (bd.i, bd.j) = (swap(bd.i), swap(bd.j));
        }
        assert_eq!(MembraneEvaluator::new(&shuffled).method(), Method::Blocks);
        // ... and the block path still gives that mesh the same forces, renumbered.
        let p = ForceParams::paper();
        let (f, g) = (eval(&m, &p), eval(&shuffled, &p));
        let scale = f.bending.iter().map(|x| x.length()).fold(0.0, f64::max);
        for i in 0..m.len() as u32 {
            let d = f.bending[i as usize] - g.bending[swap(i) as usize];
            assert!(d.length() <= 1e-12 * scale);
        }
    }

    /// A perturbed cylinder of `n` nodes per ring, for the padded lanes of the column path
    /// (n not a multiple of 8: n_pad > n, and for n = 20 a gather pass beyond n_pad).
    fn perturbed_ring_cylinder(n: usize, seed: u64) -> Mesh {
        let mut m = Mesh::cylinder(&AxonSpec {
            columns: 11,
            nodes_per_column: n,
            ..AxonSpec::paper()
        });
        let d = random_points(seed, m.nodes.len(), 1.0);
        for (r, d) in m.nodes.iter_mut().zip(d) {
            *r += (d - DVec3::splat(0.5)) * 0.01;
        }
        m.area0 *= 0.98;
        m
    }

    #[test]
    fn column_path_agrees_with_the_block_path() {
        let p = ForceParams::paper();
        let mut small = perturbed_cylinder(5, 0.05, true);
        small.area0 *= 1.05;
        let mut paper = perturbed_paper_mesh(true);
        paper.area0 *= 0.97;
        let padded = [
            perturbed_ring_cylinder(12, 3),
            perturbed_ring_cylinder(20, 4),
        ];
        for m in [small, paper].into_iter().chain(padded) {
            let ev = MembraneEvaluator::new(&m);
            assert_eq!(ev.method(), Method::Columns);
            let (c, b) = (eval(&m, &p), eval_blocks(&m, &p));
            for (name, x, y) in [
                ("bending", &c.bending, &b.bending),
                ("area", &c.area, &b.area),
                ("spectrin", &c.spectrin, &b.spectrin),
                ("actin", &c.actin, &b.actin),
            ] {
                let scale = y.iter().map(|v| v.length()).fold(0.0, f64::max);
                assert!(scale > 0.0, "{name}: no force");
                for (u, v) in x.iter().zip(y) {
                    assert!((*u - *v).length() <= 1e-12 * scale, "{name}: {u} vs {v}");
                }
            }
            for (name, x, y) in [
                ("bending", c.energy.bending, b.energy.bending),
                ("area", c.energy.area, b.energy.area),
                ("spectrin", c.energy.spectrin, b.energy.spectrin),
                ("actin", c.energy.actin, b.energy.actin),
                ("total area", c.total_area, b.total_area),
            ] {
                assert!((x - y).abs() <= 1e-12 * y.abs(), "{name}: {x} vs {y}");
            }
        }
    }

    #[test]
    fn column_path_gives_the_same_bits_with_every_instruction_set() {
        let m = perturbed_paper_mesh(true);
        let p = ForceParams::paper();
        let reference = MembraneEvaluator::new(&m)
            .with_isa(Isa::Baseline)
            .with_parallel(false)
            .compute(&m, &p);
        for isa in Isa::available() {
            let f = MembraneEvaluator::new(&m)
                .with_isa(isa)
                .with_parallel(false)
                .compute(&m, &p);
            assert!(
                bits(&f) == bits(&reference),
                "{isa:?} differs from the baseline"
            );
        }
    }

    /// The bits of a step evaluation: both sums, the factor, energies and area.
    fn step_bits(f: &StepForces) -> Vec<u64> {
        f.elastic
            .iter()
            .chain(&f.area_gradient)
            .flatten()
            .copied()
            .chain([f.area_factor, f.total_area])
            .map(f64::to_bits)
            .collect()
    }

    fn step_forces(ev: &mut MembraneEvaluator, m: &Mesh, p: &ForceParams) -> StepForces {
        let mut f = StepForces::default();
        ev.evaluate_for_step(&m.nodes, p, &mut f);
        f
    }

    /// The step evaluation (two sums, area gradient unscaled) is the per-term evaluation summed:
    /// the same force on every node to rounding, with either method, on the paper mesh and on a
    /// mesh the column path refuses and on one with padded lanes (20 nodes per ring); the same
    /// total area and area factor bit for bit.
    #[test]
    fn step_forces_are_the_per_term_forces_summed() {
        let p = ForceParams::paper();
        let mut paper = perturbed_paper_mesh(true);
        paper.area0 *= 0.97;
        let mut odd = perturbed_cylinder(3, 0.05, false);
        odd.area0 *= 1.04;
        odd.hinges.pop(); // one ring no longer full: blocks only
        assert_eq!(MembraneEvaluator::new(&odd).method(), Method::Blocks);
        let mut checked = 0;
        for m in [paper, odd, perturbed_ring_cylinder(20, 5)] {
            for method in [Method::Columns, Method::Blocks] {
                let mut ev = MembraneEvaluator::new(&m).with_method(method);
                let terms = ev.compute(&m, &p);
                let step = step_forces(&mut ev, &m, &p);
                assert_eq!(step.len(), m.nodes.len());
                let scale = (0..m.nodes.len())
                    .map(|i| terms.total(i).length())
                    .fold(0.0, f64::max);
                assert!(scale > 0.0);
                for i in 0..m.nodes.len() {
                    let (a, b) = (step.force(i), terms.total(i));
                    assert!(
                        (a - b).length() <= 1e-12 * scale,
                        "{method:?}, node {i}: {a} vs {b}"
                    );
                }
                assert_eq!(step.total_area, terms.total_area, "{method:?}");
                let c = area::force_factor(p.k_ae, m.area0, terms.total_area);
                assert_eq!(step.area_factor, c);
                checked += 1;
            }
        }
        assert_eq!(checked, 6);
    }

    #[test]
    fn step_forces_have_the_same_bits_for_any_thread_count_and_instruction_set() {
        let m = perturbed_paper_mesh(true);
        let p = ForceParams::paper();
        let mut serial = MembraneEvaluator::new(&m)
            .with_isa(Isa::Baseline)
            .with_parallel(false);
        let reference = step_bits(&step_forces(&mut serial, &m, &p));
        for isa in Isa::available() {
            for threads in [1, 2, 3] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                let mut ev = MembraneEvaluator::new(&m).with_isa(isa);
                let f = pool.install(|| step_forces(&mut ev, &m, &p));
                assert!(
                    step_bits(&f) == reference,
                    "{isa:?} on {threads} threads differs"
                );
            }
        }
    }

    /// `m` with its nodes at `pos`.
    fn at(m: &Mesh, pos: &[DVec3]) -> Mesh {
        Mesh {
            nodes: pos.to_vec(),
            ..m.clone()
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]

        #[test]
        fn every_term_is_minus_gradient(seed in 0u64..100_000, rest in proptest::bool::ANY) {
            let mut m = perturbed_cylinder(seed, 0.05, rest);
            m.area0 *= 0.9; // so that the area force is not tiny
            let p = unit_params();
            assert_gradient(
                &m.nodes,
                |x| membrane_bending::energy(p.k_b, &m.hinges, x),
                |x| eval(&at(&m, x), &p).bending,
            );
            assert_gradient(
                &m.nodes,
                |x| area::energy(p.k_ae, m.area0, &m.triangles, x),
                |x| eval(&at(&m, x), &p).area,
            );
            // Literal rest lengths (not the initial ones) so the bonds are under tension.
            let mut lit = m.clone();
            for b in lit.spectrin.iter_mut().chain(lit.actin.iter_mut()) {
                b.rest *= 0.8;
            }
            assert_gradient(
                &lit.nodes,
                |x| bonds_energy(p.k_s, &lit.spectrin, x),
                |x| eval(&at(&lit, x), &p).spectrin,
            );
            assert_gradient(
                &lit.nodes,
                |x| bonds_energy(p.k_a, &lit.actin, x),
                |x| eval(&at(&lit, x), &p).actin,
            );
            // Energies agree with the reference definitions.
            let f = eval(&lit, &p);
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1e-300);
            prop_assert!(close(f.energy.bending, membrane_bending::energy(p.k_b, &lit.hinges, &lit.nodes)));
            prop_assert!(close(f.energy.area, area::energy(p.k_ae, lit.area0, &lit.triangles, &lit.nodes)));
            prop_assert!(close(f.energy.spectrin, bonds_energy(p.k_s, &lit.spectrin, &lit.nodes)));
            prop_assert!(close(f.energy.actin, bonds_energy(p.k_a, &lit.actin, &lit.nodes)));
        }

        #[test]
        fn every_term_has_zero_net_force_and_torque(seed in 0u64..100_000, rest in proptest::bool::ANY) {
            let mut m = perturbed_cylinder(seed, 0.05, rest);
            m.area0 *= 0.9;
            for b in m.spectrin.iter_mut().chain(m.actin.iter_mut()) {
                b.rest *= 0.8;
            }
            // Move the mesh off the origin so the torque test is not helped by symmetry.
            let shift = random_points(seed, 1, 3.0)[0];
            for r in &mut m.nodes {
                *r += shift;
            }
            let f = eval(&m, &unit_params());
            for (name, forces) in [
                ("bending", &f.bending),
                ("area", &f.area),
                ("spectrin", &f.spectrin),
                ("actin", &f.actin),
            ] {
                let (mut net, mut torque, mut scale_f, mut scale_t) = (DVec3::ZERO, DVec3::ZERO, 0.0, 0.0);
                for (r, f) in m.nodes.iter().zip(forces.iter()) {
                    net += *f;
                    torque += r.cross(*f);
                    scale_f += f.length();
                    scale_t += r.length() * f.length();
                }
                prop_assert!(scale_f > 0.0, "{name}: no force");
                prop_assert!(net.length() <= 1e-12 * scale_f, "{name}: net force {net} (scale {scale_f})");
                prop_assert!(torque.length() <= 1e-12 * scale_t, "{name}: net torque {torque} (scale {scale_t})");
            }
        }
    }

    #[test]
    fn evaluator_matches_the_simple_scatter_implementations() {
        let mut m = perturbed_cylinder(3, 0.05, true);
        m.area0 *= 1.1;
        let p = unit_params();
        let f = eval_blocks(&m, &p);
        let mut bend = vec![DVec3::ZERO; m.len()];
        let eb = membrane_bending::add_forces(p.k_b, &m.hinges, &m.nodes, &mut bend);
        let mut ar = vec![DVec3::ZERO; m.len()];
        let ea = area::add_forces(p.k_ae, m.area0, &m.triangles, &m.nodes, &mut ar);
        let mut sp = vec![DVec3::ZERO; m.len()];
        for b in &m.spectrin {
            let fi = bond::force_on_i(p.k_s, b.rest, m.nodes[b.i as usize], m.nodes[b.j as usize]);
            sp[b.i as usize] += fi;
            sp[b.j as usize] -= fi;
        }
        let scale = |v: &[DVec3]| v.iter().map(|x| x.length()).fold(0.0, f64::max);
        for (a, b) in [(&f.bending, &bend), (&f.area, &ar), (&f.spectrin, &sp)] {
            let s = scale(b);
            for (x, y) in a.iter().zip(b.iter()) {
                assert!((*x - *y).length() <= 1e-13 * s, "{x} vs {y}");
            }
        }
        assert!((f.energy.bending - eb).abs() <= 1e-13 * eb);
        assert!((f.energy.area - ea).abs() <= 1e-13 * ea);
        // Each node sums in the scatter loop's order (ascending element, then position), so the
        // bending and bond forces are the same bits as the serial scatter loops.
        assert!(
            f.bending == bend,
            "bending differs bitwise from the scatter loop"
        );
        assert!(
            f.spectrin == sp,
            "spectrin differs bitwise from the scatter loop"
        );
    }

    #[test]
    fn blocking_does_not_change_the_bits_of_a_node_force() {
        // Number the paper mesh backwards so that elements straddle blocks differently: every
        // node's force must be the same bits as the serial scatter loop's, over many blocks.
        let mut m = perturbed_paper_mesh(true);
        let n = m.len() as u32;
        let flip = |i: u32| n - 1 - i;
        m.nodes.reverse();
        for t in &mut m.triangles {
            *t = t.map(flip);
        }
        for h in &mut m.hinges {
            (h.i, h.j, h.k, h.l) = (flip(h.i), flip(h.j), flip(h.k), flip(h.l));
        }
        for b in m.spectrin.iter_mut().chain(m.actin.iter_mut()) {
            (b.i, b.j) = (flip(b.i), flip(b.j));
        }
        let p = ForceParams::paper();
        let f = eval_blocks(&m, &p);
        let mut bend = vec![DVec3::ZERO; m.len()];
        let eb = membrane_bending::add_forces(p.k_b, &m.hinges, &m.nodes, &mut bend);
        assert!(f.bending == bend);
        assert!((f.energy.bending - eb).abs() <= 1e-12 * eb.abs().max(1e-300));
        let mut ac = vec![DVec3::ZERO; m.len()];
        for b in &m.actin {
            let fi = bond::force_on_i(p.k_a, b.rest, m.nodes[b.i as usize], m.nodes[b.j as usize]);
            ac[b.i as usize] += fi;
            ac[b.j as usize] -= fi;
        }
        assert!(f.actin == ac);
    }

    /// A paper-size mesh (9,648 nodes) with every node moved randomly by ~5 % of an edge.
    pub(super) fn perturbed_paper_mesh(rest_dihedral: bool) -> Mesh {
        let mut m = Mesh::cylinder(&AxonSpec {
            rest_dihedral,
            ..AxonSpec::paper()
        });
        let d = random_points(11, m.len(), 1.0);
        for (r, d) in m.nodes.iter_mut().zip(d) {
            *r += (d - DVec3::splat(0.5)) * 0.0076;
        }
        m
    }

    #[test]
    fn results_are_bitwise_identical_for_any_thread_count() {
        let m = perturbed_paper_mesh(true);
        let p = ForceParams::paper();
        for method in [Method::Columns, Method::Blocks] {
            let serial = MembraneEvaluator::new(&m)
                .with_method(method)
                .with_parallel(false)
                .compute(&m, &p);
            for threads in [1, 2, 3] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                let par = pool.install(|| {
                    MembraneEvaluator::new(&m)
                        .with_method(method)
                        .compute(&m, &p)
                });
                assert!(
                    bits(&serial) == bits(&par),
                    "{method:?}: {threads} threads differ"
                );
            }
        }
    }

    #[test]
    fn undisturbed_cylinder_with_rest_dihedral_is_force_free() {
        let m = Mesh::cylinder(&AxonSpec {
            columns: 21,
            rest_dihedral: true,
            ..AxonSpec::paper()
        });
        let f = eval(&m, &unit_params());
        for (name, v) in [
            ("bending", &f.bending),
            ("area", &f.area),
            ("spectrin", &f.spectrin),
            ("actin", &f.actin),
        ] {
            let max = v.iter().map(|x| x.length()).fold(0.0, f64::max);
            assert!(max <= 1e-12, "{name}: {max}");
        }
        assert!(f.energy.total() <= 1e-24, "{:?}", f.energy);
    }

    /// The rest-state bending force with the paper's φ0 = 0, and what it does in 1,000 steps.
    ///
    /// Every triangle of the paper layout contains an axial edge, so every face is a strip
    /// parallel to the axis and its normal depends only on the angular positions of its nodes: the
    /// undisturbed mesh is a 96-sided prism. Its dihedrals are exactly 2π/96 = 0.06545 on the
    /// 9,648 axial edges and 0 on the diagonal ones, and they do not change under a uniform radial
    /// dilation (or an axial stretch). Hence, with φ0 = 0 and constant weights, the bending energy
    /// (9.50e-5 reduced for the paper mesh) is stationary under the only symmetric modes, and the
    /// rest-state bending force vanishes on every node whose surroundings look like an infinite
    /// cylinder: on columns 2..=198 (all free nodes) it is ≤ 1e-18 (rounding; one hinge alone
    /// gives ~4e-6). Only the end columns 0, 1, 199, 200, which miss hinges beyond the end, feel
    /// |F| = 4.64e-6 reduced (2.3e-12 N): those are clamped. So the undisturbed axon stays put to
    /// ~1e-18 in 1,000 steps of dt = 1e-3 even with φ0 = 0; with unclamped ends the end columns
    /// would drift by ≈ |F|·t/γ_a ≈ 4.6e-6 (2.3 pm) in those 1,000 steps.
    #[test]
    fn paper_rest_state_bending_force_vanishes_on_free_nodes() {
        let spec = AxonSpec::paper();
        let m = Mesh::cylinder(&spec);
        let p = ForceParams::paper();
        let f = eval(&m, &p);
        // The prism's dihedrals: 2π/96 on axial edges, 0 on diagonals.
        for h in &m.hinges {
            let [i, j, k, l] = [h.i, h.j, h.k, h.l].map(|n| m.nodes[n as usize]);
            let phi = crate::mesh::dihedral(i, j, k, l);
            let axial = (i - j).x.abs() > 0.057;
            let expect = if axial {
                std::f64::consts::TAU / 96.0
            } else {
                0.0
            };
            assert!((phi - expect).abs() < 1e-12, "{phi} (axial {axial})");
        }
        let one_hinge = membrane_bending::hinge_forces(p.k_b, &m.hinges[0], &m.nodes)
            .iter()
            .map(|x| x.length())
            .fold(0.0, f64::max);
        let max_over = |pred: &dyn Fn(usize) -> bool| {
            (0..m.len())
                .filter(|&i| pred(i))
                .map(|i| f.bending[i].length())
                .fold(0.0, f64::max)
        };
        let free = max_over(&|i| !m.clamped[i]);
        let ends = max_over(&|i| m.clamped[i]);
        println!(
            "paper mesh, φ0 = 0: bending energy {:.6e}; one hinge's force {one_hinge:.3e}; \
             max rest-state bending force on free nodes {free:.3e}, on clamped end columns {ends:.6e}",
            f.energy.bending
        );
        assert!(free <= 1e-12 * one_hinge, "{free} vs {one_hinge}");
        assert!((4.5e-6..4.8e-6).contains(&ends), "{ends}");
        // At rest only bending is non-zero.
        for i in 0..m.len() {
            assert!((f.total(i) - f.bending[i]).length() <= 1e-12 * one_hinge);
        }

        // 1,000 overdamped Euler steps, dt = 1e-3, γ_a = 1.
        let run = |rest_dihedral: bool, clamped_columns: usize| {
            let mut m = Mesh::cylinder(&AxonSpec {
                rest_dihedral,
                clamped_columns,
                ..spec.clone()
            });
            let mut ev = MembraneEvaluator::new(&m);
            let mut f = MembraneForces::default();
            for _ in 0..1000 {
                ev.evaluate(&m, &p, &mut f);
                for i in 0..m.len() {
                    if !m.clamped[i] {
                        m.nodes[i] += f.total(i) * (1e-3 / p.gamma_a);
                    }
                }
            }
            m.nodes
                .iter()
                .zip(&m.rest_nodes)
                .map(|(a, b)| a.distance(*b))
                .fold(0.0, f64::max)
        };
        let paper = run(false, 2);
        let rest = run(true, 2);
        let unclamped = run(false, 0);
        println!(
            "max displacement after 1,000 steps: φ0 = 0 {paper:.3e}, φ0 = rest {rest:.3e}, \
             φ0 = 0 with free ends {unclamped:.6e}"
        );
        assert!(paper < 1e-9 && rest < 1e-9);
        assert!((unclamped - ends * 1.0).abs() < 0.05 * ends);
    }

    #[test]
    fn isolated_actin_ring_dilates_as_predicted() {
        for (n, radius, f_out, k_a) in [(48, 1.0, 1e-4, 0.26), (8, 0.7, 2e-2, 1.3)] {
            let nodes: Vec<DVec3> = (0..n)
                .map(|k| {
                    let t = std::f64::consts::TAU * k as f64 / n as f64;
                    DVec3::new(0.3, radius * t.cos(), radius * t.sin())
                })
                .collect();
            let actin = (0..n)
                .map(|k| {
                    let (i, j) = (k as u32, ((k + 1) % n) as u32);
                    MeshBond {
                        i,
                        j,
                        rest: nodes[i as usize].distance(nodes[j as usize]),
                    }
                })
                .collect();
            let mut m = Mesh {
                rest_nodes: nodes.clone(),
                nodes,
                triangles: vec![],
                spectrin: vec![],
                actin,
                hinges: vec![],
                area0: 0.0,
                clamped: vec![false; n],
                column_of: vec![],
                column_x: vec![],
                radius0: radius,
            };
            let p = ForceParams {
                k_a,
                ..ForceParams::paper()
            };
            let mut ev = MembraneEvaluator::new(&m);
            let mut f = MembraneForces::default();
            // Stiffest mode 4 k_A: stable for dt < 2/(4 k_A); slowest (breathing) mode
            // 4 k_A sin²(π/n).
            let dt = 0.4 / k_a;
            let slow = 4.0 * k_a * (std::f64::consts::PI / n as f64).sin().powi(2);
            let steps = (40.0 / (slow * dt)).ceil() as usize; // e^-40 of the initial error
            for _ in 0..steps {
                ev.evaluate(&m, &p, &mut f);
                for i in 0..n {
                    let r = m.nodes[i];
                    let out = DVec3::new(0.0, r.y, r.z).normalize() * f_out;
                    m.nodes[i] += (f.total(i) + out) * (dt / p.gamma_a);
                }
            }
            let predicted = ring_dilation(f_out, k_a, n);
            for r in &m.nodes {
                let dr = r.y.hypot(r.z) - radius;
                // Tolerance: relative 1e-9 (the relaxation is converged to e^-40 ≈ 4e-18).
                assert!(
                    (dr - predicted).abs() <= 1e-9 * predicted,
                    "n = {n}: δR {dr} vs {predicted}"
                );
                assert!((r.x - 0.3).abs() < 1e-15);
            }
        }
        // The two forms of the formula agree.
        let (f, k, n) = (1e-3, 0.26, 48);
        let alt = f / (2.0 * k * (1.0 - (std::f64::consts::TAU / n as f64).cos()));
        assert!((ring_dilation(f, k, n) - alt).abs() <= 1e-12 * alt);
    }

    /// Best-of-40 mean time (µs) of one call of `f`, over batches of 25 calls: the minimum filters
    /// out the time stolen by other processes on a shared machine.
    fn best_time_us(mut f: impl FnMut()) -> f64 {
        for _ in 0..25 {
            f();
        }
        (0..40)
            .map(|_| {
                let t = std::time::Instant::now();
                for _ in 0..25 {
                    f();
                }
                t.elapsed().as_secs_f64() / 25.0 * 1e6
            })
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    #[ignore]
    fn membrane_timing() {
        let m = perturbed_paper_mesh(false);
        let p = ForceParams::paper();
        let mut f = MembraneForces::zeros(m.len());
        let mut ev = MembraneEvaluator::new(&m).with_parallel(false);
        let serial = best_time_us(|| ev.evaluate(&m, &p, &mut f));
        println!("membrane evaluation, 9,648 nodes, serial: {serial:.1} µs");
        let mut step = StepForces::default();
        let t = best_time_us(|| ev.evaluate_for_step(&m.nodes, &p, &mut step));
        println!("membrane evaluation for a step (two sums), serial: {t:.1} µs");
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut ev = MembraneEvaluator::new(&m);
            let t = pool.install(|| best_time_us(|| ev.evaluate(&m, &p, &mut f)));
            println!("membrane evaluation, 9,648 nodes, rayon {threads} thread(s): {t:.1} µs");
        }
        let mut blocks = MembraneEvaluator::new(&m)
            .with_method(Method::Blocks)
            .with_parallel(false);
        let t = best_time_us(|| blocks.evaluate(&m, &p, &mut f));
        println!("membrane evaluation, 9,648 nodes, block path, serial: {t:.1} µs");
        for isa in Isa::available() {
            let mut ev = MembraneEvaluator::new(&m)
                .with_isa(isa)
                .with_parallel(false);
            let t = best_time_us(|| ev.evaluate(&m, &p, &mut f));
            println!("membrane evaluation, 9,648 nodes, column path {isa:?}, serial: {t:.1} µs");
        }
        let t = std::time::Instant::now();
        let _ = MembraneEvaluator::new(&m);
        println!(
            "evaluator construction: {:.1} ms",
            t.elapsed().as_secs_f64() * 1e3
        );
    }
}
#[cfg(test)]
mod instr_count {
    use super::*;
    /// For `valgrind --tool=callgrind --toggle-collect='*evaluate_positions*'`: 10 serial
    /// evaluations of the perturbed paper mesh.
    #[test]
    #[ignore]
    fn ten_serial_evaluations() {
        let m = tests::perturbed_paper_mesh(false);
        let p = ForceParams::paper();
        let mut f = MembraneForces::zeros(m.len());
        let mut ev = MembraneEvaluator::new(&m).with_parallel(false);
        for _ in 0..10 {
            ev.evaluate(&m, &p, &mut f);
        }
        std::hint::black_box(&f);
    }
}
