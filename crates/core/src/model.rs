//! The model's parameters in reduced units (see [`crate::units`]), validated.
//!
//! Configuration files (physical units) are read and converted by `axonjam-io`; everything here is
//! already reduced. [`ForceParams`] is exactly the `params` object of the force-check interface.

use serde::{Deserialize, Serialize};

/// Maximum filling fraction of hexagonally close-packed spheres (π/√18), the paper's φmax.
pub const PHI_MAX: f64 = 0.740_480_489_693_061;

/// Force-field parameters, reduced; the `params` object of `axonjam forces`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ForceParams {
    /// Bead radius r_m (0.25 = 125 nm).
    pub r_m: f64,
    /// Intra-chain spring constant k_s,mito (100 = 100 N/m).
    pub k_s_mito: f64,
    /// Chain bending rigidity k_b,mito; the angular constant is K = k_b,mito/(4 r_m) (0.8 = 1e-19 N·m²).
    pub k_b_mito: f64,
    /// Steric (Hookean overlap) constant k_M (40 = 40 N/m).
    pub k_m: f64,
    /// WCA energy φ0 of bead–node repulsion (0.02 = 5e-15 J).
    pub phi0: f64,
    /// Membrane bending rigidity k_b (2e-6 = 5e-19 J).
    pub k_b: f64,
    /// Global area-elasticity modulus k_AE (4e-3 = 1e-15 J).
    pub k_ae: f64,
    /// Spectrin spring constant k_S (2.06e-4 = 2.06e-4 N/m).
    pub k_s: f64,
    /// Actin spring constant k_A (0.26 = 0.26 N/m).
    pub k_a: f64,
    /// Anterograde self-propulsion speed (1 = 0.5 µm/s).
    pub v_a: f64,
    /// Retrograde self-propulsion speed (1 = 0.5 µm/s).
    pub v_r: f64,
    /// Mitochondrial drag γ_m (1 = 1 kg/s).
    pub gamma_m: f64,
    /// Axon-node drag γ_a (1 = 1 kg/s).
    pub gamma_a: f64,
    /// Tether stiffness k_t of a docked mitochondrion's beads to their anchors (100 = 100 N/m;
    /// not in the paper, [`crate::force::tether`]).
    pub k_tether: f64,
}

impl ForceParams {
    /// The paper's defaults (Table 1; k_b,mito = 1e-19 N·m²).
    pub fn paper() -> Self {
        Self {
            r_m: 0.25,
            k_s_mito: 100.0,
            k_b_mito: 0.8,
            k_m: 40.0,
            phi0: 0.02,
            k_b: 2e-6,
            k_ae: 4e-3,
            k_s: 2.06e-4,
            k_a: 0.26,
            v_a: 1.0,
            v_r: 1.0,
            gamma_m: 1.0,
            gamma_a: 1.0,
            k_tether: 100.0,
        }
    }

    /// Angular bending constant K = k_b,mito/(4 r_m) of U = K θ²/2 (the paper's prefactor).
    pub fn bend_constant(&self) -> f64 {
        self.k_b_mito / (4.0 * self.r_m)
    }

    /// WCA cutoff 2^(1/6) r_m.
    pub fn wca_cutoff(&self) -> f64 {
        2f64.powf(1.0 / 6.0) * self.r_m
    }
}

/// The paper's injection interval per bead of a chain, 0.01 (time unit 1 s): one pair every
/// 10·N_chain steps at dt = 1e-3.
pub const PAPER_INJECTION_INTERVAL: f64 = 0.01;

/// The paper's spacing of the mesh columns along the axon, Δx = 19 nm (axial spectrin edges of
/// 2Δx = 38 nm), reduced.
pub const PAPER_COLUMN_SPACING: f64 = 19.0 / 500.0;

/// The paper's spacing of the nodes around a column, along the circle: 65.4 nm (48 nodes on the
/// 500 nm circle), reduced.
pub const PAPER_NODE_SPACING: f64 = 65.4 / 500.0;

/// Geometry of the axon mesh (see [`crate::mesh::Mesh::cylinder`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AxonSpec {
    /// Initial radius R0 (1 = 500 nm).
    pub radius: f64,
    /// Length L (7.6 = 3.8 µm).
    pub length: f64,
    /// Whether membrane nodes move (Module 3).
    pub deformable: bool,
    /// Nodes per column around the circle (48 in the paper's layout).
    pub nodes_per_column: usize,
    /// Columns along the axon (201 in the paper's layout; spacing L/(columns − 1) = 19 nm).
    pub columns: usize,
    /// Every how many columns an actin ring sits (10: every 190 nm, 21 rings).
    pub actin_ring_every: usize,
    /// Clamped columns at each end (2).
    pub clamped_columns: usize,
    /// Hinge rest angle: the initial dihedral (true) or flat, φ0 = 0 (false, the paper).
    pub rest_dihedral: bool,
    /// Spectrin/actin rest lengths: the initial bond lengths (None, stress-free) or fixed values.
    pub literal_rest_lengths: Option<(f64, f64)>,
    /// What the bead–membrane WCA measures ([`MembraneContact`]).
    #[serde(default)]
    pub contact: MembraneContact,
    /// The radius R(x) along the axon ([`AxonShape`]; `axon.shape`).
    #[serde(default)]
    pub shape: AxonShape,
}

/// The axon's radius along its length (`axon.shape`), as a function of x from the entrance
/// x = 0 to x = L; every radius is relative to R0 ([`AxonSpec::radius`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum AxonShape {
    /// R(x) = R0 (the paper).
    #[default]
    Cylinder,
    /// Pearls on a string: R(x) = R0·(1 + a·sin(2πx/λ)), 0 ≤ a < 1.
    Pearled {
        /// Amplitude a (a fraction of R0).
        amplitude: f64,
        /// Wavelength λ (reduced length).
        wavelength: f64,
    },
    /// One Gaussian swelling: R(x) = R0·(1 + h·exp(−(x − x0)²/(2w²))), h ≥ 0.
    Swelling {
        /// Height h (a fraction of R0).
        height: f64,
        /// Width w, the Gaussian's σ (reduced length).
        width: f64,
        /// Centre x0 (reduced length).
        position: f64,
    },
}

impl AxonShape {
    /// R(x)/R0 at `x`: exactly 1 for the cylinder.
    #[inline]
    pub fn factor_at(&self, x: f64) -> f64 {
        match *self {
            AxonShape::Cylinder => 1.0,
            AxonShape::Pearled {
                amplitude,
                wavelength,
            } => 1.0 + amplitude * (std::f64::consts::TAU * x / wavelength).sin(),
            AxonShape::Swelling {
                height,
                width,
                position,
            } => {
                let u = (x - position) / width;
                1.0 + height * (-0.5 * u * u).exp()
            }
        }
    }

    /// The largest |d(R/R0)/dx| anywhere: 2πa/λ for the pearls, h·e^(−1/2)/w for the
    /// swelling, 0 for the cylinder.
    pub fn max_slope(&self) -> f64 {
        match *self {
            AxonShape::Cylinder => 0.0,
            AxonShape::Pearled {
                amplitude,
                wavelength,
            } => std::f64::consts::TAU * amplitude / wavelength,
            AxonShape::Swelling { height, width, .. } => height * (-0.5f64).exp() / width,
        }
    }

    /// The x in [0, `length`] where R(x) can be extreme: both ends and the stationary points
    /// inside (the crests and troughs of the pearls, the centre of the swelling).
    fn extreme_points(&self, length: f64) -> Vec<f64> {
        let mut xs = vec![0.0, length];
        match *self {
            AxonShape::Cylinder => {}
            AxonShape::Pearled { wavelength, .. } => {
                // sin(2πx/λ) = ±1 at x = λ(1/4 + k/2).
                let mut k = 0.0;
                loop {
                    let x = wavelength * (0.25 + 0.5 * k);
                    if x > length || x.is_nan() || k > 1e6 {
                        break;
                    }
                    xs.push(x);
                    k += 1.0;
                }
            }
            AxonShape::Swelling { position, .. } => {
                if (0.0..=length).contains(&position) {
                    xs.push(position);
                }
            }
        }
        xs
    }
}

/// The smallest and largest of `values`.
fn min_max(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    })
}

/// What the bead–membrane WCA measures (`membrane.contact`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MembraneContact {
    /// The distance from a bead to each membrane node within the cutoff (paper Eq. 7).
    #[default]
    Nodes,
    /// The distance from a bead to the nearest membrane triangle, its reaction on that
    /// triangle's three nodes ([`crate::force::faces`]); deformable axon only.
    Faces,
}

impl AxonSpec {
    pub fn paper() -> Self {
        Self {
            radius: 1.0,
            length: 7.6,
            deformable: false,
            nodes_per_column: 48,
            columns: 201,
            actin_ring_every: 10,
            clamped_columns: 2,
            rest_dihedral: false,
            literal_rest_lengths: None,
            contact: MembraneContact::Nodes,
            shape: AxonShape::Cylinder,
        }
    }

    /// The radius R(x) at `x` (0 at the entrance, L at the far end): R0 on the cylinder (the
    /// same bits), R0·[`AxonShape::factor_at`] otherwise.
    #[inline]
    pub fn radius_at(&self, x: f64) -> f64 {
        match self.shape {
            AxonShape::Cylinder => self.radius,
            shape => self.radius * shape.factor_at(x),
        }
    }

    /// The smallest radius over 0 ≤ x ≤ L (R0 on the cylinder).
    pub fn min_radius(&self) -> f64 {
        self.radius_range().0
    }

    /// The largest radius over 0 ≤ x ≤ L (R0 on the cylinder).
    pub fn max_radius(&self) -> f64 {
        self.radius_range().1
    }

    /// The smallest and largest radius over 0 ≤ x ≤ L, from R(x) at both ends and at the
    /// shape's stationary points.
    pub fn radius_range(&self) -> (f64, f64) {
        if self.shape == AxonShape::Cylinder {
            return (self.radius, self.radius);
        }
        min_max(
            self.shape
                .extreme_points(self.length)
                .into_iter()
                .map(|x| self.radius_at(x)),
        )
    }

    /// The smallest radius over `x0 ≤ x ≤ x1` (clipped to the axon; R0 on the cylinder).
    pub fn min_radius_between(&self, x0: f64, x1: f64) -> f64 {
        if self.shape == AxonShape::Cylinder {
            return self.radius;
        }
        let (x0, x1) = (x0.max(0.0), x1.min(self.length));
        self.shape
            .extreme_points(self.length)
            .into_iter()
            .filter(|x| (x0..=x1).contains(x))
            .chain([x0, x1])
            .map(|x| self.radius_at(x))
            .fold(f64::INFINITY, f64::min)
    }

    /// The radius where chains enter: the smallest R(x) over the place of a new chain at
    /// either end, `0 ≤ x ≤ span` and `L − span ≤ x ≤ L` (span = 2 r_m (N_chain − 1), the
    /// chain's length from its first bead's centre to its last's); R0 on the cylinder.
    pub fn entrance_radius(&self, span: f64) -> f64 {
        self.min_radius_between(0.0, span)
            .min(self.min_radius_between(self.length - span, self.length))
    }

    /// Columns of a mesh whose columns are `spacing` apart along an axon of `length`:
    /// round(L/Δx) + 1, so that the spacing L/(columns − 1) is the nearest to Δx (as a float, for
    /// a size check before it is used as a count).
    pub fn columns_for_spacing(length: f64, spacing: f64) -> f64 {
        (length / spacing).round() + 1.0
    }

    /// Nodes per column of a mesh whose nodes are `spacing` apart along the circle of `radius`:
    /// round(2πR/s) (as a float, like [`AxonSpec::columns_for_spacing`]).
    pub fn nodes_for_spacing(radius: f64, spacing: f64) -> f64 {
        (std::f64::consts::TAU * radius / spacing).round()
    }

    /// Spacing of the mesh columns along the axon, L/(columns − 1).
    pub fn column_spacing(&self) -> f64 {
        self.length / (self.columns.max(2) - 1) as f64
    }

    /// Distance across the axon from a node to the nodes of the next column, which sit half an
    /// angular step away: the chord 2R·sin(π/(2·nodes_per_column)).
    /// On a shaped axon this is the chord at the largest radius, where the nodes are farthest
    /// apart.
    pub fn half_step_chord(&self) -> f64 {
        2.0 * self.max_radius()
            * (std::f64::consts::PI / (2 * self.nodes_per_column.max(1)) as f64).sin()
    }

    /// Radius of the largest node-free disc on the membrane of [`crate::mesh::Mesh::cylinder`]:
    /// the farthest any point of its triangles lies from the nearest node. The nodes form a
    /// centred rectangular lattice with half-periods Δx (column spacing) and q (half-step chord),
    /// whose largest empty circle has radius (Δx² + q²)/(2·max(Δx, q)). On a shaped axon this
    /// is an upper bound: q at the largest radius, and Δx lengthened by the steepest slope,
    /// Δx·√(1 + R'²) (the column spacing measured along the wall).
    pub fn mesh_hole_radius(&self) -> f64 {
        let slope = self.radius * self.shape.max_slope();
        let (dx, q) = (
            self.column_spacing() * (1.0 + slope * slope).sqrt(),
            self.half_step_chord(),
        );
        (dx * dx + q * q) / (2.0 * dx.max(q))
    }
}

/// When injection stops (docs/design.md "Protocol").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum StopGeneration {
    /// N_mito mitochondria generated in total (default; the paper's wording).
    Generated,
    /// Until the beads present first reach N.
    Present,
}

/// Through which end a bead may leave.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ExitRule {
    /// Either end (default).
    Any,
    /// Only the end a bead moves towards; the other end is a wall.
    Far,
}

/// What the axon holds at t = 0 (`protocol.initial`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum InitialState {
    /// No beads: injection fills the axon (default; the paper).
    Empty,
    /// All N_mito chains placed without overlap at t = 0 ([`crate::protocol::Injector::fill`]);
    /// no injection.
    Filled,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Protocol {
    pub initial: InitialState,
    /// Fraction x of φmax (0.9).
    pub density_fraction: f64,
    /// Beads per injected mitochondrion N_chain (5).
    pub beads_per_mitochondrion: usize,
    pub stop_generation: StopGeneration,
    pub exit: ExitRule,
    /// Time between injections per bead of a chain (0.01 = the paper's 10 steps at dt = 1e-3);
    /// the interval between injection events is this times N_chain.
    pub injection_interval_per_bead: f64,
    /// Radius of the disc the chains' (y, z) are drawn from
    /// ([`Protocol::default_injection_disc_radius`] by default); 0 puts every chain on the axis.
    pub injection_disc_radius: f64,
    /// The cleared-entrance rule: a chain whose place is occupied (a bead within 2 r_m of one of
    /// its beads) waits until it is clear ([`crate::protocol::Injector`]). Off by default.
    pub cleared_entrance: bool,
    /// Burst (the paper) or steady traffic.
    pub mode: ProtocolMode,
    /// Steady traffic's rates, warm-up and statistics (unused in burst mode).
    pub steady: SteadySpec,
}

impl Protocol {
    pub fn paper(force: &ForceParams, axon: &AxonSpec) -> Self {
        let beads_per_mitochondrion = 5;
        Self {
            initial: InitialState::Empty,
            density_fraction: 0.9,
            beads_per_mitochondrion,
            stop_generation: StopGeneration::Generated,
            exit: ExitRule::Any,
            injection_interval_per_bead: PAPER_INJECTION_INTERVAL,
            injection_disc_radius: Self::default_injection_disc_radius(
                force,
                axon,
                beads_per_mitochondrion,
            ),
            cleared_entrance: false,
            mode: ProtocolMode::Burst,
            steady: SteadySpec::paper(),
        }
    }

    /// The injection disc radius when none is configured: R − 2^(1/6) r_m, the largest disc whose
    /// beads start outside the membrane's WCA range, with R the radius where chains of
    /// `beads_per_mitochondrion` beads enter ([`AxonSpec::entrance_radius`]: the narrowest R(x)
    /// under a new chain at either end; R0 on the cylinder).
    pub fn default_injection_disc_radius(
        force: &ForceParams,
        axon: &AxonSpec,
        beads_per_mitochondrion: usize,
    ) -> f64 {
        axon.entrance_radius(Self::chain_span(force, beads_per_mitochondrion)) - force.wca_cutoff()
    }

    /// The length of a straight chain of `beads` beads, first to last centre: 2 r_m (N − 1).
    pub fn chain_span(force: &ForceParams, beads: usize) -> f64 {
        2.0 * force.r_m * beads.saturating_sub(1) as f64
    }

    /// N = floor(x·φmax·πR²L / (4/3·π r_m³)), with R = R0 whatever `axon.shape`: a shaped axon
    /// gets the cylinder's mitochondria, so that shapes compare the same cargo.
    pub fn target_beads(&self, force: &ForceParams, axon: &AxonSpec) -> usize {
        let cylinder = std::f64::consts::PI * axon.radius * axon.radius * axon.length;
        let bead = 4.0 / 3.0 * std::f64::consts::PI * force.r_m.powi(3);
        (self.density_fraction * PHI_MAX * cylinder / bead).floor() as usize
    }

    /// N_mito = round(N / N_chain).
    pub fn target_mitochondria(&self, force: &ForceParams, axon: &AxonSpec) -> usize {
        (self.target_beads(force, axon) as f64 / self.beads_per_mitochondrion as f64).round()
            as usize
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Lifecycle {
    /// Fission rate per mitochondrion (reduced = s⁻¹).
    pub fission_rate: f64,
    /// Fusion rate per candidate end pair (reduced = s⁻¹).
    pub fusion_rate: f64,
    /// r_fusion / (2 r_m) (1.1).
    pub fusion_distance_factor: f64,
    /// θ_cutoff in radians (30°).
    pub fusion_angle: f64,
}

impl Lifecycle {
    pub fn paper() -> Self {
        Self {
            fission_rate: 0.0,
            fusion_rate: 0.0,
            fusion_distance_factor: 1.1,
            fusion_angle: 30f64.to_radians(),
        }
    }
}

/// What a run does when a bead has leaked through the membrane (`run.leak_policy`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum LeakPolicy {
    /// `Error` on a fixed axon (where a leak is a bug of the mesh or the WCA), `Warn` on a
    /// deformable one (whose stretched mesh opens gaps in dense runs); [`LeakPolicy::resolve`].
    Auto,
    /// Stop the run with an error at the first leaked bead.
    Error,
    /// Warn once at the first leaked bead and go on (the count is in the results).
    Warn,
}

impl LeakPolicy {
    /// The policy that applies to an axon (`Auto` resolved).
    pub fn resolve(self, deformable: bool) -> LeakPolicy {
        match self {
            LeakPolicy::Auto if deformable => LeakPolicy::Warn,
            LeakPolicy::Auto => LeakPolicy::Error,
            p => p,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSpec {
    pub dt: f64,
    pub t_max: f64,
    /// Whether the run stops once injection is over and every bead has left (else at `t_max`).
    pub stop_when_empty: bool,
    pub sample_interval: f64,
    pub frame_interval: f64,
    /// Membrane frames (deformable axon): coarser by default, as each is ~2 MB on disk.
    pub membrane_frame_interval: f64,
    /// Resolved: `Error` or `Warn`.
    pub leak_policy: LeakPolicy,
    /// Simulated time between checkpoints (no effect on the dynamics or the other outputs).
    pub checkpoint_interval: f64,
    /// Least wall-clock time between two checkpoints of `checkpoint_interval` (seconds).
    pub checkpoint_min_wall_s: f64,
    /// Deformable axon: the membrane nodes move every this many steps (k >= 1), by k·dt, under
    /// the membrane forces and the bead–node WCA reaction averaged over the k steps
    /// (`crate::sim` "membrane clock"); 1 moves them every step.
    pub membrane_interval: u64,
    /// `tracks.csv`: a mitochondrion with |v_x| at or below this speed (µm/s) is paused
    /// (output only: no effect on the dynamics).
    pub pause_speed_um_per_s: f64,
}

impl RunSpec {
    pub fn paper() -> Self {
        Self {
            dt: 1e-3,
            t_max: 30.0,
            stop_when_empty: true,
            sample_interval: 0.05,
            frame_interval: 0.1,
            membrane_frame_interval: 0.5,
            leak_policy: LeakPolicy::Error,
            checkpoint_interval: 5.0,
            checkpoint_min_wall_s: 10.0,
            membrane_interval: 1,
            pause_speed_um_per_s: 0.2,
        }
    }
}

/// How mitochondria enter the axon (`protocol.mode`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ProtocolMode {
    /// Pairs on a schedule until the stop rule (default; the paper): [`crate::protocol::Injector`].
    Burst,
    /// Independent Poisson entries at each end for the whole run ([`crate::traffic`]).
    Steady,
}

/// Steady traffic (`protocol.mode = "steady"`, [`crate::traffic`]), reduced units.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SteadySpec {
    /// Entry rate of anterograde mitochondria at x = 0 (per unit time).
    pub rate_antero: f64,
    /// Entry rate of retrograde mitochondria at x = L.
    pub rate_retro: f64,
    /// Time left out of the statistics at the start.
    pub warmup: f64,
    /// Bin width of the density profile (0.4 = 0.2 µm).
    pub density_bin: f64,
    /// A bead is slow when |v_x| < this × v0 (v0 the mean of v_a and v_r).
    pub jam_speed_fraction: f64,
    /// Slow beads closer than this × 2 r_m are connected.
    pub jam_contact_factor: f64,
    /// A jam holds beads of at least this many mitochondria.
    pub jam_min_mitochondria: usize,
    /// A jam lasts at least this long.
    pub jam_min_duration: f64,
}

impl SteadySpec {
    pub fn paper() -> Self {
        Self {
            rate_antero: 1.0,
            rate_retro: 1.0,
            warmup: 5.0,
            density_bin: 0.4,
            jam_speed_fraction: 0.1,
            jam_contact_factor: 1.1,
            jam_min_mitochondria: 2,
            jam_min_duration: 0.5,
        }
    }
}

/// A motor state of the switching chain ([`Motility::switching`]): a run in one direction or a
/// pause.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum MotorState {
    Anterograde,
    Pause,
    Retrograde,
}

impl MotorState {
    /// The three states, in the order of [`Motility::switching`]'s rows and columns.
    pub const ALL: [MotorState; 3] = [
        MotorState::Anterograde,
        MotorState::Pause,
        MotorState::Retrograde,
    ];

    /// Index into [`MotorState::ALL`].
    pub fn index(self) -> usize {
        match self {
            MotorState::Anterograde => 0,
            MotorState::Pause => 1,
            MotorState::Retrograde => 2,
        }
    }

    /// The name in config keys and messages.
    pub fn name(self) -> &'static str {
        match self {
            MotorState::Anterograde => "anterograde",
            MotorState::Pause => "pause",
            MotorState::Retrograde => "retrograde",
        }
    }
}

/// Stationary (docked) mitochondria and motor switching ([`crate::motility`], docs/biology.md),
/// reduced (rates per unit time = s⁻¹). All zero is the paper's model: every mitochondrion runs
/// in one direction for the whole run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Motility {
    /// Fraction of the mitochondria present at t = 0 (the filled start) that start docked.
    pub initial_stationary_fraction: f64,
    /// Docking rate per motile (running or paused) mitochondrion.
    pub docking_rate: f64,
    /// Undocking rate per docked mitochondrion.
    pub undocking_rate: f64,
    /// Switching rates `switching[from][to]` between the motor states of [`MotorState::ALL`]
    /// (the diagonal is unused and zero).
    pub switching: [[f64; 3]; 3],
    /// Self-propulsion speed of a paused mitochondrion, along its direction (0: at rest).
    pub pause_speed: f64,
}

impl Motility {
    pub fn paper() -> Self {
        Self {
            initial_stationary_fraction: 0.0,
            docking_rate: 0.0,
            undocking_rate: 0.0,
            switching: [[0.0; 3]; 3],
            pause_speed: 0.0,
        }
    }

    /// Whether docking or undocking can happen.
    pub fn anchoring(&self) -> bool {
        self.docking_rate > 0.0 || self.undocking_rate > 0.0
    }

    /// Whether any motor switching rate is positive.
    pub fn switches(&self) -> bool {
        self.switching.iter().flatten().any(|&k| k > 0.0)
    }

    /// The total rate of leaving `state`.
    pub fn exit_rate(&self, state: MotorState) -> f64 {
        self.switching[state.index()].iter().sum()
    }
}

/// Everything a run needs, reduced and validated.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Model {
    pub seed: u64,
    pub force: ForceParams,
    pub axon: AxonSpec,
    pub protocol: Protocol,
    pub lifecycle: Lifecycle,
    /// Stationary mitochondria and motor switching (none in the paper).
    pub motility: Motility,
    pub run: RunSpec,
}

impl Model {
    /// The embedded default: the paper's dense fixed-axon case.
    pub fn paper() -> Self {
        let force = ForceParams::paper();
        let axon = AxonSpec::paper();
        let protocol = Protocol::paper(&force, &axon);
        Self {
            seed: 1,
            force,
            axon,
            protocol,
            lifecycle: Lifecycle::paper(),
            motility: Motility::paper(),
            run: RunSpec::paper(),
        }
    }

    /// The membrane interval a deformable axon gets when `run.membrane_interval_steps` is not
    /// set: [`DEFAULT_MEMBRANE_INTERVAL`], or the largest k whose k·dt is below
    /// [`Model::max_stable_membrane_step`] if that is smaller (at least 1); 1 on a fixed axon.
    pub fn default_membrane_interval(&self) -> u64 {
        if !self.axon.deformable {
            return 1;
        }
        let (bound, _) = self.max_stable_membrane_step();
        (1..=DEFAULT_MEMBRANE_INTERVAL)
            .rev()
            .find(|&k| k as f64 * self.run.dt < bound)
            .unwrap_or(1)
    }

    /// Largest stable step k·dt of the membrane nodes and the term that sets it (see
    /// [`membrane_step_limits`]); infinite for a fixed axon.
    pub fn max_stable_membrane_step(&self) -> (f64, &'static str) {
        membrane_step_limits(&self.force, &self.axon)
            .into_iter()
            .fold((f64::INFINITY, "none"), |acc, (dt, name)| {
                if dt < acc.0 {
                    (dt, name)
                } else {
                    acc
                }
            })
    }

    /// Largest stable explicit-Euler step, from the stiffest term (see [`stability_limits`]),
    /// with the tether when mitochondria can dock.
    pub fn max_stable_dt(&self) -> (f64, &'static str) {
        let mut limits = stability_limits(&self.force, &self.axon);
        if self.motility.docking_rate > 0.0 || self.motility.initial_stationary_fraction > 0.0 {
            // A tethered bead: dx/dt = −(k_t/γ_m)(x − a), with its chain's springs on top
            // (k_eff ≤ k_t + 4k_s; the spring's own bound is 4k_s).
            let k = self.force.k_tether + 4.0 * self.force.k_s_mito;
            limits.push((2.0 * self.force.gamma_m / k, "anchoring.tether_n_per_m"));
        }
        limits
            .into_iter()
            .fold((f64::INFINITY, "none"), |acc, (dt, name)| {
                if dt < acc.0 {
                    (dt, name)
                } else {
                    acc
                }
            })
    }
}

/// The membrane interval of a deformable axon by default (capped by the stability bound, see
/// [`Model::default_membrane_interval`]): the largest that the accuracy study at Fig 6's
/// conditions allows (docs/deformable-axon.md "Membrane clock").
pub const DEFAULT_MEMBRANE_INTERVAL: u64 = 13;

/// Bounds on the membrane nodes' step k·dt of a deformable axon whose nodes move every k steps
/// (`run.membrane_interval_steps`): the explicit-Euler bound 2γ_a/k_eff of the membrane springs
/// (4k_A, 12k_S, as in [`stability_limits`]) and of the bead–node WCA on a node held still by its
/// bead, 2γ_a/(4φ0·114/r_m²). Empty for a fixed axon.
pub fn membrane_step_limits(force: &ForceParams, axon: &AxonSpec) -> Vec<(f64, &'static str)> {
    if !axon.deformable {
        return Vec::new();
    }
    let k_wca = 4.0 * force.phi0 * 114.0 / (force.r_m * force.r_m);
    vec![
        (
            2.0 * force.gamma_a / (4.0 * force.k_a),
            "membrane.actin_n_per_m",
        ),
        (
            2.0 * force.gamma_a / (6.0 * 2.0 * force.k_s),
            "membrane.spectrin_n_per_m",
        ),
        (2.0 * force.gamma_a / k_wca, "membrane.wca_energy_j"),
    ]
}

/// Explicit-Euler stability bound of each stiff term: for dx/dt = −(k/γ)x the step must satisfy
/// dt < 2γ/k_eff, with k_eff the largest curvature of the term's energy along one relative mode.
/// A two-bead spring has k_eff = 2k (both ends move); a bead in a straight chain can be squeezed by
/// two springs, k_eff = 4k. The bounds are conservative estimates for typical configurations,
/// not proofs for every state.
pub fn stability_limits(force: &ForceParams, axon: &AxonSpec) -> Vec<(f64, &'static str)> {
    let mut out = vec![
        (
            2.0 * force.gamma_m / (4.0 * force.k_s_mito),
            "mitochondria.spring_n_per_m",
        ),
        (
            2.0 * force.gamma_m / (4.0 * force.k_m),
            "mitochondria.steric_n_per_m",
        ),
        (
            // Bending of a chain triple: curvature of Kθ²/2 against a transverse displacement of the
            // middle bead, θ ≈ 2δ/ℓ with ℓ = 2 r_m, both ends moving: k_eff ≈ 6·4K/ℓ².
            2.0 * force.gamma_m * (2.0 * force.r_m).powi(2) / (24.0 * force.bend_constant()),
            "mitochondria.bending_rigidity_n_m2",
        ),
    ];
    // WCA: curvature of 4φ0[(σ/r)^12 − (σ/r)^6] at r = σ is 4φ0·114/σ² (closer approaches are
    // prevented by the repulsion itself at these energies).
    let k_wca = 4.0 * force.phi0 * 114.0 / (force.r_m * force.r_m);
    out.push((2.0 * force.gamma_m / k_wca, "membrane.wca_energy_j"));

    if axon.deformable {
        out.push((
            2.0 * force.gamma_a / (4.0 * force.k_a),
            "membrane.actin_n_per_m",
        ));
        out.push((
            2.0 * force.gamma_a / (6.0 * 2.0 * force.k_s),
            "membrane.spectrin_n_per_m",
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper: 81 / 162 / 243 beads at 0.3 / 0.6 / 0.9 φmax.
    #[test]
    fn bead_counts_match_the_paper() {
        let m = Model::paper();
        for (x, n) in [(0.3, 81), (0.6, 162), (0.9, 243)] {
            let p = Protocol {
                density_fraction: x,
                ..m.protocol.clone()
            };
            assert_eq!(p.target_beads(&m.force, &m.axon), n, "x = {x}");
        }
        assert_eq!(m.protocol.target_mitochondria(&m.force, &m.axon), 49);
    }

    /// The paper's spacings give the paper's 201 × 48 mesh; a 16 times longer axon gets 16 times
    /// the gaps, at the same spacing and the same largest hole.
    #[test]
    fn mesh_counts_follow_the_spacings() {
        let paper = AxonSpec::paper();
        let cols = AxonSpec::columns_for_spacing(paper.length, PAPER_COLUMN_SPACING);
        let nodes = AxonSpec::nodes_for_spacing(paper.radius, PAPER_NODE_SPACING);
        assert_eq!((cols, nodes), (201.0, 48.0));
        let long = AxonSpec {
            length: 16.0 * paper.length,
            columns: AxonSpec::columns_for_spacing(16.0 * paper.length, PAPER_COLUMN_SPACING)
                as usize,
            ..paper.clone()
        };
        assert_eq!(long.columns, 3201);
        assert!((long.column_spacing() - PAPER_COLUMN_SPACING).abs() < 1e-15);
        assert!((long.mesh_hole_radius() - paper.mesh_hole_radius()).abs() < 1e-15);
        // The nearest spacing: 3.8 µm at 25 nm is 152 gaps of exactly 25 nm; at 26 nm, 146 of
        // 26.03 nm.
        assert_eq!(AxonSpec::columns_for_spacing(7.6, 0.05), 153.0);
        assert_eq!(AxonSpec::columns_for_spacing(7.6, 0.052), 147.0);
        // 2π·500 nm / 100 nm = 31.4: 31 nodes; / 90 nm = 34.9: 35.
        assert_eq!(AxonSpec::nodes_for_spacing(1.0, 0.2), 31.0);
        assert_eq!(AxonSpec::nodes_for_spacing(1.0, 0.18), 35.0);
    }

    #[test]
    fn default_dt_is_stable() {
        let m = Model::paper();
        let (dt, _) = m.max_stable_dt();
        assert!(m.run.dt < dt, "{dt}");
    }
}
