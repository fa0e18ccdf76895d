//! Steady traffic (`protocol.mode = "steady"`, docs/traffic.md "Steady traffic"): entries at
//! both ends as independent Poisson processes, and the statistics of the run after its warm-up
//! (fluxes, the density profile, jams).
//!
//! Entries: each end has its own random stream ([`Purpose::EntryAnterograde`] at x = 0,
//! [`Purpose::EntryRetrograde`] at x = L) and its own rate λ. Arrival times are the partial sums
//! of exponential gaps of mean 1/λ (the first gap from t = 0); an arrival is handled at the
//! first step whose time is within dt/2 of it or past it. Per arrival the stream draws u1, u2
//! for the chain's (y, z) (as the burst injection does), then the next gap. An arrival whose
//! place is not clear (a bead within 2 r_m of one of the new chain's beads,
//! [`place_is_clear`], the rule of `protocol.cleared_entrance`) is refused and counted; it never
//! waits.
//!
//! Statistics start at the first step end at or after the warm-up (t ≥ warmup − dt/2). From
//! then on: crossings of the middle cross-section x = L/2 are counted per step from the sides
//! before and after the move (per direction of the bead and of the crossing); entries, refusals
//! and exits are the counts since the start; at every sample step (`run.sample_interval`) the
//! density profile adds the beads per bin and jams ([`JamTracker`]) are looked for.

use crate::model::{Model, ProtocolMode, SteadySpec};
use crate::protocol::{place_is_clear, Exits};
use crate::rng::{Purpose, Stream};
use crate::state::{Direction, Mitochondria, Motion};
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// Entry counts of one end.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct EntryCounts {
    /// Arrivals of the Poisson process.
    pub arrivals: u64,
    /// Arrivals that went in (mitochondria).
    pub entered: u64,
    /// Their beads.
    pub entered_beads: u64,
    /// Arrivals refused because the entrance was blocked.
    pub refused: u64,
}

impl EntryCounts {
    fn since(&self, start: &EntryCounts) -> EntryCounts {
        EntryCounts {
            arrivals: self.arrivals - start.arrivals,
            entered: self.entered - start.entered,
            entered_beads: self.entered_beads - start.entered_beads,
            refused: self.refused - start.refused,
        }
    }
}

/// One end's Poisson entrance.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Entrance {
    pub direction: Direction,
    pub rate: f64,
    /// Time of the next arrival (infinity for a zero rate).
    pub next: f64,
    rng: Stream,
    pub counts: EntryCounts,
}

impl Entrance {
    pub fn new(seed: u64, direction: Direction, rate: f64) -> Self {
        let purpose = match direction {
            Direction::Anterograde => Purpose::EntryAnterograde,
            Direction::Retrograde => Purpose::EntryRetrograde,
        };
        let mut rng = Stream::new(seed, purpose);
        let next = rng.exponential(rate);
        Self {
            direction,
            rate,
            next,
            rng,
            counts: EntryCounts::default(),
        }
    }

    /// Handles every arrival due at `t` (next ≤ t + dt/2): adds the chains whose place is clear
    /// to `m`, refuses the others. Returns the beads added.
    pub fn enter_due(&mut self, t: f64, model: &Model, m: &mut Mitochondria) -> usize {
        let mut added = 0;
        while self.next <= t + 0.5 * model.run.dt {
            let (u1, u2) = (self.rng.uniform(), self.rng.uniform());
            let chain = crate::protocol::chain_at(self.direction, u1, u2, model);
            self.counts.arrivals += 1;
            if place_is_clear(&chain, &m.pos, model.force.r_m) {
                m.add_chain(&chain, self.direction);
                self.counts.entered += 1;
                self.counts.entered_beads += chain.len() as u64;
                added += chain.len();
            } else {
                self.counts.refused += 1;
            }
            self.next += self.rng.exponential(self.rate);
        }
        added
    }
}

/// Crossings of the middle cross-section, in beads.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Crossings {
    /// Anterograde beads crossing towards +x (their way) and towards −x (pushed back).
    pub antero_forward: u64,
    pub antero_backward: u64,
    /// Retrograde beads crossing towards −x (their way) and towards +x.
    pub retro_forward: u64,
    pub retro_backward: u64,
}

impl Crossings {
    /// Net crossings of the anterograde beads in their direction (forward − backward).
    pub fn net_antero(&self) -> i64 {
        self.antero_forward as i64 - self.antero_backward as i64
    }
    pub fn net_retro(&self) -> i64 {
        self.retro_forward as i64 - self.retro_backward as i64
    }
}

/// The state of a steady run: the two entrances and the statistics.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Traffic {
    pub antero: Entrance,
    pub retro: Entrance,
    /// When the statistics started (None: still warming up).
    pub start: Option<f64>,
    /// Entry counts and exits at the start of the statistics.
    pub antero_at_start: EntryCounts,
    pub retro_at_start: EntryCounts,
    pub exits_at_start: Exits,
    /// Crossings of x = L/2 since the start.
    pub middle: Crossings,
    /// Per bin: beads summed over the sample steps since the start, anterograde and retrograde.
    pub density_sums: Vec<[u64; 2]>,
    /// Beads in the central half (L/4 ≤ x < 3L/4), summed the same way.
    pub central_sums: [u64; 2],
    /// Sample steps summed.
    pub density_samples: u64,
    pub jams: JamTracker,
    /// Each bead's side of x = L/2 before the step (scratch: rewritten every step).
    #[serde(skip)]
    side: Vec<bool>,
}

impl Traffic {
    /// The steady traffic of `model`, or none in burst mode.
    pub fn of(model: &Model) -> Option<Self> {
        if model.protocol.mode != ProtocolMode::Steady {
            return None;
        }
        let s = &model.protocol.steady;
        let bins = density_bins(model.axon.length, s.density_bin);
        let mut traffic = Self {
            antero: Entrance::new(model.seed, Direction::Anterograde, s.rate_antero),
            retro: Entrance::new(model.seed, Direction::Retrograde, s.rate_retro),
            start: None,
            antero_at_start: EntryCounts::default(),
            retro_at_start: EntryCounts::default(),
            exits_at_start: Exits::default(),
            middle: Crossings::default(),
            density_sums: vec![[0, 0]; bins],
            central_sums: [0, 0],
            density_samples: 0,
            jams: JamTracker::new(s, model.run.sample_interval),
            side: Vec::new(),
        };
        if s.warmup <= 0.5 * model.run.dt {
            traffic.start = Some(0.0);
        }
        Some(traffic)
    }

    /// Entries due at `t` at both ends (anterograde first). Returns the beads added.
    pub fn enter_due(&mut self, t: f64, model: &Model, m: &mut Mitochondria) -> usize {
        self.antero.enter_due(t, model, m) + self.retro.enter_due(t, model, m)
    }

    /// Before a step's move: which side of x = L/2 each bead is on.
    pub fn before_move(&mut self, pos: &[DVec3], length: f64) {
        let mid = 0.5 * length;
        self.side.clear();
        self.side.extend(pos.iter().map(|p| p.x >= mid));
    }

    /// After a step's move (before exits and entries, so the bead indices are those of
    /// [`Traffic::before_move`]): counts the crossings of x = L/2 once the statistics run.
    pub fn after_move(&mut self, pos: &[DVec3], direction: &[Direction], length: f64) {
        if self.start.is_none() || self.side.len() != pos.len() {
            return;
        }
        let mid = 0.5 * length;
        for ((p, d), &was) in pos.iter().zip(direction).zip(&self.side) {
            let now = p.x >= mid;
            if now == was {
                continue;
            }
            let c = &mut self.middle;
            match (d, now) {
                (Direction::Anterograde, true) => c.antero_forward += 1,
                (Direction::Anterograde, false) => c.antero_backward += 1,
                (Direction::Retrograde, false) => c.retro_forward += 1,
                (Direction::Retrograde, true) => c.retro_backward += 1,
            }
        }
    }

    /// At the end of step `step` (time `t`, after exits and entries): starts the statistics
    /// at the warm-up, and on a sample step adds the beads to the density sums and looks for
    /// jams.
    pub fn after_step(
        &mut self,
        step: u64,
        t: f64,
        model: &Model,
        m: &Mitochondria,
        velocity: &[DVec3],
        exits: &Exits,
    ) {
        let s = &model.protocol.steady;
        if self.start.is_none() {
            if t < s.warmup - 0.5 * model.run.dt {
                return;
            }
            self.start = Some(t);
            self.antero_at_start = self.antero.counts;
            self.retro_at_start = self.retro.counts;
            self.exits_at_start = *exits;
        }
        let every = ((model.run.sample_interval / model.run.dt).round() as u64).max(1);
        if step.is_multiple_of(every) {
            self.add_density(model, m);
            let v0 = 0.5 * (model.force.v_a + model.force.v_r);
            let clusters = slow_clusters(
                m,
                velocity,
                s.jam_speed_fraction * v0,
                s.jam_contact_factor * 2.0 * model.force.r_m,
                s.jam_min_mitochondria,
                model.force.r_m,
            );
            self.jams.observe(t, clusters);
        }
    }

    /// Adds the beads present to the density sums.
    fn add_density(&mut self, model: &Model, m: &Mitochondria) {
        let bin = model.protocol.steady.density_bin;
        let length = model.axon.length;
        let bins = self.density_sums.len();
        let (lo, hi) = (0.25 * length, 0.75 * length);
        for (p, d) in m.pos.iter().zip(&m.direction) {
            let k = ((p.x / bin).floor().max(0.0) as usize).min(bins - 1);
            let j = usize::from(*d == Direction::Retrograde);
            self.density_sums[k][j] += 1;
            if p.x >= lo && p.x < hi {
                self.central_sums[j] += 1;
            }
        }
        self.density_samples += 1;
    }

    /// Entry counts since the start of the statistics (all zero before it).
    pub fn entries_since_start(&self) -> (EntryCounts, EntryCounts) {
        if self.start.is_none() {
            return Default::default();
        }
        (
            self.antero.counts.since(&self.antero_at_start),
            self.retro.counts.since(&self.retro_at_start),
        )
    }
}

/// Bins of the density profile over [0, L]: ⌈L / bin⌉ (the last may be shorter), at least 1.
pub fn density_bins(length: f64, bin: f64) -> usize {
    ((length / bin - 1e-9).ceil() as usize).max(1)
}

/// A cluster of slow beads at one sample.
#[derive(Clone, Debug, PartialEq)]
pub struct Cluster {
    /// The beads' ids ([`Mitochondria::bead_id`]), sorted.
    pub bead_ids: Vec<u64>,
    /// Distinct mitochondria among its beads.
    pub mitochondria: usize,
    /// The beads' extent along x: max − min of the centres + 2 r_m.
    pub length: f64,
    /// The mean x of the beads.
    pub centre: f64,
}

/// The clusters of running beads with |v_x| < `slow`, two beads connected when their centres are
/// within `contact`, that hold beads of at least `min_mitochondria` mitochondria; in order of
/// their lowest bead index. Beads of paused and docked mitochondria ([`crate::motility`]) are
/// never slow: they are at rest by their own motors, not held up; a jam is mitochondria that
/// are driven but do not move.
pub fn slow_clusters(
    m: &Mitochondria,
    velocity: &[DVec3],
    slow: f64,
    contact: f64,
    min_mitochondria: usize,
    r_m: f64,
) -> Vec<Cluster> {
    let mut idx: Vec<usize> = (0..m.n_beads().min(velocity.len()))
        .filter(|&i| velocity[i].x.abs() < slow && m.motion[i] == Motion::Running)
        .collect();
    idx.sort_by(|&a, &b| m.pos[a].x.total_cmp(&m.pos[b].x).then(a.cmp(&b)));
    // Union-find over the positions in `idx`.
    let mut parent: Vec<usize> = (0..idx.len()).collect();
    fn root(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    let c2 = contact * contact;
    for (a, &ia) in idx.iter().enumerate() {
        let pa = m.pos[ia];
        for (b, &ib) in idx.iter().enumerate().skip(a + 1) {
            let pb = m.pos[ib];
            if pb.x - pa.x > contact {
                break;
            }
            if pa.distance_squared(pb) <= c2 {
                let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
                if ra != rb {
                    parent[ra.max(rb)] = ra.min(rb);
                }
            }
        }
    }
    let mut groups: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
    for (a, &ia) in idx.iter().enumerate() {
        let r = root(&mut parent, a);
        groups.entry(r).or_default().push(ia);
    }
    let mut out: Vec<(usize, Cluster)> = groups
        .into_values()
        .filter_map(|beads| {
            let mut chains: Vec<u32> = beads.iter().map(|&i| m.chain_of[i]).collect();
            chains.sort_unstable();
            chains.dedup();
            if chains.len() < min_mitochondria {
                return None;
            }
            let xs = beads.iter().map(|&i| m.pos[i].x);
            let (lo, hi) = xs
                .clone()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
                    (l.min(x), h.max(x))
                });
            let mut ids: Vec<u64> = beads.iter().map(|&i| m.bead_id[i]).collect();
            ids.sort_unstable();
            let first = *beads.iter().min().unwrap_or(&0);
            Some((
                first,
                Cluster {
                    bead_ids: ids,
                    mitochondria: chains.len(),
                    length: hi - lo + 2.0 * r_m,
                    centre: xs.sum::<f64>() / beads.len() as f64,
                },
            ))
        })
        .collect();
    out.sort_by_key(|(first, _)| *first);
    out.into_iter().map(|(_, c)| c).collect()
}

/// A jam: a cluster followed from sample to sample.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Jam {
    /// Numbered from 0 in order of start (then of the cluster order at that sample).
    pub id: u64,
    /// The first sample at which it was present.
    pub start: f64,
    /// The first sample at which it was gone, or the end of the run (then `censored`).
    pub end: f64,
    pub censored: bool,
    /// Samples at which it was present.
    pub samples: u64,
    /// The most beads and mitochondria it held at one sample, and the mean beads.
    pub peak_beads: usize,
    pub peak_mitochondria: usize,
    pub mean_beads: f64,
    /// Its length (extent along x, [`Cluster::length`]): mean and largest over its samples.
    pub mean_length: f64,
    pub max_length: f64,
    /// Its centre x, averaged over its samples.
    pub mean_position: f64,
    /// The bead ids of its last sample while it is open (to follow it); empty once closed.
    beads: Vec<u64>,
}

impl Jam {
    pub fn lifetime(&self) -> f64 {
        self.end - self.start
    }

    fn start(id: u64, t: f64, c: Cluster) -> Self {
        let mut jam = Self {
            id,
            start: t,
            end: t,
            censored: false,
            samples: 0,
            peak_beads: 0,
            peak_mitochondria: 0,
            mean_beads: 0.0,
            mean_length: 0.0,
            max_length: 0.0,
            mean_position: 0.0,
            beads: Vec::new(),
        };
        jam.add(c);
        jam
    }

    /// Adds a sample (the means are kept as sums until [`Jam::close`]).
    fn add(&mut self, c: Cluster) {
        self.samples += 1;
        self.peak_beads = self.peak_beads.max(c.bead_ids.len());
        self.peak_mitochondria = self.peak_mitochondria.max(c.mitochondria);
        self.mean_beads += c.bead_ids.len() as f64;
        self.mean_length += c.length;
        self.max_length = self.max_length.max(c.length);
        self.mean_position += c.centre;
        self.beads = c.bead_ids;
    }

    fn close(mut self, end: f64, censored: bool) -> Self {
        let n = self.samples.max(1) as f64;
        self.end = end;
        self.censored = censored;
        self.mean_beads /= n;
        self.mean_length /= n;
        self.mean_position /= n;
        self.beads.clear();
        self
    }
}

/// Beads two sorted id lists share.
fn shared(a: &[u64], b: &[u64]) -> usize {
    let (mut i, mut j, mut n) = (0, 0, 0);
    while i < a.len() && j < b.len() {
        match a[i].cmp(&b[j]) {
            std::cmp::Ordering::Less => i += 1,
            std::cmp::Ordering::Greater => j += 1,
            std::cmp::Ordering::Equal => {
                n += 1;
                i += 1;
                j += 1;
            }
        }
    }
    n
}

/// Follows clusters over samples. A cluster continues the open jam it shares the most beads
/// with (pairs taken in order of beads shared, most first; each jam and cluster at most once):
/// a jam that splits goes on as the part sharing the most, the other parts start new jams; of
/// jams that merge, the one sharing the most goes on and the others end. A jam no cluster
/// continues ends at that sample; kept are the jams with lifetime ≥ the minimum duration.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct JamTracker {
    pub min_duration: f64,
    pub open: Vec<Jam>,
    /// Ended jams that lasted long enough, in order of their end.
    pub closed: Vec<Jam>,
    next_id: u64,
    /// Jams ended too soon.
    pub short: u64,
}

impl JamTracker {
    pub fn new(spec: &SteadySpec, _sample_interval: f64) -> Self {
        Self {
            min_duration: spec.jam_min_duration,
            open: Vec::new(),
            closed: Vec::new(),
            next_id: 0,
            short: 0,
        }
    }

    /// The clusters of the sample at `t`.
    pub fn observe(&mut self, t: f64, clusters: Vec<Cluster>) {
        let mut pairs = Vec::new();
        for (j, jam) in self.open.iter().enumerate() {
            for (c, cl) in clusters.iter().enumerate() {
                let n = shared(&jam.beads, &cl.bead_ids);
                if n > 0 {
                    pairs.push((n, j, c));
                }
            }
        }
        pairs.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
        let mut jam_of: Vec<Option<usize>> = vec![None; clusters.len()];
        let mut taken = vec![false; self.open.len()];
        for (_, j, c) in pairs {
            if !taken[j] && jam_of[c].is_none() {
                taken[j] = true;
                jam_of[c] = Some(j);
            }
        }
        let mut open: Vec<Option<Jam>> = std::mem::take(&mut self.open)
            .into_iter()
            .map(Some)
            .collect();
        let mut next_open = Vec::new();
        // Continued jams keep their order; new ones follow in cluster order.
        let mut continued: Vec<(usize, Jam)> = Vec::new();
        let mut fresh = Vec::new();
        for (c, cl) in clusters.into_iter().enumerate() {
            match jam_of[c] {
                Some(j) => {
                    let mut jam = open[j].take().expect("a jam continued twice");
                    jam.add(cl);
                    continued.push((j, jam));
                }
                None => fresh.push(cl),
            }
        }
        for jam in open.into_iter().flatten() {
            self.end(jam, t, false);
        }
        continued.sort_by_key(|(j, _)| *j);
        next_open.extend(continued.into_iter().map(|(_, jam)| jam));
        for cl in fresh {
            next_open.push(Jam::start(self.next_id, t, cl));
            self.next_id += 1;
        }
        self.open = next_open;
    }

    fn end(&mut self, jam: Jam, t: f64, censored: bool) {
        let jam = jam.close(t, censored);
        if jam.lifetime() >= self.min_duration - 1e-9 {
            self.closed.push(jam);
        } else {
            self.short += 1;
        }
    }

    /// The kept jams at the end of a run at `t_end`: the ended ones and the ones still open
    /// (censored at `t_end`) that already lasted long enough, in order of id.
    pub fn jams_at(&self, t_end: f64) -> Vec<Jam> {
        let mut all = self.closed.clone();
        for jam in &self.open {
            let j = jam.clone().close(t_end, true);
            if j.lifetime() >= self.min_duration - 1e-9 {
                all.push(j);
            }
        }
        all.sort_by_key(|j| j.id);
        all
    }
}

/// The time within [start, end] covered by at least one of `jams` (the union of their
/// [start, end) intervals).
pub fn jammed_time(jams: &[Jam], start: f64, end: f64) -> f64 {
    let mut iv: Vec<(f64, f64)> = jams
        .iter()
        .map(|j| (j.start.max(start), j.end.min(end)))
        .filter(|(a, b)| b > a)
        .collect();
    iv.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut total, mut cur): (f64, Option<(f64, f64)>) = (0.0, None);
    for (a, b) in iv {
        cur = match cur {
            Some((ca, cb)) if a <= cb => Some((ca, cb.max(b))),
            Some((ca, cb)) => {
                total += cb - ca;
                Some((a, b))
            }
            None => Some((a, b)),
        };
    }
    if let Some((a, b)) = cur {
        total += b - a;
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Model, ProtocolMode};
    use crate::sim::Simulation;

    fn steady_model(rate_antero: f64, rate_retro: f64) -> Model {
        let mut model = Model::paper();
        model.protocol.mode = ProtocolMode::Steady;
        model.protocol.steady.rate_antero = rate_antero;
        model.protocol.steady.rate_retro = rate_retro;
        model
    }

    /// Arrivals of one end into an empty axon at every step (never blocked) for `steps` steps;
    /// returns the entrance and the arrivals per window of `window` steps.
    fn arrivals(
        model: &Model,
        direction: Direction,
        steps: u64,
        window: u64,
    ) -> (Entrance, Vec<u64>) {
        let rate = match direction {
            Direction::Anterograde => model.protocol.steady.rate_antero,
            Direction::Retrograde => model.protocol.steady.rate_retro,
        };
        let mut e = Entrance::new(model.seed, direction, rate);
        let mut per_window = vec![0u64; (steps / window) as usize];
        for step in 1..=steps {
            let mut m = Mitochondria::new();
            let before = e.counts.arrivals;
            e.enter_due(step as f64 * model.run.dt, model, &mut m);
            if let Some(w) = per_window.get_mut(((step - 1) / window) as usize) {
                *w += e.counts.arrivals - before;
            }
        }
        (e, per_window)
    }

    /// Poisson entries: over 1000 s at 2/s (anterograde) and 0.5/s (retrograde), seed 1, the
    /// counts are within 4σ = 4√(λT) of λT, nearly none refused (the axon is emptied before each
    /// step), and the counts in 100 windows of 10 s have the Poisson dispersion (variance /
    /// mean within 1 ± 0.4, about 3σ of the index of dispersion's sampling error √(2/99)).
    #[test]
    fn entries_match_their_poisson_rates() {
        let model = steady_model(2.0, 0.5);
        for (direction, rate) in [(Direction::Anterograde, 2.0), (Direction::Retrograde, 0.5)] {
            let (e, windows) = arrivals(&model, direction, 1_000_000, 10_000);
            let expected = rate * 1000.0;
            let n = e.counts.arrivals as f64;
            assert!(
                (n - expected).abs() < 4.0 * expected.sqrt(),
                "{direction:?}: {n} vs {expected}"
            );
            // Only two arrivals within one step can collide (the second finds the first in its
            // place): about λ²·dt·T/2 = 2 of them at 2/s.
            assert_eq!(e.counts.entered + e.counts.refused, e.counts.arrivals);
            assert!(e.counts.refused <= 10, "{:?}", e.counts);
            let mean = windows.iter().sum::<u64>() as f64 / windows.len() as f64;
            let var = windows
                .iter()
                .map(|&w| (w as f64 - mean).powi(2))
                .sum::<f64>()
                / (windows.len() - 1) as f64;
            assert!(
                (var / mean - 1.0).abs() < 0.4,
                "{direction:?}: dispersion {}",
                var / mean
            );
        }
        // The two ends draw from their own streams: the anterograde arrivals do not depend on
        // the retrograde rate.
        let other = steady_model(2.0, 1.5);
        let a = arrivals(&model, Direction::Anterograde, 20_000, 20_000).0;
        let b = arrivals(&other, Direction::Anterograde, 20_000, 20_000).0;
        assert_eq!((a.counts, a.next), (b.counts, b.next));
    }

    /// A bead at the anterograde entrance refuses every anterograde arrival (each counted);
    /// the retrograde end, 3.8 µm away, takes every one of its own.
    #[test]
    fn a_blocked_entrance_refuses_and_counts() {
        let mut model = steady_model(5.0, 5.0);
        model.protocol.injection_disc_radius = 0.0;
        let mut m = Mitochondria::new();
        m.add_chain(&[DVec3::new(0.3, 0.0, 0.0)], Direction::Retrograde);
        let mut traffic = Traffic::of(&model).unwrap();
        for step in 1..=10_000u64 {
            // Keep only the blocker: the retrograde chains leave at once.
            m.pos.truncate(1);
            let mut fresh = Mitochondria::new();
            fresh.add_chain(&m.pos.clone(), Direction::Retrograde);
            m = fresh;
            traffic.enter_due(step as f64 * model.run.dt, &model, &mut m);
        }
        let (a, r) = (traffic.antero.counts, traffic.retro.counts);
        assert!(a.arrivals > 30 && r.arrivals > 30, "{a:?} {r:?}");
        assert_eq!((a.entered, a.refused), (0, a.arrivals));
        assert_eq!((r.entered, r.refused), (r.arrivals, 0));
    }

    /// Three touching chains of two beads at rest around x = 4 reduced (2 µm) from t = 1.0 to
    /// t = 2.0 (absent from the sample at 2.0 on), a moving chain beside them, a lone resting
    /// chain far off (one mitochondrion: no jam), and a second cluster present only at 2.1 (too
    /// short for the 0.5 minimum) and from 2.4 to the end at 3.0 (censored).
    #[test]
    fn a_constructed_cluster_is_one_jam_with_its_start_end_length_and_count() {
        let r_m = 0.25;
        let d = 2.0 * r_m;
        let mut m = Mitochondria::new();
        for c in 0..3 {
            let x = 4.0 + 2.0 * d * c as f64;
            m.add_chain(
                &[DVec3::new(x + d, 0.0, 0.0), DVec3::new(x, 0.0, 0.0)],
                Direction::Anterograde,
            );
        }
        m.add_chain(&[DVec3::new(4.5, 0.4, 0.0)], Direction::Retrograde); // moving
        m.add_chain(
            &[DVec3::new(12.0, 0.0, 0.0), DVec3::new(12.5, 0.0, 0.0)],
            Direction::Retrograde,
        ); // alone
        let n = m.n_beads();
        let rest = |jammed: bool| -> Vec<DVec3> {
            (0..n)
                .map(|i| match i {
                    0..=5 if jammed => DVec3::new(0.01, 0.0, 0.0),
                    6 => DVec3::new(-1.0, 0.0, 0.0),
                    7 | 8 => DVec3::ZERO,
                    _ => DVec3::X,
                })
                .collect()
        };
        let spec = SteadySpec::paper();
        let mut tracker = JamTracker::new(&spec, 0.05);
        let mut t = 0.0;
        for k in 0..=60 {
            t = 0.05 * k as f64;
            let jammed = (20..40).contains(&k);
            let mut v = rest(jammed);
            let mut mm = m.clone();
            if k == 42 || k >= 48 {
                // Another cluster: the lone chain and a second resting chain beside it.
                mm.add_chain(&[DVec3::new(13.0, 0.0, 0.0)], Direction::Anterograde);
                v.push(DVec3::ZERO);
            }
            let clusters = slow_clusters(
                &mm,
                &v,
                spec.jam_speed_fraction,
                spec.jam_contact_factor * d,
                spec.jam_min_mitochondria,
                r_m,
            );
            tracker.observe(t, clusters);
        }
        let jams = tracker.jams_at(t);
        assert_eq!(jams.len(), 2, "{jams:?}");
        assert_eq!(tracker.short, 1);
        let j = &jams[0];
        assert!(
            (j.start - 1.0).abs() < 1e-12 && (j.end - 2.0).abs() < 1e-12,
            "{j:?}"
        );
        assert!((j.lifetime() - 1.0).abs() < 1e-12 && !j.censored);
        assert_eq!((j.samples, j.peak_beads, j.peak_mitochondria), (20, 6, 3));
        assert!((j.mean_beads - 6.0).abs() < 1e-12);
        // Centres from 4.0 to 4.0 + 5d: length 5d + 2 r_m = 3.0 reduced (1.5 µm), centre 5.25.
        assert!((j.mean_length - 3.0).abs() < 1e-12 && (j.max_length - 3.0).abs() < 1e-12);
        assert!(
            (j.mean_position - 5.25).abs() < 1e-12,
            "{}",
            j.mean_position
        );
        let c = &jams[1];
        assert!(c.censored && (c.start - 2.4).abs() < 1e-12 && (c.end - 3.0).abs() < 1e-12);
        assert_eq!((c.peak_beads, c.peak_mitochondria), (3, 2));
        // Jammed time: [1, 2) and [2.4, 3.0].
        assert!((jammed_time(&jams, 0.0, 3.0) - 1.6).abs() < 1e-12);
        assert!((jammed_time(&jams, 1.5, 3.0) - 1.1).abs() < 1e-12);
    }

    /// A sparse steady run (0.3 mitochondria per second at each end of the paper's axon, 120 s,
    /// warm-up 20 s, seed 1; an arrival within ~2.5 s of the last at its end is often refused,
    /// since a chain needs that long to clear its 1.25 µm): no jam forms; in the window every bead
    /// is accounted for (entered − left = the change of the beads present, exactly), the
    /// inflow equals the far-end outflow per direction within 0.3 beads/s (the at most ~20
    /// beads of one direction present at once, spread over 100 s), and the net flux through
    /// the middle lies between them within the same tolerance.
    #[test]
    fn a_sparse_steady_run_conserves_its_flux() {
        let mut model = steady_model(0.3, 0.3);
        model.run.t_max = 120.0;
        model.protocol.steady.warmup = 20.0;
        let mut sim = Simulation::new(model).unwrap();
        let mut at_start = None;
        while !sim.finished() {
            sim.step().unwrap();
            if at_start.is_none() && sim.traffic.as_ref().unwrap().start.is_some() {
                at_start = Some(sim.mito.n_beads() as i64);
            }
        }
        let t = sim.traffic.as_deref().unwrap();
        let (a, r) = t.entries_since_start();
        for c in [a, r] {
            assert_eq!(c.entered + c.refused, c.arrivals);
        }
        assert!(a.entered > 15 && r.entered > 15, "{a:?} {r:?}");
        let e = sim.counters.exits;
        let e0 = t.exits_at_start;
        let left = (e.total() - e0.total()) as i64;
        let entered = (a.entered_beads + r.entered_beads) as i64;
        assert_eq!(
            entered - left,
            sim.mito.n_beads() as i64 - at_start.unwrap()
        );
        let window = sim.time - t.start.unwrap();
        let rate = |n: u64| n as f64 / window;
        let (in_a, out_a) = (rate(a.entered_beads), rate(e.far_antero - e0.far_antero));
        let (in_r, out_r) = (rate(r.entered_beads), rate(e.far_retro - e0.far_retro));
        assert!(
            (in_a - out_a).abs() < 0.3 && (in_r - out_r).abs() < 0.3,
            "{in_a} {out_a} {in_r} {out_r}"
        );
        assert_eq!(e.back() - e0.back(), 0);
        let mid_a = t.middle.net_antero() as f64 / window;
        let mid_r = t.middle.net_retro() as f64 / window;
        assert!(
            (mid_a - in_a).abs() < 0.3 && (mid_r - in_r).abs() < 0.3,
            "{mid_a} {mid_r}"
        );
        assert!(t.jams.jams_at(sim.time).is_empty());
        // The density profile sums the beads at every sample of the window.
        let samples = window / sim.model.run.sample_interval;
        assert!(
            (t.density_samples as f64 - samples).abs() <= 1.0,
            "{}",
            t.density_samples
        );
    }

    #[test]
    fn burst_mode_has_no_traffic_and_a_zero_warm_up_starts_at_once() {
        assert!(Traffic::of(&Model::paper()).is_none());
        let mut model = steady_model(1.0, 1.0);
        model.protocol.steady.warmup = 0.0;
        assert_eq!(Traffic::of(&model).unwrap().start, Some(0.0));
        assert_eq!(density_bins(7.6, 0.4), 19);
        assert_eq!(density_bins(7.7, 0.4), 20);
    }
}
