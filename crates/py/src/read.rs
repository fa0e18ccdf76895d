//! Readers of a run directory's trajectory (`trajectory.gsd`) and membrane frames
//! (`membrane.pvd` and its `.vtu` files), with the crate's own readers. Coordinates in µm, x from
//! the entrance (0 … L) like `tracks.csv` and the membrane files (the GSD file itself is centred
//! on x = 0, as HOOMD boxes are).

use axonjam_io::config::Config;
use axonjam_io::results::CONFIG_FILE;
use axonjam_viz::render::data::{read_pvd, read_vtu, Trajectory};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::{PyIOError, PyIndexError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::{Path, PathBuf};

fn io_error(path: &Path, e: impl std::fmt::Display) -> PyErr {
    PyIOError::new_err(format!("{}: {e}", path.display()))
}

/// The run's `config.toml`, read back (structure only: a finished run's keys are valid).
fn run_config(dir: &Path) -> PyResult<Config> {
    let path = dir.join(CONFIG_FILE);
    let text = std::fs::read_to_string(&path)
        .map_err(|e| io_error(&path, format!("{e} (is this a run directory?)")))?;
    Config::from_toml_str(&text).map_err(|e| io_error(&path, e.message()))
}

/// A run's trajectory.gsd, frame by frame (axonjam.Trajectory wraps it as a sequence of Frame).
#[pyclass(name = "Trajectory", module = "axonjam")]
pub struct PyTrajectory {
    trajectory: Trajectory,
    dt_s: f64,
    half_length_um: f64,
    #[pyo3(get)]
    path: PathBuf,
}

#[pymethods]
impl PyTrajectory {
    /// Opens `dir/trajectory.gsd` (or the `.part` file of a run still going or stopped).
    #[new]
    fn new(dir: PathBuf) -> PyResult<Self> {
        let cfg = run_config(&dir)?;
        let path = ["trajectory.gsd", "trajectory.gsd.part"]
            .iter()
            .map(|f| dir.join(f))
            .find(|p| p.is_file())
            .ok_or_else(|| {
                io_error(
                    &dir,
                    "no trajectory.gsd (was the run made with trajectory=False?)",
                )
            })?;
        let trajectory = Trajectory::open(&path).map_err(|e| io_error(&path, e))?;
        Ok(Self {
            trajectory,
            dt_s: cfg.run.dt_s,
            half_length_um: 0.5 * cfg.axon.length_um,
            path,
        })
    }

    fn __len__(&self) -> usize {
        self.trajectory.len()
    }

    /// Frame `i` (negative counts from the end): `{"time_s", "step", "positions" (N, 3)
    /// float64 µm, "chain_ids" (N,) uint32 (the low 32 bits of the mitochondrion's id),
    /// "directions" (N,) int8 (+1 anterograde, −1 retrograde), "bonds" (M, 2) uint32,
    /// "diameter" (N,) float32 µm}`; fresh arrays.
    fn frame<'py>(&self, py: Python<'py>, i: isize) -> PyResult<Bound<'py, PyDict>> {
        let n = self.trajectory.len() as isize;
        let k = if i < 0 { i + n } else { i };
        if !(0..n).contains(&k) {
            return Err(PyIndexError::new_err(format!(
                "frame {i}: the trajectory has {n} frames"
            )));
        }
        let f = self
            .trajectory
            .frame(k as usize, self.dt_s)
            .map_err(|e| io_error(&self.path, e))?;
        let nb = f.positions.len();
        let pos: Vec<f64> = f
            .positions
            .iter()
            .flat_map(|p| [p[0] as f64 + self.half_length_um, p[1] as f64, p[2] as f64])
            .collect();
        let dirs: Vec<i8> = f
            .typeid
            .iter()
            .map(|&t| if t == 0 { 1 } else { -1 })
            .collect();
        let bonds: Vec<u32> = f.bonds.iter().flatten().copied().collect();
        let d = PyDict::new(py);
        d.set_item("time_s", f.time_s)?;
        d.set_item("step", f.step)?;
        d.set_item("positions", PyArray1::from_vec(py, pos).reshape([nb, 3])?)?;
        d.set_item("chain_ids", PyArray1::from_vec(py, f.chain_id))?;
        d.set_item("directions", PyArray1::from_vec(py, dirs))?;
        d.set_item(
            "bonds",
            PyArray1::from_vec(py, bonds).reshape([f.bonds.len(), 2])?,
        )?;
        d.set_item("diameter", PyArray1::from_vec(py, f.diameter))?;
        Ok(d)
    }
}

/// The membrane frames of a run: `[(time_s, path)]` from `membrane.pvd`, sorted by time
/// (empty for a fixed axon). A run stopped or still going has them under the staged names
/// (`membrane.pvd.part` listing the frames of `membrane.part/`).
#[pyfunction]
pub fn membrane_frame_times(dir: PathBuf) -> PyResult<Vec<(f64, PathBuf)>> {
    use axonjam_io::vtk::MembraneFrames;
    let (pvd, staged) = match [MembraneFrames::PVD_NAME, MembraneFrames::STAGED_PVD_NAME]
        .map(|name| dir.join(name))
    {
        [done, _] if done.is_file() => (done, false),
        [_, part] if part.is_file() => (part, true),
        _ => return Ok(Vec::new()),
    };
    let mut files = read_pvd(&pvd).map_err(|e| io_error(&pvd, e))?;
    if staged {
        for (_, f) in &mut files {
            if let Some(name) = f.file_name() {
                *f = dir.join(MembraneFrames::STAGED_SUBDIR).join(name);
            }
        }
        files.retain(|(_, f)| f.is_file());
    }
    files.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(files)
}

/// One membrane frame (`.vtu`): `{"time_s", "nodes" (M, 3) float64 µm, "triangles" (T, 3)
/// uint32, "actin" (A, 2) uint32, "dilation" (M,) float64 (ρ/R(x) − 1), "displacement"
/// (M, 3) float64 µm}`.
#[pyfunction]
pub fn read_membrane<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let m = read_vtu(&path).map_err(|e| io_error(&path, e))?;
    let n = m.points.len();
    let flat3 = |v: &[[f64; 3]]| -> Vec<f64> { v.iter().flatten().copied().collect() };
    let d = PyDict::new(py);
    d.set_item("time_s", m.time_s)?;
    d.set_item(
        "nodes",
        PyArray1::from_vec(py, flat3(&m.points)).reshape([n, 3])?,
    )?;
    let tri: Vec<u32> = m.triangles.iter().flatten().copied().collect();
    d.set_item(
        "triangles",
        PyArray1::from_vec(py, tri).reshape([m.triangles.len(), 3])?,
    )?;
    let lines: Vec<u32> = m.lines.iter().flatten().copied().collect();
    d.set_item(
        "actin",
        PyArray1::from_vec(py, lines).reshape([m.lines.len(), 2])?,
    )?;
    let nd = m.displacement.len();
    d.set_item("dilation", PyArray1::from_vec(py, m.dilation))?;
    d.set_item(
        "displacement",
        PyArray1::from_vec(py, flat3(&m.displacement)).reshape([nd, 3])?,
    )?;
    Ok(d)
}
