//! The extension module `axonjam._axonjam` behind the Python package `axonjam` (python/): the
//! configuration, runs, sweeps and the reproduction through the same functions as the `axonjam`
//! command (so the files are the same bytes), in-process stepping of a `Simulation`, and the
//! readers of a run's trajectory and membrane frames. The pure-Python layer (python/axonjam/)
//! adds `Run` (pandas tables), progress bars and the docstrings users read.
//!
//! Every long call releases the GIL: the work runs on a thread of its own while the calling
//! thread waits without the GIL, checks for Ctrl-C (`KeyboardInterrupt`: the run checkpoints and
//! stops, as on SIGINT) and calls the progress callback.

mod config;
mod read;
mod simulation;
mod supervise;

use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

create_exception!(
    axonjam,
    ConfigError,
    PyValueError,
    "A configuration that axonjam refuses: the message names the key, the value and what is allowed."
);
create_exception!(
    axonjam,
    RunError,
    PyRuntimeError,
    "A run, sweep or reproduction that failed (the message says where and why)."
);

#[pymodule]
fn _axonjam(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    // Ctrl-C stops runs on every thread (Python's own handler still runs); without it only
    // runs waited for on the main thread stop.
    let _ = axonjam_cli::run::flag_on_sigint();
    // Warnings and result lines reach Python (warnings.warn, print) instead of the process's
    // stderr and stdout.
    supervise::collect_messages();
    m.add("ConfigError", py.get_type::<ConfigError>())?;
    m.add("RunError", py.get_type::<RunError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<config::PyConfig>()?;
    m.add_class::<simulation::PySimulation>()?;
    m.add_class::<read::PyTrajectory>()?;
    m.add_function(wrap_pyfunction!(supervise::run, m)?)?;
    m.add_function(wrap_pyfunction!(supervise::resume, m)?)?;
    m.add_function(wrap_pyfunction!(supervise::extend, m)?)?;
    m.add_function(wrap_pyfunction!(supervise::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(supervise::reproduce, m)?)?;
    m.add_function(wrap_pyfunction!(read::read_membrane, m)?)?;
    m.add_function(wrap_pyfunction!(read::membrane_frame_times, m)?)?;
    Ok(())
}
