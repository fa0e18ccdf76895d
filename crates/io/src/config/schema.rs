//! What a configuration key is ([`KeySpec`]: section, name, kind, unit, range, documentation), the
//! macros that generate the configuration from one declaration per key ([`keys`](super::keys)),
//! and the lookups and type checks that walk a file against [`SCHEMA`].

use super::fmt::{fmt_float, printable, short_value, with_unit};
use super::keys::{SCHEMA, SECTIONS};
use super::{err, ConfigError};
use toml::Value;

/// The type of a configuration key.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A number (a TOML integer is accepted and read as a float).
    Float,
    /// A number that may be absent (its default is computed).
    OptionalFloat,
    /// A non-negative integer.
    Count,
    /// A non-negative integer that may be absent (its default is computed).
    OptionalCount,
    /// `true` or `false`.
    Bool,
    /// One of the listed strings.
    Choice(&'static [&'static str]),
}

/// The values a key allows beyond its type, checked by
/// [`Config::to_model`](super::Config::to_model). Checks that involve other keys (the stability
/// bound, the mesh, intervals against `run.dt_s`) are written by hand in
/// [`validate`](super::validate).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Range {
    /// Every value of the type.
    Any,
    /// A finite number > 0.
    Positive,
    /// A finite number >= 0.
    NonNegative,
    /// A number in (lo, hi].
    OpenClosed(f64, f64),
    /// A number in [lo, hi].
    Closed(f64, f64),
    /// A number in [lo, hi).
    ClosedOpen(f64, f64),
    /// An integer >= n.
    AtLeast(usize),
}

impl Range {
    /// Whether this range applies to values of `kind`.
    pub fn fits(self, kind: Kind) -> bool {
        match self {
            Range::Any => true,
            Range::Positive
            | Range::NonNegative
            | Range::OpenClosed(..)
            | Range::Closed(..)
            | Range::ClosedOpen(..) => {
                matches!(kind, Kind::Float | Kind::OptionalFloat)
            }
            Range::AtLeast(_) => matches!(kind, Kind::Count | Kind::OptionalCount),
        }
    }
}

/// One key of the schema.
#[derive(Clone, Copy, Debug)]
pub struct KeySpec {
    /// Section (`""` for the top level).
    pub section: &'static str,
    /// Key name inside the section.
    pub name: &'static str,
    /// Its type.
    pub kind: Kind,
    /// Its unit as written after a number in messages (`"nm"`; `""` for none).
    pub unit: &'static str,
    /// The values it allows.
    pub range: Range,
    /// Meaning, unit and source (written above the key in
    /// [`commented_default_toml`](super::commented_default_toml); whitespace is not significant).
    pub doc: &'static str,
}

impl KeySpec {
    /// The dotted key, e.g. `run.dt_s`.
    pub fn dotted(&self) -> String {
        if self.section.is_empty() {
            self.name.to_string()
        } else {
            format!("{}.{}", self.section, self.name)
        }
    }
}

/// A type a key can have: its [`Kind`] and its range check.
pub trait KeyValue {
    /// The kind of keys of this type.
    const KIND: Kind;

    /// Checks the value of key `dotted` against `range` (`unit` as in [`KeySpec::unit`]).
    fn check(&self, dotted: &str, unit: &str, range: Range) -> Result<(), ConfigError>;

    /// Whether the value is absent (left out of written files).
    fn is_absent(&self) -> bool {
        false
    }
}

pub(super) fn bad_float<T>(key: &str, value: f64, what: &str) -> Result<T, ConfigError> {
    err(format!("{key} = {}: {what}", fmt_float(value)))
}

impl KeyValue for f64 {
    const KIND: Kind = Kind::Float;

    fn check(&self, dotted: &str, unit: &str, range: Range) -> Result<(), ConfigError> {
        let x = *self;
        let (ok, what) = match range {
            Range::Positive => (x > 0.0 && x.is_finite(), "a finite number > 0".to_string()),
            Range::NonNegative => (
                x >= 0.0 && x.is_finite(),
                "a finite number >= 0".to_string(),
            ),
            Range::OpenClosed(lo, hi) => (x > lo && x <= hi, format!("in ({lo}, {hi}]")),
            Range::Closed(lo, hi) => ((lo..=hi).contains(&x), format!("in [{lo}, {hi}]")),
            Range::ClosedOpen(lo, hi) => ((lo..hi).contains(&x), format!("in [{lo}, {hi})")),
            Range::Any | Range::AtLeast(_) => (true, String::new()),
        };
        if ok {
            Ok(())
        } else {
            bad_float(dotted, x, &format!("must be {what}{}", with_unit(unit)))
        }
    }
}

impl KeyValue for Option<f64> {
    const KIND: Kind = Kind::OptionalFloat;

    fn check(&self, dotted: &str, unit: &str, range: Range) -> Result<(), ConfigError> {
        self.map_or(Ok(()), |x| x.check(dotted, unit, range))
    }

    fn is_absent(&self) -> bool {
        self.is_none()
    }
}

impl KeyValue for usize {
    const KIND: Kind = Kind::Count;

    fn check(&self, dotted: &str, _unit: &str, range: Range) -> Result<(), ConfigError> {
        match range {
            Range::AtLeast(n) if *self < n => {
                err(format!("{dotted} = {self}: must be at least {n}"))
            }
            _ => Ok(()),
        }
    }
}

impl KeyValue for Option<usize> {
    const KIND: Kind = Kind::OptionalCount;

    fn check(&self, dotted: &str, unit: &str, range: Range) -> Result<(), ConfigError> {
        self.map_or(Ok(()), |x| x.check(dotted, unit, range))
    }

    fn is_absent(&self) -> bool {
        self.is_none()
    }
}

/// A `u64` key (the seed) must also be a TOML integer, at most `i64::MAX`.
impl KeyValue for u64 {
    const KIND: Kind = Kind::Count;

    fn check(&self, dotted: &str, _unit: &str, _range: Range) -> Result<(), ConfigError> {
        if i64::try_from(*self).is_err() {
            return err(format!(
                "{dotted} = {self}: must be at most {} (a TOML integer)",
                i64::MAX
            ));
        }
        Ok(())
    }
}

impl KeyValue for bool {
    const KIND: Kind = Kind::Bool;

    fn check(&self, _dotted: &str, _unit: &str, _range: Range) -> Result<(), ConfigError> {
        Ok(())
    }
}

/// Declares the configuration: the top-level struct with its top-level keys, then each section
/// with its keys, every key once as
///
/// ```text
/// /// Documentation (meaning, unit and source), written above the key in the default config.
/// name: type = default, "unit", range;
/// ```
///
/// and generates the structs (serde, unknown fields rejected, missing keys defaulted), their
/// `Default`, [`SECTIONS`], [`SCHEMA`] and `Config::check_ranges` (every key's [`Range`], in file
/// order).
macro_rules! config_keys {
    (
        $(#[doc = $config_doc:literal])*
        pub struct $config:ident {
            $(
                $(#[doc = $top_doc:literal])+
                $top:ident: $top_ty:ty = $top_default:expr, $top_unit:literal, $top_range:expr;
            )*
        }
        $(
            $(#[doc = $section_doc:literal])+
            [$section:ident] pub struct $section_ty:ident {
                $(
                    $(#[doc = $doc:literal])+
                    $key:ident: $ty:ty = $default:expr, $unit:literal, $range:expr;
                )+
            }
        )+
    ) => {
        $(#[doc = $config_doc])*
        // The key docs are also the comments of the printed config, where `[s]` is a unit.
        #[allow(rustdoc::broken_intra_doc_links)]
        #[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
        #[serde(deny_unknown_fields, default)]
        pub struct $config {
            $(
                $(#[doc = $top_doc])+
                pub $top: $top_ty,
            )*
            $(
                #[doc = concat!("`[", stringify!($section), "]`:")]
                $(#[doc = $section_doc])+
                pub $section: $section_ty,
            )+
        }

        impl Default for $config {
            fn default() -> Self {
                Self {
                    $($top: $top_default,)*
                    $($section: $section_ty::default(),)+
                }
            }
        }

        impl $config {
            /// Checks every key against its declared range, in file order.
            pub(super) fn check_ranges(&self) -> Result<(), $crate::config::ConfigError> {
                use $crate::config::schema::KeyValue;
                $(KeyValue::check(&self.$top, stringify!($top), $top_unit, $top_range)?;)*
                $($(
                    KeyValue::check(
                        &self.$section.$key,
                        concat!(stringify!($section), ".", stringify!($key)),
                        $unit,
                        $range,
                    )?;
                )+)+
                Ok(())
            }
        }

        $(
            $(#[doc = $section_doc])+
            #[allow(rustdoc::broken_intra_doc_links)]
            #[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
            #[serde(deny_unknown_fields, default)]
            pub struct $section_ty {
                $(
                    $(#[doc = $doc])+
                    #[serde(skip_serializing_if = "crate::config::schema::KeyValue::is_absent")]
                    pub $key: $ty,
                )+
            }

            impl Default for $section_ty {
                fn default() -> Self {
                    Self { $($key: $default,)+ }
                }
            }
        )+

        /// The sections, in file order, with their documentation.
        pub const SECTIONS: &[(&str, &str)] = &[
            $((stringify!($section), concat!($($section_doc),+)),)+
        ];

        /// Every key, in file order.
        pub const SCHEMA: &[$crate::config::schema::KeySpec] = &[
            $($crate::config::schema::KeySpec {
                section: "",
                name: stringify!($top),
                kind: <$top_ty as $crate::config::schema::KeyValue>::KIND,
                unit: $top_unit,
                range: $top_range,
                doc: concat!($($top_doc),+),
            },)*
            $($($crate::config::schema::KeySpec {
                section: stringify!($section),
                name: stringify!($key),
                kind: <$ty as $crate::config::schema::KeyValue>::KIND,
                unit: $unit,
                range: $range,
                doc: concat!($($doc),+),
            },)+)+
        ];
    };
}

/// Declares the enum of a choice key: each variant with the string a file writes and the core
/// value it converts to; generates serde, [`KeyValue`] ([`Kind::Choice`] of the strings) and
/// `From` into the core type.
macro_rules! choice_key {
    (
        $(#[doc = $doc:literal])*
        pub enum $name:ident -> $core:ty {
            $(
                $(#[doc = $variant_doc:literal])*
                $variant:ident = $text:literal => $core_variant:path,
            )+
        }
    ) => {
        $(#[doc = $doc])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
        pub enum $name {
            $(
                $(#[doc = $variant_doc])*
                #[serde(rename = $text)]
                $variant,
            )+
        }

        impl $crate::config::schema::KeyValue for $name {
            const KIND: $crate::config::schema::Kind =
                $crate::config::schema::Kind::Choice(&[$($text),+]);

            fn check(
                &self,
                _dotted: &str,
                _unit: &str,
                _range: $crate::config::schema::Range,
            ) -> Result<(), $crate::config::ConfigError> {
                Ok(())
            }
        }

        impl From<$name> for $core {
            fn from(k: $name) -> Self {
                match k {
                    $($name::$variant => $core_variant,)+
                }
            }
        }
    };
}

/// The schema entry of a dotted key such as `run.dt_s` or `seed`.
pub fn key_spec(dotted: &str) -> Option<&'static KeySpec> {
    let (section, name) = dotted.rsplit_once('.').unwrap_or(("", dotted));
    find(section, name)
}

/// The schema entry of `name` in `section` (`""` for the top level).
pub(super) fn find(section: &str, name: &str) -> Option<&'static KeySpec> {
    SCHEMA
        .iter()
        .find(|k| k.section == section && k.name == name)
}

/// Every dotted key, in file order.
pub fn dotted_keys() -> Vec<String> {
    SCHEMA.iter().map(KeySpec::dotted).collect()
}

pub(super) fn is_section(name: &str) -> bool {
    SECTIONS.iter().any(|(s, _)| *s == name)
}

fn allowed_in(section: &str) -> String {
    SCHEMA
        .iter()
        .filter(|k| k.section == section)
        .map(|k| k.name)
        .collect::<Vec<_>>()
        .join(", ")
}

fn allowed_top_level() -> String {
    let mut names: Vec<&str> = SCHEMA
        .iter()
        .filter(|k| k.section.is_empty())
        .map(|k| k.name)
        .collect();
    names.extend(SECTIONS.iter().map(|(s, _)| *s));
    names.join(", ")
}

pub(super) fn unknown_key(section: &str, name: &str) -> ConfigError {
    if section.is_empty() {
        ConfigError::new(format!(
            "unknown key `{}` (allowed at the top level: {})",
            printable(name),
            allowed_top_level()
        ))
    } else {
        ConfigError::new(format!(
            "unknown key `{section}.{}` (allowed in [{section}]: {})",
            printable(name),
            allowed_in(section)
        ))
    }
}

/// Checks that a dotted key exists; the error is the same as for an unknown key in a file.
pub fn check_key(dotted: &str) -> Result<&'static KeySpec, ConfigError> {
    if let Some(spec) = key_spec(dotted) {
        return Ok(spec);
    }
    match dotted.split_once('.') {
        Some((section, rest)) if is_section(section) => Err(unknown_key(section, rest)),
        Some((section, _)) => Err(unknown_key("", section)),
        None if is_section(dotted) => err(format!(
            "`{dotted}` is a section, not a key (allowed in [{dotted}]: {})",
            allowed_in(dotted)
        )),
        None => Err(unknown_key("", dotted)),
    }
}

/// Checks a value against a key's kind; returns it normalised (integers become floats for
/// [`Kind::Float`]).
pub(super) fn check_type(dotted: &str, kind: Kind, v: &Value) -> Result<Value, ConfigError> {
    let bad = |what: String| err(format!("{dotted} = {}: {what}", short_value(v)));
    match (kind, v) {
        (Kind::Float | Kind::OptionalFloat, Value::Float(_)) => Ok(v.clone()),
        (Kind::Float | Kind::OptionalFloat, Value::Integer(i)) => Ok(Value::Float(*i as f64)),
        (Kind::Float | Kind::OptionalFloat, _) => bad("expected a number".into()),
        (Kind::Count | Kind::OptionalCount, Value::Integer(i)) if *i >= 0 => Ok(v.clone()),
        (Kind::Count | Kind::OptionalCount, Value::Integer(_)) => {
            bad("expected a non-negative integer".into())
        }
        (Kind::Count | Kind::OptionalCount, Value::Float(f)) if f.fract() == 0.0 => bad(format!(
            "expected an integer (write {} without a decimal point)",
            fmt_float(*f).trim_end_matches(".0")
        )),
        (Kind::Count | Kind::OptionalCount, _) => bad("expected a non-negative integer".into()),
        (Kind::Bool, Value::Boolean(_)) => Ok(v.clone()),
        (Kind::Bool, _) => bad("expected true or false".into()),
        (Kind::Choice(choices), Value::String(s)) if choices.contains(&s.as_str()) => Ok(v.clone()),
        (Kind::Choice(choices), _) => {
            let list: Vec<String> = choices.iter().map(|c| format!("\"{c}\"")).collect();
            bad(format!("expected one of {}", list.join(", ")))
        }
    }
}
