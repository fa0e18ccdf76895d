//! The membrane clock: multiple time stepping of a deformable axon (`run.membrane_interval_steps`
//! = k > 1).
//!
//! The steps are grouped in blocks of k, the last one of each block the step s with s ≡ 0 mod k
//! (1-based). Within a block the nodes stand still: the beads move every step against them, and
//! the bead–node WCA reaction of each (sub-)step is summed per node, weighted by its length in
//! units of dt, into the block's impulse J. On the block's last step the membrane forces are
//! evaluated (at the nodes the whole block saw) and the free nodes make one Euler step of k·dt:
//!
//! Δr = (k·F_membrane + J) · dt/γ_a,
//!
//! which moves each node by the impulse the WCA gave it over the block, plus k steps of its
//! membrane force; J is then zeroed. A step of the block retried in sub-steps (bead runaway)
//! counts each sub-step's reaction with weight h/dt, so the impulse stays the one of the motion
//! the beads actually made. The per-step cost is the bead side on still nodes (as on a fixed axon,
//! plus the reactions) and one membrane evaluation and node step per k steps. k = 1 is the plain
//! step (nodes move every step with the forces of that step), bit for bit.

use glam::DVec3;
use serde::{Deserialize, Serialize};

/// The state a block carries from step to step (serialized with the simulation, so a run resumed
/// within a block continues with the same bits).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct MembraneClock {
    /// k: the nodes move every `interval` steps.
    pub interval: u64,
    /// Σ over the block's (sub-)steps so far of (h/dt)·F_WCA on each node (reduced force).
    pub impulse: Vec<DVec3>,
    /// Set while a step is being retried in sub-steps: the reactions then go to the per-step
    /// buffer and are weighed into `impulse` by [`MembraneClock::weigh_in`].
    #[serde(skip)]
    pub(super) retrying: bool,
    /// The impulse at the start of the step being retried (each division restarts from it).
    #[serde(skip)]
    pub(super) at_step_start: Vec<DVec3>,
}

impl MembraneClock {
    /// The clock of a mesh of `n_nodes` nodes moving every `interval` steps; `None` for 1 (the
    /// plain step).
    pub fn new(interval: u64, n_nodes: usize) -> Option<Self> {
        (interval > 1).then(|| Self {
            interval,
            impulse: vec![DVec3::ZERO; n_nodes],
            retrying: false,
            at_step_start: Vec::new(),
        })
    }

    /// Whether the step after `completed` steps is the last of its block (the nodes move).
    pub fn moves_nodes(&self, completed: u64) -> bool {
        (completed + 1).is_multiple_of(self.interval)
    }

    /// Starts a retry: the first attempt's reactions `first` (evaluated again into the per-step
    /// buffer at the unchanged start state) come out of the impulse.
    pub(super) fn begin_retry(&mut self, first: &[DVec3]) {
        self.retrying = true;
        self.at_step_start.clear();
        self.at_step_start
            .extend(self.impulse.iter().zip(first).map(|(j, w)| *j - *w));
    }

    /// Starts a division of the retried step: the impulse goes back to the step's start.
    pub(super) fn restart_division(&mut self) {
        self.impulse.copy_from_slice(&self.at_step_start);
    }

    /// Adds a sub-step's reactions `w`, with weight `h / dt` (a power of two: exact).
    pub(super) fn weigh_in(&mut self, w: &[DVec3], weight: f64) {
        for (j, w) in self.impulse.iter_mut().zip(w) {
            *j += *w * weight;
        }
    }

    /// Ends a retry (successful or not).
    pub(super) fn end_retry(&mut self) {
        self.retrying = false;
        self.at_step_start = Vec::new();
    }

    /// After the nodes moved: a new block starts with no impulse.
    pub(super) fn reset(&mut self) {
        self.impulse.iter_mut().for_each(|j| *j = DVec3::ZERO);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_is_the_plain_step_and_blocks_end_on_multiples() {
        assert!(MembraneClock::new(1, 10).is_none());
        let c = MembraneClock::new(4, 10).unwrap();
        let moving: Vec<u64> = (0..12).filter(|&s| c.moves_nodes(s)).collect();
        // Completed steps 3, 7, 11: the 4th, 8th and 12th steps move the nodes.
        assert_eq!(moving, vec![3, 7, 11]);
    }

    #[test]
    fn a_retry_restarts_from_the_impulse_before_the_step() {
        let mut c = MembraneClock::new(2, 2).unwrap();
        c.impulse = vec![DVec3::new(1.0, 2.0, 3.0), DVec3::ZERO];
        let first = [DVec3::new(0.5, 0.0, 0.0), DVec3::new(0.0, 4.0, 0.0)];
        c.weigh_in(&first, 1.0);
        c.begin_retry(&first);
        c.restart_division();
        c.weigh_in(&first, 0.5);
        c.weigh_in(&first, 0.5);
        assert_eq!(c.impulse[0], DVec3::new(1.5, 2.0, 3.0));
        assert_eq!(c.impulse[1], DVec3::new(0.0, 4.0, 0.0));
        c.end_retry();
        assert!(!c.retrying);
    }
}
