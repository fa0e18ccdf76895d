//! The step loop. [`Simulation`] holds all state; [`Simulation::step`] advances it by dt:
//! forces → integrate (overdamped forward Euler) → fission → fusion → removal → injection.
//!
//! Beads: dr/dt = F/γ_m + v·n̂ (n̂ = +x̂ anterograde, −x̂ retrograde). Membrane nodes (deformable
//! axon): dr/dt = F/γ_a, clamped nodes fixed; every step, or every k steps by k·dt on the membrane
//! clock ([`mts`], `RunSpec::membrane_interval`). A step whose Euler update would move a bead or
//! node farther than [`RUNAWAY_DISPLACEMENT_IN_R_M`] r_m is retried from its start in 2, 4, …
//! sub-steps (down to dt/2^[`MAX_SUBSTEP_HALVINGS`]), each a full force evaluation and
//! integration; fission, fusion, exits and injection then run once with the full dt. The velocity
//! recorded for observables is the one of the Euler step, or for a sub-stepped step the bead's
//! displacement over the step divided by dt (free propulsion for a bead injected this step).

pub mod mts;

pub use mts::MembraneClock;

use crate::force::bend::{self, BendScratch};
use crate::force::faces::FaceContact;
use crate::force::membrane::{MembraneEvaluator, MembraneForces, StepForces};
use crate::force::pair::{add_cross, add_pairs};
use crate::force::wca::{self, Wca};
use crate::force::{spring, steric::Steric, tether};
use crate::mesh::Mesh;
use crate::model::{InitialState, MembraneContact, Model};
use crate::neighbor::VerletLists;
use crate::observe;
use crate::protocol::{mark_exits, Exits, Injector};
use crate::rng::{Purpose, Stream};
use crate::state::{Direction, Mitochondria, Motion};
use crate::traffic::Traffic;
use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Verlet-list skin (reduced length). Beads move ~1e-3 per step, so lists last ~25+ steps; the
/// forces do not depend on this value (see [`crate::neighbor`]), only the speed does.
pub const DEFAULT_SKIN: f64 = 0.1;
/// Skin of the bead–node lists: smaller, because candidates grow with the area of a disc on the
/// membrane while per-bead rebuilds are cheap (callgrind, dense default, 6 s: 0.04 → 1.70e9,
/// 0.02 → 1.65e9, 0.01 → 1.78e9 instructions; on a fixed axon with the lattice lists and the WCA
/// lanes 0.02 was also fastest in wall time against 0.01 and 0.005).
pub const DEFAULT_NODE_SKIN: f64 = 0.02;

/// A step that moves any bead or node farther than this (in units of r_m) is a runaway: the forces
/// have blown up (dt too large for the configuration, or overlapping injection far beyond the
/// paper's regime), and continuing would produce garbage rather than physics.
pub const RUNAWAY_DISPLACEMENT_IN_R_M: f64 = 1.0;

/// A step that runs away is retried in 2^k sub-steps of dt/2^k for k = 1, 2, … up to this; a step
/// that still runs away at dt/2^8 = dt/256 stops the run. The floor bounds the work a hopeless step
/// costs (2 + 4 + … + 256 = 510 force evaluations); a step that needs a finer one has forces far
/// outside the model's regime (a bead almost on a node), not a dt slightly too large.
pub const MAX_SUBSTEP_HALVINGS: u32 = 8;

/// Membrane nodes per parallel task of the integrator (ten tasks on the paper mesh).
const INTEGRATE_CHUNK: usize = 1024;

/// Per-term forces on beads (reduced), recomputed every step.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct BeadForces {
    pub spring: Vec<DVec3>,
    pub bend: Vec<DVec3>,
    pub steric: Vec<DVec3>,
    pub wca: Vec<DVec3>,
    /// The anchors' tethers ([`crate::force::tether`]): one entry per bead in an evaluation
    /// with energies, and in a step's only when some mitochondrion is docked (else empty).
    pub tether: Vec<DVec3>,
    /// Working arrays of the bending lanes (no state: rebuilt at every evaluation).
    #[serde(skip)]
    pub bend_scratch: BendScratch,
    /// Node chunks of the WCA lanes when the lists keep none (no state).
    #[serde(skip)]
    pub node_chunks: Vec<crate::neighbor::NodeChunk>,
}

/// A bead force term, in the order of [`BeadForces::TERMS`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BeadTerm {
    Spring,
    Bend,
    Steric,
    Wca,
    Tether,
}

impl BeadTerm {
    /// The term's name in messages and in the force-check JSON.
    pub const fn name(self) -> &'static str {
        match self {
            BeadTerm::Spring => "spring",
            BeadTerm::Bend => "bend",
            BeadTerm::Steric => "steric",
            BeadTerm::Wca => "wca",
            BeadTerm::Tether => "tether",
        }
    }
}

impl std::fmt::Display for BeadTerm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl BeadForces {
    pub const TERMS: [BeadTerm; 5] = [
        BeadTerm::Spring,
        BeadTerm::Bend,
        BeadTerm::Steric,
        BeadTerm::Wca,
        BeadTerm::Tether,
    ];

    fn reset(&mut self, n: usize) {
        for v in [
            &mut self.spring,
            &mut self.bend,
            &mut self.steric,
            &mut self.wca,
        ] {
            v.clear();
            v.resize(n, DVec3::ZERO);
        }
    }

    pub fn term(&self, term: BeadTerm) -> &[DVec3] {
        match term {
            BeadTerm::Spring => &self.spring,
            BeadTerm::Bend => &self.bend,
            BeadTerm::Steric => &self.steric,
            BeadTerm::Wca => &self.wca,
            BeadTerm::Tether => &self.tether,
        }
    }

    /// The total force on bead `i` (an empty tether array counts as zero).
    pub fn total(&self, i: usize) -> DVec3 {
        let f = self.spring[i] + self.bend[i] + self.steric[i] + self.wca[i];
        match self.tether.get(i) {
            Some(t) => f + *t,
            None => f,
        }
    }
}

/// Energies of the bead terms at the last force evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BeadEnergies {
    pub spring: f64,
    pub bend: f64,
    pub steric: f64,
    pub wca: f64,
    pub tether: f64,
}

/// Evaluates every bead term for `m` against `nodes`, using the given lists; node reactions of
/// the WCA are added to `node_wca` when given. Returns the energies.
pub fn bead_forces(
    model: &Model,
    m: &Mitochondria,
    nodes: &[DVec3],
    lists: &VerletLists,
    out: &mut BeadForces,
    node_wca: Option<&mut [DVec3]>,
) -> BeadEnergies {
    bead_terms::<true>(model, m, nodes, lists, out, node_wca, None)
}

/// [`bead_forces`], with the energies only if `ENERGY` (else the pair terms' and the spring's are
/// 0: a step needs the forces alone, and the energies' arithmetic compiles away). `faces`: the
/// faces contact ([`FaceContact::add`]), which replaces the bead–node WCA when the nodes feel the
/// reaction.
fn bead_terms<const ENERGY: bool>(
    model: &Model,
    m: &Mitochondria,
    nodes: &[DVec3],
    lists: &VerletLists,
    out: &mut BeadForces,
    node_wca: Option<&mut [DVec3]>,
    faces: Option<&mut FaceContact>,
) -> BeadEnergies {
    let p = &model.force;
    out.reset(m.n_beads());
    let spring = if ENERGY {
        spring::add(p, &m.pos, &m.bonds, &mut out.spring)
    } else {
        spring::add_forces(p, &m.pos, &m.bonds, &mut out.spring);
        0.0
    };
    let bend = bend::add_with(
        p,
        &m.pos,
        &m.triples,
        &mut out.bend,
        &mut out.bend_scratch,
        bend::Isa::detect(),
    );
    // A pair list built without the bonded pairs needs no test per pair.
    let steric = if lists.pairs_exclude_bonded {
        add_pairs::<ENERGY, _>(
            &Steric::new(p),
            &m.pos,
            &lists.bead_pairs,
            |_, _| false,
            &mut out.steric,
        )
    } else {
        add_pairs::<ENERGY, _>(
            &Steric::new(p),
            &m.pos,
            &lists.bead_pairs,
            |i, j| m.are_bonded(i, j),
            &mut out.steric,
        )
    };
    // Nodes that feel the reaction (a deformable axon): pair by pair. Otherwise in lanes.
    let wca = match (node_wca, faces) {
        (Some(node_wca), Some(faces)) => faces.add::<ENERGY>(
            &Wca::new(p),
            &m.pos,
            nodes,
            &lists.bead_nodes,
            &mut out.wca,
            node_wca,
        ),
        (Some(node_wca), None) => add_cross::<ENERGY, _>(
            &Wca::new(p),
            &m.pos,
            nodes,
            &lists.bead_nodes,
            &mut out.wca,
            Some(node_wca),
        ),
        (None, _) => wca::add_lanes::<ENERGY>(
            &Wca::new(p),
            &m.pos,
            nodes,
            &lists.bead_nodes,
            lists.node_chunks(),
            &mut out.wca,
            &mut out.node_chunks,
            wca::Isa::detect(),
        ),
    };
    // The tethers of docked mitochondria: sized only when some bead is tethered, or for the
    // energies (an evaluation that reports every term).
    out.tether.clear();
    let tether = if ENERGY || !m.tethered.is_empty() {
        out.tether.resize(m.n_beads(), DVec3::ZERO);
        tether::add(p.k_tether, &m.pos, &m.anchor, &m.tethered, &mut out.tether)
    } else {
        0.0
    };
    BeadEnergies {
        spring,
        bend,
        steric,
        wca,
        tether,
    }
}

/// The self-propulsion of a bead moving in direction `d` in state `motion`: v·n̂ running, the
/// pause speed along n̂ paused, none docked ([`crate::motility`]).
#[inline(always)]
fn propulsion(d: Direction, motion: Motion, v_a: f64, v_r: f64, v_pause: f64) -> DVec3 {
    let speed = match (motion, d) {
        (Motion::Running, Direction::Anterograde) => v_a,
        (Motion::Running, Direction::Retrograde) => v_r,
        (Motion::Paused, _) => v_pause,
        (Motion::Docked, _) => 0.0,
    };
    DVec3::X * (speed * d.sign())
}

/// A squared step that is NaN or beyond the squared limit.
#[inline(always)]
fn runs_away(moved2: f64, limit2: f64) -> bool {
    moved2.is_nan() || moved2 > limit2
}

/// Names the term pulling hardest on node `i` in its step of `h`, the step after `step`, ending at
/// `time` (nodes have no propulsion and one drag: the largest force moves a node farthest). The
/// per-term forces are evaluated again here, at the positions of the failed step (the integrator
/// writes the new positions to a second buffer and has not swapped it in), since a step keeps only
/// the sums it integrates.
///
/// With the membrane clock (k > 1) `h` is the nodes' step k·dt and `wca` the reaction averaged
/// over the block (impulse / k).
fn node_runaway(
    evaluator: &mut MembraneEvaluator,
    wca: DVec3,
    nodes: &[DVec3],
    params: &crate::model::ForceParams,
    i: usize,
    dx: DVec3,
    (h, step, time): (f64, u64, f64),
) -> SimError {
    let mut f = MembraneForces::zeros(nodes.len());
    evaluator.evaluate_positions(nodes, params, &mut f);
    let terms = [
        ("bending", f.bending[i]),
        ("area", f.area[i]),
        ("spectrin", f.spectrin[i]),
        ("actin", f.actin[i]),
        ("wca", wca),
    ];
    let (term, f) =
        terms
            .iter()
            .map(|(n, f)| (*n, f.length()))
            .fold(("bending", -1.0f64), |a, b| {
                if !b.1.is_finite() || (a.1.is_finite() && b.1 > a.1) {
                    b
                } else {
                    a
                }
            });
    SimError::Runaway {
        step: step + 1,
        time_s: time,
        term,
        object: "membrane node",
        index: i,
        magnitude: f,
        moved: f / params.gamma_a * h,
        substep: 1,
        substeps: 1,
        what: if dx.is_finite() {
            "a displacement larger than r_m in one step"
        } else {
            "a non-finite value (NaN or infinity)"
        },
    }
}

/// The name of the self-propulsion v·n̂ of a bead in a [`SimError::Runaway`].
pub const PROPULSION: &str = "propulsion";

/// ", sub-step 3 of 256 after every coarser division ran away" for a divided step, nothing for a
/// whole one.
fn substep_note(substep: u64, substeps: u64) -> String {
    if substeps > 1 {
        format!(", sub-step {substep} of {substeps} after every coarser division ran away")
    } else {
        String::new()
    }
}

/// Cumulative event counters of a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Counters {
    pub exits: Exits,
    pub fissions: u64,
    pub fusions: u64,
    pub mixed_fusions: u64,
    pub list_builds: u64,
    /// Steps that ran away at dt and were retried in sub-steps (and then succeeded).
    pub retried_steps: u64,
    /// Sub-steps integrated by the retried steps (2^k for a step that succeeded at dt/2^k).
    pub substeps: u64,
    /// Largest k of a retried step that succeeded at dt/2^k (0: no step was retried).
    pub max_substep_halvings: u32,
    /// Mitochondria that docked (after t = 0) and that undocked ([`crate::motility`]).
    pub dockings: u64,
    pub undockings: u64,
    /// Motor switches (run ↔ pause, reversals).
    pub motor_switches: u64,
}

/// Why a run had to stop.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    #[error(
        "step {step} (t = {time_s:.4} s{}): {what} in the {term} {} on {object} {index} \
         ({} = {magnitude:.3e} reduced, moving it {moved:.3e} reduced in the step); state dumped \
         for `axonjam forces`",
        substep_note(*.substep, *.substeps),
        if *.term == PROPULSION { "term" } else { "force" },
        if *.term == PROPULSION { "|v|" } else { "|F|" },
    )]
    Runaway {
        /// The step (1-based) that ran away.
        step: u64,
        /// The end of the step, or of the sub-step, that ran away (reduced time).
        time_s: f64,
        /// The term that moved the object farthest: a force term, or [`PROPULSION`].
        term: &'static str,
        object: &'static str,
        index: usize,
        /// |F| of the force term, or |v| of the propulsion (reduced).
        magnitude: f64,
        /// The term's contribution to the displacement, |F|/γ·h or |v|·h (reduced length).
        moved: f64,
        /// Which sub-step (1-based) of `substeps` ran away; 1 of 1 when the step was not divided.
        substep: u64,
        /// Sub-steps the step was divided into when it ran away: 1, or 2^MAX_SUBSTEP_HALVINGS
        /// (every coarser division ran away first).
        substeps: u64,
        what: &'static str,
    },
    #[error("model not supported: {0}")]
    Unsupported(String),
}

/// One sample of the observables (docs/design.md "Observables").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    pub t: f64,
    pub n_beads: usize,
    pub n_mitochondria: usize,
    pub speeds: observe::Speeds,
    pub nematic_order: f64,
    pub shape_factor: f64,
    pub mean_chain_length: f64,
    pub fissions: u64,
    pub fusions: u64,
    pub exits: Exits,
    pub max_dilation: f64,
    pub leaked_beads: usize,
}

/// Membrane mechanics of a deformable axon.
#[derive(Clone, Debug)]
pub struct MembraneState {
    pub evaluator: MembraneEvaluator,
    /// The membrane forces of the last evaluation, as the integrator reads them.
    pub forces: StepForces,
    /// Reaction of the bead–membrane WCA on each node.
    pub wca: Vec<DVec3>,
    /// `membrane.contact = "faces"`: the triangles' contact (else the WCA is on the nodes).
    pub faces: Option<FaceContact>,
    /// The integrator's output buffer: the nodes' new positions, swapped with `Mesh::nodes` once
    /// every node has moved without running away (so that a failed step leaves the positions it
    /// was evaluated at).
    pub next_nodes: Vec<DVec3>,
}

impl MembraneState {
    /// The evaluator of `mesh`, zeroed buffers, and the faces contact if `contact` asks for it.
    fn of(mesh: &Mesh, contact: MembraneContact) -> Self {
        Self {
            evaluator: MembraneEvaluator::new(mesh),
            faces: (contact == MembraneContact::Faces)
                .then(|| FaceContact::new(&mesh.triangles, mesh.nodes.len())),
            forces: StepForces::default(),
            wca: vec![DVec3::ZERO; mesh.nodes.len()],
            next_nodes: mesh.nodes.clone(),
        }
    }
}

/// The whole state of a run. It serializes (serde) to everything a continued run needs for the
/// same bits as an uninterrupted one; after deserializing, call [`Simulation::restore_derived`].
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Simulation {
    pub model: Model,
    pub mito: Mitochondria,
    /// [`Mesh::for_axon`]: the whole cylinder of a deformable axon, the nodes only of a fixed one.
    /// Serialized as its node positions only: the rest is rebuilt by
    /// [`Simulation::restore_derived`].
    #[serde(with = "mesh_nodes")]
    pub mesh: Mesh,
    /// Velocity of each bead in its last Euler step.
    pub velocity: Vec<DVec3>,
    pub forces: BeadForces,
    /// Deformable axon: the membrane evaluator, its per-term node forces, and the WCA reaction.
    /// Not serialized: all of it is derived from the mesh's topology or recomputed every step,
    /// and [`Simulation::restore_derived`] rebuilds it.
    #[serde(skip)]
    pub membrane: Option<Box<MembraneState>>,
    /// Deformable axon whose nodes move every k > 1 steps (`RunSpec::membrane_interval`): the
    /// WCA impulse of the current block ([`mts`]).
    pub clock: Option<MembraneClock>,
    pub lists: VerletLists,
    pub injector: Injector,
    /// Steady traffic (`protocol.mode = "steady"`): the entrances and the statistics.
    pub traffic: Option<Box<Traffic>>,
    pub counters: Counters,
    pub step: u64,
    pub time: f64,
    injection_rng: Stream,
    fission_rng: Stream,
    fusion_rng: Stream,
    anchoring_rng: Stream,
    motor_rng: Stream,
    leave: Vec<bool>,
    /// Largest node displacement of the last step (bounds the node motion for the lists).
    node_step: f64,
    /// The integrator's bead velocities, applied once no bead or node ran away.
    next_velocity: Vec<DVec3>,
    /// The bonded neighbours before the lifecycle's events (scratch of [`Simulation::lifecycle`]).
    #[serde(skip)]
    bonded_before: Vec<[u32; 2]>,
}

impl Simulation {
    /// A run at t = 0 with its first injection event done.
    pub fn new(model: Model) -> Result<Self, SimError> {
        let mesh = Mesh::for_axon(&model.axon);
        let membrane = model
            .axon
            .deformable
            .then(|| Box::new(MembraneState::of(&mesh, model.axon.contact)));
        let injector = Injector::new(&model.protocol, &model.force, &model.axon);
        let clock = model
            .axon
            .deformable
            .then(|| MembraneClock::new(model.run.membrane_interval, mesh.nodes.len()))
            .flatten();
        let mut sim = Self {
            clock,
            injection_rng: Stream::new(model.seed, Purpose::Injection),
            fission_rng: Stream::new(model.seed, Purpose::Fission),
            fusion_rng: Stream::new(model.seed, Purpose::Fusion),
            anchoring_rng: Stream::new(model.seed, Purpose::Anchoring),
            motor_rng: Stream::new(model.seed, Purpose::Motors),
            mesh,
            mito: Mitochondria::new(),
            velocity: Vec::new(),
            forces: BeadForces::default(),
            membrane,
            lists: VerletLists::new(DEFAULT_SKIN, DEFAULT_NODE_SKIN),
            injector,
            traffic: Traffic::of(&model).map(Box::new),
            counters: Counters::default(),
            step: 0,
            time: 0.0,
            leave: Vec::new(),
            node_step: 0.0,
            next_velocity: Vec::new(),
            bonded_before: Vec::new(),
            model,
        };
        match sim.model.protocol.initial {
            InitialState::Empty => sim.inject(),
            InitialState::Filled => sim.fill()?,
        }
        Ok(sim)
    }

    /// Rebuilds what serialization leaves out (the membrane evaluator and its buffers, from the
    /// mesh; the bead-pair list is marked for a rebuild). The evaluator depends only on the mesh's topology and rest geometry, and every
    /// buffer is overwritten before it is read, so the next step has the same bits as in the
    /// run that was serialized.
    pub fn restore_derived(&mut self) -> Result<(), SimError> {
        let mut mesh = Mesh::for_axon(&self.model.axon);
        if mesh.nodes.len() != self.mesh.nodes.len() {
            return Err(SimError::Unsupported(format!(
                "a saved state with {} membrane nodes for a mesh of {}",
                self.mesh.nodes.len(),
                mesh.nodes.len()
            )));
        }
        mesh.nodes = std::mem::take(&mut self.mesh.nodes);
        self.mesh = mesh;
        self.membrane = self
            .model
            .axon
            .deformable
            .then(|| Box::new(MembraneState::of(&self.mesh, self.model.axon.contact)));
        Ok(())
    }

    fn inject(&mut self) {
        let before = self.mito.n_beads();
        if let Some(traffic) = self.traffic.as_deref_mut() {
            if traffic.enter_due(self.time, &self.model, &mut self.mito) > 0 {
                self.added_beads(before);
            }
            return;
        }
        let n = self.injector.inject_due(
            self.time,
            &self.model,
            &mut self.mito,
            &mut self.injection_rng,
        );
        if n > 0 {
            self.added_beads(before);
        }
    }

    /// The pre-filled start (`protocol.initial = "filled"`, [`Injector::fill`]).
    fn fill(&mut self) -> Result<(), SimError> {
        let before = self.mito.n_beads();
        self.injector
            .fill(&self.model, &mut self.mito, &mut self.injection_rng)
            .map_err(|slots| {
                SimError::Unsupported(format!(
                    "a filled start with {} chains in an axon that holds {slots}",
                    self.injector.target_mitochondria
                ))
            })?;
        // The stationary ones among them, before their first velocities are set.
        let fraction = self.model.motility.initial_stationary_fraction;
        let mut rng = Stream::new(self.model.seed, Purpose::InitialAnchoring);
        crate::motility::dock_initial(&mut self.mito, fraction, &mut rng);
        self.added_beads(before);
        Ok(())
    }

    /// Free velocities and list entries of the beads from `before` on, just added.
    fn added_beads(&mut self, before: usize) {
        for i in before..self.mito.n_beads() {
            let v = self.free_velocity(i);
            self.velocity.push(v);
        }
        self.lists.append_beads(self.mito.n_beads() - before);
    }

    /// True when generation has ended and every generated bead has left (never in steady
    /// traffic, whose entries go on to t_max).
    pub fn emptied(&self) -> bool {
        self.traffic.is_none() && self.injector.done && self.mito.n_beads() == 0
    }

    fn free_velocity(&self, i: usize) -> DVec3 {
        let (p, m) = (&self.model.force, &self.mito);
        let v_pause = self.model.motility.pause_speed;
        propulsion(m.direction[i], m.motion[i], p.v_a, p.v_r, v_pause)
    }

    /// True when the run is over: t ≥ t_max, or every generated bead has left (after generation
    /// ended) and `run.stop_when_empty` holds.
    pub fn finished(&self) -> bool {
        (self.model.run.stop_when_empty && self.emptied())
            || self.time >= self.model.run.t_max - 0.5 * self.model.run.dt
    }

    /// Evaluates the forces at the current state (rebuilding lists if needed).
    pub fn compute_forces(&mut self) {
        let node_motion = self.model.axon.deformable.then_some(self.node_step);
        self.node_step = 0.0;
        let (model, mito, mesh) = (&self.model, &self.mito, &self.mesh);
        let (lists, bead_out) = (&mut self.lists, &mut self.forces);
        let p = &model.force;
        // The faces contact finds a bead's triangles through the nodes within the cutoff plus
        // their own longest edge E (every vertex of a triangle within the cutoff is that near).
        // The lists reach one node skin farther, with E as measured when the node grid was
        // built: until the grid is built again the nodes move less than half a node skin, so
        // an E grows by less than one. (Measured again only after the nodes moved.)
        let moved = node_motion.is_some_and(|d| d > 0.0);
        let faces_on = self
            .membrane
            .as_deref_mut()
            .and_then(|m| m.faces.as_mut())
            .map(|f| f.longest_edge(&mesh.nodes, moved))
            .is_some();
        let node_cutoff = p.wca_cutoff() + if faces_on { lists.node_skin } else { 0.0 };
        // The lists, then the bead terms, against the nodes' positions (WCA reactions into
        // `node_wca` when the membrane moves). Returns whether a list was rebuilt.
        let mut beads = |node_wca: Option<&mut [DVec3]>, faces: Option<&mut FaceContact>| {
            let rebuilt = lists.update_with(
                &mito.pos,
                &mesh.nodes,
                node_motion,
                2.0 * p.r_m,
                node_cutoff,
                faces.as_deref().map(FaceContact::node_edges),
                Some(&mito.bonded),
            );
            bead_terms::<false>(model, mito, &mesh.nodes, lists, bead_out, node_wca, faces);
            rebuilt
        };
        let rebuilt = match self.membrane.as_deref_mut() {
            None => beads(None, None),
            Some(membrane) => {
                // The bead side (lists and bead terms, serial) and the membrane terms (parallel
                // over rings) read the same positions and write disjoint arrays, so they run
                // side by side: one thread starts on the beads while the other takes membrane
                // work, and both share what is left. Neither result depends on the scheduling.
                let MembraneState {
                    evaluator,
                    forces,
                    wca,
                    faces,
                    ..
                } = membrane;
                let faces = faces.as_mut();
                match self.clock.as_mut() {
                    None => {
                        let (bead_side, ()) = rayon::join(
                            || {
                                wca.iter_mut().for_each(|f| *f = DVec3::ZERO);
                                beads(Some(&mut wca[..]), faces)
                            },
                            || evaluator.evaluate_for_step(&mesh.nodes, p, forces),
                        );
                        bead_side
                    }
                    // The membrane clock: the reactions add up in the block's impulse (in a
                    // retried step, in `wca`, weighed in per sub-step), and the membrane is
                    // evaluated once, on the block's last step, at the nodes the block saw (a
                    // retry keeps that evaluation: the nodes have not moved).
                    Some(clock) => {
                        let evaluate = clock.moves_nodes(self.step) && !clock.retrying;
                        let target = if clock.retrying {
                            wca.iter_mut().for_each(|f| *f = DVec3::ZERO);
                            &mut wca[..]
                        } else {
                            &mut clock.impulse[..]
                        };
                        if evaluate {
                            let (bead_side, ()) = rayon::join(
                                || beads(Some(target), faces),
                                || evaluator.evaluate_for_step(&mesh.nodes, p, forces),
                            );
                            bead_side
                        } else {
                            beads(Some(target), faces)
                        }
                    }
                }
            }
        };
        if rebuilt {
            self.counters.list_builds += 1;
        }
    }

    /// Advances by one step. A step that runs away at dt is retried in sub-steps (module docs);
    /// only one that still runs away at dt/2^[`MAX_SUBSTEP_HALVINGS`] is an error, and then the
    /// state is the one the failing sub-step was evaluated at.
    pub fn step(&mut self) -> Result<(), SimError> {
        let dt = self.model.run.dt;
        let length = self.model.axon.length;
        if let Some(traffic) = self.traffic.as_deref_mut() {
            traffic.before_move(&self.mito.pos, length);
        }
        self.compute_forces();
        if let Err(runaway) = self.integrate(dt, true) {
            self.retry_in_substeps(dt, runaway)?;
        }
        self.step += 1;
        self.time = self.step as f64 * dt;
        if let Some(traffic) = self.traffic.as_deref_mut() {
            traffic.after_move(&self.mito.pos, &self.mito.direction, length);
        }
        self.lifecycle(dt);
        self.motility(dt);
        self.remove_exits();
        self.inject();
        if let Some(traffic) = self.traffic.as_deref_mut() {
            let (m, v, e) = (&self.mito, &self.velocity, &self.counters.exits);
            traffic.after_step(self.step, self.time, &self.model, m, v, e);
        }
        Ok(())
    }

    /// Redoes a step that ran away at dt from its start, in 2^k sub-steps of dt/2^k for
    /// k = 1, 2, …, [`MAX_SUBSTEP_HALVINGS`], until one division runs through. Each sub-step is a
    /// force evaluation and an integration of beads and nodes, exactly a step of dt/2^k without
    /// the lifecycle events. The recorded velocity becomes the displacement over the step / dt.
    fn retry_in_substeps(&mut self, dt: f64, runaway: SimError) -> Result<(), SimError> {
        // A failed integration moves nothing, so this is the state at the start of the step, and
        // the forces of the failed attempt are those of the first sub-step.
        let start_beads = self.mito.pos.clone();
        let start_nodes = self.membrane.is_some().then(|| self.mesh.nodes.clone());
        if self.clock.is_some() {
            // The reactions of the failed attempt, again, into the per-step buffer: the impulse
            // before the step is the impulse without them.
            if let Some(c) = self.clock.as_mut() {
                c.retrying = true;
            }
            self.compute_forces();
            if let (Some(c), Some(m)) = (self.clock.as_mut(), self.membrane.as_deref()) {
                c.begin_retry(&m.wca);
            }
        }
        let result = self.divide(dt, start_beads, start_nodes, runaway);
        if let Some(c) = self.clock.as_mut() {
            c.end_retry();
        }
        result
    }

    /// The divisions of [`Simulation::retry_in_substeps`], from the start state.
    fn divide(
        &mut self,
        dt: f64,
        start_beads: Vec<DVec3>,
        start_nodes: Option<Vec<DVec3>>,
        mut runaway: SimError,
    ) -> Result<(), SimError> {
        for k in 1..=MAX_SUBSTEP_HALVINGS {
            let n = 1u64 << k;
            let h = dt / n as f64;
            if k > 1 {
                self.mito.pos.copy_from_slice(&start_beads);
                if let Some(nodes) = &start_nodes {
                    self.mesh.nodes.copy_from_slice(nodes);
                }
                // The nodes are back where the step started: no farther from where the node grid
                // was built than the lists' accumulated motion bound already allows.
                self.node_step = 0.0;
                if let Some(f) = self.membrane.as_deref_mut().and_then(|m| m.faces.as_mut()) {
                    f.forget_edges();
                }
                self.compute_forces();
            }
            if let Some(c) = self.clock.as_mut() {
                c.restart_division();
            }
            match self.substeps(dt, h, n) {
                Ok(()) => {
                    let c = &mut self.counters;
                    c.retried_steps += 1;
                    c.substeps += n;
                    c.max_substep_halvings = c.max_substep_halvings.max(k);
                    let moved = self.mito.pos.iter().zip(&start_beads);
                    for (v, (p, p0)) in self.velocity.iter_mut().zip(moved) {
                        *v = (*p - *p0) / dt;
                    }
                    return Ok(());
                }
                Err(e) => runaway = e,
            }
        }
        Err(runaway)
    }

    /// `n` sub-steps of `h` (= dt/n) from the current state, whose forces are evaluated.
    fn substeps(&mut self, dt: f64, h: f64, n: u64) -> Result<(), SimError> {
        for j in 1..=n {
            if j > 1 {
                self.compute_forces();
            }
            if let (Some(c), Some(m)) = (self.clock.as_mut(), self.membrane.as_deref()) {
                c.weigh_in(&m.wca, h / dt);
            }
            if let Err(mut e) = self.integrate(h, j == n) {
                if let SimError::Runaway {
                    time_s,
                    substep,
                    substeps,
                    ..
                } = &mut e
                {
                    (*time_s, *substep, *substeps) = (self.time + j as f64 * h, j, n);
                }
                return Err(e);
            }
        }
        Ok(())
    }

    /// One Euler update by `h` of every bead and free node, from the evaluated forces. Two
    /// phases: every displacement is computed and checked, and only if none runs away are they
    /// applied, so a runaway leaves the state exactly as it was evaluated. With the membrane
    /// clock the nodes move only in the last (sub-)step (`last`) of a block's last step, by
    /// (k·F + J)·dt/γ_a ([`mts`]).
    fn integrate(&mut self, h: f64, last: bool) -> Result<(), SimError> {
        // F·(1/γ): one division a step rather than three a bead (a power-of-two γ, such as the
        // paper's 1, gives the quotient's bits).
        let inv_gamma = 1.0 / self.model.force.gamma_m;
        let limit = RUNAWAY_DISPLACEMENT_IN_R_M * self.model.force.r_m;
        let n_beads = self.mito.n_beads();
        let f = &self.forces;
        let totals = f.spring.iter().zip(&f.bend).zip(&f.steric).zip(&f.wca);
        let (v_a, v_r) = (self.model.force.v_a, self.model.force.v_r);
        let limit2 = limit * limit;
        // Every bead's velocity in one branch-free loop; only if one ran away, the first that
        // did (the one a loop stopping there would report).
        self.next_velocity.resize(n_beads, DVec3::ZERO);
        let mut ran_away = false;
        let mut written = 0;
        // BeadForces::total and the propulsion, without the indexing: one loop per case, so
        // that the paper's (every bead running, no tether) reads no motion and no tether.
        let m = &self.mito;
        let v_pause = self.model.motility.pause_speed;
        // Writes the bead's velocity; whether it runs away.
        let step = |next: &mut DVec3, force: DVec3, drive: DVec3| {
            let v = force * inv_gamma + drive;
            *next = v;
            runs_away((v * h).length_squared(), limit2)
        };
        let beads = self.next_velocity.iter_mut().zip(totals.zip(&m.direction));
        if m.all_running() {
            for (next, ((((s, b), st), w), d)) in beads {
                let drive = propulsion(*d, Motion::Running, v_a, v_r, 0.0);
                ran_away |= step(next, *s + *b + *st + *w, drive);
                written += 1;
            }
        } else if f.tether.is_empty() {
            for ((next, ((((s, b), st), w), d)), mo) in beads.zip(&m.motion) {
                let drive = propulsion(*d, *mo, v_a, v_r, v_pause);
                ran_away |= step(next, *s + *b + *st + *w, drive);
                written += 1;
            }
        } else {
            for (((next, ((((s, b), st), w), d)), mo), t) in beads.zip(&m.motion).zip(&f.tether) {
                let drive = propulsion(*d, *mo, v_a, v_r, v_pause);
                ran_away |= step(next, (*s + *b + *st + *w) + *t, drive);
                written += 1;
            }
        }
        assert_eq!(written, n_beads, "a force array is short");
        if ran_away {
            let (i, v) = self
                .next_velocity
                .iter()
                .enumerate()
                .find(|(_, v)| runs_away((**v * h).length_squared(), limit2))
                .expect("a bead ran away");
            return Err(self.runaway(i, *v * h, h));
        }
        let mut node_step = 0.0;
        // The nodes' step: the force's multiplier, the reaction, and h/γ_a.
        let node_move = match (self.membrane.as_deref_mut(), self.clock.as_ref()) {
            (None, _) => None,
            (Some(m), None) => Some((m, 1.0, None, h)),
            (Some(m), Some(c)) => (last && c.moves_nodes(self.step)).then(|| {
                let dt = self.model.run.dt;
                (m, c.interval as f64, Some(&c.impulse[..]), dt)
            }),
        };
        let moves_nodes = node_move.is_some();
        if let Some((m, scale, impulse, node_h)) = node_move {
            let inv_gamma = node_h / self.model.force.gamma_a;
            let (clamped, nodes) = (&self.mesh.clamped, &self.mesh.nodes);
            let MembraneState {
                evaluator,
                forces,
                wca,
                next_nodes,
                ..
            } = m;
            let (forces, wca) = (&*forces, impulse.unwrap_or(&wca[..]));
            let limit2 = limit * limit;
            // Nodes are independent: chunks in parallel. A chunk moves all its nodes in one
            // branch-free loop (LLVM vectorises it), then, only if one ran away, finds its
            // first runaway; the lowest-index runaway over the chunks is reported (the one a
            // serial loop would find). Each chunk also returns its largest squared step, for the
            // neighbour lists' motion bound.
            let move_chunk = |(c, next): (usize, &mut [DVec3])| -> (Option<(usize, DVec3)>, f64) {
                let range = c * INTEGRATE_CHUNK..c * INTEGRATE_CHUNK + next.len();
                let len = next.len();
                let membrane = forces.nodes(range.clone());
                let (wca, old, clamped) = (
                    &wca[range.clone()],
                    &nodes[range.clone()],
                    &clamped[range.clone()],
                );
                // Zipped below (no bounds checks), so a length mismatch would drop nodes.
                assert!(membrane.len() == len && wca.len() == len);
                assert!(old.len() == len && clamped.len() == len);
                // Each node's step and whether it is clamped.
                let steps = || {
                    membrane
                        .iter()
                        .zip(wca)
                        .map(|(f, w)| (f * scale + *w) * inv_gamma)
                        .zip(clamped)
                };
                let mut largest2 = 0.0f64;
                let mut runaway = false;
                for ((new, &old), (dx, &clamped)) in next.iter_mut().zip(old).zip(steps()) {
                    let moved2 = if clamped { 0.0 } else { dx.length_squared() };
                    runaway |= runs_away(moved2, limit2);
                    largest2 = largest2.max(moved2);
                    *new = if clamped { old } else { old + dx };
                }
                if !runaway {
                    return (None, largest2);
                }
                let first = steps().enumerate().find(|(_, (dx, clamped))| {
                    !**clamped && runs_away(dx.length_squared(), limit2)
                });
                (first.map(|(k, (dx, _))| (range.start + k, dx)), largest2)
            };
            let chunks: Vec<(Option<(usize, DVec3)>, f64)> = next_nodes
                .par_chunks_mut(INTEGRATE_CHUNK)
                .enumerate()
                .map(move_chunk)
                .collect();
            if let Some((i, dx)) = chunks.iter().find_map(|c| c.0) {
                let at = (scale * node_h, self.step, self.time + h);
                let w = wca[i] / scale;
                let mut e = node_runaway(evaluator, w, nodes, &self.model.force, i, dx, at);
                if let (SimError::Runaway { what, .. }, true) = (&mut e, scale > 1.0) {
                    if dx.is_finite() {
                        *what = "a displacement larger than r_m in one membrane step (k·dt, \
                                 run.membrane_interval_steps)";
                    }
                }
                return Err(e);
            }
            // √ of the largest square: the largest length, bit for bit (√ is monotonic and
            // correctly rounded).
            node_step = chunks.iter().fold(0.0f64, |a, c| a.max(c.1)).sqrt();
        }
        // Nothing ran away: apply.
        self.velocity.resize(n_beads, DVec3::ZERO);
        let new = self.velocity.iter_mut().zip(&mut self.mito.pos);
        for ((v, p), &next) in new.zip(&self.next_velocity) {
            *v = next;
            *p += next * h;
        }
        if let (Some(m), true) = (self.membrane.as_deref_mut(), moves_nodes) {
            self.node_step = node_step;
            std::mem::swap(&mut self.mesh.nodes, &mut m.next_nodes);
            if let Some(c) = self.clock.as_mut() {
                c.reset();
            }
        }
        Ok(())
    }

    /// Names the term that moved bead `i` farthest in its step `dx` of `h`: the force terms
    /// (|F|/γ_m·h each) and the propulsion (|v|·h); a non-finite force comes first.
    fn runaway(&self, i: usize, dx: DVec3, h: f64) -> SimError {
        let v_self = self.free_velocity(i).length();
        let (mut term, mut magnitude, mut moved) = (PROPULSION, v_self, v_self * h);
        for t in BeadForces::TERMS {
            let Some(f) = self.forces.term(t).get(i).map(|f| f.length()) else {
                continue;
            };
            let by = f / self.model.force.gamma_m * h;
            if !by.is_finite() {
                (term, magnitude, moved) = (t.name(), f, by);
                break;
            }
            if by > moved {
                (term, magnitude, moved) = (t.name(), f, by);
            }
        }
        SimError::Runaway {
            step: self.step + 1,
            time_s: self.time + h,
            term,
            object: "bead",
            index: i,
            magnitude,
            moved,
            substep: 1,
            substeps: 1,
            what: if dx.is_finite() {
                "a displacement larger than r_m in one step"
            } else {
                "a non-finite value (NaN or infinity)"
            },
        }
    }

    /// Fission, then fusion, each from its own stream. Bead indices do not change, so the
    /// neighbour lists stay valid once the pair list has the pairs of broken bonds back and
    /// has lost those of new ones ([`VerletLists::rebond`]).
    fn lifecycle(&mut self, dt: f64) {
        let lc = &self.model.lifecycle;
        if lc.fission_rate <= 0.0 && lc.fusion_rate <= 0.0 {
            return;
        }
        let before = self.counters.fissions + self.counters.fusions;
        self.bonded_before.clone_from(&self.mito.bonded);
        if lc.fission_rate > 0.0 {
            let n = crate::lifecycle::fission::step(
                &mut self.mito,
                lc.fission_rate * dt,
                &mut self.fission_rng,
            );
            self.counters.fissions += n as u64;
        }
        if lc.fusion_rate > 0.0 {
            let out = crate::lifecycle::fusion::step(
                &mut self.mito,
                lc,
                self.model.force.r_m,
                dt,
                &mut self.fusion_rng,
            );
            self.counters.fusions += out.events as u64;
            self.counters.mixed_fusions += out.mixed_events as u64;
        }
        if self.counters.fissions + self.counters.fusions != before {
            self.lists.rebond(&self.bonded_before, &self.mito.bonded);
        }
    }

    /// Docking, undocking and motor switching ([`crate::motility`]), each from its own stream.
    fn motility(&mut self, dt: f64) {
        let spec = &self.model.motility;
        if !(spec.anchoring() || spec.switches()) {
            return;
        }
        let (a, m) = (&mut self.anchoring_rng, &mut self.motor_rng);
        let t = crate::motility::step(&mut self.mito, spec, dt, a, m);
        self.counters.dockings += t.docked;
        self.counters.undockings += t.undocked;
        self.counters.motor_switches += t.switched;
    }

    fn remove_exits(&mut self) {
        let n = mark_exits(
            self.model.protocol.exit,
            self.model.axon.length,
            &mut self.mito.pos,
            &self.mito.direction,
            &mut self.leave,
            &mut self.counters.exits,
        );
        if n > 0 {
            let mut k = 0;
            let leave = &self.leave;
            self.velocity.retain(|_| {
                k += 1;
                !leave[k - 1]
            });
            self.mito.remove_beads(&self.leave);
            self.lists.remove_beads(&self.leave);
        }
    }

    /// The observables now.
    pub fn sample(&self) -> Sample {
        let m = &self.mito;
        Sample {
            t: self.time,
            n_beads: m.n_beads(),
            n_mitochondria: m.chains.len(),
            speeds: observe::speeds(&self.velocity, &m.direction),
            nematic_order: observe::nematic_order(&m.pos, &m.bonds),
            shape_factor: observe::shape_factor(m, self.model.force.r_m),
            mean_chain_length: observe::mean_chain_length(m),
            fissions: self.counters.fissions,
            fusions: self.counters.fusions,
            exits: self.counters.exits,
            max_dilation: if self.model.axon.deformable {
                observe::max_dilation(&self.mesh)
            } else {
                0.0
            },
            leaked_beads: observe::leaked_beads(&m.pos, &self.mesh, self.model.axon.deformable),
        }
    }

    /// Reference propulsion speed v0 for the relief threshold: the mean of v_a and v_r.
    pub fn reference_speed(&self) -> f64 {
        0.5 * (self.model.force.v_a + self.model.force.v_r)
    }
}

/// Serde of [`super::Simulation::mesh`]: the node positions only (the topology and rest geometry
/// are those of [`Mesh::for_axon`]; [`super::Simulation::restore_derived`] puts the nodes back).
mod mesh_nodes {
    use crate::mesh::Mesh;
    use glam::DVec3;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(mesh: &Mesh, s: S) -> Result<S::Ok, S::Error> {
        mesh.nodes.serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Mesh, D::Error> {
        let nodes = Vec::<DVec3>::deserialize(d)?;
        Ok(Mesh {
            nodes,
            ..Mesh::default()
        })
    }
}
