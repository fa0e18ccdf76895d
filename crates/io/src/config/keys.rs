//! Every configuration key, declared once: name, type, default (the paper's dense fixed-axon
//! case), unit, range and documentation. The line under each key's documentation reads
//! `name: type = default, "unit", range;` (see [`config_keys!`](super::schema)); the unit is the
//! one written after a number in messages and the range is a [`Range`](super::Range).

use axonjam_core::model::{
    ExitRule, InitialState, LeakPolicy, MembraneContact, ProtocolMode, StopGeneration,
};

/// The shape of `axon.shape` (the core's [`AxonShape`](axonjam_core::model::AxonShape) also
/// holds its parameters, which [`Config::to_model`](super::Config::to_model) fills in).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shape {
    /// R(x) = R0.
    Cylinder,
    /// Pearls on a string.
    Pearled,
    /// One Gaussian swelling.
    Swelling,
}

#[allow(clippy::enum_glob_use)]
use super::schema::Range::*;

choice_key! {
    /// `protocol.stop_generation`.
    pub enum StopGenerationKey -> StopGeneration {
        /// `"generated"`: N_mito generated in total.
        Generated = "generated" => StopGeneration::Generated,
        /// `"present"`: until the beads present first reach N.
        Present = "present" => StopGeneration::Present,
    }
}

choice_key! {
    /// `protocol.initial`.
    pub enum InitialKey -> InitialState {
        /// `"empty"`: no beads at t = 0; injection fills the axon.
        Empty = "empty" => InitialState::Empty,
        /// `"filled"`: every mitochondrion placed without overlap at t = 0.
        Filled = "filled" => InitialState::Filled,
    }
}

choice_key! {
    /// `protocol.mode`.
    pub enum ModeKey -> ProtocolMode {
        /// `"burst"`: pairs injected on a schedule until the stop rule (the paper).
        Burst = "burst" => ProtocolMode::Burst,
        /// `"steady"`: Poisson entries at both ends for the whole run.
        Steady = "steady" => ProtocolMode::Steady,
    }
}

choice_key! {
    /// `protocol.exit`.
    pub enum ExitKey -> ExitRule {
        /// `"any"`: either end.
        Any = "any" => ExitRule::Any,
        /// `"far"`: only the end a bead moves towards.
        Far = "far" => ExitRule::Far,
    }
}

choice_key! {
    /// `run.leak_policy`.
    pub enum LeakPolicyKey -> LeakPolicy {
        /// `"auto"`: "error" on a fixed axon, "warn" on a deformable one.
        Auto = "auto" => LeakPolicy::Auto,
        /// `"error"`: the first leaked bead stops the run with an error.
        Error = "error" => LeakPolicy::Error,
        /// `"warn"`: the first leaked bead prints a warning; the run goes on.
        Warn = "warn" => LeakPolicy::Warn,
    }
}

choice_key! {
    /// `membrane.contact`.
    pub enum ContactKey -> MembraneContact {
        /// `"nodes"`: the WCA between a bead and each membrane node within the cutoff.
        Nodes = "nodes" => MembraneContact::Nodes,
        /// `"faces"`: the WCA on the distance to the nearest membrane triangle.
        Faces = "faces" => MembraneContact::Faces,
    }
}

choice_key! {
    /// `axon.shape`.
    pub enum ShapeKey -> Shape {
        /// `"cylinder"`: R(x) = R0 (the paper).
        Cylinder = "cylinder" => Shape::Cylinder,
        /// `"pearled"`: R(x) = R0·(1 + a·sin(2πx/λ)).
        Pearled = "pearled" => Shape::Pearled,
        /// `"swelling"`: R(x) = R0·(1 + h·exp(-(x - x0)²/(2w²))).
        Swelling = "swelling" => Shape::Swelling,
    }
}

config_keys! {
    /// A complete configuration in the paper's physical units; `Default` is the paper's dense
    /// fixed-axon case (φ = 0.9 φmax, N_chain = 5, k_b,mito = 1e-19 N·m², no fission or fusion).
    pub struct Config {
        /// Master random seed (non-negative integer): keys the injection, fission and fusion random
        /// streams. Not in the paper (docs/design.md "Fission and fusion").
        seed: u64 = 1, "", Any;
    }

    /// Time integration and output.
    [run] pub struct RunConfig {
        /// Time step Δt [s] of the overdamped forward-Euler integrator; must stay below the
        /// explicit-Euler stability bound of the stiffest term. docs/design.md (the paper does not
        /// state Δt).
        dt_s: f64 = 1e-3, "s", Positive;
        /// Maximum simulated time [s]; a run also stops once every generated bead has left,
        /// unless run.stop_when_empty = false. docs/design.md default.
        t_max_s: f64 = 30.0, "s", Positive;
        /// Whether a run stops once injection is over and every bead has left (true), or goes
        /// on to run.t_max_s with an empty axon (false: a deformable membrane relaxing after
        /// the jam). Not in the paper.
        stop_when_empty: bool = true, "", Any;
        /// Interval between observable samples (timeseries.csv) [s], at least dt. Not in the paper
        /// (docs/design.md "Observables").
        sample_interval_s: f64 = 0.05, "s", Positive;
        /// Interval between trajectory frames (trajectory.gsd) [s], at least dt. Not in the paper
        /// (docs/design.md).
        frame_interval_s: f64 = 0.1, "s", Positive;
        /// Interval between membrane frames (.vtu + legacy .vtk, ~2 MB each) of a deformable axon
        /// [s], at least dt. Not in the paper.
        membrane_frame_interval_s: f64 = 0.5, "s", Positive;
        /// What a bead outside the membrane does to the run (checked at every sample; the count
        /// is in timeseries.csv, summary.json and conditions.csv either way): "error" stops it
        /// with a non-zero exit, "warn" prints one warning and goes on, "auto" = "error" on a
        /// fixed axon (a leak is a bug there) and "warn" on a deformable one (dense runs open
        /// gaps in the stretched mesh). Not in the paper.
        leak_policy: LeakPolicyKey = LeakPolicyKey::Auto, "", Any;
        /// Simulated time between checkpoints (checkpoint.bin, to resume the run) [s], at least
        /// dt; a checkpoint is also taken after 60 s of wall-clock time, whichever comes first.
        /// Checkpoints change no other file. Not in the paper.
        checkpoint_interval_s: f64 = 5.0, "s", Positive;
        /// Least wall-clock time between two checkpoints of run.checkpoint_interval_s [s] (a
        /// fast run, whose 5 s take a fraction of a second, then checkpoints only at its end);
        /// 0: every interval. Not in the paper.
        checkpoint_min_wall_s: f64 = 10.0, "s", NonNegative;
        /// Deformable axon: the membrane nodes move every this many steps k (at least 1), by k·dt,
        /// under the membrane forces evaluated once per k steps and the bead-node WCA reaction
        /// summed over the k steps; the beads move every step against the still nodes. k·dt must
        /// stay below the membrane's stability bound (actin, spectrin, and the WCA on a node).
        /// 1 moves the nodes every step. Absent: 13, or the largest k below the bound if that
        /// is smaller (the accuracy study: docs/deformable-axon.md "Membrane clock").
        membrane_interval_steps: Option<usize> = None, "", AtLeast(1);
    }

    /// Axon geometry and the membrane mesh (docs/design.md "Axon membrane mesh").
    [axon] pub struct AxonConfig {
        /// Initial axon radius r_0,a [nm] (the reduced length unit stays 500 nm). Paper Table 1
        /// (Perge 2012).
        radius_nm: f64 = 500.0, "nm", Positive;
        /// Axon length L [µm]. Paper "Simulation Protocol" (3.8 µm cylinder).
        length_um: f64 = 3.8, "µm", Positive;
        /// Whether membrane nodes move (paper Module 3, Fig. 6) or the axon is a fixed cylinder
        /// (Figs. 2-5). Paper "Results".
        deformable: bool = false, "", Any;
        /// Hinge rest angle: false = flat, φ0 = 0 (the paper: no spontaneous curvature); true = the
        /// initial dihedral, so the undeformed cylinder is bending-free. docs/design.md option.
        rest_dihedral: bool = false, "", Any;
        /// Spectrin/actin rest lengths: false = each bond's initial length (stress-free axon,
        /// docs/design.md); true = membrane.spectrin_rest_nm and membrane.actin_rest_nm (paper
        /// Table 1).
        literal_rest_lengths: bool = false, "", Any;
        /// Spacing Δx of the lattice columns along the axon [nm]: the mesh has round(L/Δx) + 1
        /// columns, L/(columns - 1) apart (the axial spectrin edge is 2Δx). Absent: 19 nm (38 nm
        /// axial edges, 201 columns on the 3.8 µm axon), unless axon.columns is given. docs/design.md
        /// mesh layout (paper Table 1, l_0 = 38 nm).
        column_spacing_nm: Option<f64> = None, "nm", Positive;
        /// Spacing s of the nodes around each column, along the circle [nm]: round(2πR/s) nodes
        /// per column (at least 3). Absent: 65.4 nm (48 nodes on the 500 nm circle, the paper's
        /// 38 nm spectrin edges and 65 nm actin chords), unless axon.nodes_per_column is given.
        /// docs/design.md mesh layout.
        node_spacing_nm: Option<f64> = None, "nm", Positive;
        /// Lattice columns along the axon (at least 5), instead of axon.column_spacing_nm (give
        /// one or the other). Absent: computed from the spacing. docs/design.md mesh layout.
        columns: Option<usize> = None, "", AtLeast(5);
        /// Membrane nodes around each column (at least 3), instead of axon.node_spacing_nm (give
        /// one or the other). Absent: computed from the spacing. docs/design.md mesh layout.
        nodes_per_column: Option<usize> = None, "", AtLeast(3);
        /// An actin ring every this many columns (10: every 190 nm, 21 rings of 65 nm chords).
        /// docs/design.md mesh layout; the paper's periodic actin-spectrin skeleton.
        actin_ring_every: usize = 10, "", AtLeast(1);
        /// Columns clamped at each end of a deformable axon. docs/design.md (not in the paper).
        clamped_columns: usize = 2, "", Any;
        /// The axon's radius along its length, x from the entrance x = 0 to L: "cylinder" =
        /// axon.radius_nm everywhere (the paper); "pearled" = pearls on a string, R(x) =
        /// R0·(1 + a·sin(2πx/λ)) with a = axon.pearl_amplitude and λ =
        /// axon.pearl_wavelength_um; "swelling" = one Gaussian swelling, R(x) = R0·(1 +
        /// h·exp(-(x - x0)²/(2w²))) with h = axon.swelling_height, w = axon.swelling_width_um
        /// and x0 = axon.swelling_position_um. Each mesh column sits on the circle of radius
        /// R(x) (the same nodes per column); rest lengths and, with axon.rest_dihedral, rest
        /// angles are those of that mesh, and N still counts the cylinder of R0 (the same
        /// cargo whatever the shape). The keys of the other shapes must keep their defaults.
        /// Not in the paper (pearled axons: Griswold et al. 2025; docs/biology.md).
        shape: ShapeKey = ShapeKey::Cylinder, "", Any;
        /// axon.shape = "pearled": amplitude a of R(x) = R0·(1 + a·sin(2πx/λ)), a fraction of
        /// R0 in [0, 1); the necks, R0·(1 - a), must stay wider than the WCA cutoff
        /// 2^(1/6)·r_m. Not in the paper.
        pearl_amplitude: f64 = 0.2, "(a fraction of R0)", ClosedOpen(0.0, 1.0);
        /// axon.shape = "pearled": wavelength λ, the length of one pearl and its neck [µm];
        /// 1.9 µm puts two pearls in the 3.8 µm axon, both ends at R0. Not in the paper.
        pearl_wavelength_um: f64 = 1.9, "µm", Positive;
        /// axon.shape = "swelling": height h of R(x) = R0·(1 + h·exp(-(x - x0)²/(2w²))), a
        /// fraction of R0 (0.5: 1.5 R0 at the centre). Not in the paper.
        swelling_height: f64 = 0.5, "(a fraction of R0)", NonNegative;
        /// axon.shape = "swelling": width w, the Gaussian's σ [µm]. Not in the paper.
        swelling_width_um: f64 = 0.3, "µm", Positive;
        /// axon.shape = "swelling": centre x0 of the swelling [µm], in [0, axon.length_um].
        /// Absent: the middle, L/2. Not in the paper.
        swelling_position_um: Option<f64> = None, "µm", Any;
    }

    /// Mitochondrial density, chains and the bead force field (paper Module 1).
    [mitochondria] pub struct MitochondriaConfig {
        /// Density φ as a fraction x of φmax = 0.7405, in (0, 1]; N = floor(x·φmax·πR²L /
        /// (4/3·π·r_m³)) beads. Paper Table 1 (0.3-0.9 φmax); default the dense case 0.9.
        density_fraction: f64 = 0.9, "(a fraction of φmax)", OpenClosed(0.0, 1.0);
        /// Beads per injected mitochondrion N_chain (at least 1). Paper Table 1 (1-5).
        beads_per_mitochondrion: usize = 5, "", AtLeast(1);
        /// Mitochondrial bead radius r_m [nm]. Paper Table 1 (Teixeira 2024).
        bead_radius_nm: f64 = 125.0, "nm", Positive;
        /// Anterograde self-propulsion speed v_a [µm/s] (the reduced velocity unit stays v0 = 0.5
        /// µm/s). Paper Table 1 (Kang 2008).
        anterograde_velocity_um_per_s: f64 = 0.5, "µm/s", NonNegative;
        /// Retrograde self-propulsion speed v_r [µm/s]. Paper Table 1 (Kang 2008).
        retrograde_velocity_um_per_s: f64 = 0.5, "µm/s", NonNegative;
        /// Mitochondrial drag coefficient γ_m [kg/s]. Paper Table 1.
        drag_kg_per_s: f64 = 1.0, "kg/s", Positive;
        /// Intra-chain spring constant k_s,mito [N/m], rest length 2 r_m. Paper Table 1.
        spring_n_per_m: f64 = 100.0, "N/m", Positive;
        /// Chain bending rigidity k_b,mito [N·m²]; angular constant K = k_b,mito/(4 r_m). Paper
        /// Table 1 (1e-21 to 1e-19); default 1e-19.
        bending_rigidity_n_m2: f64 = 1e-19, "N·m²", NonNegative;
        /// Steric (Hookean overlap) constant k_M between beads not bonded in one chain [N/m]. Paper
        /// Table 1.
        steric_n_per_m: f64 = 40.0, "N/m", NonNegative;
    }

    /// Fission and fusion (paper Module 2).
    [lifecycle] pub struct LifecycleConfig {
        /// Fission rate k_fission per mitochondrion [1/s]; probability k·dt per step, so k·dt <= 1.
        /// Paper Table 1 (0.01-100, Arkfeld 2025); default 0 (no fission).
        fission_rate_per_s: f64 = 0.0, "1/s", NonNegative;
        /// Fusion rate k_fusion per candidate pair of end beads [1/s]; probability k·dt per step,
        /// so k·dt <= 1. Paper Table 1 (0.01-100, Arkfeld 2025); default 0 (no fusion).
        fusion_rate_per_s: f64 = 0.0, "1/s", NonNegative;
        /// Fusion threshold distance r_fusion in units of 2 r_m. Paper Table 1 (1.1 × 2 r_m).
        fusion_distance_factor: f64 = 1.1, "", Positive;
        /// Fusion orientation threshold θ_cutoff [degrees], in [0, 90]. Paper Table 1.
        fusion_angle_deg: f64 = 30.0, "degrees", Closed(0.0, 90.0);
    }

    /// Stationary (docked) mitochondria (docs/biology.md "Stationary mitochondria"). Not in the
    /// paper; all rates 0 and no stationary fraction is the paper's model.
    [anchoring] pub struct AnchoringConfig {
        /// Fraction of the mitochondria present at t = 0 that start docked, in [0, 1]:
        /// round(f·N_mito) of them, chosen at random. Needs protocol.initial = "filled" (an
        /// empty start has no mitochondrion at t = 0). Axons in vivo: most mitochondria are
        /// stationary (docs/biology.md).
        initial_stationary_fraction: f64 = 0.0, "", Closed(0.0, 1.0);
        /// Docking rate k_dock per motile (running or paused) mitochondrion [1/s]: probability
        /// k·dt per step, so k·dt <= 1. A docked mitochondrion stops its motors and each bead is
        /// held by a tether to where it docked; it still feels every other force.
        docking_rate_per_s: f64 = 0.0, "1/s", NonNegative;
        /// Undocking rate k_undock per docked mitochondrion [1/s]: probability k·dt per step, so
        /// k·dt <= 1. It then runs again in the direction it had.
        undocking_rate_per_s: f64 = 0.0, "1/s", NonNegative;
        /// Stiffness k_t of the harmonic tether U = k_t/2·|r - a|² holding each bead of a
        /// docked mitochondrion to its anchor a [N/m]; a push F moves an anchored bead F/k_t.
        tether_n_per_m: f64 = 100.0, "N/m", Positive;
    }

    /// Motor switching of motile mitochondria between anterograde runs, pauses and retrograde
    /// runs, a Markov chain with these rates (docs/biology.md "Motor switching"). Not in the
    /// paper; all rates 0 is the paper's model (every mitochondrion runs one way throughout).
    /// From each state the rates out, times run.dt_s, must sum to at most 1.
    [motors] pub struct MotorsConfig {
        /// Rate of an anterograde run pausing [1/s].
        anterograde_to_pause_rate_per_s: f64 = 0.0, "1/s", NonNegative;
        /// Rate of an anterograde run reversing into a retrograde run [1/s].
        anterograde_to_retrograde_rate_per_s: f64 = 0.0, "1/s", NonNegative;
        /// Rate of a pause ending in an anterograde run [1/s].
        pause_to_anterograde_rate_per_s: f64 = 0.0, "1/s", NonNegative;
        /// Rate of a pause ending in a retrograde run [1/s].
        pause_to_retrograde_rate_per_s: f64 = 0.0, "1/s", NonNegative;
        /// Rate of a retrograde run reversing into an anterograde run [1/s].
        retrograde_to_anterograde_rate_per_s: f64 = 0.0, "1/s", NonNegative;
        /// Rate of a retrograde run pausing [1/s].
        retrograde_to_pause_rate_per_s: f64 = 0.0, "1/s", NonNegative;
        /// Self-propulsion speed of a paused mitochondrion along the direction of its last run
        /// [µm/s]; runs move at mitochondria.anterograde_velocity_um_per_s and
        /// mitochondria.retrograde_velocity_um_per_s.
        pause_velocity_um_per_s: f64 = 0.0, "µm/s", NonNegative;
    }

    /// Injection and exit rules (paper "Simulation Protocol"; docs/design.md "Protocol").
    [protocol] pub struct ProtocolConfig {
        /// What the axon holds at t = 0: "empty" = nothing, injection fills it (the paper);
        /// "filled" = all N_mito chains of N_chain beads, anterograde and retrograde alternating,
        /// placed straight along x without overlap on the rows of a close packing within the
        /// injection disc, chosen from the seed; nothing is injected. docs/design.md "Protocol"
        /// (not in the paper).
        initial: InitialKey = InitialKey::Empty, "", Any;
        /// When injection stops: "generated" = N_mito = round(N/N_chain) generated in total (the
        /// paper's wording); "present" = until the beads present first reach N. docs/design.md
        /// "Protocol".
        stop_generation: StopGenerationKey = StopGenerationKey::Generated, "", Any;
        /// Exit rule: "any" = beads leave through either end; "far" = only through the end they
        /// move towards (the other end is a wall). docs/design.md "Protocol" (not in the paper).
        exit: ExitKey = ExitKey::Any, "", Any;
        /// Time between injections per bead of a chain [s]; one pair is injected every N_chain
        /// times this, the same time at any run.dt_s. Absent: 0.01 s (the paper's every
        /// 10·N_chain steps at dt = 1e-3), unless protocol.injection_interval_steps_per_bead is
        /// given (give one or the other). Paper "Simulation Protocol"; docs/design.md "Protocol".
        injection_interval_s_per_bead: Option<f64> = None, "s", Positive;
        /// Steps between injections per bead of a chain (at least 1), instead of
        /// protocol.injection_interval_s_per_bead: one pair every N_chain times this many steps,
        /// so the interval in time follows run.dt_s (the paper's words: "every 10 × N_chain
        /// subsequent timesteps"). Absent: the interval is held in seconds. docs/design.md
        /// "Protocol".
        injection_interval_steps_per_bead: Option<usize> = None, "", AtLeast(1);
        /// Radius of the disc the chains' (y, z) are drawn from [nm], in [0, R - r_m]; 0 puts
        /// every chain on the axis. Absent: R - 2^(1/6)·r_m (every bead starts outside the
        /// membrane's WCA range). docs/design.md "Protocol" (not in the paper).
        injection_disc_radius_nm: Option<f64> = None, "nm", Any;
        /// The cleared-entrance rule: true = a chain due for injection waits until no bead is
        /// within 2 r_m of any bead of its place (the pair's other chain goes in when its own
        /// place is clear, and the next pair is due one interval after the last chain of this
        /// one went in); false = inject on time, overlapping or not (the paper). docs/design.md
        /// "Protocol" (not in the paper).
        cleared_entrance: bool = false, "", Any;
        /// How mitochondria enter: "burst" = pairs on the injection schedule until the stop rule
        /// (the paper); "steady" = each end an independent Poisson process of its own rate for
        /// the whole run, an arrival refused when its place is blocked (the rule of
        /// protocol.cleared_entrance), statistics after protocol.warmup_s (docs/traffic.md
        /// "Steady traffic"). The keys from protocol.anterograde_rate_per_s on are for "steady"
        /// only and must keep their defaults in "burst"; "steady" refuses
        /// protocol.stop_generation = "present", protocol.cleared_entrance = true and the
        /// injection interval keys. Not in the paper.
        mode: ModeKey = ModeKey::Burst, "", Any;
        /// Steady traffic: entry rate of anterograde mitochondria at x = 0 [1/s], at most
        /// 1/run.dt_s. Not in the paper.
        anterograde_rate_per_s: f64 = 1.0, "1/s", NonNegative;
        /// Steady traffic: entry rate of retrograde mitochondria at x = L [1/s], at most
        /// 1/run.dt_s. Not in the paper.
        retrograde_rate_per_s: f64 = 1.0, "1/s", NonNegative;
        /// Steady traffic: time at the start left out of the statistics [s], below run.t_max_s.
        /// Not in the paper.
        warmup_s: f64 = 5.0, "s", NonNegative;
        /// Steady traffic: bin width of density_profile.csv along x [µm]. Not in the paper.
        density_bin_um: f64 = 0.2, "µm", Positive;
        /// Steady traffic: a bead of a running mitochondrion is slow when |v_x| is below this
        /// fraction of v0 (the mean of the two propulsion speeds), in (0, 1]; jams are clusters
        /// of slow beads (paused and docked mitochondria are never slow). Not in the paper.
        jam_speed_fraction: f64 = 0.1, "(a fraction of v0)", OpenClosed(0.0, 1.0);
        /// Steady traffic: two slow beads belong to one cluster when their centres are within
        /// this many times 2 r_m (1.1: the fusion distance). Not in the paper.
        jam_contact_factor: f64 = 1.1, "(times 2 r_m)", Positive;
        /// Steady traffic: a jam's cluster holds beads of at least this many mitochondria. Not
        /// in the paper.
        jam_min_mitochondria: usize = 2, "", AtLeast(1);
        /// Steady traffic: a jam lasts at least this long [s] (its lifetime counts samples of
        /// run.sample_interval_s). Not in the paper.
        jam_min_duration_s: f64 = 0.5, "s", NonNegative;
    }

    /// Tracks of the mitochondria (tracks.csv, lineage.csv) and the kymograph metrics
    /// (docs/traffic.md "Kymographs and tracks"); output only, no effect on the dynamics.
    [tracks] pub struct TracksConfig {
        /// A mitochondrion whose |v_x| is at or below this speed [µm/s] is paused, above it
        /// moving: KymoAnalyzer's pause rule (Neumann et al. 2017, Traffic 18:71; a segment is
        /// a pause when |Δx/Δt| ≤ 0.2/F µm/s, F = 10 s⁻¹ / frame rate) at the trajectory's
        /// 10 frames per second. docs/traffic.md.
        pause_speed_um_per_s: f64 = 0.2, "µm/s", Positive;
    }

    /// Membrane mechanics (paper Module 3; only a deformable axon uses them, except the WCA energy,
    /// which always confines the beads).
    [membrane] pub struct MembraneConfig {
        /// Membrane bending rigidity k_b [J]. Paper Table 1 (Bochicchio 2016, Simson 1998, Lang
        /// 2017).
        bending_rigidity_j: f64 = 5e-19, "J", NonNegative;
        /// Global area-elasticity modulus k_AE [J]. Paper Table 1 (Runser 2024).
        area_modulus_j: f64 = 1e-15, "J", NonNegative;
        /// Spectrin spring constant k_S [N/m]. Paper Table 1 (Hossain 2024).
        spectrin_n_per_m: f64 = 2.06e-4, "N/m", NonNegative;
        /// Actin spring constant k_A [N/m]. Paper Table 1 (Zhang 2017).
        actin_n_per_m: f64 = 0.26, "N/m", NonNegative;
        /// Bead-membrane WCA energy φ0 [J]. Paper Table 1.
        wca_energy_j: f64 = 5e-15, "J", Positive;
        /// What the bead-membrane WCA measures: "nodes" = the distance from a bead to each
        /// membrane node within the cutoff (paper Eq. 7); "faces" = the distance to the nearest
        /// membrane triangle, with the reaction on its three nodes, which no stretched mesh lets a
        /// bead through (deformable axon only; docs/deformable-axon.md "Faces contact"). Not in
        /// the paper.
        contact: ContactKey = ContactKey::Nodes, "", Any;
        /// Membrane-node drag coefficient γ_a [kg/s]. Paper Table 1.
        drag_kg_per_s: f64 = 1.0, "kg/s", Positive;
        /// Spectrin rest length l_0 [nm], used only with axon.literal_rest_lengths = true. Paper
        /// Table 1.
        spectrin_rest_nm: f64 = 38.0, "nm", Positive;
        /// Actin rest length l_a [nm], used only with axon.literal_rest_lengths = true. Paper
        /// Table 1.
        actin_rest_nm: f64 = 65.0, "nm", Positive;
    }
}
