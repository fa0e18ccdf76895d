//! [`Config::to_model`]: every key's declared range, the checks that involve several keys, and
//! the conversion to reduced units (through [`axonjam_core::units`] only).

use axonjam_core::model::{
    AxonShape, AxonSpec, ForceParams, InitialState, Lifecycle, MembraneContact, Model, Motility,
    MotorState, Protocol, RunSpec, SteadySpec, PAPER_COLUMN_SPACING, PAPER_INJECTION_INTERVAL,
    PAPER_NODE_SPACING,
};
use axonjam_core::protocol::{fill_radius, fill_slots};
use axonjam_core::units;

use super::fmt::{fmt_float, fmt_sig};
use super::keys::{ModeKey, Shape, ShapeKey, StopGenerationKey};
use super::schema::bad_float;
use super::{err, Config, ConfigError};

/// `x` rounded to three significant digits, in shortest form (`510`, `15.3`, `3.06e-5`).
fn sig3(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return fmt_sig(x);
    }
    let p = 10f64.powi(x.abs().log10().floor() as i32 - 2);
    let rounded = (x / p).round() * p;
    if x.abs() < 1e-3 {
        // Shortest round trip of the rounded value, in exponent form: 3.06e-5.
        format!("{:e}", fmt_sig(rounded).parse::<f64>().unwrap_or(rounded))
    } else {
        fmt_sig(rounded)
    }
}

/// `x` rounded down to three significant digits, in shortest form: a bound that, written in a
/// message, still satisfies it.
fn sig3_down(x: f64) -> String {
    if x <= 0.0 || !x.is_finite() {
        return fmt_sig(x);
    }
    let p = 10f64.powi(x.log10().floor() as i32 - 2);
    fmt_sig((x / p).floor() * p)
}

/// How one mesh count was set: the key and value that set it (`axon.columns = 201` or
/// `axon.column_spacing_nm = 19.0`, the default spacing written out when neither is given) and
/// the count.
struct Setting {
    key_value: String,
    given_as_count: bool,
    count: f64,
}

impl Setting {
    fn count(key: &str, count: f64) -> Self {
        Self {
            key_value: format!("{key} = {count}"),
            given_as_count: true,
            count,
        }
    }

    fn spacing(key: &str, spacing_nm: f64, count: f64) -> Self {
        Self {
            key_value: format!("{key} = {}", fmt_sig(spacing_nm)),
            given_as_count: false,
            count,
        }
    }
}

/// The mesh's counts, as set by the configuration ([`Config::mesh_counts`]).
struct MeshCounts {
    columns: Setting,
    nodes: Setting,
}

impl MeshCounts {
    fn columns(&self) -> usize {
        self.columns.count as usize
    }

    fn nodes_per_column(&self) -> usize {
        self.nodes.count as usize
    }
}

/// The WCA cutoff 2^(1/6)·r_m in units of r_m.
pub(super) fn wca_factor() -> f64 {
    2f64.powf(1.0 / 6.0)
}

impl Config {
    /// Validates and converts to the reduced-unit [`Model`]: first every key's declared range, in
    /// file order, then the checks that involve several keys (mesh size, beads inside the axon,
    /// bead counts, the explicit-Euler stability bound of `run.dt_s`, event probabilities and
    /// intervals per step).
    pub fn to_model(&self) -> Result<Model, ConfigError> {
        self.check_ranges()?;
        self.check_mode()?;
        self.check_shape()?;
        let mesh = self.mesh_counts()?;
        self.check_geometry(&mesh)?;
        let model = self.reduced(&mesh);
        self.check_against_model(&model, &mesh)?;
        Ok(model)
    }

    /// The keys of one protocol.mode against the other: steady-only keys keep their defaults in
    /// burst mode; steady mode refuses the burst rules that do not apply to it; the warm-up
    /// ends before run.t_max_s and the rates stay at most one arrival per step.
    fn check_mode(&self) -> Result<(), ConfigError> {
        let p = &self.protocol;
        let d = super::ProtocolConfig::default();
        match p.mode {
            ModeKey::Burst => {
                let floats = [
                    (
                        "anterograde_rate_per_s",
                        p.anterograde_rate_per_s,
                        d.anterograde_rate_per_s,
                    ),
                    (
                        "retrograde_rate_per_s",
                        p.retrograde_rate_per_s,
                        d.retrograde_rate_per_s,
                    ),
                    ("warmup_s", p.warmup_s, d.warmup_s),
                    ("density_bin_um", p.density_bin_um, d.density_bin_um),
                    (
                        "jam_speed_fraction",
                        p.jam_speed_fraction,
                        d.jam_speed_fraction,
                    ),
                    (
                        "jam_contact_factor",
                        p.jam_contact_factor,
                        d.jam_contact_factor,
                    ),
                    (
                        "jam_min_duration_s",
                        p.jam_min_duration_s,
                        d.jam_min_duration_s,
                    ),
                ];
                let mut changed = floats
                    .iter()
                    .find(|(_, v, def)| v != def)
                    .map(|(k, v, _)| (*k, fmt_float(*v)));
                if changed.is_none() && p.jam_min_mitochondria != d.jam_min_mitochondria {
                    changed = Some(("jam_min_mitochondria", p.jam_min_mitochondria.to_string()));
                }
                if let Some((key, value)) = changed {
                    return err(format!(
                        "protocol.{key} = {value}: only steady traffic uses it; set \
                        protocol.mode = \"steady\" or leave it at its default (protocol.mode \
                        is \"burst\")"
                    ));
                }
            }
            ModeKey::Steady => {
                let burst_only = |key: &str, value: String| {
                    err(format!(
                        "{key} = {value}: burst mode only; protocol.mode = \"steady\" refuses a \
                        blocked entry at once and never stops entries (remove it or set \
                        protocol.mode = \"burst\")"
                    ))
                };
                if p.cleared_entrance {
                    return burst_only("protocol.cleared_entrance", "true".into());
                }
                if p.stop_generation == StopGenerationKey::Present {
                    return burst_only("protocol.stop_generation", "\"present\"".into());
                }
                if let Some(s) = p.injection_interval_s_per_bead {
                    return burst_only("protocol.injection_interval_s_per_bead", fmt_float(s));
                }
                if let Some(k) = p.injection_interval_steps_per_bead {
                    return burst_only("protocol.injection_interval_steps_per_bead", k.to_string());
                }
                if p.warmup_s >= self.run.t_max_s {
                    return err(format!(
                        "protocol.warmup_s = {}: must be below run.t_max_s = {} s (the \
                         statistics are taken after the warm-up)",
                        fmt_float(p.warmup_s),
                        fmt_float(self.run.t_max_s)
                    ));
                }
                for (key, rate) in [
                    ("anterograde_rate_per_s", p.anterograde_rate_per_s),
                    ("retrograde_rate_per_s", p.retrograde_rate_per_s),
                ] {
                    if rate * self.run.dt_s > 1.0 {
                        return err(format!(
                            "protocol.{key} = {}: at most 1/run.dt_s = {} per s (one arrival \
                             per step; more are refused at the blocked entrance anyway)",
                            fmt_float(rate),
                            fmt_sig(1.0 / self.run.dt_s)
                        ));
                    }
                }
            }
        }
        Ok(())
    }

    /// The radius profile of axon.shape in reduced units (x0 absent: L/2).
    pub fn axon_shape(&self) -> AxonShape {
        let a = &self.axon;
        match Shape::from(a.shape) {
            Shape::Cylinder => AxonShape::Cylinder,
            Shape::Pearled => AxonShape::Pearled {
                amplitude: a.pearl_amplitude,
                wavelength: units::length_from_um(a.pearl_wavelength_um),
            },
            Shape::Swelling => AxonShape::Swelling {
                height: a.swelling_height,
                width: units::length_from_um(a.swelling_width_um),
                position: units::length_from_um(
                    a.swelling_position_um.unwrap_or(0.5 * a.length_um),
                ),
            },
        }
    }

    /// The radius where chains enter (nm) ([`AxonSpec::entrance_radius`]: the narrowest R(x)
    /// under a new chain at either end; axon.radius_nm on the cylinder).
    pub fn entrance_radius_nm(&self) -> f64 {
        let spec = AxonSpec {
            radius: 1.0,
            length: units::length_from_um(self.axon.length_um),
            shape: self.axon_shape(),
            ..AxonSpec::paper()
        };
        let span = units::length_from_nm(
            2.0 * self.mitochondria.bead_radius_nm
                * self.mitochondria.beads_per_mitochondrion.saturating_sub(1) as f64,
        );
        self.axon.radius_nm * spec.entrance_radius(span)
    }

    /// The keys of axon.shape: those of the other shapes keep their defaults (as the
    /// steady-only keys in burst mode), the swelling sits on the axon, and the necks of the
    /// pearls let a bead's centre through (R_min above the WCA cutoff 2^(1/6)·r_m).
    fn check_shape(&self) -> Result<(), ConfigError> {
        let a = &self.axon;
        let d = super::AxonConfig::default();
        let shape = Shape::from(a.shape);
        let name = match a.shape {
            ShapeKey::Cylinder => "cylinder",
            ShapeKey::Pearled => "pearled",
            ShapeKey::Swelling => "swelling",
        };
        let keys = [
            (
                "pearl_amplitude",
                Shape::Pearled,
                a.pearl_amplitude,
                d.pearl_amplitude,
            ),
            (
                "pearl_wavelength_um",
                Shape::Pearled,
                a.pearl_wavelength_um,
                d.pearl_wavelength_um,
            ),
            (
                "swelling_height",
                Shape::Swelling,
                a.swelling_height,
                d.swelling_height,
            ),
            (
                "swelling_width_um",
                Shape::Swelling,
                a.swelling_width_um,
                d.swelling_width_um,
            ),
        ];
        let position = a
            .swelling_position_um
            .map(|x| ("swelling_position_um", Shape::Swelling, x));
        let changed = keys
            .iter()
            .filter(|(_, owner, v, def)| *owner != shape && v != def)
            .map(|(k, owner, v, _)| (*k, *owner, *v))
            .chain(position.filter(|(_, owner, _)| *owner != shape))
            .next();
        if let Some((key, owner, value)) = changed {
            let owner = if owner == Shape::Pearled {
                "pearled"
            } else {
                "swelling"
            };
            return err(format!(
                "axon.{key} = {}: only axon.shape = \"{owner}\" uses it; set axon.shape = \
                 \"{owner}\" or leave it at its default (axon.shape is \"{name}\")",
                fmt_float(value)
            ));
        }
        if let (Shape::Swelling, Some(x0)) = (shape, a.swelling_position_um) {
            if !(0.0..=a.length_um).contains(&x0) {
                return bad_float(
                    "axon.swelling_position_um",
                    x0,
                    &format!(
                        "must be in [0, {}] µm (on the axon, axon.length_um)",
                        fmt_float(a.length_um)
                    ),
                );
            }
        }
        if shape == Shape::Pearled {
            // R_min = R0·(1 + a·s), s the smallest sin(2πx/λ) over the axon (−1 once it
            // holds a trough).
            let unit = AxonSpec {
                radius: 1.0,
                length: units::length_from_um(a.length_um),
                shape: AxonShape::Pearled {
                    amplitude: 1.0,
                    wavelength: units::length_from_um(a.pearl_wavelength_um),
                },
                ..AxonSpec::paper()
            };
            let s_min = unit.min_radius() - 1.0;
            let cutoff_nm = self.mitochondria.bead_radius_nm * wca_factor();
            let r_min_nm = a.radius_nm * (1.0 + a.pearl_amplitude * s_min);
            if s_min < 0.0 && r_min_nm <= cutoff_nm {
                let largest = (1.0 - cutoff_nm / a.radius_nm) / -s_min;
                return err(format!(
                    "axon.pearl_amplitude = {}: the narrowest radius R0·(1 - a) = {} nm must be \
                     above the WCA cutoff 2^(1/6)·r_m = {} nm (mitochondria.bead_radius_nm = {} \
                     nm) so that beads pass the necks; at most {}",
                    fmt_float(a.pearl_amplitude),
                    sig3(r_min_nm),
                    sig3(cutoff_nm),
                    fmt_float(self.mitochondria.bead_radius_nm),
                    sig3_down(largest)
                ));
            }
        }
        Ok(())
    }

    /// The injection interval per bead in seconds: protocol.injection_interval_s_per_bead, or
    /// protocol.injection_interval_steps_per_bead × run.dt_s, or the paper's 0.01 s.
    pub fn injection_interval_s_per_bead(&self) -> f64 {
        let p = &self.protocol;
        match (
            p.injection_interval_s_per_bead,
            p.injection_interval_steps_per_bead,
        ) {
            (Some(s), _) => s,
            (None, Some(k)) => k as f64 * self.run.dt_s,
            (None, None) => units::time_to_s(PAPER_INJECTION_INTERVAL),
        }
    }

    /// The mesh's columns and nodes per column: the count keys where given, else from the
    /// spacing keys (the paper's 19 nm and 65.4 nm when absent); a count and its spacing
    /// together are refused, as are meshes of fewer than 5 columns, 3 nodes per column or more
    /// than 10^7 nodes.
    fn mesh_counts(&self) -> Result<MeshCounts, ConfigError> {
        const MAX_NODES: f64 = 10_000_000.0;
        let a = &self.axon;
        let length = units::length_from_um(a.length_um);
        let radius = units::length_from_nm(a.radius_nm);
        let nm = |x: f64| units::length_to_um(x) * 1e3;
        let columns = match (a.columns, a.column_spacing_nm) {
            (Some(c), Some(dx)) => {
                return err(format!(
                    "axon.columns = {c}: axon.column_spacing_nm = {} is also given; set the \
                     columns by one of them only",
                    fmt_float(dx)
                ))
            }
            (Some(c), None) => Setting::count("axon.columns", c as f64),
            (None, dx_nm) => {
                let dx = dx_nm.map_or(PAPER_COLUMN_SPACING, units::length_from_nm);
                let c = AxonSpec::columns_for_spacing(length, dx);
                if c < 5.0 {
                    return err(format!(
                        "axon.column_spacing_nm = {}: gives {c} columns over axon.length_um = {} \
                         µm, fewer than 5; the spacing must be at most {} nm",
                        fmt_float(nm(dx)),
                        fmt_float(a.length_um),
                        sig3_down(a.length_um * 1e3 / 3.5)
                    ));
                }
                Setting::spacing("axon.column_spacing_nm", nm(dx), c)
            }
        };
        let nodes = match (a.nodes_per_column, a.node_spacing_nm) {
            (Some(n), Some(s)) => {
                return err(format!(
                    "axon.nodes_per_column = {n}: axon.node_spacing_nm = {} is also given; set \
                     the nodes per column by one of them only",
                    fmt_float(s)
                ))
            }
            (Some(n), None) => Setting::count("axon.nodes_per_column", n as f64),
            (None, s_nm) => {
                let s = s_nm.map_or(PAPER_NODE_SPACING, units::length_from_nm);
                let n = AxonSpec::nodes_for_spacing(radius, s);
                if n < 3.0 {
                    return err(format!(
                        "axon.node_spacing_nm = {}: gives {n} nodes around the circle of \
                         axon.radius_nm = {} nm, fewer than 3; the spacing must be at most {} nm",
                        fmt_float(nm(s)),
                        fmt_float(a.radius_nm),
                        sig3_down(std::f64::consts::TAU * a.radius_nm / 2.5)
                    ));
                }
                Setting::spacing("axon.node_spacing_nm", nm(s), n)
            }
        };
        if columns.count * nodes.count > MAX_NODES {
            return err(format!(
                "{}: with {} the mesh has {:.0} columns × {:.0} nodes = {:.0} nodes over \
                 axon.length_um = {} µm, more than {MAX_NODES:e}",
                columns.key_value,
                nodes.key_value,
                columns.count,
                nodes.count,
                columns.count * nodes.count,
                fmt_float(a.length_um),
            ));
        }
        Ok(MeshCounts { columns, nodes })
    }

    /// Checks between the mesh, bead and axon keys.
    fn check_geometry(&self, mesh: &MeshCounts) -> Result<(), ConfigError> {
        let a = &self.axon;
        let m = &self.mitochondria;
        let columns = mesh.columns();
        if a.clamped_columns.saturating_mul(2) >= columns {
            return err(format!(
                "axon.clamped_columns = {}: must leave free columns, at most {} with {} columns \
                 ({})",
                a.clamped_columns,
                (columns - 1) / 2,
                columns,
                mesh.columns.key_value
            ));
        }
        if m.bead_radius_nm * wca_factor() >= a.radius_nm {
            return err(format!(
                "mitochondria.bead_radius_nm = {}: must be below axon.radius_nm / 2^(1/6) = {} nm \
                 so that beads fit inside the membrane's WCA range",
                fmt_float(m.bead_radius_nm),
                fmt_sig(a.radius_nm / wca_factor())
            ));
        }
        let chain_span_nm = 2.0 * m.bead_radius_nm * (m.beads_per_mitochondrion - 1) as f64;
        if chain_span_nm >= a.length_um * 1e3 {
            return err(format!(
                "mitochondria.beads_per_mitochondrion = {}: a chain spans {} nm, longer than \
                 axon.length_um = {} µm",
                m.beads_per_mitochondrion,
                fmt_sig(chain_span_nm),
                fmt_float(a.length_um)
            ));
        }
        if let Some(disc) = self.protocol.injection_disc_radius_nm {
            // The radius where chains enter: axon.radius_nm on the cylinder.
            let shape = self.axon_shape();
            let entrance = self.entrance_radius_nm();
            let max = entrance - m.bead_radius_nm;
            if !(disc >= 0.0 && disc <= max) {
                let what = if shape == AxonShape::Cylinder {
                    "axon.radius_nm"
                } else {
                    "the radius at the entrances"
                };
                return bad_float(
                    "protocol.injection_disc_radius_nm",
                    disc,
                    &format!(
                        "must be in [0, {}] nm ({what} - mitochondria.bead_radius_nm; 0: on the \
                         axis)",
                        fmt_sig(max)
                    ),
                );
            }
        }
        Ok(())
    }

    /// The model in reduced units: one line per model field.
    fn reduced(&self, mesh: &MeshCounts) -> Model {
        let m = &self.mitochondria;
        let a = &self.axon;
        let mem = &self.membrane;
        let l = &self.lifecycle;
        let p = &self.protocol;
        let r = &self.run;
        let force = ForceParams {
            r_m: units::length_from_nm(m.bead_radius_nm),
            k_s_mito: units::stiffness_from_n_per_m(m.spring_n_per_m),
            k_b_mito: units::rigidity_from_n_m2(m.bending_rigidity_n_m2),
            k_m: units::stiffness_from_n_per_m(m.steric_n_per_m),
            phi0: units::energy_from_j(mem.wca_energy_j),
            k_b: units::energy_from_j(mem.bending_rigidity_j),
            k_ae: units::energy_from_j(mem.area_modulus_j),
            k_s: units::stiffness_from_n_per_m(mem.spectrin_n_per_m),
            k_a: units::stiffness_from_n_per_m(mem.actin_n_per_m),
            v_a: units::velocity_from_um_per_s(m.anterograde_velocity_um_per_s),
            v_r: units::velocity_from_um_per_s(m.retrograde_velocity_um_per_s),
            gamma_m: units::drag_from_kg_per_s(m.drag_kg_per_s),
            gamma_a: units::drag_from_kg_per_s(mem.drag_kg_per_s),
            k_tether: units::stiffness_from_n_per_m(self.anchoring.tether_n_per_m),
        };
        let axon = AxonSpec {
            radius: units::length_from_nm(a.radius_nm),
            length: units::length_from_um(a.length_um),
            deformable: a.deformable,
            nodes_per_column: mesh.nodes_per_column(),
            columns: mesh.columns(),
            actin_ring_every: a.actin_ring_every,
            clamped_columns: a.clamped_columns,
            rest_dihedral: a.rest_dihedral,
            literal_rest_lengths: a.literal_rest_lengths.then(|| {
                (
                    units::length_from_nm(mem.spectrin_rest_nm),
                    units::length_from_nm(mem.actin_rest_nm),
                )
            }),
            contact: mem.contact.into(),
            shape: self.axon_shape(),
        };
        let protocol = Protocol {
            initial: p.initial.into(),
            density_fraction: m.density_fraction,
            beads_per_mitochondrion: m.beads_per_mitochondrion,
            stop_generation: p.stop_generation.into(),
            exit: p.exit.into(),
            injection_interval_per_bead: units::time_from_s(self.injection_interval_s_per_bead()),
            injection_disc_radius: match p.injection_disc_radius_nm {
                Some(nm) => units::length_from_nm(nm),
                None => Protocol::default_injection_disc_radius(
                    &force,
                    &axon,
                    m.beads_per_mitochondrion,
                ),
            },
            cleared_entrance: p.cleared_entrance,
            mode: p.mode.into(),
            steady: SteadySpec {
                rate_antero: units::rate_from_per_s(p.anterograde_rate_per_s),
                rate_retro: units::rate_from_per_s(p.retrograde_rate_per_s),
                warmup: units::time_from_s(p.warmup_s),
                density_bin: units::length_from_um(p.density_bin_um),
                jam_speed_fraction: p.jam_speed_fraction,
                jam_contact_factor: p.jam_contact_factor,
                jam_min_mitochondria: p.jam_min_mitochondria,
                jam_min_duration: units::time_from_s(p.jam_min_duration_s),
            },
        };
        let lifecycle = Lifecycle {
            fission_rate: units::rate_from_per_s(l.fission_rate_per_s),
            fusion_rate: units::rate_from_per_s(l.fusion_rate_per_s),
            fusion_distance_factor: l.fusion_distance_factor,
            fusion_angle: l.fusion_angle_deg.to_radians(),
        };
        let run = RunSpec {
            dt: units::time_from_s(r.dt_s),
            t_max: units::time_from_s(r.t_max_s),
            stop_when_empty: r.stop_when_empty,
            sample_interval: units::time_from_s(r.sample_interval_s),
            frame_interval: units::time_from_s(r.frame_interval_s),
            membrane_frame_interval: units::time_from_s(r.membrane_frame_interval_s),
            leak_policy: axonjam_core::model::LeakPolicy::from(r.leak_policy).resolve(a.deformable),
            checkpoint_interval: units::time_from_s(r.checkpoint_interval_s),
            checkpoint_min_wall_s: r.checkpoint_min_wall_s,
            membrane_interval: 1,
            pause_speed_um_per_s: self.tracks.pause_speed_um_per_s,
        };
        let mut model = Model {
            seed: self.seed,
            force,
            axon,
            protocol,
            lifecycle,
            motility: self.motility(),
            run,
        };
        model.run.membrane_interval = match r.membrane_interval_steps {
            Some(k) => k as u64,
            None => model.default_membrane_interval(),
        };
        model
    }

    /// The `[anchoring]` and `[motors]` sections, reduced.
    fn motility(&self) -> Motility {
        let (an, mo) = (&self.anchoring, &self.motors);
        let rate = units::rate_from_per_s;
        let mut switching = [[0.0; 3]; 3];
        for (from, to, k) in self.switching_rates() {
            switching[from.index()][to.index()] = rate(k);
        }
        Motility {
            initial_stationary_fraction: an.initial_stationary_fraction,
            docking_rate: rate(an.docking_rate_per_s),
            undocking_rate: rate(an.undocking_rate_per_s),
            switching,
            pause_speed: units::velocity_from_um_per_s(mo.pause_velocity_um_per_s),
        }
    }

    /// The six motor switching rates [1/s]: (from, to, rate), grouped by the state they leave.
    fn switching_rates(&self) -> [(MotorState, MotorState, f64); 6] {
        use MotorState::{Anterograde as A, Pause as P, Retrograde as R};
        let mo = &self.motors;
        [
            (A, P, mo.anterograde_to_pause_rate_per_s),
            (A, R, mo.anterograde_to_retrograde_rate_per_s),
            (P, A, mo.pause_to_anterograde_rate_per_s),
            (P, R, mo.pause_to_retrograde_rate_per_s),
            (R, A, mo.retrograde_to_anterograde_rate_per_s),
            (R, P, mo.retrograde_to_pause_rate_per_s),
        ]
    }

    /// The mesh against the bead: a bead must not fit through the membrane between its nodes.
    /// A hard sphere of radius r_m (the WCA σ, where the bead–node energy is φ0) cannot pass a
    /// hole of radius below r_m, so the largest node-free disc of the mesh
    /// ([`AxonSpec::mesh_hole_radius`]) must be smaller than r_m. Softer squeezing through a
    /// mesh that passes is caught during the run (`run.leak_policy`).
    fn check_mesh_resolution(&self, model: &Model, mesh: &MeshCounts) -> Result<(), ConfigError> {
        let axon = &model.axon;
        let r_m = model.force.r_m;
        let hole = axon.mesh_hole_radius();
        if hole < r_m {
            return Ok(());
        }
        let nm = |x: f64| units::length_to_um(x) * 1e3;
        let (dx, q) = (axon.column_spacing(), axon.half_step_chord());
        // What would do: more columns if the chord alone fits (Δx below r_m + √(r_m² − q²)),
        // else more nodes around (q = 2R·sin(π/2n) below r_m).
        let fix = if q < r_m {
            let dx_max = r_m + (r_m * r_m - q * q).sqrt();
            let columns = (axon.length / dx_max).floor() as usize + 2;
            if mesh.columns.given_as_count {
                format!("axon.columns >= {columns} would do")
            } else {
                format!(
                    "axon.column_spacing_nm <= {} would do",
                    sig3_down(nm(axon.length) / (columns - 1) as f64)
                )
            }
        } else {
            let n_min = std::f64::consts::PI / (2.0 * (r_m / (2.0 * axon.max_radius())).asin());
            let n_min = n_min.floor() as usize + 1;
            if mesh.nodes.given_as_count {
                format!("needs axon.nodes_per_column >= {n_min}")
            } else {
                format!(
                    "needs axon.node_spacing_nm <= {}",
                    sig3_down(std::f64::consts::TAU * nm(axon.radius) / n_min as f64)
                )
            }
        };
        err(format!(
            "{}, {}: the membrane has holes of radius {} nm between its nodes ({} columns {} nm \
             apart, {} nodes around, {} nm across), not below the bead radius \
             mitochondria.bead_radius_nm = {} nm, so beads pass through it; {fix}",
            mesh.nodes.key_value,
            mesh.columns.key_value,
            sig3(nm(hole)),
            axon.columns,
            sig3(nm(dx)),
            axon.nodes_per_column,
            sig3(nm(q)),
            fmt_float(self.mitochondria.bead_radius_nm),
        ))
    }

    /// The free propulsion step v·dt against the WCA layer: a bead must not cross the layer
    /// between the cutoff 2^(1/6)·r_m and σ = r_m, where the wall's repulsion rises from 0 to
    /// φ0, in one step ((2^(1/6) − 1)·r_m ≈ 0.12 r_m, well under the runaway bound
    /// [`RUNAWAY_DISPLACEMENT_IN_R_M`](axonjam_core::sim::RUNAWAY_DISPLACEMENT_IN_R_M)·r_m), or
    /// the wall sees the bead only once it is deep inside.
    fn check_propulsion_step(&self, model: &Model) -> Result<(), ConfigError> {
        let m = &self.mitochondria;
        let r = &self.run;
        let layer = (wca_factor() - 1.0) * model.force.r_m;
        for (key, v, v_um_per_s) in [
            (
                "mitochondria.anterograde_velocity_um_per_s",
                model.force.v_a,
                m.anterograde_velocity_um_per_s,
            ),
            (
                "mitochondria.retrograde_velocity_um_per_s",
                model.force.v_r,
                m.retrograde_velocity_um_per_s,
            ),
        ] {
            let step = v * model.run.dt;
            if step >= layer {
                let nm = |x: f64| units::length_to_um(x) * 1e3;
                return err(format!(
                    "{key} = {}: the propulsion step v·dt = {} nm per step of run.dt_s = {} s \
                     must be below the width of the membrane's WCA layer (2^(1/6) - 1)·r_m = {} \
                     nm (mitochondria.bead_radius_nm = {} nm); lower the velocity below {} µm/s \
                     or run.dt_s below {} s",
                    fmt_float(v_um_per_s),
                    sig3(nm(step)),
                    fmt_float(r.dt_s),
                    sig3(nm(layer)),
                    fmt_float(m.bead_radius_nm),
                    sig3(v_um_per_s * layer / step),
                    sig3(r.dt_s * layer / step),
                ));
            }
        }
        Ok(())
    }

    /// Checks that need the converted model or the time step: the mesh against the bead, bead
    /// counts, the stability bound, the propulsion step, event probabilities and intervals per
    /// step.
    fn check_against_model(&self, model: &Model, mesh: &MeshCounts) -> Result<(), ConfigError> {
        let m = &self.mitochondria;
        let l = &self.lifecycle;
        let p = &self.protocol;
        let r = &self.run;

        if model.axon.contact == MembraneContact::Faces && !model.axon.deformable {
            return err(
                "membrane.contact = \"faces\": needs axon.deformable = true (a fixed axon keeps \
                 only the nodes of its mesh; \"nodes\" is allowed)"
                    .to_string(),
            );
        }
        // The faces of a mesh leave no hole between its nodes.
        if model.axon.contact == MembraneContact::Nodes {
            self.check_mesh_resolution(model, mesh)?;
        }

        const MAX_BEADS: usize = 10_000_000;
        let n_beads = model.protocol.target_beads(&model.force, &model.axon);
        let n_mito = model
            .protocol
            .target_mitochondria(&model.force, &model.axon);
        if n_beads > MAX_BEADS {
            return err(format!(
                "mitochondria.density_fraction = {}: gives N = {n_beads} beads, more than \
                 {MAX_BEADS} (check mitochondria.bead_radius_nm and the axon size)",
                fmt_float(m.density_fraction)
            ));
        }
        if n_mito < 1 {
            return err(format!(
                "mitochondria.density_fraction = {}: gives N = {n_beads} beads, \
                 N_mito = round(N / N_chain) = 0 mitochondria; need at least 1",
                fmt_float(m.density_fraction)
            ));
        }

        if model.protocol.initial == InitialState::Filled {
            let slots = fill_slots(&model.protocol, &model.force, &model.axon).len();
            if n_mito > slots {
                let per_unit = n_beads as f64 / m.density_fraction;
                return err(format!(
                    "protocol.initial = \"filled\": N_mito = {n_mito} chains of {} beads \
                     (mitochondria.density_fraction = {}) do not fit without overlap; this axon \
                     holds {slots} chains within {} nm of the axis (the injection disc, within \
                     the narrowest radius less the WCA cutoff), so \
                     mitochondria.density_fraction <= {} (or \
                     protocol.initial = \"empty\")",
                    m.beads_per_mitochondrion,
                    fmt_float(m.density_fraction),
                    sig3(
                        units::length_to_um(fill_radius(
                            &model.protocol,
                            &model.force,
                            &model.axon
                        )) * 1e3
                    ),
                    sig3_down((slots * m.beads_per_mitochondrion) as f64 / per_unit),
                ));
            }
        }

        // Stability of explicit Euler.
        let (bound, term) = model.max_stable_dt();
        let bound_s = units::time_to_s(bound);
        if r.dt_s.partial_cmp(&bound_s) != Some(std::cmp::Ordering::Less) {
            return err(format!(
                "run.dt_s = {}: must be below the explicit-Euler stability bound {} s set by {}",
                fmt_float(r.dt_s),
                fmt_sig(bound_s),
                term
            ));
        }
        self.check_propulsion_step(model)?;
        let (bound, term) = model.max_stable_membrane_step();
        let k = model.run.membrane_interval;
        if (k as f64 * model.run.dt).partial_cmp(&bound) != Some(std::cmp::Ordering::Less) {
            return err(format!(
                "run.membrane_interval_steps = {k}: the membrane step k·dt = {} s must be below \
                 its explicit-Euler stability bound {} s set by {} (at most {} steps with \
                 run.dt_s = {})",
                fmt_sig(k as f64 * r.dt_s),
                fmt_sig(units::time_to_s(bound)),
                term,
                ((bound / model.run.dt).ceil() as u64)
                    .saturating_sub(1)
                    .max(1),
                fmt_float(r.dt_s),
            ));
        }

        let an = &self.anchoring;
        if an.initial_stationary_fraction > 0.0 && model.protocol.initial != InitialState::Filled {
            return err(format!(
                "anchoring.initial_stationary_fraction = {}: needs protocol.initial = \"filled\" \
                 (an empty axon has no mitochondrion at t = 0; anchoring.docking_rate_per_s docks \
                 moving ones)",
                fmt_float(an.initial_stationary_fraction)
            ));
        }
        // Event probabilities per step.
        for (key, rate) in [
            ("lifecycle.fission_rate_per_s", l.fission_rate_per_s),
            ("lifecycle.fusion_rate_per_s", l.fusion_rate_per_s),
            ("anchoring.docking_rate_per_s", an.docking_rate_per_s),
            ("anchoring.undocking_rate_per_s", an.undocking_rate_per_s),
        ] {
            if rate * r.dt_s > 1.0 {
                return err(format!(
                    "{key} = {}: probability per step k·dt = {} exceeds 1 with run.dt_s = {}; \
                     the maximum allowed rate is 1/dt = {} 1/s",
                    fmt_float(rate),
                    fmt_sig(rate * r.dt_s),
                    fmt_float(r.dt_s),
                    fmt_sig(1.0 / r.dt_s)
                ));
            }
        }
        // Motor switching: the probabilities of leaving a state in one step sum to at most 1.
        let rates = self.switching_rates();
        for from in MotorState::ALL {
            let out: Vec<_> = rates.iter().filter(|(f, _, _)| *f == from).collect();
            let total: f64 = out.iter().map(|(_, _, k)| k).sum();
            if total * r.dt_s > 1.0 {
                let key =
                    |to: MotorState| format!("motors.{}_to_{}_rate_per_s", from.name(), to.name());
                let (a, b) = (out[0], out[1]);
                return err(format!(
                    "{} = {} and {} = {}: the probability of leaving the {} state in one step, \
                     (sum of the rates)·dt = {}, exceeds 1 with run.dt_s = {}; their sum may be \
                     at most 1/dt = {} 1/s",
                    key(a.1),
                    fmt_float(a.2),
                    key(b.1),
                    fmt_float(b.2),
                    from.name(),
                    fmt_sig(total * r.dt_s),
                    fmt_float(r.dt_s),
                    fmt_sig(1.0 / r.dt_s)
                ));
            }
        }

        // Intervals.
        for (key, value) in [
            ("run.sample_interval_s", r.sample_interval_s),
            ("run.frame_interval_s", r.frame_interval_s),
            ("run.membrane_frame_interval_s", r.membrane_frame_interval_s),
            ("run.checkpoint_interval_s", r.checkpoint_interval_s),
        ] {
            if value < r.dt_s {
                return err(format!(
                    "{key} = {}: must be at least run.dt_s = {} s",
                    fmt_float(value),
                    fmt_float(r.dt_s)
                ));
            }
            // The run writes every k-th step: the interval must be k·dt, or the file would
            // record one interval and sample another.
            let k = value / r.dt_s;
            if (k - k.round()).abs() > 1e-9 * k {
                let lo = k.floor().max(1.0) * r.dt_s;
                let hi = k.ceil() * r.dt_s;
                return err(format!(
                    "{key} = {}: must be a whole multiple of run.dt_s = {} s (it is {} steps; \
                     the nearest are {} s and {} s)",
                    fmt_float(value),
                    fmt_float(r.dt_s),
                    fmt_sig(k),
                    fmt_sig(lo),
                    fmt_sig(hi)
                ));
            }
        }
        if let (Some(s), Some(k)) = (
            p.injection_interval_s_per_bead,
            p.injection_interval_steps_per_bead,
        ) {
            return err(format!(
                "protocol.injection_interval_s_per_bead = {}: \
                 protocol.injection_interval_steps_per_bead = {k} is also given; set the \
                 injection interval by one of them only",
                fmt_float(s)
            ));
        }
        if let Some(s) = p.injection_interval_s_per_bead {
            let event_interval = s * m.beads_per_mitochondrion as f64;
            if event_interval < r.dt_s {
                return err(format!(
                    "protocol.injection_interval_s_per_bead = {}: the interval between \
                     injections ({} × N_chain = {} s) must be at least run.dt_s = {} s",
                    fmt_float(s),
                    fmt_float(s),
                    fmt_sig(event_interval),
                    fmt_float(r.dt_s)
                ));
            }
        }
        let steps = r.t_max_s / r.dt_s;
        if steps > 1e12 {
            return err(format!(
                "run.t_max_s = {}: {} steps of run.dt_s = {} s, more than 1e12",
                fmt_float(r.t_max_s),
                fmt_sig(steps),
                fmt_float(r.dt_s)
            ));
        }
        Ok(())
    }
}
