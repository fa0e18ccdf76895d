//! Reading a configuration: TOML text to a table, `--set KEY=VALUE` overrides, and the walk of a
//! table against [`SCHEMA`](super::SCHEMA) that rejects unknown keys and wrong types and fills in
//! defaults.

use std::path::Path;

use toml::{Table, Value};

use super::fmt::{printable, short_value};
use super::schema::{check_key, check_type, find, is_section, unknown_key};
use super::{err, Config, ConfigError};

/// Parses TOML text into a table; a syntax error becomes one line with its line and column.
pub fn parse_toml(text: &str) -> Result<Table, ConfigError> {
    text.parse::<Table>().map_err(|e| {
        let message = e.message().trim().to_string();
        match e.span() {
            Some(span) => {
                let (line, col) = line_col(text, span.start);
                ConfigError::new(format!(
                    "TOML syntax error at line {line}, column {col}: {message}"
                ))
            }
            None => ConfigError::new(format!("TOML syntax error: {message}")),
        }
    })
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let mut line = 1;
    let mut col = 1;
    for (i, c) in text.char_indices() {
        if i >= offset {
            break;
        }
        if c == '\n' {
            line += 1;
            col = 1;
        } else {
            col += 1;
        }
    }
    (line, col)
}

/// Sets a dotted key in a (partial) configuration table, creating its section when absent.
/// Unknown keys are rejected with the same message as in files; types are checked later, by
/// [`Config::from_table`]. Useful for sweep points whose values are already TOML values.
pub fn set_value(table: &mut Table, dotted: &str, value: Value) -> Result<(), ConfigError> {
    let spec = check_key(dotted)?;
    if spec.section.is_empty() {
        table.insert(spec.name.to_string(), value);
        return Ok(());
    }
    let section = table
        .entry(spec.section.to_string())
        .or_insert_with(|| Value::Table(Table::new()));
    match section {
        Value::Table(t) => {
            t.insert(spec.name.to_string(), value);
            Ok(())
        }
        other => err(format!(
            "{} = {}: expected a table [{}]",
            spec.section,
            short_value(other),
            spec.section
        )),
    }
}

/// Applies one `--set KEY=VALUE` assignment: KEY a dotted path (`run.t_max_s`, `seed`), VALUE
/// parsed as a TOML value, or taken as a string when it does not parse (`protocol.exit=far`).
pub fn apply_override(table: &mut Table, assignment: &str) -> Result<(), ConfigError> {
    let Some((key, value)) = assignment.split_once('=') else {
        return err(format!(
            "--set {}: expected KEY=VALUE, e.g. run.t_max_s=5",
            printable(assignment)
        ));
    };
    let key = key.trim();
    let key = key
        .strip_prefix('"')
        .and_then(|k| k.strip_suffix('"'))
        .unwrap_or(key);
    if key.is_empty() {
        return err(format!(
            "--set {}: missing the key before `=`",
            printable(assignment)
        ));
    }
    let text = value.trim();
    let value = text
        .parse::<Value>()
        .unwrap_or_else(|_| Value::String(text.to_string()));
    set_value(table, key, value)
}

impl Config {
    /// Parses and validates the structure of a configuration file (unknown keys, types); missing
    /// keys take their defaults. Ranges are checked by [`Config::to_model`].
    pub fn from_toml_str(text: &str) -> Result<Config, ConfigError> {
        Self::from_table(&parse_toml(text)?)
    }

    /// [`Config::from_toml_str`] after applying `--set KEY=VALUE` assignments, in order.
    pub fn from_toml_str_with_overrides<S: AsRef<str>>(
        text: &str,
        overrides: &[S],
    ) -> Result<Config, ConfigError> {
        let mut table = parse_toml(text)?;
        for o in overrides {
            apply_override(&mut table, o.as_ref())?;
        }
        Self::from_table(&table)
    }

    /// Reads a configuration file and applies overrides. Errors are prefixed with the path.
    /// (Without a file, use `from_toml_str_with_overrides("", overrides)`: the embedded default.)
    pub fn load<S: AsRef<str>>(path: &Path, overrides: &[S]) -> Result<Config, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            ConfigError::new(format!("cannot read config file {}: {e}", path.display()))
        })?;
        Self::from_toml_str_with_overrides(&text, overrides)
            .map_err(|e| ConfigError::new(format!("{}: {}", path.display(), e.message())))
    }

    /// Builds a configuration from a parsed table, walking it against [`SCHEMA`](super::SCHEMA).
    pub fn from_table(table: &Table) -> Result<Config, ConfigError> {
        let mut merged = Config::default().to_table();
        for (name, value) in table {
            if is_section(name) {
                let Value::Table(section) = value else {
                    return err(format!(
                        "{name} = {}: expected a table [{name}]",
                        short_value(value)
                    ));
                };
                let Some(Value::Table(dst)) = merged.get_mut(name.as_str()) else {
                    return err(format!("internal error: no default section [{name}]"));
                };
                for (key, v) in section {
                    let spec = find(name, key).ok_or_else(|| unknown_key(name, key))?;
                    dst.insert(key.clone(), check_type(&spec.dotted(), spec.kind, v)?);
                }
            } else if let Some(spec) = find("", name) {
                merged.insert(name.clone(), check_type(name, spec.kind, value)?);
            } else {
                return Err(unknown_key("", name));
            }
        }
        Value::Table(merged)
            .try_into::<Config>()
            .map_err(|e| ConfigError::new(format!("invalid configuration: {}", e.message())))
    }

    /// The configuration as a TOML table (all keys; an absent optional key stays absent).
    pub fn to_table(&self) -> Table {
        // TOML integers are i64: a seed above i64::MAX (rejected by `to_model`) saturates.
        let mut plain = self.clone();
        plain.seed = 0;
        // Serialising plain numbers, booleans and strings cannot fail.
        let mut table = Table::try_from(&plain).unwrap_or_default();
        let seed = i64::try_from(self.seed).unwrap_or(i64::MAX);
        table.insert("seed".to_string(), Value::Integer(seed));
        table
    }
}
