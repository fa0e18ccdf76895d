//! The results schema: one row type per results file, shared by the writers (the run writer,
//! the sweep aggregation) and the readers (the plots, the claims report, the CLI).
//!
//! ```text
//! run directory   timeseries.csv            TimeseriesRow, one per sample
//!                 summary.json              Summary (its `tracks` field: TrackSummary)
//!                 tracks.csv                TrackRow, one per mitochondrion per frame
//!                 lineage.csv               LineageRow, one per fission, fusion or exit split
//!                 summary.json              Summary (steady traffic: its `steady` object,
//!                                           SteadySummary)
//!                 density_profile.csv       DensityRow, one per bin (steady traffic)
//!                 jams.csv                  JamRow, one per jam (steady traffic)
//! sweep directory conditions.csv            PointRow<RunConditions>, one per complete run
//!                 conditions_summary.csv    PointRow<PointConditions>, one per point
//!                 aggregate/pPPP.csv        EnsembleRow, one per sample time of the point
//!                 sweep_summary.json        SweepSummary
//! ```
//!
//! Fixed columns are the field names of the row types ([`field_names`]); the dynamic ones are
//! named by one function each: the sweep axes are the varied config keys ([`axis`] names the
//! ones the figures and claims know), and the mean and std columns of a statistic or a time
//! series column are [`mean_column`] and [`std_column`]. Every CSV file is read with [`Table`].
//!
//! Cells: floats in the time series with six decimals; floats elsewhere in their shortest
//! round-trip form ([`fmt_f64`]: `0.3`, `30.0`, `1e-19`); an empty cell is a missing value.

use crate::run_dir::{read_json, write_atomic};
use axonjam_core::sim::Sample;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::io;
use std::path::Path;

/// `config.toml` of a run directory: the resolved configuration.
pub const CONFIG_FILE: &str = "config.toml";
/// `timeseries.csv` of a run directory.
pub const TIMESERIES_FILE: &str = "timeseries.csv";
/// `summary.json` of a run directory (written last: its presence marks a complete run).
pub const SUMMARY_FILE: &str = "summary.json";
/// `tracks.csv` of a run directory: every mitochondrion at every trajectory frame.
pub const TRACKS_FILE: &str = "tracks.csv";
/// `lineage.csv` of a run directory: the identity changes (fission, fusion, exit splits).
pub const LINEAGE_FILE: &str = "lineage.csv";
/// `density_profile.csv` of a steady run's directory.
pub const DENSITY_PROFILE_FILE: &str = "density_profile.csv";
/// `jams.csv` of a steady run's directory.
pub const JAMS_FILE: &str = "jams.csv";
/// `conditions.csv` of a sweep directory.
pub const CONDITIONS_FILE: &str = "conditions.csv";
/// `conditions_summary.csv` of a sweep directory.
pub const CONDITIONS_SUMMARY_FILE: &str = "conditions_summary.csv";
/// `sweep_summary.json` of a sweep directory.
pub const SWEEP_SUMMARY_FILE: &str = "sweep_summary.json";

/// The sweep axes (dotted config keys) that the figures and the claims report look for.
pub mod axis {
    /// Density φ/φmax.
    pub const DENSITY: &str = "mitochondria.density_fraction";
    /// Beads per mitochondrion N_chain.
    pub const CHAIN: &str = "mitochondria.beads_per_mitochondrion";
    /// Chain bending rigidity k_b,mito [N·m²].
    pub const STIFFNESS: &str = "mitochondria.bending_rigidity_n_m2";
    /// Fission rate [1/s].
    pub const FISSION: &str = "lifecycle.fission_rate_per_s";
    /// Fusion rate [1/s].
    pub const FUSION: &str = "lifecycle.fusion_rate_per_s";
    /// When injection stops ("generated" or "present").
    pub const STOP_GENERATION: &str = "protocol.stop_generation";
    /// The exit rule ("any" or "far").
    pub const EXIT: &str = "protocol.exit";
    /// Injection spacing [s per bead].
    pub const INJECTION_SPACING: &str = "protocol.injection_interval_s_per_bead";
    /// Amplitude a of a pearled axon (`axon.shape = "pearled"`), a fraction of R0.
    pub const PEARL_AMPLITUDE: &str = "axon.pearl_amplitude";
    /// Radius of the injection disc (nm) (absent: the default).
    pub const INJECTION_DISC: &str = "protocol.injection_disc_radius_nm";
    /// Steady traffic: the entry rates of mitochondria at each end [1/s].
    pub const ANTERO_RATE: &str = "protocol.anterograde_rate_per_s";
    pub const RETRO_RATE: &str = "protocol.retrograde_rate_per_s";
    /// Stationary mitochondria: the fraction docked at t = 0 (filled start).
    pub const STATIONARY_FRACTION: &str = "anchoring.initial_stationary_fraction";
    /// Motor switching: the rates of a run pausing, per direction [1/s].
    pub const PAUSE_RATE_ANTERO: &str = "motors.anterograde_to_pause_rate_per_s";
    pub const PAUSE_RATE_RETRO: &str = "motors.retrograde_to_pause_rate_per_s";
    /// The membrane constants of Table 1 (deformable axon), in the order of the config.
    pub const MEMBRANE_CONSTANTS: [&str; 5] = [
        "membrane.bending_rigidity_j",
        "membrane.area_modulus_j",
        "membrane.spectrin_n_per_m",
        "membrane.actin_n_per_m",
        "membrane.drag_kg_per_s",
    ];
}

/// The name of a column of a row type, checked against the type's fields at compile time:
/// `column!(TimeseriesRow, n_beads)` is `"n_beads"`.
#[macro_export]
macro_rules! column {
    ($row:ty, $field:ident) => {{
        #[allow(dead_code)]
        fn field_exists(row: &$row) {
            let _ = &row.$field;
        }
        stringify!($field)
    }};
}

/// The field names of a row type, in declaration order: its fixed columns.
pub fn field_names<T: DeserializeOwned>() -> &'static [&'static str] {
    serde_aux::serde_introspection::serde_introspect::<T>()
}

fn owned(names: &[&str]) -> Vec<String> {
    names.iter().map(|s| s.to_string()).collect()
}

/// The mean column of a statistic or a time series column: `<name>_mean`.
pub fn mean_column(name: &str) -> String {
    format!("{name}_mean")
}

/// The sample-std column of a statistic or a time series column: `<name>_std`.
pub fn std_column(name: &str) -> String {
    format!("{name}_std")
}

/// A float, shortest round-trip form (`0.3`, `30.0`, `1e-19`; `nan`, `inf`, `-inf`).
pub fn fmt_f64(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        format!("{x:?}")
    }
}

/// Serde helpers for cells.
mod cell {
    use super::*;

    /// A float with six decimals (the time series).
    pub fn fixed6<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&format!("{x:.6}"))
    }

    /// An optional float with six decimals, empty if missing (a mean over no beads); read as
    /// missing if the cell is empty or not a number.
    pub mod opt_fixed6 {
        use super::*;

        pub fn serialize<S: Serializer>(x: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
            match x {
                Some(x) => s.serialize_str(&format!("{x:.6}")),
                None => s.serialize_none(),
            }
        }

        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
            csv::invalid_option(d)
        }
    }

    /// A float in shortest form.
    pub fn shortest<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&fmt_f64(*x))
    }

    /// An optional float in shortest form, empty if missing; read as missing if the cell is
    /// empty or not a number.
    pub mod opt_f64 {
        use super::*;

        pub fn serialize<S: Serializer>(x: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
            match x {
                Some(x) => s.serialize_str(&fmt_f64(*x)),
                None => s.serialize_none(),
            }
        }

        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
            csv::invalid_option(d)
        }
    }

    /// A JSON float that may be null (serde_json writes a non-finite float as null): NaN.
    pub fn null_as_nan<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }

    /// A float key missing from a JSON file: NaN (an empty cell), not 0.
    pub fn missing_nan() -> f64 {
        f64::NAN
    }
}

// ---------------------------------------------------------------------------------------------
// Reading and writing CSV
// ---------------------------------------------------------------------------------------------

fn invalid(path: &Path, e: impl std::fmt::Display) -> io::Error {
    io::Error::new(
        io::ErrorKind::InvalidData,
        format!("{}: {e}", path.display()),
    )
}

/// A CSV file as read (the csv crate): its header and its records of text cells. Every results
/// file is read through this.
#[derive(Clone, Debug, Default)]
pub struct Table {
    pub header: csv::StringRecord,
    pub rows: Vec<csv::StringRecord>,
}

impl Table {
    /// Reads `path`; errors name the file.
    pub fn read(path: &Path) -> io::Result<Table> {
        let mut r = csv::Reader::from_path(path).map_err(|e| invalid(path, e))?;
        let header = r.headers().map_err(|e| invalid(path, e))?.clone();
        let rows = r
            .records()
            .collect::<Result<_, _>>()
            .map_err(|e| invalid(path, e))?;
        Ok(Table { header, rows })
    }

    /// The header as owned strings.
    pub fn columns(&self) -> Vec<String> {
        self.header.iter().map(str::to_string).collect()
    }

    /// The index of column `name`.
    pub fn col(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// A cell as text (`None` if the column or the cell is absent).
    pub fn cell(&self, row: usize, name: &str) -> Option<&str> {
        self.rows.get(row)?.get(self.col(name)?)
    }

    /// A cell as a number (`None` if absent, empty or not a number).
    pub fn num(&self, row: usize, name: &str) -> Option<f64> {
        self.cell(row, name)?.trim().parse().ok()
    }

    /// The whole column `name` as numbers.
    pub fn column(&self, name: &str) -> Option<Vec<Option<f64>>> {
        let c = self.col(name)?;
        Some(
            self.rows
                .iter()
                .map(|r| r.get(c).and_then(|s| s.trim().parse().ok()))
                .collect(),
        )
    }

    /// Every cell as a number (`None` where a cell is not one).
    pub fn numbers(&self) -> Vec<Vec<Option<f64>>> {
        self.rows
            .iter()
            .map(|r| r.iter().map(|c| c.trim().parse().ok()).collect())
            .collect()
    }

    /// Row `row` as a row type, its fields taken by column name (other columns ignored).
    pub fn record<R: DeserializeOwned>(&self, row: usize) -> Result<R, csv::Error> {
        self.rows[row].deserialize(Some(&self.header))
    }
}

/// Writes a CSV file atomically: `header`, then one record per row (see [`write_atomic`]).
pub fn write_csv<R: Serialize>(path: &Path, header: &[String], rows: &[R]) -> io::Result<()> {
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(Vec::new());
    w.write_record(header).map_err(|e| invalid(path, e))?;
    for row in rows {
        w.serialize(row).map_err(|e| invalid(path, e))?;
    }
    let bytes = w.into_inner().map_err(|e| invalid(path, e))?;
    write_atomic(path, &bytes)
}

// ---------------------------------------------------------------------------------------------
// A run: timeseries.csv and summary.json
// ---------------------------------------------------------------------------------------------

/// One row of `timeseries.csv`: docs/design.md's columns, then per-direction speeds, exits and leaks.
/// Speeds in units of v0; counts cumulative. The [`PER_BEAD_COLUMNS`] are empty cells where they
/// would be a mean over no beads (an empty axon; for the per-direction speeds, no bead of that
/// direction), never 0.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TimeseriesRow {
    #[serde(serialize_with = "cell::fixed6")]
    pub t_s: f64,
    pub n_beads: usize,
    pub n_mitochondria: usize,
    #[serde(with = "cell::opt_fixed6")]
    pub mean_abs_vx: Option<f64>,
    #[serde(with = "cell::opt_fixed6")]
    pub mean_speed: Option<f64>,
    #[serde(with = "cell::opt_fixed6")]
    pub nematic_order: Option<f64>,
    #[serde(with = "cell::opt_fixed6")]
    pub shape_factor: Option<f64>,
    #[serde(with = "cell::opt_fixed6")]
    pub mean_chain_length: Option<f64>,
    pub fissions: u64,
    pub fusions: u64,
    pub exits_far: u64,
    pub exits_back: u64,
    #[serde(serialize_with = "cell::fixed6")]
    pub max_dilation: f64,
    #[serde(with = "cell::opt_fixed6")]
    pub mean_abs_vx_antero: Option<f64>,
    #[serde(with = "cell::opt_fixed6")]
    pub mean_abs_vx_retro: Option<f64>,
    pub exits_far_antero: u64,
    pub exits_far_retro: u64,
    pub exits_back_antero: u64,
    pub exits_back_retro: u64,
    pub leaked_beads: usize,
}

impl TimeseriesRow {
    /// The columns of `timeseries.csv`.
    pub fn columns() -> Vec<String> {
        owned(field_names::<TimeseriesRow>())
    }

    /// The row of a sample.
    pub fn of(s: &Sample) -> TimeseriesRow {
        let e = s.exits;
        let beads = |x: f64| (s.n_beads > 0).then_some(x);
        TimeseriesRow {
            t_s: s.t,
            n_beads: s.n_beads,
            n_mitochondria: s.n_mitochondria,
            mean_abs_vx: s.speeds.mean_abs_vx,
            mean_speed: s.speeds.mean_speed,
            nematic_order: beads(s.nematic_order),
            shape_factor: beads(s.shape_factor),
            mean_chain_length: beads(s.mean_chain_length),
            fissions: s.fissions,
            fusions: s.fusions,
            exits_far: e.far(),
            exits_back: e.back(),
            max_dilation: s.max_dilation,
            mean_abs_vx_antero: s.speeds.mean_abs_vx_antero,
            mean_abs_vx_retro: s.speeds.mean_abs_vx_retro,
            exits_far_antero: e.far_antero,
            exits_far_retro: e.far_retro,
            exits_back_antero: e.back_antero,
            exits_back_retro: e.back_retro,
            leaked_beads: s.leaked_beads,
        }
    }
}

/// One row of `tracks.csv`: one mitochondrion (chain) at one trajectory frame. `x_um` is the
/// mean x of its beads, from 0 (the anterograde entrance, the soma side) to the axon length;
/// `v_x_um_per_s` the mean x velocity of its beads over the last step; `state` is `paused`
/// when |v_x| ≤ `tracks.pause_speed_um_per_s`, else `moving` (the kymograph's reading);
/// `motion` is what its motors do (`run`, `pause` or `docked`, docs/biology.md; always `run` in
/// the paper's model).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrackRow {
    #[serde(serialize_with = "cell::fixed6")]
    pub t_s: f64,
    /// The chain id (unique over the run; fission and fusion start new ids, `lineage.csv`).
    pub id: u64,
    /// `anterograde` or `retrograde`.
    pub direction: String,
    pub beads: usize,
    #[serde(serialize_with = "cell::fixed6")]
    pub x_um: f64,
    #[serde(serialize_with = "cell::fixed6")]
    pub v_x_um_per_s: f64,
    /// `moving` or `paused`.
    pub state: String,
    /// `run`, `pause` or `docked` ([`axonjam_core::state::Motion::name`]).
    #[serde(default = "running")]
    pub motion: String,
}

fn running() -> String {
    axonjam_core::state::Motion::Running.name().to_string()
}

/// The `state` of a moving mitochondrion in `tracks.csv`.
pub const MOVING: &str = "moving";
/// The `state` of a paused mitochondrion in `tracks.csv`.
pub const PAUSED: &str = "paused";

impl TrackRow {
    /// The columns of `tracks.csv`.
    pub fn columns() -> Vec<String> {
        owned(field_names::<TrackRow>())
    }

    /// The rows of every chain of `sim` now, in chain order.
    pub fn of(sim: &axonjam_core::sim::Simulation) -> Vec<TrackRow> {
        let um = axonjam_core::units::length_to_um;
        let t = axonjam_core::units::time_to_s(sim.time);
        let pause = sim.model.run.pause_speed_um_per_s;
        let m = &sim.mito;
        m.chains
            .iter()
            .map(|c| {
                let n = c.beads.len().max(1) as f64;
                let x = c.beads.iter().map(|&b| m.pos[b as usize].x).sum::<f64>() / n;
                let vx = c
                    .beads
                    .iter()
                    .map(|&b| sim.velocity.get(b as usize).map_or(0.0, |v| v.x))
                    .sum::<f64>()
                    / n;
                // reduced velocity (500 nm per 1 s) in µm/s
                let v = um(vx);
                TrackRow {
                    t_s: t,
                    id: c.id,
                    direction: match c.direction {
                        axonjam_core::state::Direction::Anterograde => "anterograde",
                        axonjam_core::state::Direction::Retrograde => "retrograde",
                    }
                    .to_string(),
                    beads: c.beads.len(),
                    x_um: um(x),
                    v_x_um_per_s: v,
                    state: if v.abs() <= pause { PAUSED } else { MOVING }.to_string(),
                    motion: c.motion.name().to_string(),
                }
            })
            .collect()
    }
}

/// One row of `lineage.csv`: an identity change between the previous trajectory frame and the
/// frame at `t_s` (the first frame at which the children can appear in `tracks.csv`). Ids are
/// `;`-separated: fission one parent and two children (front, rear), fusion two parents and
/// one child, exit split one parent and its pieces.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LineageRow {
    #[serde(serialize_with = "cell::fixed6")]
    pub t_s: f64,
    /// `fission`, `fusion` or `exit_split`.
    pub event: String,
    pub parents: String,
    pub children: String,
}

impl LineageRow {
    /// The columns of `lineage.csv`.
    pub fn columns() -> Vec<String> {
        owned(field_names::<LineageRow>())
    }

    /// The row of an event recorded before the frame at `t_s`.
    pub fn of(t_s: f64, e: &axonjam_core::state::LineageEvent) -> LineageRow {
        let ids = |v: &[u64]| {
            v.iter()
                .map(|i| i.to_string())
                .collect::<Vec<_>>()
                .join(";")
        };
        LineageRow {
            t_s,
            event: e.kind.name().to_string(),
            parents: ids(&e.parents),
            children: ids(&e.children),
        }
    }

    /// The ids of a `parents` or `children` cell.
    pub fn ids(cell: &str) -> Result<Vec<u64>, String> {
        cell.split(';')
            .filter(|s| !s.is_empty())
            .map(|s| s.parse().map_err(|_| format!("bad id {s:?}")))
            .collect()
    }
}

/// The kymograph metrics of a run (`summary.json` field `tracks`), over every track of
/// `tracks.csv` (docs/traffic.md "Kymographs and tracks" defines each). Means over no value
/// are NaN (null in the file).
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
#[serde(default)]
pub struct TrackSummary {
    /// The pause threshold used (`tracks.pause_speed_um_per_s`).
    #[serde(deserialize_with = "cell::null_as_nan", default = "cell::missing_nan")]
    pub pause_speed_um_per_s: f64,
    /// Tracks (chain ids) with at least two frames.
    pub tracks: usize,
    /// Time moving over time observed, summed over every track.
    #[serde(deserialize_with = "cell::null_as_nan", default = "cell::missing_nan")]
    pub fraction_moving: f64,
    #[serde(deserialize_with = "cell::null_as_nan", default = "cell::missing_nan")]
    pub mean_net_displacement_um: f64,
    #[serde(deserialize_with = "cell::null_as_nan", default = "cell::missing_nan")]
    pub mean_total_displacement_um: f64,
    pub runs: usize,
    #[serde(deserialize_with = "cell::null_as_nan", default = "cell::missing_nan")]
    pub mean_run_length_um: f64,
    #[serde(deserialize_with = "cell::null_as_nan", default = "cell::missing_nan")]
    pub mean_run_speed_um_per_s: f64,
    pub pauses: usize,
    #[serde(deserialize_with = "cell::null_as_nan", default = "cell::missing_nan")]
    pub mean_pause_s: f64,
    pub reversals: usize,
}

/// Columns of `timeseries.csv` that are averages over the beads present: undefined, an empty
/// cell, when the axon is empty (`n_beads` = 0, e.g. the last sample of a run that ended
/// because every bead left). The ensemble mean (`aggregate/pPPP.csv`) leaves such samples out
/// (also those of files from older versions, which wrote zeros there).
pub const PER_BEAD_COLUMNS: [&str; 7] = [
    column!(TimeseriesRow, mean_abs_vx),
    column!(TimeseriesRow, mean_speed),
    column!(TimeseriesRow, nematic_order),
    column!(TimeseriesRow, shape_factor),
    column!(TimeseriesRow, mean_chain_length),
    column!(TimeseriesRow, mean_abs_vx_antero),
    column!(TimeseriesRow, mean_abs_vx_retro),
];

/// `summary.json`. A float key that is null or missing from a file (one written by an older
/// version) reads as NaN, an empty cell in the aggregates; other missing keys read as 0 or empty.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
#[serde(default)]
pub struct Summary {
    /// First time after the minimum of ⟨|v_x|⟩ at which ⟨|v_x|⟩ ≥ 0.95 v0; null if the run
    /// never jammed or never recovered.
    pub relief_time_s: Option<f64>,
    /// Whether ⟨|v_x|⟩ fell below 0.95 v0 at a sample after t = 0 with beads
    /// (`axonjam_core::observe::jammed`). Null in files of older versions.
    pub jammed: Option<bool>,
    #[serde(deserialize_with = "cell::null_as_nan", default = "cell::missing_nan")]
    pub min_nematic_order: f64,
    #[serde(deserialize_with = "cell::null_as_nan", default = "cell::missing_nan")]
    pub t_min_nematic_order_s: f64,
    #[serde(deserialize_with = "cell::null_as_nan", default = "cell::missing_nan")]
    pub shape_factor_at_min_nematic: f64,
    /// Max over samples of the max radial dilation (0 for a fixed axon).
    #[serde(deserialize_with = "cell::null_as_nan", default = "cell::missing_nan")]
    pub max_dilation: f64,
    pub steps: u64,
    #[serde(deserialize_with = "cell::null_as_nan", default = "cell::missing_nan")]
    pub wall_s: f64,
    // ---- beyond docs/design.md's keys ----
    pub seed: u64,
    #[serde(deserialize_with = "cell::null_as_nan", default = "cell::missing_nan")]
    pub t_end_s: f64,
    /// "all_beads_left" or "t_max".
    pub ended_by: String,
    #[serde(deserialize_with = "cell::null_as_nan", default = "cell::missing_nan")]
    pub min_mean_abs_vx: f64,
    #[serde(deserialize_with = "cell::null_as_nan", default = "cell::missing_nan")]
    pub t_min_mean_abs_vx_s: f64,
    pub generated_mitochondria: usize,
    pub generated_beads: usize,
    pub exits_far_antero: u64,
    pub exits_far_retro: u64,
    pub exits_back_antero: u64,
    pub exits_back_retro: u64,
    /// Exit rule "far" only: times a bead was stopped at its own entrance.
    pub wall_contacts: u64,
    pub beads_remaining: usize,
    pub fissions: u64,
    pub fusions: u64,
    pub mixed_fusions: u64,
    /// The largest number of beads outside the membrane at one sample.
    pub max_leaked_beads: usize,
    /// The first sample time with a bead outside the membrane; null if none.
    pub first_leak_t_s: Option<f64>,
    pub samples: usize,
    pub frames: u64,
    /// Steps that ran away at dt and were redone in sub-steps (docs/design.md "Motion").
    #[serde(default)]
    pub retried_steps: u64,
    /// Sub-steps integrated by the retried steps.
    #[serde(default)]
    pub substeps: u64,
    /// The finest division a retried step needed: dt/2^k (0: none was retried).
    #[serde(default)]
    pub max_substep_halvings: u32,
    /// Cleared-entrance rule (`protocol.cleared_entrance`): chains that waited at least one
    /// step for their place (0 without the rule).
    #[serde(default)]
    pub injection_waits: u64,
    /// Cleared-entrance rule: the time waited, summed over the waiting chains, in seconds.
    #[serde(default)]
    pub injection_wait_s: f64,
    /// Mitochondria that docked after t = 0, and that undocked (`[anchoring]`).
    #[serde(default)]
    pub dockings: u64,
    #[serde(default)]
    pub undockings: u64,
    /// Motor switches between runs and pauses and reversals (`[motors]`).
    #[serde(default)]
    pub motor_switches: u64,
    /// Docked mitochondria at the end of the run.
    #[serde(default)]
    pub docked_at_end: usize,
    /// The kymograph metrics of `tracks.csv` (all zero / NaN for a run that wrote none).
    #[serde(default)]
    pub tracks: TrackSummary,
    /// Steady traffic (`protocol.mode = "steady"`) only: fluxes, densities and jams after the
    /// warm-up.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steady: Option<SteadySummary>,
}

/// The `steady` object of `summary.json` (docs/traffic.md "Steady traffic"): everything over
/// the statistics window, from `statistics_from_s` to the end of the run. Counts are beads
/// unless named mitochondria; rates are per second; densities beads per µm, time-averaged over
/// the samples (`run.sample_interval_s`) of the window.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
#[serde(default)]
pub struct SteadySummary {
    pub statistics_from_s: f64,
    pub statistics_s: f64,
    /// Poisson arrivals at each end, the mitochondria that went in, and those refused at a
    /// blocked entrance.
    pub arrivals_antero: u64,
    pub arrivals_retro: u64,
    pub entered_antero: u64,
    pub entered_retro: u64,
    pub refused_antero: u64,
    pub refused_retro: u64,
    /// Beads entering at each end per second (anterograde at x = 0, retrograde at x = L).
    pub inflow_antero_per_s: f64,
    pub inflow_retro_per_s: f64,
    /// Beads leaving through the far end per second (anterograde at x = L, retrograde at 0).
    pub outflow_antero_per_s: f64,
    pub outflow_retro_per_s: f64,
    /// Beads leaving back through their own entrance per second.
    pub backflow_antero_per_s: f64,
    pub backflow_retro_per_s: f64,
    /// Crossings of the middle cross-section x = L/2 per direction of the bead: forward (its
    /// own way) and backward.
    pub middle_antero_forward: u64,
    pub middle_antero_backward: u64,
    pub middle_retro_forward: u64,
    pub middle_retro_backward: u64,
    /// Net flux through x = L/2 in each bead's own direction (forward − backward) per second.
    pub flux_middle_antero_per_s: f64,
    pub flux_middle_retro_per_s: f64,
    /// Mean density over the whole axon and over its central half (L/4 ≤ x < 3L/4).
    pub density_antero_per_um: f64,
    pub density_retro_per_um: f64,
    pub central_density_antero_per_um: f64,
    pub central_density_retro_per_um: f64,
    /// Jams (jams.csv) per second of the window, their number, how many were still present at
    /// the end (censored), their lifetimes, and the fraction of the window with a jam present.
    pub jam_count: u64,
    pub jams_censored: u64,
    pub jam_rate_per_s: f64,
    pub jam_mean_lifetime_s: Option<f64>,
    pub jam_median_lifetime_s: Option<f64>,
    pub jam_max_lifetime_s: Option<f64>,
    pub jam_mean_beads: Option<f64>,
    pub jam_time_fraction: f64,
}

/// One bin of `density_profile.csv`: its range along x, the time-averaged beads per µm in it
/// (both directions, then each).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DensityRow {
    #[serde(serialize_with = "cell::shortest")]
    pub x_start_um: f64,
    #[serde(serialize_with = "cell::shortest")]
    pub x_end_um: f64,
    #[serde(serialize_with = "cell::fixed6")]
    pub density_per_um: f64,
    #[serde(serialize_with = "cell::fixed6")]
    pub density_antero_per_um: f64,
    #[serde(serialize_with = "cell::fixed6")]
    pub density_retro_per_um: f64,
}

impl DensityRow {
    pub fn columns() -> Vec<String> {
        owned(field_names::<DensityRow>())
    }
}

/// One jam of `jams.csv` (docs/traffic.md "Steady traffic"): a cluster of slow beads followed
/// over the samples from `start_s` (first present) to `end_s` (first gone, or the end of the run
/// when `censored` = 1); its length is the extent of its beads along x.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct JamRow {
    pub id: u64,
    #[serde(serialize_with = "cell::fixed6")]
    pub start_s: f64,
    #[serde(serialize_with = "cell::fixed6")]
    pub end_s: f64,
    #[serde(serialize_with = "cell::fixed6")]
    pub lifetime_s: f64,
    pub censored: u8,
    pub samples: u64,
    pub peak_beads: usize,
    pub peak_mitochondria: usize,
    #[serde(serialize_with = "cell::fixed6")]
    pub mean_beads: f64,
    #[serde(serialize_with = "cell::fixed6")]
    pub mean_length_um: f64,
    #[serde(serialize_with = "cell::fixed6")]
    pub max_length_um: f64,
    #[serde(serialize_with = "cell::fixed6")]
    pub position_um: f64,
}

impl JamRow {
    pub fn columns() -> Vec<String> {
        owned(field_names::<JamRow>())
    }
}

impl Summary {
    /// Reads `summary.json` of a run directory.
    pub fn read(run_dir: &Path) -> io::Result<Summary> {
        read_json(&run_dir.join(SUMMARY_FILE))
    }

    /// Writes `summary.json` of a run directory atomically.
    pub fn write(&self, run_dir: &Path) -> io::Result<()> {
        let text = serde_json::to_string_pretty(self).map_err(io::Error::other)?;
        write_atomic(&run_dir.join(SUMMARY_FILE), text.as_bytes())
    }
}

// ---------------------------------------------------------------------------------------------
// A sweep: conditions.csv, conditions_summary.csv, aggregate/pPPP.csv, sweep_summary.json
// ---------------------------------------------------------------------------------------------

/// The column of the point index, first in `conditions.csv` and `conditions_summary.csv`.
pub const POINT_COLUMN: &str = "point";

/// A row of `conditions.csv` (`R` = [`RunConditions`]) or `conditions_summary.csv`
/// ([`PointConditions`]): `point`, one cell per sweep axis, then the fixed columns of `R`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PointRow<R> {
    pub point: usize,
    /// The axis cells: numbers in shortest form, strings without quotes, empty if the point's
    /// configuration has no such key.
    pub axes: Vec<String>,
    pub row: R,
}

/// A `conditions.csv` or `conditions_summary.csv` file, read.
#[derive(Clone, Debug, PartialEq)]
pub struct PointTable<R> {
    /// The axis columns (the varied keys), in file order.
    pub axes: Vec<String>,
    pub rows: Vec<PointRow<R>>,
}

/// The header of a file of [`PointRow`]s: `point`, the axes, the fixed columns.
pub fn point_header(axes: &[String], fixed: &[String]) -> Vec<String> {
    let mut h = vec![POINT_COLUMN.to_string()];
    h.extend(axes.iter().cloned());
    h.extend(fixed.iter().cloned());
    h
}

/// Reads a file of [`PointRow`]s whose fixed columns are `fixed`: every other column (but
/// `point`) is an axis. `row` reads the fixed part of a row.
fn read_point_table<R>(
    path: &Path,
    fixed: &[String],
    row: impl Fn(&Table, usize) -> Result<R, String>,
) -> io::Result<PointTable<R>> {
    let t = Table::read(path)?;
    let axes: Vec<(usize, String)> = t
        .header
        .iter()
        .enumerate()
        .filter(|(_, h)| *h != POINT_COLUMN && !fixed.iter().any(|f| f == h))
        .map(|(i, h)| (i, h.to_string()))
        .collect();
    let mut rows = Vec::with_capacity(t.rows.len());
    for r in 0..t.rows.len() {
        let at = |e: String| invalid(path, format!("row {}: {e}", r + 2));
        let point = t
            .num(r, POINT_COLUMN)
            .ok_or_else(|| at("no point".into()))? as usize;
        rows.push(PointRow {
            point,
            axes: axes
                .iter()
                .map(|(i, _)| t.rows[r].get(*i).unwrap_or("").trim().to_string())
                .collect(),
            row: row(&t, r).map_err(at)?,
        });
    }
    Ok(PointTable {
        axes: axes.into_iter().map(|(_, h)| h).collect(),
        rows,
    })
}

/// The columns of `conditions.csv` after `point` and the axes: one complete run.
/// `target_beads` and the `*_loaded` columns come from the run's `config.toml` and
/// `timeseries.csv` (the loaded window), `replicate` and `seed` from the plan, the others from
/// its `summary.json`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RunConditions {
    pub replicate: usize,
    pub seed: u64,
    #[serde(with = "cell::opt_f64")]
    pub relief_time_s: Option<f64>,
    /// 1 if relieved, 0 if not.
    pub relieved: u8,
    /// 1 if the run jammed (summary.json `jammed`), 0 if not: only jammed runs can be relieved.
    pub jammed: u8,
    #[serde(with = "cell::opt_f64")]
    pub min_nematic_order: Option<f64>,
    #[serde(with = "cell::opt_f64")]
    pub t_min_nematic_order_s: Option<f64>,
    #[serde(with = "cell::opt_f64")]
    pub shape_factor_at_min_nematic: Option<f64>,
    /// The bead count N the loaded window is defined from.
    #[serde(deserialize_with = "csv::invalid_option")]
    pub target_beads: Option<usize>,
    /// The loaded window: samples with `n_beads` at least this.
    #[serde(with = "cell::opt_f64")]
    pub loaded_min_beads: Option<f64>,
    #[serde(with = "cell::opt_f64")]
    pub min_nematic_order_loaded: Option<f64>,
    #[serde(with = "cell::opt_f64")]
    pub t_min_nematic_order_loaded_s: Option<f64>,
    #[serde(with = "cell::opt_f64")]
    pub shape_factor_at_min_nematic_loaded: Option<f64>,
    /// Mean S_x over the end of the plateau after the loaded minimum (the loaded samples within
    /// 2 s before the last one holding 90 % of the most beads present since the minimum;
    /// `axonjam_analysis::sweep::late_window`): the order the run recovered, or kept, before
    /// chains began to leave the axon or the run ended.
    #[serde(with = "cell::opt_f64")]
    pub nematic_order_end_loaded: Option<f64>,
    /// Mean SF over the same samples.
    #[serde(with = "cell::opt_f64")]
    pub shape_factor_end_loaded: Option<f64>,
    /// Mean SF over the whole loaded window.
    #[serde(with = "cell::opt_f64")]
    pub mean_shape_factor_loaded: Option<f64>,
    /// Mean SF over the draining tail: the samples with beads after the last loaded one
    /// (empty: the axon never drained below the window within the run).
    #[serde(with = "cell::opt_f64")]
    pub mean_shape_factor_tail: Option<f64>,
    /// Time after t = 0 with ⟨|v_x|⟩ below the relief threshold (0.95 v0), summed over the
    /// sample intervals: the period of stalling, at most t_max (never censored).
    #[serde(with = "cell::opt_f64")]
    pub stalled_s: Option<f64>,
    #[serde(with = "cell::opt_f64")]
    pub max_dilation: Option<f64>,
    /// Time of the largest dilation: the first sample at `max_dilation` (`None`: no dilation,
    /// e.g. a fixed axon).
    #[serde(with = "cell::opt_f64")]
    pub t_peak_dilation_s: Option<f64>,
    /// The dilation at the last sample (`None`: no dilation); below `max_dilation` when the
    /// swelling went back down within the run.
    #[serde(with = "cell::opt_f64")]
    pub dilation_end: Option<f64>,
    #[serde(with = "cell::opt_f64")]
    pub min_mean_abs_vx: Option<f64>,
    /// Both directions summed.
    #[serde(deserialize_with = "csv::invalid_option")]
    pub exits_back: Option<u64>,
    #[serde(deserialize_with = "csv::invalid_option")]
    pub exits_far: Option<u64>,
    /// The largest number of beads outside the membrane at one sample (0: no leak).
    #[serde(deserialize_with = "csv::invalid_option")]
    pub max_leaked_beads: Option<usize>,
    #[serde(deserialize_with = "csv::invalid_option")]
    pub steps: Option<u64>,
    /// Steps redone in sub-steps because they ran away at dt.
    #[serde(deserialize_with = "csv::invalid_option")]
    pub retried_steps: Option<u64>,
    /// Steady traffic (summary.json `steady`; empty for a burst run): the net fluxes through
    /// the middle, the inflows and far-end outflows, the densities of the central half, the
    /// refused entries and the jams.
    #[serde(with = "cell::opt_f64")]
    pub flux_middle_antero_per_s: Option<f64>,
    #[serde(with = "cell::opt_f64")]
    pub flux_middle_retro_per_s: Option<f64>,
    #[serde(with = "cell::opt_f64")]
    pub inflow_antero_per_s: Option<f64>,
    #[serde(with = "cell::opt_f64")]
    pub inflow_retro_per_s: Option<f64>,
    #[serde(with = "cell::opt_f64")]
    pub outflow_antero_per_s: Option<f64>,
    #[serde(with = "cell::opt_f64")]
    pub outflow_retro_per_s: Option<f64>,
    #[serde(with = "cell::opt_f64")]
    pub central_density_antero_per_um: Option<f64>,
    #[serde(with = "cell::opt_f64")]
    pub central_density_retro_per_um: Option<f64>,
    #[serde(deserialize_with = "csv::invalid_option")]
    pub refused_antero: Option<u64>,
    #[serde(deserialize_with = "csv::invalid_option")]
    pub refused_retro: Option<u64>,
    #[serde(deserialize_with = "csv::invalid_option")]
    pub jam_count: Option<u64>,
    #[serde(with = "cell::opt_f64")]
    pub jam_mean_lifetime_s: Option<f64>,
    #[serde(with = "cell::opt_f64")]
    pub jam_time_fraction: Option<f64>,
    /// The only column that differs between two sweeps of the same plan.
    #[serde(with = "cell::opt_f64")]
    pub wall_s: Option<f64>,
}

impl RunConditions {
    /// The fixed columns of `conditions.csv`.
    pub fn columns() -> Vec<String> {
        owned(field_names::<RunConditions>())
    }

    /// The header of `conditions.csv`.
    pub fn header(axes: &[String]) -> Vec<String> {
        point_header(axes, &Self::columns())
    }

    /// Reads `conditions.csv` of a sweep directory.
    pub fn read(sweep_dir: &Path) -> io::Result<PointTable<RunConditions>> {
        read_point_table(
            &sweep_dir.join(CONDITIONS_FILE),
            &Self::columns(),
            |t, r| t.record(r).map_err(|e| e.to_string()),
        )
    }
}

/// A mean and a sample std (`None`: no values, or fewer than two for the std).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct MeanStd {
    #[serde(serialize_with = "cell::opt_f64::serialize")]
    pub mean: Option<f64>,
    #[serde(serialize_with = "cell::opt_f64::serialize")]
    pub std: Option<f64>,
}

/// A statistic of `conditions_summary.csv`: the `conditions.csv` column it summarises over a
/// point's complete replicates, as [`mean_column`] and [`std_column`] of its name.
#[derive(Clone, Copy, Debug)]
pub struct Stat {
    pub name: &'static str,
    pub of: fn(&RunConditions) -> Option<f64>,
}

impl PartialEq for Stat {
    fn eq(&self, other: &Stat) -> bool {
        self.name == other.name
    }
}

macro_rules! stat {
    ($field:ident) => {
        Stat {
            name: column!(RunConditions, $field),
            of: |r| r.$field,
        }
    };
}

/// The statistics of `conditions_summary.csv`.
pub mod stat {
    use super::{RunConditions, Stat};
    pub const MIN_NEMATIC_ORDER: Stat = stat!(min_nematic_order);
    /// Over the loaded window (n_beads ≥ N/2).
    pub const MIN_NEMATIC_ORDER_LOADED: Stat = stat!(min_nematic_order_loaded);
    pub const SHAPE_FACTOR_AT_MIN_NEMATIC: Stat = stat!(shape_factor_at_min_nematic);
    pub const SHAPE_FACTOR_AT_MIN_NEMATIC_LOADED: Stat = stat!(shape_factor_at_min_nematic_loaded);
    pub const MAX_DILATION: Stat = stat!(max_dilation);
    /// Over the end of the plateau after the loaded minimum (the order and shape recovered or
    /// kept).
    pub const NEMATIC_ORDER_END_LOADED: Stat = stat!(nematic_order_end_loaded);
    pub const SHAPE_FACTOR_END_LOADED: Stat = stat!(shape_factor_end_loaded);
    /// Time means of SF over the loaded window and over the draining tail.
    pub const MEAN_SHAPE_FACTOR_LOADED: Stat = stat!(mean_shape_factor_loaded);
    pub const MEAN_SHAPE_FACTOR_TAIL: Stat = stat!(mean_shape_factor_tail);
    /// The period of stalling and its depth (the minimum of ⟨|v_x|⟩, in v0).
    pub const STALLED_S: Stat = stat!(stalled_s);
    pub const T_PEAK_DILATION_S: Stat = stat!(t_peak_dilation_s);
    pub const DILATION_END: Stat = stat!(dilation_end);
    pub const MIN_MEAN_ABS_VX: Stat = stat!(min_mean_abs_vx);
    /// Steady traffic: flux through the middle and density of the central half per direction,
    /// and the fraction of time a jam is present (the fundamental diagram).
    pub const FLUX_MIDDLE_ANTERO: Stat = stat!(flux_middle_antero_per_s);
    pub const FLUX_MIDDLE_RETRO: Stat = stat!(flux_middle_retro_per_s);
    pub const CENTRAL_DENSITY_ANTERO: Stat = stat!(central_density_antero_per_um);
    pub const CENTRAL_DENSITY_RETRO: Stat = stat!(central_density_retro_per_um);
    pub const JAM_TIME_FRACTION: Stat = stat!(jam_time_fraction);
}

/// The statistics of `conditions_summary.csv`, in file order.
pub const SUMMARY_STATS: [Stat; 18] = [
    stat::MIN_NEMATIC_ORDER,
    stat::MIN_NEMATIC_ORDER_LOADED,
    stat::SHAPE_FACTOR_AT_MIN_NEMATIC,
    stat::SHAPE_FACTOR_AT_MIN_NEMATIC_LOADED,
    stat::MAX_DILATION,
    stat::NEMATIC_ORDER_END_LOADED,
    stat::SHAPE_FACTOR_END_LOADED,
    stat::MEAN_SHAPE_FACTOR_LOADED,
    stat::MEAN_SHAPE_FACTOR_TAIL,
    stat::STALLED_S,
    stat::MIN_MEAN_ABS_VX,
    stat::T_PEAK_DILATION_S,
    stat::DILATION_END,
    stat::FLUX_MIDDLE_ANTERO,
    stat::FLUX_MIDDLE_RETRO,
    stat::CENTRAL_DENSITY_ANTERO,
    stat::CENTRAL_DENSITY_RETRO,
    stat::JAM_TIME_FRACTION,
];

/// The relief columns of `conditions_summary.csv`, after `point` and the axes.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ReliefConditions {
    /// Replicates complete.
    pub n: usize,
    /// Complete replicates that jammed (empty in files of older versions: read it as `n`).
    #[serde(deserialize_with = "csv::invalid_option")]
    pub jammed: Option<usize>,
    /// Relieved replicates / jammed ones (empty if none jammed).
    #[serde(with = "cell::opt_f64")]
    pub relieved_fraction: Option<f64>,
    /// Over the relieved replicates only.
    #[serde(with = "cell::opt_f64")]
    pub relief_time_mean_s: Option<f64>,
    #[serde(with = "cell::opt_f64")]
    pub relief_time_std_s: Option<f64>,
}

/// The columns of `conditions_summary.csv` after `point` and the axes: one point.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct PointConditions {
    pub relief: ReliefConditions,
    /// One per [`SUMMARY_STATS`], in order.
    pub stats: Vec<MeanStd>,
}

impl PointConditions {
    /// A statistic.
    pub fn get(&self, stat: Stat) -> MeanStd {
        SUMMARY_STATS
            .iter()
            .position(|s| *s == stat)
            .and_then(|i| self.stats.get(i).copied())
            .unwrap_or_default()
    }

    /// The fixed columns of `conditions_summary.csv`.
    pub fn columns() -> Vec<String> {
        let mut cols = owned(field_names::<ReliefConditions>());
        for s in SUMMARY_STATS {
            cols.push(mean_column(s.name));
            cols.push(std_column(s.name));
        }
        cols
    }

    /// The header of `conditions_summary.csv`.
    pub fn header(axes: &[String]) -> Vec<String> {
        point_header(axes, &Self::columns())
    }

    /// Reads `conditions_summary.csv` of a sweep directory. A statistic without columns (a
    /// file of an older version) has no values.
    pub fn read(sweep_dir: &Path) -> io::Result<PointTable<PointConditions>> {
        read_point_table(
            &sweep_dir.join(CONDITIONS_SUMMARY_FILE),
            &Self::columns(),
            |t, r| {
                Ok(PointConditions {
                    relief: t.record(r).map_err(|e| e.to_string())?,
                    stats: SUMMARY_STATS
                        .iter()
                        .map(|s| MeanStd {
                            mean: t.num(r, &mean_column(s.name)),
                            std: t.num(r, &std_column(s.name)),
                        })
                        .collect(),
                })
            },
        )
    }
}

/// The columns of `conditions_summary.csv` that are not sweep axes, in file order: `point`, then
/// (after the axis columns) [`PointConditions::columns`]. Readers tell axis columns from
/// statistics by this list.
pub fn summary_stat_columns() -> Vec<String> {
    let mut cols = vec![POINT_COLUMN.to_string()];
    cols.extend(PointConditions::columns());
    cols
}

/// The first two columns of `aggregate/pPPP.csv`: the sample time and the replicates with a
/// sample there.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EnsembleTime {
    #[serde(serialize_with = "cell::shortest")]
    pub t_s: f64,
    pub n: usize,
}

/// One row of `aggregate/pPPP.csv`: a sample time, then the mean and std over the replicates of
/// every numeric `timeseries.csv` column (columns [`mean_column`], [`std_column`]).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct EnsembleRow {
    pub time: EnsembleTime,
    pub values: Vec<MeanStd>,
}

impl EnsembleRow {
    /// The header of an aggregate file over the time series columns `columns`.
    pub fn header(columns: &[String]) -> Vec<String> {
        let mut h = owned(field_names::<EnsembleTime>());
        for c in columns {
            h.push(mean_column(c));
            h.push(std_column(c));
        }
        h
    }
}

/// An `aggregate/pPPP.csv` file, read.
#[derive(Clone, Debug, Default)]
pub struct Ensemble {
    pub table: Table,
}

impl Ensemble {
    pub fn read(path: &Path) -> io::Result<Ensemble> {
        Ok(Ensemble {
            table: Table::read(path)?,
        })
    }

    /// The sample times.
    pub fn t_s(&self) -> Option<Vec<Option<f64>>> {
        self.table.column(column!(EnsembleTime, t_s))
    }

    /// The mean of time series column `column` (e.g. `mean_abs_vx`) at each sample time.
    pub fn mean(&self, column: &str) -> Option<Vec<Option<f64>>> {
        self.table.column(&mean_column(column))
    }

    /// Its std.
    pub fn std(&self, column: &str) -> Option<Vec<Option<f64>>> {
        self.table.column(&std_column(column))
    }
}

/// A failed run in [`SweepSummary`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FailedRun {
    pub dir: String,
    pub index: usize,
    pub message: String,
}

/// `sweep_summary.json`. Fields in alphabetical order, the order of the file's keys.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepSummary {
    /// Grid only: the axes in file order.
    pub axes: Vec<crate::sweep::Axis>,
    /// The varied keys.
    pub columns: Vec<String>,
    pub design: String,
    pub failed: Vec<FailedRun>,
    pub master_seed: u64,
    /// Run directories without a result.
    pub missing: Vec<String>,
    pub name: String,
    pub points: usize,
    pub replicates: usize,
    pub runs: usize,
    pub runs_complete: usize,
    pub runs_failed: usize,
    pub runs_missing: usize,
    /// The sweep's wall time (null if unknown, e.g. with `--aggregate-only`).
    pub wall_s: Option<f64>,
}

impl SweepSummary {
    /// Writes `sweep_summary.json` of a sweep directory atomically.
    pub fn write(&self, sweep_dir: &Path) -> io::Result<()> {
        let text = serde_json::to_string_pretty(self).map_err(io::Error::other)? + "\n";
        write_atomic(&sweep_dir.join(SWEEP_SUMMARY_FILE), text.as_bytes())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summary_floats_missing_or_null_read_as_nan_not_zero() {
        let s: Summary = serde_json::from_str(
            r#"{"relief_time_s": 2.5, "min_nematic_order": null, "steps": 7}"#,
        )
        .unwrap();
        assert_eq!(s.relief_time_s, Some(2.5));
        assert_eq!(s.steps, 7);
        assert!(s.min_nematic_order.is_nan());
        assert!(
            s.wall_s.is_nan(),
            "a missing float is NaN, not {}",
            s.wall_s
        );
        assert!(s.max_dilation.is_nan());
        assert_eq!(s.generated_beads, 0);
    }

    #[test]
    fn per_bead_columns_are_timeseries_columns() {
        let cols = TimeseriesRow::columns();
        assert_eq!(cols.len(), 20);
        assert_eq!(cols[0], "t_s");
        assert_eq!(cols[19], "leaked_beads");
        for c in PER_BEAD_COLUMNS {
            assert!(cols.iter().any(|x| x == c), "{c}");
        }
    }

    #[test]
    fn rows_are_written_in_the_file_formats() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.csv");
        let row = TimeseriesRow {
            t_s: 0.05,
            n_beads: 3,
            mean_abs_vx: Some(1.0 / 3.0),
            mean_speed: Some(0.0),
            ..Default::default()
        };
        write_csv(&path, &TimeseriesRow::columns(), &[row]).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let line = text.lines().nth(1).unwrap();
        assert!(
            line.starts_with("0.050000,3,0,0.333333,0.000000,,"),
            "{line}"
        );
        // An empty axon: the per-bead means are empty cells, read back as missing.
        let empty = TimeseriesRow {
            t_s: 1.0,
            ..Default::default()
        };
        write_csv(
            &path,
            &TimeseriesRow::columns(),
            std::slice::from_ref(&empty),
        )
        .unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(
            text.lines().nth(1).unwrap(),
            "1.000000,0,0,,,,,,0,0,0,0,0.000000,,,0,0,0,0,0"
        );
        let t = Table::read(&path).unwrap();
        assert_eq!(t.record::<TimeseriesRow>(0).unwrap(), empty);
        assert_eq!(t.num(0, "mean_abs_vx"), None);

        let run = PointRow {
            point: 1,
            axes: vec!["0.3".into(), "far".into()],
            row: RunConditions {
                replicate: 2,
                seed: 7,
                relief_time_s: Some(30.0),
                relieved: 1,
                min_nematic_order: Some(f64::NAN),
                target_beads: Some(81),
                loaded_min_beads: Some(1e-19),
                exits_back: Some(4),
                ..Default::default()
            },
        };
        let axes = vec!["a.b".to_string(), "c.d".to_string()];
        write_csv(
            &path,
            &RunConditions::header(&axes),
            std::slice::from_ref(&run),
        )
        .unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let line = text.lines().nth(1).unwrap();
        assert_eq!(
            line,
            // ... exits_back = 4, then exits_far to retried_steps, the 13 steady columns and
            // wall_s, all empty.
            "1,0.3,far,2,7,30.0,1,0,nan,,,81,1e-19,,,,,,,,,,,,,4,,,,,,,,,,,,,,,,,,"
        );
        let back = RunConditions::read_from(&path);
        assert_eq!(back.axes, axes);
        assert_eq!(back.rows[0].point, 1);
        assert_eq!(back.rows[0].axes, run.axes);
        assert_eq!(back.rows[0].row.exits_back, Some(4));
        assert_eq!(back.rows[0].row.relief_time_s, Some(30.0));
        assert!(back.rows[0].row.min_nematic_order.unwrap().is_nan());
        assert_eq!(back.rows[0].row.t_min_nematic_order_s, None);

        let ens = EnsembleRow {
            time: EnsembleTime { t_s: 0.1, n: 2 },
            values: vec![
                MeanStd {
                    mean: Some(1.5),
                    std: Some(0.5f64.sqrt()),
                },
                MeanStd {
                    mean: Some(5.0),
                    std: None,
                },
            ],
        };
        let cols = vec!["a".to_string(), "b".to_string()];
        write_csv(&path, &EnsembleRow::header(&cols), &[ens]).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(
            text,
            "t_s,n,a_mean,a_std,b_mean,b_std\n0.1,2,1.5,0.7071067811865476,5.0,\n"
        );
    }

    impl RunConditions {
        fn read_from(path: &Path) -> PointTable<RunConditions> {
            read_point_table(path, &Self::columns(), |t, r| {
                t.record(r).map_err(|e| e.to_string())
            })
            .unwrap()
        }
    }

    #[test]
    fn summary_reads_files_without_newer_keys_and_null_floats() {
        let s: Summary = serde_json::from_str(
            r#"{"relief_time_s": null, "min_nematic_order": null, "steps": 3}"#,
        )
        .unwrap();
        assert_eq!(s.relief_time_s, None);
        assert!(s.min_nematic_order.is_nan());
        assert_eq!(s.steps, 3);
        assert_eq!(s.wall_contacts, 0);
    }

    #[test]
    fn summary_columns_name_the_stats() {
        let cols = summary_stat_columns();
        assert_eq!(
            cols[..5],
            [
                "point",
                "n",
                "jammed",
                "relieved_fraction",
                "relief_time_mean_s",
            ]
        );
        assert_eq!(cols[6], "min_nematic_order_mean");
        assert_eq!(cols[15], "max_dilation_std");
        assert_eq!(cols[16], "nematic_order_end_loaded_mean");
        assert_eq!(cols[27], "min_mean_abs_vx_std");
        assert_eq!(cols[31], "dilation_end_std");
        assert_eq!(cols[32], "flux_middle_antero_per_s_mean");
        assert_eq!(cols.last().unwrap(), "jam_time_fraction_std");
        assert_eq!(cols.len(), 42);
    }
}
