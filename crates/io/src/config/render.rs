//! Writing a configuration: [`commented_default_toml`] (every key under its documentation) and
//! [`resolved_toml`] (a run's keys followed by the reduced values as a commented section).

use axonjam_core::model::{
    AxonSpec, Model, PAPER_COLUMN_SPACING, PAPER_INJECTION_INTERVAL, PAPER_NODE_SPACING,
};
use axonjam_core::units;
use toml::Value;

use super::fmt::{fmt_float, fmt_sig, one_line};
use super::validate::wca_factor;
use super::{Config, KeySpec, SCHEMA, SECTIONS};

fn wrap_comment(out: &mut String, text: &str) {
    const WIDTH: usize = 98;
    // Keep "Table 1", "k·dt <= 1", "R - r_m" together: never break before a token that starts
    // with a digit or is an operator, nor after an operator.
    let is_op = |w: &str| matches!(w, "-" | "+" | "=" | "<=" | ">=" | "×" | "/");
    let mut units: Vec<String> = Vec::new();
    let mut glue_next = false;
    for word in text.split_whitespace() {
        let starts_digit = word.chars().next().is_some_and(|c| c.is_ascii_digit());
        match units.last_mut() {
            Some(last) if glue_next || starts_digit || is_op(word) => {
                last.push(' ');
                last.push_str(word);
            }
            _ => units.push(word.to_string()),
        }
        glue_next = is_op(word);
    }
    let mut line = String::from("#");
    for unit in units {
        if line.chars().count() + 1 + unit.chars().count() > WIDTH && line != "#" {
            out.push_str(&line);
            out.push('\n');
            line = String::from("#");
        }
        line.push(' ');
        line.push_str(&unit);
    }
    out.push_str(&line);
    out.push('\n');
}

fn value_text(v: &Value) -> String {
    match v {
        Value::Float(f) => fmt_float(*f),
        other => one_line(other, 0),
    }
}

fn optional_note(spec: &KeySpec, config: &Config) -> Option<String> {
    let a = &config.axon;
    let nm = |x: f64| units::length_to_um(x) * 1e3;
    let (value, note) = match (spec.section, spec.name) {
        ("protocol", "injection_disc_radius_nm") => {
            // R where chains enter: axon.radius_nm on the cylinder.
            (
                fmt_sig(
                    config.entrance_radius_nm() - wca_factor() * config.mitochondria.bead_radius_nm,
                ),
                "the computed default R - 2^(1/6)·r_m; uncomment to set",
            )
        }
        ("axon", "swelling_position_um") => (
            fmt_sig(0.5 * a.length_um),
            "the default, the middle L/2; uncomment to set",
        ),
        ("protocol", "injection_interval_s_per_bead")
            if config.protocol.injection_interval_steps_per_bead.is_none() =>
        {
            (
                fmt_float(units::time_to_s(PAPER_INJECTION_INTERVAL)),
                "the default; uncomment to set",
            )
        }
        ("protocol", "injection_interval_steps_per_bead")
            if config.protocol.injection_interval_s_per_bead.is_none() =>
        {
            let k = config.injection_interval_s_per_bead() / config.run.dt_s;
            if (k - k.round()).abs() > 1e-9 * k || k.round() < 1.0 {
                return None;
            }
            (
                format!("{}", k.round() as u64),
                "the default in steps; uncomment to hold steps",
            )
        }
        ("axon", "column_spacing_nm") if a.columns.is_none() => (
            fmt_sig(nm(PAPER_COLUMN_SPACING)),
            "the default; uncomment to set",
        ),
        ("axon", "node_spacing_nm") if a.nodes_per_column.is_none() => (
            fmt_sig(nm(PAPER_NODE_SPACING)),
            "the default; uncomment to set",
        ),
        ("axon", "columns") if a.column_spacing_nm.is_none() => (
            fmt_sig(AxonSpec::columns_for_spacing(
                units::length_from_um(a.length_um),
                PAPER_COLUMN_SPACING,
            )),
            "from the default spacing; uncomment to set instead",
        ),
        ("axon", "nodes_per_column") if a.node_spacing_nm.is_none() => (
            fmt_sig(AxonSpec::nodes_for_spacing(
                units::length_from_nm(a.radius_nm),
                PAPER_NODE_SPACING,
            )),
            "from the default spacing; uncomment to set instead",
        ),
        ("run", "membrane_interval_steps") => (
            config
                .to_model()
                .map_or(1, |m| m.run.membrane_interval)
                .to_string(),
            "the computed default (13 on a deformable axon); uncomment to set",
        ),
        _ => return None,
    };
    Some(format!("# {} = {value}   # {note}\n", spec.name))
}

impl Config {
    /// Every key in schema order (an absent optional key as a comment), one comment per key
    /// above it with `comments`; the text parses back to this configuration.
    pub fn to_toml(&self, comments: bool) -> String {
        render(self, comments)
    }
}

/// Writes every key of `config` in schema order, with the documentation when `docs` is set.
fn render(config: &Config, docs: bool) -> String {
    let table = config.to_table();
    let mut out = String::new();
    let mut current = "";
    for spec in SCHEMA {
        if spec.section != current {
            current = spec.section;
            if !out.is_empty() && !out.ends_with("\n\n") {
                out.push('\n');
            }
            if docs {
                if let Some((_, doc)) = SECTIONS.iter().find(|(s, _)| *s == current) {
                    wrap_comment(&mut out, doc);
                }
            }
            out.push_str(&format!("[{current}]\n"));
        }
        if docs {
            wrap_comment(&mut out, spec.doc);
        }
        let value = if spec.section.is_empty() {
            table.get(spec.name)
        } else {
            table
                .get(spec.section)
                .and_then(Value::as_table)
                .and_then(|t| t.get(spec.name))
        };
        match value {
            Some(v) => out.push_str(&format!("{} = {}\n", spec.name, value_text(v))),
            None => {
                if let Some(note) = optional_note(spec, config) {
                    out.push_str(&note);
                }
            }
        }
        if docs {
            out.push('\n');
        }
    }
    out
}

/// The complete default configuration, every key with a comment above it (meaning, unit, source).
/// It parses back to [`Config::default`].
pub fn commented_default_toml() -> String {
    let mut out = String::new();
    wrap_comment(
        &mut out,
        "axonjam configuration: the paper's dense fixed-axon case (φ = 0.9 φmax, N_chain = 5, \
         k_b,mito = 1e-19 N·m², no fission or fusion). Physical units, the unit in each key's \
         name. A missing key takes the default written here; unknown keys are rejected. Override \
         any key on the command line with --set KEY=VALUE (e.g. --set run.t_max_s=5).",
    );
    out.push('\n');
    out.push_str(&render(&Config::default(), true));
    out
}

/// A run's resolved configuration: every key in physical units, followed by a commented
/// `# [reduced]` section listing the reduced values the engine used (reading the file back
/// ignores the comments, so it parses to the same [`Config`]).
pub fn resolved_toml(config: &Config, model: &Model) -> String {
    let mut out = String::new();
    out.push_str(
        "# axonjam resolved configuration (physical units). Re-run it with `axonjam run` on \
         this file.\n# The commented [reduced] section at the end records the reduced values the \
         engine used;\n# it is not read back.\n",
    );
    out.push_str(&render(config, false));
    out.push('\n');
    out.push_str(&reduced_section(model));
    out
}

fn reduced_section(model: &Model) -> String {
    let f = &model.force;
    let a = &model.axon;
    let p = &model.protocol;
    let l = &model.lifecycle;
    let r = &model.run;
    let (bound, term) = model.max_stable_dt();
    let mut rows: Vec<(&str, String, &str)> = vec![
        ("length_unit_m", fmt_float(units::LENGTH_M), "r0"),
        ("time_unit_s", fmt_float(units::TIME_S), "r0/v0"),
        ("force_unit_n", fmt_float(units::FORCE_N), "γ_m·v0"),
        ("energy_unit_j", fmt_float(units::ENERGY_J), "γ_m·v0·r0"),
        ("r_m", fmt_float(f.r_m), "bead radius"),
        ("k_s_mito", fmt_float(f.k_s_mito), "chain spring"),
        ("k_b_mito", fmt_float(f.k_b_mito), "chain bending rigidity"),
        (
            "bend_constant",
            fmt_float(f.bend_constant()),
            "K = k_b_mito/(4 r_m)",
        ),
        ("k_M", fmt_float(f.k_m), "steric"),
        ("phi0", fmt_float(f.phi0), "WCA energy"),
        ("wca_cutoff", fmt_float(f.wca_cutoff()), "2^(1/6) r_m"),
        ("k_b", fmt_float(f.k_b), "membrane bending"),
        ("k_AE", fmt_float(f.k_ae), "area elasticity"),
        ("k_S", fmt_float(f.k_s), "spectrin"),
        ("k_A", fmt_float(f.k_a), "actin"),
        ("v_a", fmt_float(f.v_a), "anterograde speed"),
        ("v_r", fmt_float(f.v_r), "retrograde speed"),
        ("gamma_m", fmt_float(f.gamma_m), "bead drag"),
        ("gamma_a", fmt_float(f.gamma_a), "node drag"),
        ("R", fmt_float(a.radius), "axon radius"),
        ("L", fmt_float(a.length), "axon length"),
        (
            "column_spacing",
            fmt_float(a.length / (a.columns.max(2) - 1) as f64),
            "L/(columns - 1)",
        ),
        ("columns", a.columns.to_string(), "mesh columns"),
        (
            "nodes_per_column",
            a.nodes_per_column.to_string(),
            "mesh nodes around",
        ),
        (
            "mesh_nodes",
            a.nodes_per_column.saturating_mul(a.columns).to_string(),
            "nodes_per_column × columns",
        ),
    ];
    if let Some((s, ac)) = a.literal_rest_lengths {
        rows.push(("spectrin_rest", fmt_float(s), "literal rest length"));
        rows.push(("actin_rest", fmt_float(ac), "literal rest length"));
    }
    let n_chain = p.beads_per_mitochondrion;
    rows.extend([
        (
            "n_beads",
            p.target_beads(f, a).to_string(),
            "N = floor(x·φmax·πR²L/(4/3·π r_m³))",
        ),
        (
            "n_mitochondria",
            p.target_mitochondria(f, a).to_string(),
            "N_mito = round(N/N_chain)",
        ),
        ("beads_per_mitochondrion", n_chain.to_string(), "N_chain"),
        (
            "injection_interval",
            fmt_float(p.injection_interval_per_bead * n_chain as f64),
            "between injection events",
        ),
        (
            "injection_disc_radius",
            fmt_float(p.injection_disc_radius),
            "(y, z) disc",
        ),
        ("fission_rate", fmt_float(l.fission_rate), "per time unit"),
        ("fusion_rate", fmt_float(l.fusion_rate), "per time unit"),
        (
            "fusion_distance",
            fmt_float(l.fusion_distance_factor * 2.0 * f.r_m),
            "r_fusion",
        ),
        ("fusion_angle_rad", fmt_float(l.fusion_angle), "θ_cutoff"),
        ("dt", fmt_float(r.dt), "time step"),
        ("t_max", fmt_float(r.t_max), "maximum time"),
        ("sample_interval", fmt_float(r.sample_interval), ""),
        ("frame_interval", fmt_float(r.frame_interval), ""),
        (
            "membrane_frame_interval",
            fmt_float(r.membrane_frame_interval),
            "",
        ),
        ("checkpoint_interval", fmt_float(r.checkpoint_interval), ""),
        (
            "membrane_interval",
            r.membrane_interval.to_string(),
            "steps between node moves",
        ),
        (
            "max_steps",
            format!("{:.0}", (r.t_max / r.dt).ceil()),
            "t_max/dt",
        ),
        ("dt_stability_bound", fmt_float(bound), term),
    ]);
    let mut out = String::from(
        "# [reduced]  (reduced units: length r0 = 500 nm, time r0/v0 = 1 s, force γ_m·v0 = 5e-7 N)\n",
    );
    for (k, v, note) in rows {
        if note.is_empty() {
            out.push_str(&format!("# {k} = {v}\n"));
        } else {
            out.push_str(&format!("# {k} = {v}   # {note}\n"));
        }
    }
    out
}
