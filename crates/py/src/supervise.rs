//! Runs, sweeps and the reproduction from Python: the command line's own functions
//! (`axonjam_cli`), on a worker thread, while the calling thread waits without the GIL.

use crate::config::{config_error, from_py, PyConfig};
use crate::RunError;
use axonjam_cli::report::Level;
use axonjam_cli::run::{
    clear_stop, default_run_dir, execute, request_stop, Counter, Existing, Interrupted, Progress,
    Start,
};
use axonjam_io::config::resolved_toml;
use pyo3::exceptions::{PyKeyboardInterrupt, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::Duration;

/// How often the waiting thread wakes to check Ctrl-C and report progress.
const POLL: Duration = Duration::from_millis(100);

/// The pipeline's messages (`axonjam_cli::report`) since a waiting thread last passed them to
/// Python.
static MESSAGES: std::sync::Mutex<Vec<(Level, String)>> = std::sync::Mutex::new(Vec::new());

/// Takes the pipeline's messages from here on (called when the module loads).
pub fn collect_messages() {
    axonjam_cli::report::set_sink(|level, message| {
        if let Ok(mut m) = MESSAGES.lock() {
            m.push((level, message.to_string()));
        }
    });
}

/// Passes the messages so far to Python: warnings to `warnings.warn` (RuntimeWarning), result
/// lines to `print` when `show` (the call shows its progress).
fn pass_messages(py: Python<'_>, show: bool) -> PyResult<()> {
    let taken = match MESSAGES.lock() {
        Ok(mut m) => std::mem::take(&mut *m),
        Err(_) => return Ok(()),
    };
    for (level, message) in taken {
        match level {
            Level::Warning => {
                let text = message.strip_prefix("warning: ").unwrap_or(&message);
                let text = std::ffi::CString::new(text.replace('\0', " "))
                    .unwrap_or_else(|_| c"axonjam warning".into());
                PyErr::warn(
                    py,
                    &py.get_type::<pyo3::exceptions::PyRuntimeWarning>(),
                    &text,
                    1,
                )?;
            }
            Level::Info if show => {
                py.import("builtins")?.getattr("print")?.call1((message,))?;
            }
            Level::Info => {}
        }
    }
    Ok(())
}

/// Supervised calls going on in this process. The stop flag (set by SIGINT through
/// `flag_on_sigint`, or by a waiting thread) is cleared when the first one starts and when
/// the last one ends, so a Ctrl-C stops every run then going on, and only those.
static ACTIVE: AtomicUsize = AtomicUsize::new(0);

/// Counts a supervised call while it lives.
struct Active;

impl Active {
    fn enter() -> Self {
        if ACTIVE.fetch_add(1, Ordering::SeqCst) == 0 {
            clear_stop();
        }
        Active
    }
}

impl Drop for Active {
    fn drop(&mut self) {
        if ACTIVE.fetch_sub(1, Ordering::SeqCst) == 1 {
            clear_stop();
        }
    }
}

/// An error of the pipeline as a Python exception (`RunError`; `KeyboardInterrupt` for a run
/// stopped with its checkpoint written).
fn run_error(e: anyhow::Error) -> PyErr {
    if let Some(i) = e.downcast_ref::<Interrupted>() {
        return PyKeyboardInterrupt::new_err(python_hints(&i.0));
    }
    RunError::new_err(python_hints(&format!("{e:#}")))
}

/// The command line's advice in a message ("axonjam run --resume DIR", "--force", "--out"),
/// followed by the same in Python's terms.
fn python_hints(message: &str) -> String {
    let mut hints = Vec::new();
    if let Some((_, dir)) = message.split_once("axonjam run --resume ") {
        let dir = dir
            .split_whitespace()
            .next()
            .unwrap_or("")
            .trim_end_matches([',', ')']);
        hints.push(format!("axonjam.resume({dir:?}) continues it"));
    }
    if message.contains("axonjam run --extend") {
        hints.push("axonjam.extend(dir, t_max_s) continues it".to_string());
    }
    if message.contains("--force") {
        hints.push("force=True replaces it".to_string());
    }
    if message.contains("--out") {
        hints.push("or give another out=".to_string());
    }
    if hints.is_empty() {
        message.to_string()
    } else {
        format!("{message} (from Python: {})", hints.join("; "))
    }
}

/// Runs `work` on a thread of its own with `threads` rayon threads (0: all cores) while this
/// thread waits without the GIL. Every [`POLL`] it checks for Ctrl-C (then asks the work to
/// checkpoint and stop, waits for it and raises `KeyboardInterrupt`) and calls
/// `progress(step, total)` when the step counter moved. On a thread other than Python's main
/// one, Ctrl-C reaches the work through the SIGINT flag (`flag_on_sigint`, set up when the
/// module loads), and the work's `Interrupted` becomes `KeyboardInterrupt` here too.
fn supervise<T: Send>(
    py: Python<'_>,
    threads: usize,
    show: bool,
    progress: Option<&Bound<'_, PyAny>>,
    counter: &Counter,
    work: impl FnOnce() -> anyhow::Result<T> + Send,
) -> PyResult<T> {
    let _active = Active::enter();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| RunError::new_err(format!("cannot start the thread pool: {e}")))?;
    std::thread::scope(|s| {
        let (tx, rx) = mpsc::channel::<()>();
        let rx = std::sync::Mutex::new(rx);
        let handle = s.spawn(move || {
            let result = pool.install(work);
            let _ = tx.send(());
            result
        });
        let mut shown = u64::MAX;
        let mut stop: Option<PyErr> = None;
        loop {
            let done = py.detach(|| {
                rx.lock()
                    .map(|r| r.recv_timeout(POLL).is_ok())
                    .unwrap_or(true)
            });
            if done || handle.is_finished() {
                break;
            }
            if stop.is_some() {
                continue;
            }
            if let Err(e) = pass_messages(py, show) {
                request_stop();
                stop = Some(e);
                continue;
            }
            if let Err(e) = py.check_signals() {
                request_stop();
                stop = Some(e);
                continue;
            }
            if let Some(cb) = progress {
                let step = counter.done.load(Ordering::Relaxed);
                if step != shown {
                    shown = step;
                    let total = counter.total.load(Ordering::Relaxed);
                    if let Err(e) = cb.call1((step, total)) {
                        request_stop();
                        stop = Some(e);
                    }
                }
            }
        }
        let result = py.detach(|| handle.join());
        let passed = pass_messages(py, show);
        // a Ctrl-C that stopped the work through the flag before this thread saw it: taken
        // here, so that Python does not raise it a second time after this call
        if stop.is_none() {
            stop = py.check_signals().err();
        }
        let result = match result {
            Ok(r) => r,
            Err(panic) => {
                let what = panic
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "unknown panic".into());
                return Err(RunError::new_err(format!("the run panicked: {what}")));
            }
        };
        if let Some(cb) = progress {
            let step = counter.done.load(Ordering::Relaxed);
            let total = counter.total.load(Ordering::Relaxed);
            if step != shown && result.is_ok() {
                cb.call1((step, total))?;
            }
        }
        passed?;
        match (result, stop) {
            // Ctrl-C: KeyboardInterrupt with the checkpoint's message; a failed progress
            // callback: its own error (the checkpoint is written all the same)
            (Err(e), Some(signal))
                if e.is::<Interrupted>() && signal.is_instance_of::<PyKeyboardInterrupt>(py) =>
            {
                Err(run_error(e))
            }
            (Err(_), Some(signal)) => Err(signal),
            (r, Some(signal)) => r.map_err(run_error).and(Err(signal)),
            (r, None) => r.map_err(run_error),
        }
    })
}

/// Starts, resumes or extends the run in `out` under [`supervise`]; returns `out`.
fn run_in(
    py: Python<'_>,
    start: Start,
    out: PathBuf,
    trajectory: bool,
    jobs: Option<usize>,
    progress: Option<Bound<'_, PyAny>>,
) -> PyResult<String> {
    let counter = Counter::default();
    supervise(
        py,
        jobs.unwrap_or(0),
        progress.is_some(),
        progress.as_ref(),
        &counter,
        || execute(start, &out, trajectory, Progress::Count(&counter)),
    )?;
    Ok(out.to_string_lossy().into_owned())
}

/// Runs `config` (with `seed` applied as `--seed`) into `out` (default: the command line's
/// `runs/<name>-<hash>-seed<seed>`). Returns the run directory.
#[pyfunction]
#[pyo3(signature = (config, out = None, seed = None, trajectory = true, force = false, jobs = None, progress = None))]
#[allow(clippy::too_many_arguments)]
pub fn run(
    py: Python<'_>,
    config: &PyConfig,
    out: Option<PathBuf>,
    seed: Option<u64>,
    trajectory: bool,
    force: bool,
    jobs: Option<usize>,
    progress: Option<Bound<'_, PyAny>>,
) -> PyResult<String> {
    let cfg = config.with_seed(seed)?;
    let model = cfg.to_model().map_err(config_error)?;
    let resolved = resolved_toml(&cfg, &model);
    let out = out
        .unwrap_or_else(|| default_run_dir(config.pseudo_path().as_ref(), &resolved, model.seed));
    let start = Start::New {
        model: Box::new(model),
        resolved,
        existing: if force {
            Existing::Replace
        } else {
            Existing::Refuse
        },
    };
    run_in(py, start, out, trajectory, jobs, progress)
}

/// Continues the stopped or killed run in `dir` from its checkpoint.
#[pyfunction]
#[pyo3(signature = (dir, jobs = None, progress = None))]
pub fn resume(
    py: Python<'_>,
    dir: PathBuf,
    jobs: Option<usize>,
    progress: Option<Bound<'_, PyAny>>,
) -> PyResult<String> {
    run_in(py, Start::Resume, dir, true, jobs, progress)
}

/// Continues the complete run in `dir` to the later end `t_max_s`.
#[pyfunction]
#[pyo3(signature = (dir, t_max_s, jobs = None, progress = None))]
pub fn extend(
    py: Python<'_>,
    dir: PathBuf,
    t_max_s: f64,
    jobs: Option<usize>,
    progress: Option<Bound<'_, PyAny>>,
) -> PyResult<String> {
    let set = vec![format!("run.t_max_s={t_max_s:?}")];
    run_in(py, Start::Extend { set }, dir, true, jobs, progress)
}

/// A sweep given as a dict, as TOML text (a `str`) or as a file (a path-like object: the
/// Python layer tells a path from text): the file to run and the sweep directory.
fn sweep_file(spec: &Bound<'_, PyAny>, out: Option<&Path>) -> PyResult<(PathBuf, PathBuf)> {
    let text = if let Ok(d) = spec.cast::<PyDict>() {
        let table = match from_py("sweep", d.as_any())? {
            toml::Value::Table(t) => t,
            _ => unreachable!("a dict converts to a table"),
        };
        Some(toml::to_string(&table).map_err(|e| PyValueError::new_err(format!("sweep: {e}")))?)
    } else if let Ok(s) = spec.cast::<PyString>() {
        Some(s.extract::<String>()?)
    } else {
        None
    };
    let Some(text) = text else {
        let file: PathBuf = spec.extract()?;
        let out = out
            .map(Path::to_path_buf)
            .unwrap_or_else(|| axonjam_io::sweep::default_sweep_dir(&file));
        return Ok((file, out));
    };
    let parsed = axonjam_io::sweep::SweepSpec::parse(&text).map_err(config_error)?;
    let out = match out {
        Some(o) => o.to_path_buf(),
        None => PathBuf::from("sweeps").join(parsed.name.as_deref().unwrap_or("sweep")),
    };
    std::fs::create_dir_all(&out)
        .map_err(|e| RunError::new_err(format!("cannot create {}: {e}", out.display())))?;
    let file = out.join("sweep.toml");
    if std::fs::read_to_string(&file).ok().as_deref() != Some(text.as_str()) {
        axonjam_io::run_dir::write_atomic(&file, text.as_bytes())
            .map_err(|e| RunError::new_err(format!("cannot write {}: {e}", file.display())))?;
    }
    Ok((file, out))
}

/// Runs a sweep (a dict, TOML text, or a path-like file) into `out`; returns the sweep
/// directory.
/// `progress(runs done, runs in all)` is called as runs finish.
#[pyfunction]
#[pyo3(signature = (spec, out = None, jobs = None, trajectory = true, aggregate_only = false, progress = None))]
pub fn sweep(
    py: Python<'_>,
    spec: &Bound<'_, PyAny>,
    out: Option<PathBuf>,
    jobs: Option<usize>,
    trajectory: bool,
    aggregate_only: bool,
    progress: Option<Bound<'_, PyAny>>,
) -> PyResult<String> {
    let (file, out) = sweep_file(spec, out.as_deref())?;
    let args = axonjam_cli::sweep::SweepArgs {
        file,
        out: Some(out.clone()),
        jobs,
        aggregate_only,
        trajectory,
    };
    let counter = Counter::default();
    supervise(
        py,
        1,
        progress.is_some(),
        progress.as_ref(),
        &counter,
        || axonjam_cli::sweep::sweep_with(args, Progress::Count(&counter)),
    )?;
    Ok(out.to_string_lossy().into_owned())
}

/// `axonjam reproduce` with these arguments (`args`: the command line's, after `reproduce`).
#[pyfunction]
pub fn reproduce(py: Python<'_>, args: Vec<String>) -> PyResult<()> {
    use clap::Parser;
    #[derive(Parser)]
    #[command(name = "axonjam reproduce")]
    struct Reproduce {
        #[command(flatten)]
        args: axonjam_cli::reproduce::ReproduceArgs,
    }
    let parsed = Reproduce::try_parse_from(std::iter::once("reproduce".to_string()).chain(args))
        .map_err(|e| {
            // clap's message on one line, without its pointer to --help
            let text = e.render().to_string();
            let lines: Vec<&str> = text
                .lines()
                .map(str::trim)
                .take_while(|l| !l.starts_with("For more information"))
                .filter(|l| !l.is_empty())
                .collect();
            let joined = lines.join(" ");
            PyValueError::new_err(
                joined
                    .strip_prefix("error: ")
                    .unwrap_or(&joined)
                    .to_string(),
            )
        })?;
    let counter = Counter::default();
    supervise(py, 1, true, None, &counter, || {
        axonjam_cli::reproduce::reproduce(parsed.args)
    })
}
