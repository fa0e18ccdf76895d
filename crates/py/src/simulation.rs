//! `axonjam.Simulation`: the engine stepped in-process. Arrays are fresh numpy copies in
//! physical units (µm, µm/s, N, J, s), x measured from the entrance (0 … L) as in `tracks.csv`.

use crate::config::{config_error, PyConfig};
use crate::RunError;
use axonjam_core::check::evaluate;
use axonjam_core::mesh::Mesh;
use axonjam_core::sim::{BeadForces, Simulation};
use axonjam_core::units;
use axonjam_io::results::TimeseriesRow;
use axonjam_io::state_json::StateJson;
use glam::DVec3;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Steps between two checks for Ctrl-C in `step(n)`.
const CHUNK: u64 = 1000;

fn vec3s<'py>(py: Python<'py>, v: &[DVec3], scale: f64) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = v.iter().flat_map(|p| (*p * scale).to_array()).collect();
    PyArray1::from_vec(py, flat).reshape([v.len(), 3])
}

fn pairs<'py>(py: Python<'py>, v: &[[u32; 2]]) -> PyResult<Bound<'py, PyArray2<u32>>> {
    let flat: Vec<u32> = v.iter().flatten().copied().collect();
    PyArray1::from_vec(py, flat).reshape([v.len(), 2])
}

fn triples<'py>(py: Python<'py>, v: &[[u32; 3]]) -> PyResult<Bound<'py, PyArray2<u32>>> {
    let flat: Vec<u32> = v.iter().flatten().copied().collect();
    PyArray1::from_vec(py, flat).reshape([v.len(), 3])
}

/// The engine stepped in-process, without files: Simulation(config=None, seed=None) is at
/// t = 0 with its first injection done; step(n) advances it (the GIL released). Arrays are
/// fresh copies in µm and µm/s with x from the entrance; forces() in N and J; observe() is a
/// row of timeseries.csv (its speeds in units of v0 = 0.5 µm/s).
#[pyclass(name = "Simulation", module = "axonjam", subclass)]
pub struct PySimulation {
    sim: Simulation,
    config: PyConfig,
}

#[pymethods]
impl PySimulation {
    /// A simulation of `config` (default: the embedded default) at t = 0, its first injection
    /// done; `seed` overrides the config's, as `axonjam run --seed`.
    #[new]
    #[pyo3(signature = (config = None, seed = None))]
    fn new(config: Option<PyConfig>, seed: Option<u64>) -> PyResult<Self> {
        let config = match config {
            Some(c) => c,
            None => PyConfig {
                table: Default::default(),
                name: "default".into(),
            },
        };
        let model = config.with_seed(seed)?.to_model().map_err(config_error)?;
        let sim = Simulation::new(model).map_err(|e| RunError::new_err(e.to_string()))?;
        Ok(Self { sim, config })
    }

    /// Advances `n` steps (the GIL released; Ctrl-C is checked every 1,000 steps). Steps past
    /// `t_max_s` are allowed (`finished` tells when a run would have stopped). A step whose
    /// forces blow up raises `RunError` naming the term and the bead; the state is then that
    /// of the step before.
    #[pyo3(signature = (n = 1))]
    fn step(&mut self, py: Python<'_>, n: u64) -> PyResult<()> {
        let mut left = n;
        while left > 0 {
            let k = left.min(CHUNK);
            let sim = &mut self.sim;
            py.detach(|| (0..k).try_for_each(|_| sim.step()))
                .map_err(|e| RunError::new_err(e.to_string()))?;
            left -= k;
            if left > 0 {
                py.check_signals()?;
            }
        }
        Ok(())
    }

    /// Simulated time (s).
    #[getter]
    fn time(&self) -> f64 {
        units::time_to_s(self.sim.time)
    }

    /// Steps done since t = 0.
    #[getter]
    fn steps(&self) -> u64 {
        self.sim.step
    }

    /// The time step (s).
    #[getter]
    fn dt(&self) -> f64 {
        units::time_to_s(self.sim.model.run.dt)
    }

    /// Whether a run would stop here (t ≥ t_max, or the axon emptied with no injection left).
    #[getter]
    fn finished(&self) -> bool {
        self.sim.finished()
    }

    /// The configuration it was made from.
    #[getter]
    fn config(&self) -> PyConfig {
        self.config.clone()
    }

    #[getter]
    fn n_beads(&self) -> usize {
        self.sim.mito.n_beads()
    }

    #[getter]
    fn n_mitochondria(&self) -> usize {
        self.sim.mito.chains.len()
    }

    /// Bead positions, (N, 3) float64, µm (x from the entrance).
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        vec3s(py, &self.sim.mito.pos, units::length_to_um(1.0))
    }

    /// Bead velocities of the last step, (N, 3) float64, µm/s.
    #[getter]
    fn velocities<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let scale = units::VELOCITY_M_PER_S * 1e6;
        let v = &self.sim.velocity;
        // beads injected at this step have no velocity yet
        let mut all = v.clone();
        all.resize(self.sim.mito.n_beads(), DVec3::ZERO);
        vec3s(py, &all, scale)
    }

    /// Id of each bead's mitochondrion, (N,) uint64 (ids are never reused; fission and fusion
    /// give the products new ones).
    #[getter]
    fn chain_ids<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u64>> {
        let m = &self.sim.mito;
        let ids: Vec<u64> = m
            .chain_of
            .iter()
            .map(|&c| m.chains[c as usize].id)
            .collect();
        PyArray1::from_vec(py, ids)
    }

    /// Each bead's id, (N,) uint64 (given at injection, never reused).
    #[getter]
    fn bead_ids<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u64>> {
        PyArray1::from_vec(py, self.sim.mito.bead_id.clone())
    }

    /// Each bead's direction, (N,) int8: +1 anterograde, −1 retrograde.
    #[getter]
    fn directions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i8>> {
        let d: Vec<i8> = self.sim.mito.direction.iter().map(|d| d.as_i8()).collect();
        PyArray1::from_vec(py, d)
    }

    /// Each bead's motion: "run", "pause" or "docked" (as `tracks.csv`'s `motion`).
    #[getter]
    fn motion(&self) -> Vec<&'static str> {
        self.sim.mito.motion.iter().map(|m| m.name()).collect()
    }

    /// The bonds of the chains, (M, 2) uint32 bead indices.
    #[getter]
    fn bonds<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<u32>>> {
        pairs(py, &self.sim.mito.bonds)
    }

    /// Membrane node positions, (M, 3) float64, µm (x from the entrance; fixed for a fixed
    /// axon).
    #[getter]
    fn membrane_nodes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        vec3s(py, &self.sim.mesh.nodes, units::length_to_um(1.0))
    }

    /// The membrane's triangles, (T, 3) uint32 node indices.
    #[getter]
    fn membrane_triangles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<u32>>> {
        if self.sim.model.axon.deformable {
            triples(py, &self.sim.mesh.triangles)
        } else {
            triples(py, &Mesh::cylinder(&self.sim.model.axon).triangles)
        }
    }

    /// The forces of every term on the current state, as `axonjam forces` evaluates them:
    /// `{"beads": {term: (N, 3)}, "membrane": {term: (M, 3)}, "energy": {term: float}}`, in
    /// newtons and joules. Bead terms: spring, bend, steric, wca, tether; membrane terms
    /// (per node): bending, area, spectrin, actin and wca (the beads' push).
    fn forces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let state = StateJson::from_simulation(&self.sim, true);
        let check = state
            .to_check_state()
            .map_err(|e| RunError::new_err(format!("cannot evaluate the forces: {e}")))?;
        let report = evaluate(&check);
        let f = units::FORCE_N;
        let out = PyDict::new(py);
        let beads = PyDict::new(py);
        for term in BeadForces::TERMS {
            beads.set_item(term.name(), vec3s(py, report.beads.term(term), f)?)?;
        }
        out.set_item("beads", beads)?;
        let energy = PyDict::new(py);
        let e = &report.bead_energy;
        let j = units::ENERGY_J;
        for (name, x) in [
            ("spring", e.spring),
            ("bend", e.bend),
            ("steric", e.steric),
            ("wca", e.wca),
            ("tether", e.tether),
        ] {
            energy.set_item(name, x * j)?;
        }
        if let Some(m) = &report.membrane {
            let membrane = PyDict::new(py);
            for (name, v) in [
                ("bending", &m.bending),
                ("area", &m.area),
                ("spectrin", &m.spectrin),
                ("actin", &m.actin),
                ("wca", &report.node_wca),
            ] {
                membrane.set_item(name, vec3s(py, v, f)?)?;
            }
            out.set_item("membrane", membrane)?;
            for (name, x) in [
                ("bending", m.energy.bending),
                ("area", m.energy.area),
                ("spectrin", m.energy.spectrin),
                ("actin", m.energy.actin),
            ] {
                energy.set_item(name, x * j)?;
            }
        }
        out.set_item("energy", energy)?;
        Ok(out)
    }

    /// The observables now, as a row of `timeseries.csv` (`{column: value}`, the file's
    /// rounding and units: speeds in units of v0 = 0.5 µm/s; a mean over no beads is NaN).
    fn observe<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let row = TimeseriesRow::of(&self.sim.sample());
        let mut w = csv::Writer::from_writer(Vec::new());
        w.serialize(row)
            .map_err(|e| RunError::new_err(format!("cannot write the row: {e}")))?;
        let bytes = w
            .into_inner()
            .map_err(|e| RunError::new_err(format!("cannot write the row: {e}")))?;
        let text = String::from_utf8_lossy(&bytes);
        let mut lines = text.lines();
        let (head, values) = (lines.next().unwrap_or(""), lines.next().unwrap_or(""));
        let d = PyDict::new(py);
        for (k, v) in head.split(',').zip(values.split(',')) {
            if let Ok(i) = v.parse::<i64>() {
                d.set_item(k, i)?;
            } else {
                d.set_item(k, v.parse::<f64>().unwrap_or(f64::NAN))?;
            }
        }
        Ok(d)
    }

    /// The state as the force-check JSON of `axonjam forces` (reduced units; docs/design.md).
    fn state_json(&self) -> PyResult<String> {
        serde_json::to_string(&StateJson::from_simulation(&self.sim, true))
            .map_err(|e| RunError::new_err(e.to_string()))
    }

    fn __repr__(&self) -> String {
        format!(
            "Simulation(t = {:.3} s, step {}, {} beads in {} mitochondria)",
            self.time(),
            self.sim.step,
            self.sim.mito.n_beads(),
            self.sim.mito.chains.len()
        )
    }
}
