//! The block path of [`MembraneEvaluator`](super::MembraneEvaluator): any triangulated mesh, and
//! the reference the column path is tested against.
//!
//! The nodes are cut into fixed blocks of [`NODE_BLOCK`] consecutive indices. Each block is
//! handled by one thread, which evaluates every hinge, triangle and bond touching one of its nodes
//! and adds the contributions to its own nodes only, in ascending element order and then position
//! within the element. So every node's sum has one fixed order (the order of the serial scatter
//! loops, [`bending::add_forces`] and the like, whose bits it reproduces), no thread writes
//! another's nodes, and nothing is stored per element; elements straddling two blocks are
//! evaluated by both (≈ 5 % of them on the paper mesh, numbered column by column). Energies and
//! the total area are summed per block over the elements whose lowest node the block holds, then
//! over the blocks in order. The area gradient is returned unscaled: its factor needs the total
//! area.

use super::bending;
use super::bonds::bond_force_energy;
use super::forces::TermSums;
use crate::force::area;
use crate::mesh::{Mesh, MeshBond};
use crate::model::ForceParams;
use glam::DVec3;
use rayon::prelude::*;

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

/// The block path's elements and per-block lists (see the module doc), built once per mesh
/// topology.
#[derive(Clone, Debug)]
pub(super) struct BlockEvaluator {
    hinges: Vec<HingeTerm>,
    triangles: Vec<[u32; 3]>,
    spectrin: Vec<BondTerm>,
    actin: Vec<BondTerm>,
    blocks: Vec<Block>,
    sums: Vec<TermSums>,
}

impl BlockEvaluator {
    /// Precomputes the elements and block lists of `mesh`.
    pub(super) fn new(mesh: &Mesh) -> Self {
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
            hinges,
            triangles: mesh.triangles.clone(),
            spectrin,
            actin,
            blocks,
            sums: Vec::new(),
        }
    }

    /// Whether `mesh` has as many hinges, triangles and bonds as the mesh this was built from.
    pub(super) fn fits(&self, mesh: &Mesh) -> bool {
        mesh.hinges.len() == self.hinges.len()
            && mesh.triangles.len() == self.triangles.len()
            && mesh.spectrin.len() == self.spectrin.len()
            && mesh.actin.len() == self.actin.len()
    }

    /// Evaluates every term at `pos` into the four per-term arrays (the area one receives
    /// Σ_f ∇A_f, unscaled): every node block in parallel (rayon, with `parallel`) or in order,
    /// then the block sums in order. Returns the sums of the energies and areas.
    pub(super) fn evaluate(
        &mut self,
        pos: &[DVec3],
        params: &ForceParams,
        parallel: bool,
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
        if parallel {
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
            let (fh, e) =
                bending::hinge_forces_energy(k_b * h.weight, h.cos_phi0, h.sin_phi0, i, j, k, l);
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
}

/// One block's slices of the four per-term force arrays.
struct BlockForces<'a> {
    bending: &'a mut [DVec3],
    area: &'a mut [DVec3],
    spectrin: &'a mut [DVec3],
    actin: &'a mut [DVec3],
}

/// The bonds of one block: F_i = −k (|r_ij| − ℓ0) r̂_ij on i and −F_i on j, added to the block's
/// nodes; returns the energy of the owned bonds. Same formulas (and bits) as
/// [`bond::force_on_i`](crate::force::bond::force_on_i) and
/// [`bond::energy`](crate::force::bond::energy), with one square root per bond.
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
