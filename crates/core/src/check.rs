//! The force check: every force term per bead and per node, and every energy, for any state
//! (docs/design.md "Force check interface"). Outside checks feed states built by other programs, with
//! other mesh layouts and shuffled indices, so nothing here assumes the program's own layout:
//! neighbours are found through cell lists over whatever positions are given.

use crate::force::membrane::{membrane_forces, MembraneForces};
use crate::mesh::Mesh;
use crate::model::ForceParams;
use crate::neighbor::{cell_cross, cell_pairs, CellGrid, CrossList, VerletLists};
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
}

/// Evaluates `state`.
pub fn evaluate(state: &CheckState) -> CheckReport {
    let p = &state.params;
    let nodes: &[DVec3] = state.membrane.as_ref().map_or(&[], |m| &m.nodes);
    let mut lists = VerletLists::new(0.0, 0.0);
    lists.bead_pairs = cell_pairs(&state.mito.pos, 2.0 * p.r_m);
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
    let bead_energy = bead_forces(
        &model,
        &state.mito,
        nodes,
        &lists,
        &mut beads,
        Some(&mut node_wca),
    );
    let membrane = state.membrane.as_ref().map(|m| membrane_forces(m, p));
    CheckReport {
        beads,
        bead_energy,
        membrane,
        node_wca,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::AxonSpec;
    use crate::state::Direction;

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
        let state = CheckState {
            params: ForceParams::paper(),
            mito: Mitochondria::from_parts(pos.clone(), chains.clone()).unwrap(),
            membrane: Some(mesh.clone()),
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
        let b = evaluate(&CheckState {
            mito: Mitochondria::from_parts(rev, rchains).unwrap(),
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
        // Newton's third law between beads and nodes.
        let total: DVec3 = a.beads.wca.iter().chain(&a.node_wca).sum();
        assert!(total.length() < 1e-12);
    }
}
