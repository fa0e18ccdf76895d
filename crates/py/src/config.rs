//! `axonjam.Config`: a configuration as the keys the user set over the embedded default, checked
//! as the command line checks a file and its `--set`.

use crate::ConfigError;
use axonjam_io::config::{apply_override, check_key, parse_toml, set_value, Config};
use pyo3::exceptions::{PyKeyError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyString};
use pyo3::IntoPyObjectExt;
use std::path::PathBuf;
use toml::{Table, Value};

/// The error of a refused configuration, as a Python exception.
pub fn config_error(e: axonjam_io::config::ConfigError) -> PyErr {
    ConfigError::new_err(e.message().to_string())
}

/// A configuration: the keys set (by a TOML file or text, or `set`) over the embedded default,
/// the paper's dense fixed axon.
///
/// Config() is the default; Config(text) reads TOML text; Config.from_file(path) a file. Dict-like:
/// cfg["run.t_max_s"], cfg["run.t_max_s"] = 5, del cfg[key] (back to the default), "seed" in cfg,
/// iteration over the dotted keys, keys(), items(), to_dict(). Keys and types are checked when
/// set (ConfigError, a ValueError, with the command line's message); ranges and the rules
/// between keys when the configuration is used (validate(), run, Simulation).
#[pyclass(name = "Config", module = "axonjam")]
#[derive(Clone)]
pub struct PyConfig {
    /// The keys given (a file's, then `set`'s), as the TOML table `Config::from_table` reads.
    pub table: Table,
    /// The name of the default run directory (`runs/<name>-<hash>-seed<seed>`): the file's stem,
    /// or `default`.
    #[pyo3(get, set)]
    pub name: String,
}

impl PyConfig {
    /// The checked configuration (keys and types; ranges are checked by [`PyConfig::model`]).
    pub fn config(&self) -> PyResult<Config> {
        Config::from_table(&self.table).map_err(config_error)
    }

    /// The configuration with `--seed` applied, as the command line applies it.
    pub fn with_seed(&self, seed: Option<u64>) -> PyResult<Config> {
        let mut table = self.table.clone();
        if let Some(s) = seed {
            apply_override(&mut table, &format!("seed={s}")).map_err(config_error)?;
        }
        Config::from_table(&table).map_err(config_error)
    }

    /// Sets `key` to `value` (`None`: removes it, back to its default) if the keys and types
    /// still check; otherwise changes nothing and raises `ConfigError`.
    fn assign(&mut self, key: &str, value: Option<Value>) -> PyResult<()> {
        let spec = check_key(key).map_err(config_error)?;
        let mut table = self.table.clone();
        match value {
            Some(v) => set_value(&mut table, key, v).map_err(config_error)?,
            None => {
                let section = if spec.section.is_empty() {
                    Some(&mut table)
                } else {
                    table.get_mut(spec.section).and_then(|s| s.as_table_mut())
                };
                if let Some(s) = section {
                    s.remove(spec.name);
                }
            }
        }
        Config::from_table(&table).map_err(config_error)?;
        self.table = table;
        Ok(())
    }

    /// The path the command line would have been given (for the run directory's name).
    pub fn pseudo_path(&self) -> Option<PathBuf> {
        (self.name != "default").then(|| PathBuf::from(format!("{}.toml", self.name)))
    }
}

/// A Python value as the TOML value of a key (`None`: the key's default).
fn toml_value(key: &str, v: &Bound<'_, PyAny>) -> PyResult<Option<Value>> {
    if v.is_none() {
        return Ok(None);
    }
    if v.is_instance_of::<PyBool>() {
        return Ok(Some(Value::Boolean(v.extract()?)));
    }
    if v.is_instance_of::<PyInt>() || v.hasattr("__index__")? {
        if let Ok(i) = v.extract::<i64>() {
            return Ok(Some(Value::Integer(i)));
        }
        return Err(ConfigError::new_err(format!(
            "{key} = {}: an integer beyond the range of TOML integers (±2^63)",
            v.str()?
        )));
    }
    if v.is_instance_of::<PyFloat>() || v.hasattr("__float__")? {
        return Ok(Some(Value::Float(v.extract()?)));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(Some(Value::String(v.extract()?)));
    }
    Err(PyTypeError::new_err(format!(
        "{key}: a {} is not a configuration value (give a number, a bool, a str or None)",
        v.get_type().name()?
    )))
}

/// A TOML value as a Python value.
pub fn to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    match v {
        Value::Boolean(b) => b.into_bound_py_any(py),
        Value::Integer(i) => i.into_bound_py_any(py),
        Value::Float(x) => x.into_bound_py_any(py),
        Value::String(s) => s.into_bound_py_any(py),
        Value::Array(a) => {
            let items: PyResult<Vec<_>> = a.iter().map(|x| to_py(py, x)).collect();
            items?.into_bound_py_any(py)
        }
        Value::Table(t) => {
            let d = PyDict::new(py);
            for (k, x) in t {
                d.set_item(k, to_py(py, x)?)?;
            }
            Ok(d.into_any())
        }
        Value::Datetime(d) => d.to_string().into_bound_py_any(py),
    }
}

/// A Python value (dict, list, number, bool, str) as a TOML value, for sweep specifications.
pub fn from_py(what: &str, v: &Bound<'_, PyAny>) -> PyResult<Value> {
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = Table::new();
        for (k, x) in d.iter() {
            let k: String = k.extract()?;
            t.insert(k.clone(), from_py(&format!("{what}.{k}"), &x)?);
        }
        return Ok(Value::Table(t));
    }
    if !v.is_instance_of::<PyString>() {
        if let Ok(items) = v.extract::<Vec<Bound<'_, PyAny>>>() {
            let a: PyResult<Vec<Value>> = items.iter().map(|x| from_py(what, x)).collect();
            return Ok(Value::Array(a?));
        }
    }
    toml_value(what, v)?.ok_or_else(|| PyTypeError::new_err(format!("{what}: None is not a value")))
}

/// The value of a dotted key in a full table (`None` for an absent optional key).
fn lookup<'a>(full: &'a Table, key: &str) -> Option<&'a Value> {
    match key.rsplit_once('.') {
        Some((section, name)) => full.get(section)?.as_table()?.get(name),
        None => full.get(key),
    }
}

#[pymethods]
impl PyConfig {
    /// The embedded default (the paper's dense fixed axon), or the configuration in the TOML
    /// text `toml` (missing keys take their defaults).
    #[new]
    #[pyo3(signature = (toml = None))]
    fn new(toml: Option<&str>) -> PyResult<Self> {
        let table = match toml {
            Some(text) => parse_toml(text).map_err(|e| {
                let t = text.trim();
                if t.ends_with(".toml") && !t.contains('\n') {
                    ConfigError::new_err(format!(
                        "{} (Config(text) reads TOML text; for a file: Config.from_file({t:?}))",
                        e.message()
                    ))
                } else {
                    config_error(e)
                }
            })?,
            None => Table::new(),
        };
        let c = Self {
            table,
            name: "default".into(),
        };
        c.config()?;
        Ok(c)
    }

    /// The configuration in a TOML file (errors name the file, as the command line's do).
    #[staticmethod]
    fn from_file(path: PathBuf) -> PyResult<Self> {
        let text = std::fs::read_to_string(&path).map_err(|e| {
            ConfigError::new_err(format!("cannot read config file {}: {e}", path.display()))
        })?;
        let table = parse_toml(&text)
            .and_then(|t| Config::from_table(&t).map(|_| t))
            .map_err(|e| ConfigError::new_err(format!("{}: {}", path.display(), e.message())))?;
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "default".into());
        Ok(Self { table, name })
    }

    /// Sets a dotted key (`"run.t_max_s"`, `"seed"`) to a number, bool or str (`None`: back to
    /// its default). The key and the type are checked now; ranges and the checks between keys
    /// when the configuration is used (`validate`, `run`, `Simulation`). Returns the config.
    fn set<'py>(
        mut slf: PyRefMut<'py, Self>,
        key: &str,
        value: &Bound<'py, PyAny>,
    ) -> PyResult<PyRefMut<'py, Self>> {
        slf.assign(key, toml_value(key, value)?)?;
        Ok(slf)
    }

    fn __setitem__(&mut self, key: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        self.assign(key, toml_value(key, value)?)
    }

    fn __delitem__(&mut self, key: &str) -> PyResult<()> {
        self.assign(key, None)
    }

    fn __getitem__<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        check_key(key).map_err(|e| PyKeyError::new_err(e.message().to_string()))?;
        let full = self.config()?.to_table();
        match lookup(&full, key) {
            Some(v) => to_py(py, v),
            None => Ok(py.None().into_bound(py)),
        }
    }

    /// The value of `key`, or `default` if `key` is not a configuration key.
    #[pyo3(signature = (key, default = None))]
    fn get<'py>(
        &self,
        py: Python<'py>,
        key: &str,
        default: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        if check_key(key).is_err() {
            return Ok(default.unwrap_or_else(|| py.None().into_bound(py)));
        }
        self.__getitem__(py, key)
    }

    fn __contains__(&self, key: &str) -> bool {
        check_key(key).is_ok()
    }

    /// Every dotted key, in the order of `axonjam config`.
    fn keys(&self) -> Vec<String> {
        axonjam_io::config::dotted_keys()
    }

    fn __iter__(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let keys = self.keys().into_pyobject(py)?;
        Ok(keys.try_iter()?.into_any().unbind())
    }

    fn __len__(&self) -> usize {
        axonjam_io::config::dotted_keys().len()
    }

    /// Every (dotted key, value), defaults filled in.
    fn items<'py>(&self, py: Python<'py>) -> PyResult<Vec<(String, Bound<'py, PyAny>)>> {
        let full = self.config()?.to_table();
        self.keys()
            .into_iter()
            .map(|k| {
                let v = match lookup(&full, &k) {
                    Some(v) => to_py(py, v)?,
                    None => py.None().into_bound(py),
                };
                Ok((k, v))
            })
            .collect()
    }

    /// `{dotted key: value}` for every key, defaults filled in.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in self.items(py)? {
            d.set_item(k, v)?;
        }
        Ok(d)
    }

    /// The keys set explicitly (by the file or `set`), as `{dotted key: value}`.
    fn overrides<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in &self.table {
            match v {
                Value::Table(t) => {
                    for (name, x) in t {
                        d.set_item(format!("{k}.{name}"), to_py(py, x)?)?;
                    }
                }
                other => d.set_item(k, to_py(py, other)?)?,
            }
        }
        Ok(d)
    }

    /// The complete configuration as TOML (every key; `Config(text)` reads it back). With
    /// `comments`, one comment per key (meaning, unit, source), as `axonjam config` prints the
    /// default.
    #[pyo3(signature = (comments = false))]
    fn to_toml(&self, comments: bool) -> PyResult<String> {
        Ok(self.config()?.to_toml(comments))
    }

    /// Checks every range and the rules between keys, as a run would; raises `ConfigError`.
    fn validate(&self) -> PyResult<()> {
        self.config()?.to_model().map_err(config_error)?;
        Ok(())
    }

    /// The documentation of a key (meaning, unit, source), as `axonjam config` comments it.
    #[staticmethod]
    fn describe(key: &str) -> PyResult<String> {
        let spec = check_key(key).map_err(config_error)?;
        Ok(spec.doc.split_whitespace().collect::<Vec<_>>().join(" "))
    }

    fn copy(&self) -> Self {
        self.clone()
    }

    fn __copy__(&self) -> Self {
        self.clone()
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> PyResult<bool> {
        let Ok(other) = other.extract::<PyRef<'_, PyConfig>>() else {
            return Ok(false);
        };
        Ok(self.config()?.to_table() == other.config()?.to_table())
    }

    fn __reduce__(&self, py: Python<'_>) -> PyResult<(Py<PyAny>, (String, String))> {
        let rebuild = py.import("axonjam")?.getattr("_config_from_state")?;
        Ok((rebuild.unbind(), (self.to_toml(false)?, self.name.clone())))
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let set = self.overrides(py)?.repr()?;
        Ok(format!("Config(name={:?}, set={set})", self.name))
    }
}
