//! Mitochondria: beads and the chains they form, with the derived topology the forces use.
//!
//! The chains are the source of truth: each [`Chain`] lists its beads in order along the chain.
//! After any change of membership (injection, removal, fission, fusion), call
//! [`Mitochondria::rebuild_topology`], which derives bonds, bending triples and per-bead chain,
//! direction and bonded neighbours. [`Mitochondria::check_invariants`] states what must hold.

use glam::DVec3;
use serde::{Deserialize, Serialize};

/// Anterograde (+x̂, towards the synapse) or retrograde (−x̂, towards the soma).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Direction {
    Anterograde,
    Retrograde,
}

impl Direction {
    /// +1 or −1, the sign of the propulsion along x.
    pub fn sign(self) -> f64 {
        match self {
            Direction::Anterograde => 1.0,
            Direction::Retrograde => -1.0,
        }
    }
    pub fn as_i8(self) -> i8 {
        match self {
            Direction::Anterograde => 1,
            Direction::Retrograde => -1,
        }
    }
    pub fn from_sign(s: i64) -> Option<Self> {
        match s {
            1 => Some(Direction::Anterograde),
            -1 => Some(Direction::Retrograde),
            _ => None,
        }
    }
    /// Type index used in trajectories (0 anterograde, 1 retrograde).
    pub fn type_id(self) -> u32 {
        match self {
            Direction::Anterograde => 0,
            Direction::Retrograde => 1,
        }
    }
}

/// What a mitochondrion's motors do now (docs/biology.md): the states of the motor-switching
/// chain and the anchored state ([`crate::motility`]). The paper's model: every mitochondrion
/// runs, in one direction, for the whole run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Motion {
    /// Self-propelled at its direction's run speed (v_a or v_r).
    #[default]
    Running,
    /// Self-propelled at the pause speed, along its direction (the direction of its last run).
    Paused,
    /// Anchored: no self-propulsion; each bead tethered to its anchor point
    /// ([`Mitochondria::anchor`], [`crate::force::tether`]). Its direction is kept for when it
    /// undocks.
    Docked,
}

impl Motion {
    /// The name written in `tracks.csv` (`run`, `pause`, `docked`).
    pub fn name(self) -> &'static str {
        match self {
            Motion::Running => "run",
            Motion::Paused => "pause",
            Motion::Docked => "docked",
        }
    }
}

/// One mitochondrion: a path of beads.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Chain {
    /// Unique over the run; fission and fusion give the products new ids.
    pub id: u64,
    /// Its run direction: the direction it runs in, or ran in last when paused or docked.
    pub direction: Direction,
    /// Bead indices in order along the chain.
    pub beads: Vec<u32>,
    /// Running, paused or docked.
    pub motion: Motion,
}

/// What changed the identity of mitochondria (one entry of [`Mitochondria::events`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum LineageKind {
    /// One chain split in two at a bond (`crate::lifecycle::fission`).
    Fission,
    /// Two chains joined end to end (`crate::lifecycle::fusion`).
    Fusion,
    /// A chain lost an interior bead through an end of the axon and fell into pieces
    /// ([`Mitochondria::remove_beads`]).
    ExitSplit,
}

impl LineageKind {
    /// The name written in `lineage.csv`.
    pub fn name(self) -> &'static str {
        match self {
            LineageKind::Fission => "fission",
            LineageKind::Fusion => "fusion",
            LineageKind::ExitSplit => "exit_split",
        }
    }
}

/// One identity change: the chain ids that ended and the ids that began.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct LineageEvent {
    pub kind: LineageKind,
    pub parents: Vec<u64>,
    pub children: Vec<u64>,
}

/// "No bonded neighbour" marker in [`Mitochondria::bonded`].
pub const NONE: u32 = u32::MAX;

/// All beads and chains.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Mitochondria {
    pub pos: Vec<DVec3>,
    /// Unique id of each bead (given at injection, never reused).
    pub bead_id: Vec<u64>,
    /// Anchor point of each bead: where it was when its mitochondrion docked (read only for the
    /// beads of [`Motion::Docked`] chains; a bead never docked holds its position at injection).
    pub anchor: Vec<DVec3>,
    pub chains: Vec<Chain>,
    // ---- derived by rebuild_topology ----
    /// Chain index (into `chains`) of each bead.
    pub chain_of: Vec<u32>,
    /// Direction of each bead (its chain's).
    pub direction: Vec<Direction>,
    /// Motion of each bead (its chain's).
    pub motion: Vec<Motion>,
    /// The beads of docked chains, in index order (the tether's list).
    pub tethered: Vec<u32>,
    /// Beads whose chain is not running (paused or docked): 0 in the paper's model, where the
    /// step takes its plain propulsion loop ([`Mitochondria::all_running`]).
    pub not_running: usize,
    /// The up to two bonded neighbours of each bead ([`NONE`] if absent).
    pub bonded: Vec<[u32; 2]>,
    /// Consecutive pairs (a, b) of every chain.
    pub bonds: Vec<[u32; 2]>,
    /// Bending triples (j, i, k): i the middle bead, j before and k after it.
    pub triples: Vec<[u32; 3]>,
    next_chain_id: u64,
    next_bead_id: u64,
    /// Identity changes since the output last drained them ([`Mitochondria::drain_events`]):
    /// appended by fission, fusion and exit splits, read by no force or rule, so they change
    /// no result. Kept in checkpoints so that a continued run writes the same lineage.
    pub events: Vec<LineageEvent>,
}

impl Mitochondria {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn n_beads(&self) -> usize {
        self.pos.len()
    }

    /// Takes the identity changes recorded so far, oldest first.
    pub fn drain_events(&mut self) -> Vec<LineageEvent> {
        std::mem::take(&mut self.events)
    }

    /// A fresh chain id.
    pub fn new_chain_id(&mut self) -> u64 {
        let id = self.next_chain_id;
        self.next_chain_id += 1;
        id
    }

    /// Appends a chain with the given bead positions (in order); returns its chain index.
    pub fn add_chain(&mut self, positions: &[DVec3], direction: Direction) -> usize {
        self.push_chain(positions, direction);
        self.rebuild_topology();
        self.chains.len() - 1
    }

    /// Appends chains as [`Mitochondria::add_chain`] one after the other would (the same ids and
    /// order), deriving the topology once.
    pub fn add_chains<'a>(&mut self, chains: impl IntoIterator<Item = (&'a [DVec3], Direction)>) {
        for (positions, direction) in chains {
            self.push_chain(positions, direction);
        }
        self.rebuild_topology();
    }

    fn push_chain(&mut self, positions: &[DVec3], direction: Direction) {
        let mut beads = Vec::with_capacity(positions.len());
        for &p in positions {
            beads.push(self.pos.len() as u32);
            self.pos.push(p);
            self.anchor.push(p);
            self.bead_id.push(self.next_bead_id);
            self.next_bead_id += 1;
        }
        let id = self.new_chain_id();
        self.chains.push(Chain {
            id,
            direction,
            beads,
            motion: Motion::Running,
        });
    }

    /// Builds a state from explicit positions and chains (force-check input). Beads that are in no
    /// chain become single-bead anterograde chains would be wrong, so every bead must be listed.
    pub fn from_parts(pos: Vec<DVec3>, chains: Vec<(Direction, Vec<u32>)>) -> Result<Self, String> {
        let n = pos.len();
        let mut seen = vec![false; n];
        for (ci, (_, beads)) in chains.iter().enumerate() {
            if beads.is_empty() {
                return Err(format!("chains[{ci}] has no beads"));
            }
            for &b in beads {
                let Some(s) = seen.get_mut(b as usize) else {
                    return Err(format!(
                        "chains[{ci}] lists bead {b}, but there are {n} beads"
                    ));
                };
                if *s {
                    return Err(format!(
                        "bead {b} is listed in more than one chain (or twice)"
                    ));
                }
                *s = true;
            }
        }
        if let Some(b) = seen.iter().position(|s| !s) {
            return Err(format!(
                "bead {b} is in no chain; every bead must belong to one"
            ));
        }
        let mut m = Self {
            bead_id: (0..n as u64).collect(),
            anchor: pos.clone(),
            pos,
            next_bead_id: n as u64,
            ..Self::default()
        };
        for (direction, beads) in chains {
            let id = m.new_chain_id();
            m.chains.push(Chain {
                id,
                direction,
                beads,
                motion: Motion::Running,
            });
        }
        m.rebuild_topology();
        Ok(m)
    }

    /// Recomputes every derived array from `chains`.
    pub fn rebuild_topology(&mut self) {
        let n = self.pos.len();
        self.chain_of.clear();
        self.chain_of.resize(n, NONE);
        self.direction.clear();
        self.direction.resize(n, Direction::Anterograde);
        self.motion.clear();
        self.motion.resize(n, Motion::Running);
        self.tethered.clear();
        self.bonded.clear();
        self.bonded.resize(n, [NONE, NONE]);
        self.bonds.clear();
        self.triples.clear();
        for (ci, chain) in self.chains.iter().enumerate() {
            for (k, &b) in chain.beads.iter().enumerate() {
                let b = b as usize;
                self.chain_of[b] = ci as u32;
                self.direction[b] = chain.direction;
                self.motion[b] = chain.motion;
                let prev = if k > 0 { chain.beads[k - 1] } else { NONE };
                let next = chain.beads.get(k + 1).copied().unwrap_or(NONE);
                self.bonded[b] = [prev, next];
            }
            for w in chain.beads.windows(2) {
                self.bonds.push([w[0], w[1]]);
            }
            for w in chain.beads.windows(3) {
                self.triples.push([w[0], w[1], w[2]]);
            }
        }
        self.derive_motion_lists();
    }

    /// `tethered` and `not_running` from the per-bead motion.
    fn derive_motion_lists(&mut self) {
        let motion = &self.motion;
        self.tethered.clear();
        self.tethered
            .extend((0..motion.len() as u32).filter(|&b| motion[b as usize] == Motion::Docked));
        self.not_running = motion.iter().filter(|&&m| m != Motion::Running).count();
    }

    /// Whether every mitochondrion runs (none paused or docked).
    #[inline]
    pub fn all_running(&self) -> bool {
        self.not_running == 0
    }

    /// Sets chain `ci`'s motion (and its beads' derived motion); a chain that docks is anchored
    /// where its beads are now.
    pub fn set_motion(&mut self, ci: usize, motion: Motion) {
        let chain = &mut self.chains[ci];
        if chain.motion == motion {
            return;
        }
        let docks = motion == Motion::Docked;
        chain.motion = motion;
        for &b in &chain.beads {
            let b = b as usize;
            self.motion[b] = motion;
            if docks {
                self.anchor[b] = self.pos[b];
            }
        }
        self.derive_motion_lists();
    }

    /// Sets chain `ci`'s run direction (and its beads' derived direction).
    pub fn set_direction(&mut self, ci: usize, direction: Direction) {
        self.chains[ci].direction = direction;
        for &b in &self.chains[ci].beads {
            self.direction[b as usize] = direction;
        }
    }

    /// Number of chains in `motion`.
    pub fn count_in(&self, motion: Motion) -> usize {
        self.chains.iter().filter(|c| c.motion == motion).count()
    }

    /// Whether beads a and b are consecutive in one chain (excluded from steric repulsion).
    #[inline]
    pub fn are_bonded(&self, a: usize, b: usize) -> bool {
        let nb = self.bonded[a];
        nb[0] == b as u32 || nb[1] == b as u32
    }

    /// Removes the beads for which `leave` is true. A chain losing an interior bead splits; its
    /// pieces get new chain ids (the piece keeping the old id would be arbitrary), a chain losing
    /// only end beads keeps its id. Returns the number of beads removed.
    pub fn remove_beads(&mut self, leave: &[bool]) -> usize {
        assert_eq!(leave.len(), self.pos.len());
        let removed = leave.iter().filter(|&&l| l).count();
        if removed == 0 {
            return 0;
        }
        // Old index → new index.
        let mut remap = vec![NONE; self.pos.len()];
        let mut next = 0u32;
        for (i, &l) in leave.iter().enumerate() {
            if !l {
                remap[i] = next;
                next += 1;
            }
        }
        let old_chains = std::mem::take(&mut self.chains);
        for chain in old_chains {
            let pieces: Vec<Vec<u32>> = chain
                .beads
                .split(|&b| leave[b as usize])
                .filter(|p| !p.is_empty())
                .map(|p| p.iter().map(|&b| remap[b as usize]).collect())
                .collect();
            let split = pieces.len() > 1;
            let mut children = Vec::new();
            for beads in pieces {
                let id = if split { self.new_chain_id() } else { chain.id };
                if split {
                    children.push(id);
                }
                self.chains.push(Chain {
                    id,
                    direction: chain.direction,
                    beads,
                    motion: chain.motion,
                });
            }
            if split {
                self.events.push(LineageEvent {
                    kind: LineageKind::ExitSplit,
                    parents: vec![chain.id],
                    children,
                });
            }
        }
        let mut k = 0;
        self.pos.retain(|_| {
            k += 1;
            !leave[k - 1]
        });
        let mut k = 0;
        self.bead_id.retain(|_| {
            k += 1;
            !leave[k - 1]
        });
        let mut k = 0;
        self.anchor.retain(|_| {
            k += 1;
            !leave[k - 1]
        });
        self.rebuild_topology();
        removed
    }

    /// Checks the bookkeeping: every bead in exactly one chain, chains non-empty paths, chain ids
    /// unique, derived arrays consistent with the chains. Returns the first violation.
    pub fn check_invariants(&self) -> Result<(), String> {
        let n = self.pos.len();
        if self.bead_id.len() != n
            || self.anchor.len() != n
            || self.chain_of.len() != n
            || self.bonded.len() != n
            || self.motion.len() != n
        {
            return Err("per-bead arrays have different lengths".into());
        }
        let mut seen = vec![false; n];
        let mut ids = std::collections::HashSet::new();
        let mut bonds = 0;
        let mut triples = 0;
        for (ci, c) in self.chains.iter().enumerate() {
            if c.beads.is_empty() {
                return Err(format!("chain {ci} is empty"));
            }
            if !ids.insert(c.id) {
                return Err(format!("chain id {} used twice", c.id));
            }
            for (k, &b) in c.beads.iter().enumerate() {
                let b = b as usize;
                if b >= n || seen[b] {
                    return Err(format!("bead {b} missing or in two chains"));
                }
                seen[b] = true;
                if self.chain_of[b] != ci as u32
                    || self.direction[b] != c.direction
                    || self.motion[b] != c.motion
                {
                    return Err(format!("bead {b}: stale chain, direction or motion"));
                }
                let prev = if k > 0 { c.beads[k - 1] } else { NONE };
                let next = c.beads.get(k + 1).copied().unwrap_or(NONE);
                if self.bonded[b] != [prev, next] {
                    return Err(format!("bead {b}: stale bonded neighbours"));
                }
            }
            bonds += c.beads.len() - 1;
            triples += c.beads.len().saturating_sub(2);
        }
        if let Some(b) = seen.iter().position(|s| !s) {
            return Err(format!("bead {b} in no chain"));
        }
        if bonds != self.bonds.len() || triples != self.triples.len() {
            return Err("bond or triple count stale".into());
        }
        let tethered = (0..n as u32).filter(|&b| self.motion[b as usize] == Motion::Docked);
        if !tethered.eq(self.tethered.iter().copied()) {
            return Err("tethered beads stale".into());
        }
        if self.not_running
            != self
                .motion
                .iter()
                .filter(|&&m| m != Motion::Running)
                .count()
        {
            return Err("count of beads not running stale".into());
        }
        let mut bead_ids = std::collections::HashSet::new();
        if !self.bead_id.iter().all(|id| bead_ids.insert(*id)) {
            return Err("bead id used twice".into());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(n: usize, y: f64) -> Vec<DVec3> {
        (0..n).map(|i| DVec3::new(i as f64 * 0.5, y, 0.0)).collect()
    }

    #[test]
    fn removing_an_interior_bead_splits_the_chain() {
        let mut m = Mitochondria::new();
        m.add_chain(&line(5, 0.0), Direction::Anterograde);
        m.add_chain(&line(3, 1.0), Direction::Retrograde);
        let mut leave = vec![false; 8];
        leave[2] = true; // middle of the first chain
        leave[7] = true; // end of the second
        assert_eq!(m.remove_beads(&leave), 2);
        m.check_invariants().unwrap();
        assert_eq!(m.n_beads(), 6);
        let lens: Vec<usize> = m.chains.iter().map(|c| c.beads.len()).collect();
        assert_eq!(lens, vec![2, 2, 2]);
        // The shortened retrograde chain keeps its id; the split pieces get new ones.
        assert_eq!(m.chains[2].id, 1);
        assert!(m.chains[0].id > 1 && m.chains[1].id > 1 && m.chains[0].id != m.chains[1].id);
        assert_eq!(m.bonds.len(), 3);
        assert_eq!(m.triples.len(), 0);
        // The split is in the lineage (the shortened chain, keeping its id, is not).
        assert_eq!(
            m.drain_events(),
            [LineageEvent {
                kind: LineageKind::ExitSplit,
                parents: vec![0],
                children: vec![m.chains[0].id, m.chains[1].id],
            }]
        );
    }

    #[test]
    fn from_parts_rejects_bad_chains() {
        let pos = line(3, 0.0);
        assert!(
            Mitochondria::from_parts(pos.clone(), vec![(Direction::Anterograde, vec![0, 1])])
                .unwrap_err()
                .contains("bead 2 is in no chain")
        );
        assert!(Mitochondria::from_parts(
            pos.clone(),
            vec![(Direction::Anterograde, vec![0, 1, 2, 1])]
        )
        .unwrap_err()
        .contains("more than one chain"));
        assert!(
            Mitochondria::from_parts(pos, vec![(Direction::Anterograde, vec![0, 1, 5])])
                .unwrap_err()
                .contains("there are 3 beads")
        );
    }
}
