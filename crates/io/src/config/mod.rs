//! Configuration files: a TOML schema in the paper's physical units, validated and converted to
//! the reduced-unit [`Model`](axonjam_core::model::Model) of `axonjam-core`.
//!
//! Every key is declared once, in [`keys`]: name, type, default, unit, range and documentation.
//! From that table the [`config_keys!`](schema) macro generates the section structs with their
//! `Default` (the paper's dense fixed-axon case), [`SCHEMA`] and [`SECTIONS`], and the per-key
//! range checks. The rest is split by job:
//!
//! - [`schema`]: what a key is ([`KeySpec`], [`Kind`], [`Range`]), lookups and type checks;
//! - [`parse`]: parsing, `--set KEY=VALUE` overrides and the walk of a parsed table
//!   against [`SCHEMA`] (unknown keys and wrong types are rejected with one-line messages naming
//!   the dotted key; a missing key takes its default);
//! - [`validate`]: [`Config::to_model`], the range checks, the checks that involve several keys
//!   (the explicit-Euler stability bound, the mesh, the bead counts) and the conversion through
//!   [`axonjam_core::units`], the only place units are converted;
//! - [`render`]: [`commented_default_toml`] (every key with its meaning, unit and source) and
//!   [`resolved_toml`] (a run's resolved config followed by the reduced values the engine used, as
//!   a *commented* `# [reduced]` section: reading the file back ignores it, so a resolved config is
//!   a valid input and can never smuggle reduced values in).
//!
//! Every [`ConfigError`] is a single line, e.g.
//! ``mitochondria.density_fraction = 1.5: must be in (0, 1] (a fraction of φmax)``.

mod fmt;
#[macro_use]
pub mod schema;
pub mod keys;
pub mod parse;
pub mod render;
pub mod validate;

#[cfg(test)]
mod tests;

pub use keys::{
    AnchoringConfig, AxonConfig, Config, ExitKey, LifecycleConfig, MembraneConfig,
    MitochondriaConfig, MotorsConfig, ProtocolConfig, RunConfig, StopGenerationKey, TracksConfig,
    SCHEMA, SECTIONS,
};
pub use parse::{apply_override, parse_toml, set_value};
pub use render::{commented_default_toml, resolved_toml};
pub use schema::{check_key, dotted_keys, key_spec, KeySpec, KeyValue, Kind, Range};

/// A configuration error: one line naming the dotted key, the offending value and what is allowed.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct ConfigError {
    message: String,
}

impl ConfigError {
    /// An error with this message (newlines are replaced so that it stays one line).
    pub fn new(message: impl Into<String>) -> Self {
        let message: String = message.into();
        let message = if message.contains(['\n', '\r']) {
            message
                .split(['\n', '\r'])
                .map(str::trim)
                .filter(|s| !s.is_empty())
                .collect::<Vec<_>>()
                .join(" ")
        } else {
            message
        };
        Self { message }
    }

    /// The one-line message.
    pub fn message(&self) -> &str {
        &self.message
    }
}

fn err<T>(message: impl Into<String>) -> Result<T, ConfigError> {
    Err(ConfigError::new(message))
}
