//! The force check: every force term per bead and per node, and every energy, for any state
//! (docs/design.md "Force check interface"). Outside checks feed states built by other programs, with
//! other mesh layouts and shuffled indices, so nothing here assumes the program's own layout:
//! neighbours are found through cell lists over whatever positions are given.

use crate::force::faces;
use crate::force::membrane::{MembraneEvaluator, MembraneForces, Method};
use crate::force::wca::Wca;
use crate::mesh::Mesh;
use crate::model::{ForceParams, MembraneContact};
use crate::neighbor::{cell_cross, pairs_within, CellGrid, CrossList, VerletLists};
use crate::sim::{bead_forces, BeadEnergies, BeadForces};
use crate::state::Mitochondria;
use glam::DVec3;

/// A state to evaluate: parameters, beads with their chains, and optionally a membrane.
#[derive(Clone, Debug)]
pub struct CheckState {
    pub params: ForceParams,
    pub mito: Mitochondria,
    /// Nodes, triangles, spectrin, actin, hinges and area0 are used; other fields may be empty.
    pub membrane: Option<Mesh>,
    /// What the bead–membrane WCA measures: with [`MembraneContact::Faces`] it is evaluated by
    /// brute force over every triangle of `membrane` ([`faces::brute_force`]), independently of
    /// the candidate lists a run uses.
    pub contact: MembraneContact,
}

/// Every term, per bead and per node, and every energy.
#[derive(Clone, Debug)]
pub struct CheckReport {
    pub beads: BeadForces,
    pub bead_energy: BeadEnergies,
    /// Membrane terms (bending, area, spectrin, actin) when the state has a membrane.
    pub membrane: Option<MembraneForces>,
    /// Reaction of the bead–node WCA on each node (exactly opposite to the force on the beads).
    pub node_wca: Vec<DVec3>,
    /// The evaluation the membrane terms took (see [`membrane_evaluator`]).
    pub membrane_method: Option<Method>,
}

/// The membrane evaluator for a state's mesh, and the mesh it evaluates. A state file does not
/// carry the ring layout (`column_of`, `column_x`), so it is found here: when the nodes are
/// numbered ring by ring, as in the program's cylinder and therefore in every state exported from
/// a run or by `axonjam forces --example-state`, the evaluation takes the column path, the one a
/// run takes; any other numbering (a shuffled state, another program's mesh) takes the block path.
///
/// The ring sizes tried are the divisors n ≥ 3 of the node count, smallest first, that also
/// divide the number of triangles, hinges, spectrin and actin bonds (each element type of the
/// column path fills whole rings) and for which every triangle spans at most three consecutive
/// rings (ring = index / n); the first the column path accepts wins (the path itself checks that
/// every ring is complete).
pub fn membrane_evaluator(mesh: &Mesh) -> (MembraneEvaluator, Mesh) {
    let total = mesh.nodes.len();
    if mesh.column_of.is_empty() && total > 0 && !mesh.triangles.is_empty() {
        let counts = [
            total,
            mesh.triangles.len(),
            mesh.hinges.len(),
            mesh.spectrin.len(),
            mesh.actin.len(),
        ];
        for n in (3..=total / 2).filter(|&n| counts.iter().all(|c| c.is_multiple_of(n))) {
            let spans_few_rings = mesh.triangles.iter().all(|t| {
                let ring = t.map(|i| i as usize / n);
                ring.iter().max().unwrap() - ring.iter().min().unwrap() <= 2
            });
            if !spans_few_rings {
                continue;
            }
            let rings = total / n;
            let column_x = (0..rings)
                .map(|c| {
                    mesh.nodes[c * n..(c + 1) * n]
                        .iter()
                        .map(|p| p.x)
                        .sum::<f64>()
                        / n as f64
                })
                .collect();
            let candidate = Mesh {
                column_of: (0..total).map(|i| (i / n) as u32).collect(),
                column_x,
                ..mesh.clone()
            };
            let ev = MembraneEvaluator::new(&candidate);
            if ev.method() == Method::Columns {
                return (ev, candidate);
            }
        }
    }
    (MembraneEvaluator::new(mesh), mesh.clone())
}

/// Evaluates `state`.
pub fn evaluate(state: &CheckState) -> CheckReport {
    let p = &state.params;
    let nodes: &[DVec3] = state.membrane.as_ref().map_or(&[], |m| &m.nodes);
    let mut lists = VerletLists::new(0.0, 0.0);
    lists.bead_pairs = pairs_within(&state.mito.pos, 2.0 * p.r_m);
    lists.bead_nodes = if nodes.is_empty() {
        CrossList::empty(state.mito.n_beads())
    } else {
        let range = p.wca_cutoff();
        let grid = CellGrid::new(nodes, range);
        cell_cross(&state.mito.pos, &grid, nodes, range, |_| false)
    };
    let model = crate::model::Model {
        force: p.clone(),
        ..crate::model::Model::paper()
    };
    let mut beads = BeadForces::default();
    let mut node_wca = vec![DVec3::ZERO; nodes.len()];
    let mut bead_energy = bead_forces(
        &model,
        &state.mito,
        nodes,
        &lists,
        &mut beads,
        Some(&mut node_wca),
    );
    if let (MembraneContact::Faces, Some(m)) = (state.contact, &state.membrane) {
        beads.wca.iter_mut().for_each(|f| *f = DVec3::ZERO);
        node_wca.iter_mut().for_each(|f| *f = DVec3::ZERO);
        bead_energy.wca = faces::brute_force(
            &Wca::new(p),
            &state.mito.pos,
            nodes,
            &m.triangles,
            &mut beads.wca,
            &mut node_wca,
        );
    }
    let (membrane, membrane_method) = match &state.membrane {
        None => (None, None),
        Some(m) => {
            let (mut ev, mesh) = membrane_evaluator(m);
            (Some(ev.compute(&mesh, p)), Some(ev.method()))
        }
    };
    CheckReport {
        beads,
        bead_energy,
        membrane,
        node_wca,
        membrane_method,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::AxonSpec;
    use crate::state::{Direction, Motion};

    /// A paper mesh read without its ring layout (as from a state file) gets it back and takes
    /// the column path, with the forces of the evaluator a run builds; the same mesh with two
    /// nodes swapped takes the block path, with the same forces to rounding.
    #[test]
    fn a_mesh_numbered_ring_by_ring_takes_the_column_path() {
        use crate::force::membrane::membrane_forces;
        let mut run_mesh = Mesh::cylinder(&AxonSpec::paper());
        let d = crate::force::testing::random_points(5, run_mesh.len(), 1.0);
        for (r, d) in run_mesh.nodes.iter_mut().zip(d) {
            *r += (d - DVec3::splat(0.5)) * 0.0076;
        }
        let p = ForceParams::paper();
        let from_file = Mesh {
            column_of: Vec::new(),
            column_x: Vec::new(),
            ..run_mesh.clone()
        };
        let (mut ev, mesh) = membrane_evaluator(&from_file);
        assert_eq!(ev.method(), Method::Columns);
        assert_eq!(mesh.column_of, run_mesh.column_of);
        assert_eq!(mesh.column_x.len(), run_mesh.column_x.len());
        let got = ev.compute(&mesh, &p);
        let want = membrane_forces(&run_mesh, &p);
        assert_eq!(MembraneEvaluator::new(&run_mesh).method(), Method::Columns);
        for (a, b) in [
            (&got.bending, &want.bending),
            (&got.area, &want.area),
            (&got.spectrin, &want.spectrin),
            (&got.actin, &want.actin),
        ] {
            assert!(a.iter().zip(b).all(|(x, y)| x.to_array() == y.to_array()));
        }

        // Swap nodes 0 and 1 (and every reference to them): no ring layout any more.
        let mut swapped = from_file.clone();
        swapped.nodes.swap(0, 1);
        let swap = |i: &mut u32| {
            *i = match *i {
                0 => 1,
                1 => 0,
                x => x,
            }
        };
        swapped.triangles.iter_mut().flatten().for_each(swap);
        for b in swapped.spectrin.iter_mut().chain(&mut swapped.actin) {
            swap(&mut b.i);
            swap(&mut b.j);
        }
        for h in &mut swapped.hinges {
            for i in [&mut h.i, &mut h.j, &mut h.k, &mut h.l] {
                swap(i);
            }
        }
        let (mut ev, mesh) = membrane_evaluator(&swapped);
        assert_eq!(ev.method(), Method::Blocks);
        let blocks = ev.compute(&mesh, &p);
        let scale = want.bending.iter().map(|f| f.length()).fold(0.0, f64::max);
        for i in 2..mesh.len() {
            assert!((blocks.bending[i] - want.bending[i]).length() <= 1e-12 * scale);
        }
        assert!((blocks.bending[0] - want.bending[1]).length() <= 1e-12 * scale);
    }

    /// Shuffling bead and node indices permutes the forces and leaves energies unchanged.
    #[test]
    fn evaluation_is_independent_of_index_order() {
        let spec = AxonSpec {
            columns: 21,
            nodes_per_column: 16,
            ..AxonSpec::paper()
        };
        let mesh = Mesh::cylinder(&spec);
        // Two overlapping bent chains pressed against the membrane.
        let pos: Vec<DVec3> = (0..6)
            .map(|i| {
                DVec3::new(
                    0.3 + 0.45 * i as f64,
                    0.74 + 0.02 * (i % 2) as f64,
                    0.05 * i as f64,
                )
            })
            .chain((0..4).map(|i| DVec3::new(0.5 + 0.4 * i as f64, 0.6, 0.2)))
            .collect();
        let chains = vec![
            (Direction::Anterograde, (0..6).collect::<Vec<u32>>()),
            (Direction::Retrograde, (6..10).collect()),
        ];
        // The second chain docked, each bead 0.01 from its anchor in its own direction.
        let anchored = |pos: Vec<DVec3>, chains: Vec<(Direction, Vec<u32>)>, docked: usize| {
            let mut m = Mitochondria::from_parts(pos, chains).unwrap();
            m.set_motion(docked, Motion::Docked);
            for &b in &m.chains[docked].beads.clone() {
                let off = DVec3::new(0.01, -0.005 * (b % 3) as f64, 0.002 * b as f64);
                m.anchor[b as usize] = m.pos[b as usize] + off;
            }
            m
        };
        let state = CheckState {
            params: ForceParams::paper(),
            mito: anchored(pos.clone(), chains.clone(), 1),
            membrane: Some(mesh.clone()),
            contact: MembraneContact::Nodes,
        };
        let a = evaluate(&state);
        for term in BeadForces::TERMS {
            assert!(
                a.beads.term(term).iter().any(|f| f.length() > 0.0),
                "{term} is all zero"
            );
        }
        // Reverse the bead order.
        let n = pos.len() as u32;
        let rev: Vec<DVec3> = pos.iter().rev().copied().collect();
        let rchains = chains
            .iter()
            .map(|(d, b)| (*d, b.iter().map(|&i| n - 1 - i).collect()))
            .collect();
        let mut mito = Mitochondria::from_parts(rev, rchains).unwrap();
        mito.set_motion(1, Motion::Docked);
        for i in 0..pos.len() {
            mito.anchor[pos.len() - 1 - i] = state.mito.anchor[i];
        }
        let b = evaluate(&CheckState {
            mito,
            ..state.clone()
        });
        for term in BeadForces::TERMS {
            for i in 0..pos.len() {
                let (fa, fb) = (a.beads.term(term)[i], b.beads.term(term)[pos.len() - 1 - i]);
                assert!(
                    (fa - fb).length() <= 1e-12 * (1.0 + fa.length()),
                    "{term} {i}"
                );
            }
        }
        assert!((a.bead_energy.wca - b.bead_energy.wca).abs() < 1e-12);
        assert!((a.bead_energy.tether - b.bead_energy.tether).abs() < 1e-12);
        // Newton's third law between beads and nodes.
        let total: DVec3 = a.beads.wca.iter().chain(&a.node_wca).sum();
        assert!(total.length() < 1e-12);
    }
}
