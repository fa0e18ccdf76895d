//! [`MembraneEvaluator`]: the membrane forces of one mesh topology, by the column path on a mesh
//! of complete rings and by the block path otherwise ([`Method`]).

use super::blocks::BlockEvaluator;
use super::columns::{ColumnEvaluator, Isa, NodeOut, Sums};
use super::forces::{MembraneEnergies, MembraneForces, StepForces};
use crate::force::area;
use crate::mesh::Mesh;
use crate::model::ForceParams;
use glam::DVec3;

/// Evaluates all membrane terms for one mesh topology, with the same bits whatever the number of
/// threads (see the module doc of [`super`]). Topology, hinge weights and rest angles, bond rest
/// lengths and A0 are taken from the mesh at construction; only positions are read at each
/// evaluation (rebuild the evaluator if the topology or the rest state changes).
#[derive(Clone, Debug)]
pub struct MembraneEvaluator {
    n_nodes: usize,
    area0: f64,
    /// The block path, for any mesh.
    blocks: BlockEvaluator,
    /// The column path, when the mesh is made of complete rings (the paper's cylinder).
    columns: Option<ColumnEvaluator>,
    method: Method,
    parallel: bool,
    /// Per-term forces of a step evaluation on the block path, before they are summed.
    step_terms: MembraneForces,
}

/// Which of the two equivalent evaluations runs. They use the same per-element formulas (same
/// bits per element) and differ only in the order in which a node adds up its contributions, so
/// they agree to rounding (tested to 1e-12 relative).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Per-ring stencil in SIMD lanes (the column path); needs a mesh of complete rings,
    /// otherwise the blocks run.
    Columns,
    /// Per-node-block element lists: any triangulated mesh; each node sums in ascending element
    /// order, the same bits as the serial scatter loops.
    Blocks,
}

impl MembraneEvaluator {
    /// Precomputes the block lists of `mesh` and, on a mesh of complete rings, the column path's
    /// element types and recipes. Runs in parallel (rayon) by default.
    pub fn new(mesh: &Mesh) -> Self {
        Self {
            n_nodes: mesh.nodes.len(),
            area0: mesh.area0,
            blocks: BlockEvaluator::new(mesh),
            columns: ColumnEvaluator::new(mesh),
            method: Method::Columns,
            parallel: true,
            step_terms: MembraneForces::default(),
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

    /// Number of nodes of the mesh it was built for.
    pub fn nodes(&self) -> usize {
        self.n_nodes
    }

    /// Evaluates all terms at `mesh.nodes` (the mesh must be the one, or have the topology of the
    /// one, the evaluator was built from) into `out`.
    pub fn evaluate(&mut self, mesh: &Mesh, params: &ForceParams, out: &mut MembraneForces) {
        assert!(
            self.blocks.fits(mesh),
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
            _ => self.blocks.evaluate(pos, params, self.parallel, terms),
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
                let terms = [&mut bending[..], area, spectrin, actin];
                let total = self.blocks.evaluate(pos, params, self.parallel, terms);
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

    /// Convenience: a fresh [`MembraneForces`] for `mesh.nodes`.
    pub fn compute(&mut self, mesh: &Mesh, params: &ForceParams) -> MembraneForces {
        let mut out = MembraneForces::zeros(self.n_nodes);
        self.evaluate(mesh, params, &mut out);
        out
    }
}

/// All membrane forces and energies of `mesh` (builds a [`MembraneEvaluator`]; keep one instead
/// when evaluating repeatedly).
pub fn membrane_forces(mesh: &Mesh, params: &ForceParams) -> MembraneForces {
    MembraneEvaluator::new(mesh).compute(mesh, params)
}
