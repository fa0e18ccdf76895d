//! Tests of the whole configuration layer: parsing, overrides, messages, conversion, writing.

use super::*;
use axonjam_core::model::{AxonSpec, ForceParams, Model};
use proptest::prelude::*;
use toml::{Table, Value};

fn close(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 1e-12 * a.abs().max(b.abs())
}

/// Every field of two models equal, numbers within 1e-12 (relative): their `Debug` texts
/// compared token by token, so a new model field is compared without being listed here.
fn assert_models_close(a: &Model, b: &Model) {
    let tokens = |m: &Model| -> Vec<String> {
        format!("{m:?}")
            .split(|c: char| c.is_whitespace() || "{}()[],:".contains(c))
            .filter(|t| !t.is_empty())
            .map(str::to_string)
            .collect()
    };
    let (ta, tb) = (tokens(a), tokens(b));
    assert_eq!(ta.len(), tb.len(), "{a:?}\nvs\n{b:?}");
    let mut field = "";
    for (x, y) in ta.iter().zip(&tb) {
        match (x.parse::<f64>(), y.parse::<f64>()) {
            (Ok(x), Ok(y)) => assert!(close(x, y), "{field}: {x} vs {y}"),
            _ => {
                assert_eq!(x, y, "after {field}");
                field = x;
            }
        }
    }
}

#[test]
fn assert_models_close_sees_every_kind_of_field() {
    let paper = Model::paper();
    assert_models_close(&paper, &paper.clone());
    let changes: [fn(&mut Model); 5] = [
        |m| m.seed += 1,
        |m| m.force.k_a *= 1.0 + 1e-9,
        |m| m.axon.deformable = true,
        |m| m.axon.literal_rest_lengths = Some((0.076, 0.13)),
        |m| m.protocol.exit = axonjam_core::model::ExitRule::Far,
    ];
    for change in changes {
        let mut other = paper.clone();
        change(&mut other);
        let caught = std::panic::catch_unwind(|| assert_models_close(&paper, &other));
        assert!(caught.is_err(), "{other:?}");
    }
}

fn message(r: Result<impl std::fmt::Debug, ConfigError>) -> String {
    let e = r.expect_err("expected an error");
    let m = e.to_string();
    assert!(!m.contains('\n'), "multi-line message: {m}");
    m
}

fn model_err(text: &str) -> String {
    message(Config::from_toml_str(text).and_then(|c| c.to_model()))
}

#[test]
fn defaults_convert_to_the_paper_model() {
    let model = Config::default().to_model().unwrap();
    assert_models_close(&model, &Model::paper());
}

#[test]
fn empty_file_is_the_default() {
    assert_eq!(Config::from_toml_str("").unwrap(), Config::default());
}

#[test]
fn commented_default_parses_back_and_documents_every_key() {
    let text = commented_default_toml();
    assert_eq!(Config::from_toml_str(&text).unwrap(), Config::default());
    let lines: Vec<&str> = text.lines().collect();
    for spec in SCHEMA {
        let prefix = format!("{} = ", spec.name);
        let commented = format!("# {} = ", spec.name);
        let i = lines
            .iter()
            .position(|l| l.starts_with(&prefix) || l.starts_with(&commented))
            .unwrap_or_else(|| panic!("{} missing", spec.dotted()));
        assert!(
            i > 0 && lines[i - 1].starts_with('#'),
            "{} has no comment",
            spec.dotted()
        );
    }
    for line in &lines {
        assert!(line.chars().count() <= 100, "long line: {line}");
    }
}

#[test]
fn resolved_round_trips() {
    let mut config = Config::from_toml_str(
        "seed = 7\n[lifecycle]\nfission_rate_per_s = 1.5\nfusion_rate_per_s = 0.25\n\
         [protocol]\nexit = \"far\"\ninjection_disc_radius_nm = 300\n\
         [axon]\ndeformable = true\nliteral_rest_lengths = true\n",
    )
    .unwrap();
    config.mitochondria.bending_rigidity_n_m2 = 1.234_567_890_123e-21;
    config.run.dt_s = 1.0 / 3.0 * 1e-3;
    let model = config.to_model().unwrap();
    let text = resolved_toml(&config, &model);
    assert!(text.contains("# [reduced]"));
    assert!(text.contains("# n_beads = 243"));
    let back = Config::from_toml_str(&text).unwrap();
    assert_eq!(back, config);
    assert_models_close(&back.to_model().unwrap(), &model);

    let default = Config::default();
    let text = resolved_toml(&default, &default.to_model().unwrap());
    assert_eq!(Config::from_toml_str(&text).unwrap(), default);
    assert!(text.contains("# injection_disc_radius_nm = 359.69"));
}

#[test]
fn overrides() {
    let c = Config::from_toml_str_with_overrides(
        "[run]\nt_max_s = 10\n",
        &[
            "run.t_max_s=5",
            "protocol.exit=far",
            "protocol.stop_generation = \"present\"",
            "seed=42",
            "axon.deformable=true",
            "lifecycle.fission_rate_per_s=10",
            "mitochondria.beads_per_mitochondrion=1",
        ],
    )
    .unwrap();
    assert_eq!(c.run.t_max_s, 5.0);
    assert_eq!(c.protocol.exit, ExitKey::Far);
    assert_eq!(c.protocol.stop_generation, StopGenerationKey::Present);
    assert_eq!(c.seed, 42);
    assert!(c.axon.deformable);
    assert_eq!(c.lifecycle.fission_rate_per_s, 10.0);
    assert_eq!(c.mitochondria.beads_per_mitochondrion, 1);
    c.to_model().unwrap();

    let m = message(Config::from_toml_str_with_overrides("", &["run.dtt=1"]));
    assert!(
        m.starts_with("unknown key `run.dtt` (allowed in [run]: dt_s, t_max_s"),
        "{m}"
    );
    // Same message as in a file.
    assert_eq!(m, message(Config::from_toml_str("[run]\ndtt = 1")));
    let m = message(Config::from_toml_str_with_overrides("", &["foo.bar=1"]));
    assert!(m.starts_with("unknown key `foo`"), "{m}");
    let m = message(Config::from_toml_str_with_overrides("", &["run.dt_s=fast"]));
    assert_eq!(m, "run.dt_s = \"fast\": expected a number");
    let m = message(Config::from_toml_str_with_overrides("", &["run.dt_s"]));
    assert!(m.contains("expected KEY=VALUE"), "{m}");
    let m = message(Config::from_toml_str_with_overrides("", &["run=1"]));
    assert!(m.contains("is a section"), "{m}");
    let m = message(Config::from_toml_str_with_overrides(
        "run = 3",
        &["run.dt_s=1"],
    ));
    assert!(m.contains("expected a table"), "{m}");
}

#[test]
fn set_value_for_sweeps() {
    let mut t = Table::new();
    set_value(&mut t, "mitochondria.density_fraction", Value::Float(0.3)).unwrap();
    let c = Config::from_table(&t).unwrap();
    assert_eq!(c.mitochondria.density_fraction, 0.3);
    assert_eq!(
        c.to_model()
            .unwrap()
            .protocol
            .target_beads(&ForceParams::paper(), &AxonSpec::paper()),
        81
    );
    assert!(set_value(&mut t, "mitochondria.densty", Value::Float(0.3)).is_err());
}

/// The mesh follows the spacing keys: the paper's axon gets exactly the paper's 201 × 48 mesh
/// (the same model as the counts), a 16 times longer one 16 times the gaps at 19 nm and the same
/// largest hole, and other spacings the nearest whole numbers of gaps and nodes.
#[test]
fn long_axon_mesh_spacing_follows_the_keys() {
    let model = |text: &str| Config::from_toml_str(text).unwrap().to_model().unwrap();
    let paper = model("");
    assert_eq!((paper.axon.columns, paper.axon.nodes_per_column), (201, 48));
    let spec = AxonSpec::paper();
    assert_eq!((spec.columns, spec.nodes_per_column), (201, 48));
    assert_eq!(model("[axon]\ncolumns = 201\nnodes_per_column = 48"), paper);
    assert_eq!(
        model("[axon]\ncolumn_spacing_nm = 19\nnode_spacing_nm = 65.4"),
        paper
    );
    let long = model("[axon]\nlength_um = 60.8").axon;
    assert_eq!((long.columns, long.nodes_per_column), (3201, 48));
    assert!((long.column_spacing() * 500.0 - 19.0).abs() < 1e-12);
    assert!((long.mesh_hole_radius() - paper.axon.mesh_hole_radius()).abs() < 1e-15);
    let other = model(
        "[axon]\nlength_um = 10\nradius_nm = 400\ncolumn_spacing_nm = 24\nnode_spacing_nm = 60",
    )
    .axon;
    // 10 µm / 24 nm = 416.7 gaps: 417 (23.98 nm); 2π·400 nm / 60 nm = 41.9: 42 nodes.
    assert_eq!((other.columns, other.nodes_per_column), (418, 42));
    // The 60.8 µm axon with the paper's 201 columns has 0.3 µm gaps: refused.
    assert!(model_err("[axon]\nlength_um = 60.8\ncolumns = 201").contains("304 nm apart"));
}

#[test]
fn messages_are_specific() {
    assert_eq!(
        model_err("[mitochondria]\ndensity_fraction = 1.5"),
        "mitochondria.density_fraction = 1.5: must be in (0, 1] (a fraction of φmax)"
    );
    assert_eq!(
        model_err("[run]\ndt_s = \"fast\""),
        "run.dt_s = \"fast\": expected a number"
    );
    let m = model_err("[run]\ndt_s = 0.01");
    assert!(
        m.contains("run.dt_s = 0.01")
            && m.contains("stability bound 0.005 s")
            && m.contains("mitochondria.spring_n_per_m"),
        "{m}"
    );
    let m = model_err("[lifecycle]\nfission_rate_per_s = 2000");
    assert!(
        m.contains("lifecycle.fission_rate_per_s = 2000.0") && m.contains("1/dt = 1000 1/s"),
        "{m}"
    );
    let m = model_err("[lifecycle]\nfusion_rate_per_s = 1000.5");
    assert!(m.starts_with("lifecycle.fusion_rate_per_s = 1000.5"), "{m}");
    // Exactly k·dt = 1 is allowed.
    Config::from_toml_str("[lifecycle]\nfission_rate_per_s = 1000")
        .unwrap()
        .to_model()
        .unwrap();
    let m = model_err("[mitochondria]\nbeads_per_mitochondrion = 2.0");
    assert!(m.contains("expected an integer"), "{m}");
    let m = model_err("[mitochondria]\nbeads_per_mitochondrion = -2");
    assert!(m.contains("non-negative integer"), "{m}");
    let m = model_err("[protocol]\nexit = \"near\"");
    assert_eq!(
        m,
        "protocol.exit = \"near\": expected one of \"any\", \"far\""
    );
    let m = model_err("[run]\ndt_s = nan");
    assert!(
        m.starts_with("run.dt_s = nan: must be a finite number > 0"),
        "{m}"
    );
    let m = model_err("sed = 3");
    assert!(
        m.starts_with("unknown key `sed` (allowed at the top level: seed, run"),
        "{m}"
    );
    let m = model_err("[run]\ndt_s = 1e-3\n[run]\nt_max_s = 2");
    assert!(m.starts_with("TOML syntax error at line 3"), "{m}");
    let m = model_err("[protocol]\ninjection_disc_radius_nm = 400");
    assert!(m.contains("must be in [0, 375] nm"), "{m}");
    let m = model_err("[mitochondria]\ndensity_fraction = 1e-4");
    assert!(m.contains("need at least 1"), "{m}");
    let m = model_err("[axon]\nclamped_columns = 3\ncolumns = 6");
    assert!(m.starts_with("axon.clamped_columns = 3"), "{m}");
}

#[test]
fn deformable_bound_names_the_membrane_term() {
    // A stiff actin makes the membrane the stiffest term.
    let m = model_err("[axon]\ndeformable = true\n[membrane]\nactin_n_per_m = 1000");
    assert!(m.contains("membrane.actin_n_per_m"), "{m}");
    // The same on a fixed axon is fine (its forces are not computed).
    Config::from_toml_str("[membrane]\nactin_n_per_m = 1000")
        .unwrap()
        .to_model()
        .unwrap();
}

fn arb_value() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        any::<i64>().prop_map(Value::Integer),
        any::<f64>().prop_map(Value::Float),
        prop::num::f64::ANY.prop_map(Value::Float),
        (-1e3f64..1e3).prop_map(Value::Float),
        (0i64..300).prop_map(Value::Integer),
        any::<bool>().prop_map(Value::Boolean),
        ".{0,12}".prop_map(Value::String),
        prop::sample::select(vec!["any", "far", "generated", "present"])
            .prop_map(|s| Value::String(s.into())),
    ];
    leaf.prop_recursive(2, 8, 4, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..4).prop_map(Value::Array),
            prop::collection::btree_map(".{0,6}", inner, 0..4)
                .prop_map(|m| Value::Table(m.into_iter().collect())),
        ]
    })
}

fn arb_key() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => prop::sample::select(dotted_keys()),
        1 => "[a-z_.]{0,16}",
    ]
}

proptest! {
    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,200}") {
        if let Err(e) = Config::from_toml_str(&text).and_then(|c| c.to_model()) {
            prop_assert!(!e.to_string().contains('\n'));
        }
    }

    #[test]
    fn arbitrary_toml_like_text_never_panics(
        text in "(\\[(run|axon|protocol|x)\\]\n)?([a-z_]{1,12} = [-0-9.e\"a-z]{0,8}\n){0,4}"
    ) {
        if let Err(e) = Config::from_toml_str(&text).and_then(|c| c.to_model()) {
            prop_assert!(!e.to_string().contains('\n'));
        }
    }

    #[test]
    fn arbitrary_values_never_panic(
        entries in prop::collection::vec((arb_key(), arb_value()), 0..6)
    ) {
        let mut table = Table::new();
        for (k, v) in entries {
            let _ = set_value(&mut table, &k, v.clone());
            table.entry(k).or_insert(v);
        }
        match Config::from_table(&table).and_then(|c| c.to_model().map(|m| (c, m))) {
            Ok((c, m)) => {
                let text = resolved_toml(&c, &m);
                prop_assert_eq!(Config::from_toml_str(&text).unwrap(), c);
            }
            Err(e) => prop_assert!(!e.to_string().contains('\n')),
        }
    }

    #[test]
    fn arbitrary_overrides_never_panic(assignments in prop::collection::vec(".{0,30}", 0..4)) {
        if let Err(e) = Config::from_toml_str_with_overrides("", &assignments)
            .and_then(|c| c.to_model())
        {
            prop_assert!(!e.to_string().contains('\n'));
        }
    }
}

#[test]
fn every_range_fits_its_kind_and_every_key_is_documented() {
    for spec in SCHEMA {
        assert!(spec.range.fits(spec.kind), "{}", spec.dotted());
        assert!(!spec.doc.trim().is_empty(), "{}", spec.dotted());
    }
    for (section, doc) in SECTIONS {
        assert!(!doc.trim().is_empty(), "[{section}]");
    }
}

#[test]
fn every_declared_range_is_checked() {
    let mut checked = 0;
    for spec in SCHEMA {
        let bad = match spec.range {
            Range::Any => continue,
            Range::Positive => "0".to_string(),
            Range::NonNegative => "-1".to_string(),
            Range::OpenClosed(lo, _) => lo.to_string(),
            Range::Closed(lo, _) => (lo - 1.0).to_string(),
            Range::ClosedOpen(_, hi) => hi.to_string(),
            Range::AtLeast(n) => (n - 1).to_string(),
        };
        let key = spec.dotted();
        let m = message(
            Config::from_toml_str_with_overrides("", &[format!("{key}={bad}")])
                .and_then(|c| c.to_model()),
        );
        assert!(
            m.starts_with(&format!("{key} = ")) && m.contains(": must be "),
            "{m}"
        );
        checked += 1;
    }
    assert_eq!(checked, 62);
}

#[test]
fn the_injection_interval_is_held_in_seconds_or_in_steps() {
    let model = |sets: &[&str]| {
        Config::from_toml_str_with_overrides("", sets)
            .and_then(|c| c.to_model())
            .unwrap()
    };
    // Seconds (the default): the same time at any dt.
    for dt in ["1e-3", "5e-4", "2.5e-4"] {
        let m = model(&[&format!("run.dt_s={dt}")]);
        assert_eq!(m.protocol.injection_interval_per_bead, 0.01, "dt {dt}");
    }
    // Steps: the time follows dt (10 steps per bead: 0.01, 0.005, 0.0025 s).
    for (dt, want) in [(1e-3, 0.01), (5e-4, 0.005), (2.5e-4, 0.0025)] {
        let m = model(&[
            &format!("run.dt_s={dt}"),
            "protocol.injection_interval_steps_per_bead=10",
        ]);
        let got = m.protocol.injection_interval_per_bead;
        assert!((got - want).abs() < 1e-15, "dt {dt}: {got}");
    }
    // The resolved config keeps the steps (and reads back to the same config).
    let c = Config::from_toml_str_with_overrides(
        "",
        &[
            "run.dt_s=5e-4",
            "protocol.injection_interval_steps_per_bead=10",
        ],
    )
    .unwrap();
    let text = resolved_toml(&c, &c.to_model().unwrap());
    assert!(
        text.contains("injection_interval_steps_per_bead = 10\n"),
        "{text}"
    );
    assert!(!text.contains("injection_interval_s_per_bead"), "{text}");
    assert_eq!(Config::from_toml_str(&text).unwrap(), c);
    // A disc of radius 0 and the cleared-entrance rule reach the model.
    let m = model(&[
        "protocol.injection_disc_radius_nm=0",
        "protocol.cleared_entrance=true",
    ]);
    assert_eq!(m.protocol.injection_disc_radius, 0.0);
    assert!(m.protocol.cleared_entrance);
    assert!(!Model::paper().protocol.cleared_entrance);
}
