//! Lifecycle (fission, fusion): statistics against the stated per-step probabilities, and a
//! property test that random sequences of fission, fusion, injection and removal keep the chain
//! bookkeeping sound.
//!
//! Statistical tests use fixed seeds and accept within 4σ of the binomial expectation (a false
//! alarm rate of ~6e-5 per check for a fresh seed; with the fixed seeds they are deterministic).

use axonjam_core::lifecycle::{fission, fusion};
use axonjam_core::model::Lifecycle;
use axonjam_core::rng::{Purpose, Stream};
use axonjam_core::state::{Direction, Mitochondria};
use axonjam_core::DVec3;
use proptest::prelude::*;
use std::collections::HashSet;

const R_M: f64 = 0.25;
const DT: f64 = 1e-3;

fn line(n: usize, y: f64) -> Vec<DVec3> {
    (0..n)
        .map(|i| DVec3::new(i as f64 * 2.0 * R_M, y, 0.0))
        .collect()
}

/// |observed − n p| < 4 sqrt(n p (1 − p)).
fn assert_binomial(observed: usize, n: usize, p: f64, what: &str) {
    let mean = n as f64 * p;
    let sigma = (n as f64 * p * (1.0 - p)).sqrt();
    assert!(
        (observed as f64 - mean).abs() < 4.0 * sigma,
        "{what}: observed {observed}, expected {mean:.1} ± {sigma:.1} (4σ)"
    );
}

fn lifecycle(rate: f64) -> Lifecycle {
    Lifecycle {
        fusion_rate: rate,
        ..Lifecycle::paper()
    }
}

// ---------------------------------------------------------------- fission

/// A population held fixed (the template is restored every step): 200 eligible chains and 20
/// single beads; events ~ Binomial(steps · 200, p) (4σ ≈ 1.7 % of the mean here).
#[test]
fn fission_count_matches_p_times_eligible_chains() {
    let mut template = Mitochondria::new();
    for i in 0..200 {
        template.add_chain(&line(5, i as f64), Direction::Anterograde);
    }
    for i in 0..20 {
        template.add_chain(&line(1, -1.0 - i as f64), Direction::Retrograde);
    }
    let p = 0.05;
    let steps = 5000;
    let mut rng = Stream::new(101, Purpose::Fission);
    let mut events = 0;
    for _ in 0..steps {
        let mut m = template.clone();
        events += fission::step(&mut m, p, &mut rng);
    }
    assert_binomial(events, steps * 200, p, "fission events (fixed population)");
}

/// An evolving population (chains shorten as they split): the events of step t are a sum of
/// Bernoulli(p) over the eligible chains at the start of step t, so the total is within 4σ of
/// Σ_t p·eligible_t, σ² = Σ_t p(1 − p)·eligible_t.
#[test]
fn fission_count_in_an_evolving_population() {
    let mut m = Mitochondria::new();
    for i in 0..60 {
        m.add_chain(&line(8, i as f64), Direction::Anterograde);
    }
    let p = 0.01;
    let mut rng = Stream::new(102, Purpose::Fission);
    let (mut events, mut mean, mut var) = (0usize, 0.0, 0.0);
    for _ in 0..3000 {
        let eligible = m.chains.iter().filter(|c| c.beads.len() >= 2).count() as f64;
        mean += p * eligible;
        var += p * (1.0 - p) * eligible;
        events += fission::step(&mut m, p, &mut rng);
    }
    m.check_invariants().unwrap();
    assert_eq!(m.n_beads(), 480);
    assert_eq!(m.chains.len(), 60 + events);
    assert!(
        (events as f64 - mean).abs() < 4.0 * var.sqrt(),
        "events {events}, expected {mean:.1} ± {:.1}",
        var.sqrt()
    );
}

/// With p = 1 every 8-bead chain splits once; the cut bond (front part length − 1) is uniform
/// over the 7 bonds: each count within 4σ of n/7, and χ² (6 dof) below 27.86 (p = 1e-4).
#[test]
fn fission_bond_is_uniform() {
    let n_beads = 8;
    let n_bonds = n_beads - 1;
    let mut template = Mitochondria::new();
    for i in 0..50 {
        template.add_chain(&line(n_beads, i as f64), Direction::Retrograde);
    }
    let mut rng = Stream::new(103, Purpose::Fission);
    let mut counts = vec![0usize; n_bonds];
    let mut total = 0;
    for _ in 0..400 {
        let mut m = template.clone();
        assert_eq!(fission::step(&mut m, 1.0, &mut rng), 50);
        for ci in 0..50 {
            // Front part stays at the parent's index.
            let k = m.chains[ci].beads.len() - 1;
            counts[k] += 1;
            total += 1;
        }
    }
    let p = 1.0 / n_bonds as f64;
    for (k, &c) in counts.iter().enumerate() {
        assert_binomial(c, total, p, &format!("bond {k} of {counts:?}"));
    }
    let e = total as f64 * p;
    let chi2: f64 = counts.iter().map(|&c| (c as f64 - e).powi(2) / e).sum();
    assert!(chi2 < 27.86, "χ² = {chi2} for {counts:?}");
}

// ---------------------------------------------------------------- fusion

/// One pair of single beads held in range (fresh state each trial): fuses with probability
/// k_fusion·Δt per step.
#[test]
fn fusion_probability_per_step() {
    for (rate, seed) in [(300.0, 201u64), (20.0, 202)] {
        let p = rate * DT;
        let lc = lifecycle(rate);
        let mut rng = Stream::new(seed, Purpose::Fusion);
        let trials = 20_000;
        let mut events = 0;
        for _ in 0..trials {
            let mut m = Mitochondria::new();
            m.add_chain(&[DVec3::ZERO], Direction::Anterograde);
            m.add_chain(&[DVec3::new(0.5, 0.1, 0.0)], Direction::Anterograde);
            events += fusion::step(&mut m, &lc, R_M, DT, &mut rng).events;
        }
        assert_binomial(events, trials, p, &format!("fusions at p = {p}"));
    }
}

/// Two 2-bead chains end to end, re-separated after each fusion (the state is rebuilt): the
/// number of steps to fusion is geometric, so the fraction of steps that fuse is p.
#[test]
fn fusion_probability_per_step_for_chains_held_in_range() {
    let rate = 100.0;
    let p = rate * DT;
    let lc = lifecycle(rate);
    let fresh = || {
        let mut m = Mitochondria::new();
        m.add_chain(&line(2, 0.0), Direction::Retrograde);
        m.add_chain(
            &[DVec3::new(1.0, 0.0, 0.0), DVec3::new(1.5, 0.0, 0.0)],
            Direction::Retrograde,
        );
        m
    };
    let mut rng = Stream::new(203, Purpose::Fusion);
    let mut m = fresh();
    let steps = 30_000;
    let mut events = 0;
    for _ in 0..steps {
        let out = fusion::step(&mut m, &lc, R_M, DT, &mut rng);
        if out.events > 0 {
            assert_eq!(m.chains.len(), 1);
            assert_eq!(m.chains[0].direction, Direction::Retrograde);
            events += out.events;
            m = fresh();
        }
    }
    assert_binomial(events, steps, p, "fusions of a pair held in range");
}

/// Mixed-direction fusions come out anterograde half the time.
#[test]
fn mixed_fusion_direction_is_fair() {
    let lc = lifecycle(1.0 / DT);
    let mut rng = Stream::new(204, Purpose::Fusion);
    let trials = 20_000;
    let mut ante = 0;
    for i in 0..trials {
        let mut m = Mitochondria::new();
        // Alternate which chain is anterograde so bead order cannot matter.
        let (d0, d1) = if i % 2 == 0 {
            (Direction::Anterograde, Direction::Retrograde)
        } else {
            (Direction::Retrograde, Direction::Anterograde)
        };
        m.add_chain(&[DVec3::ZERO], d0);
        m.add_chain(&[DVec3::new(0.0, 0.5, 0.0)], d1);
        let out = fusion::step(&mut m, &lc, R_M, DT, &mut rng);
        assert_eq!(out.events, 1);
        assert_eq!(out.mixed_events, 1);
        if m.chains[0].direction == Direction::Anterograde {
            ante += 1;
        }
    }
    assert_binomial(ante, trials, 0.5, "anterograde outcomes of mixed fusions");
}

/// Competing candidates: the order they are tried in does not favour any. Three single beads in
/// a row (A–B and B–C in range, A–C not) with p = 1: exactly one fusion, A–B or B–C with 1/2
/// each; three in an equilateral triangle: each pair 1/3.
#[test]
fn competing_candidates_are_unbiased() {
    let lc = lifecycle(1.0 / DT);
    let trials = 12_000;
    let layouts: [(&[DVec3], &str); 2] = [
        (
            &[
                DVec3::ZERO,
                DVec3::new(0.5, 0.0, 0.0),
                DVec3::new(1.0, 0.0, 0.0),
            ],
            "row",
        ),
        (
            &[
                DVec3::ZERO,
                DVec3::new(0.5, 0.0, 0.0),
                DVec3::new(0.25, 0.5 * 0.75f64.sqrt(), 0.0),
            ],
            "triangle",
        ),
    ];
    for (li, (pos, name)) in layouts.into_iter().enumerate() {
        let mut rng = Stream::new(205 + li as u64, Purpose::Fusion);
        let mut counts = std::collections::BTreeMap::new();
        for _ in 0..trials {
            let mut m = Mitochondria::new();
            for &p in pos {
                m.add_chain(&[p], Direction::Anterograde);
            }
            assert_eq!(fusion::step(&mut m, &lc, R_M, DT, &mut rng).events, 1);
            let pair = m.bonds[0];
            *counts
                .entry((pair[0].min(pair[1]), pair[0].max(pair[1])))
                .or_insert(0usize) += 1;
        }
        let n_pairs = counts.len();
        assert_eq!(
            n_pairs,
            if name == "row" { 2 } else { 3 },
            "{name}: {counts:?}"
        );
        for (&pair, &c) in &counts {
            assert_binomial(
                c,
                trials,
                1.0 / n_pairs as f64,
                &format!("{name} pair {pair:?} of {counts:?}"),
            );
        }
    }
}

// ---------------------------------------------------------------- property test

#[derive(Clone, Debug)]
enum Op {
    Fission {
        p: f64,
        seed: u64,
    },
    Fusion {
        rate: f64,
        angle: f64,
        seed: u64,
    },
    Inject {
        n: usize,
        start: (f64, f64, f64),
        axis: (f64, f64),
        anterograde: bool,
    },
    Remove {
        frac: f64,
        seed: u64,
    },
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        (0.0..1.2f64, any::<u64>()).prop_map(|(p, seed)| Op::Fission { p, seed }),
        (
            0.0..1500.0f64,
            0.0..std::f64::consts::FRAC_PI_2,
            any::<u64>()
        )
            .prop_map(|(rate, angle, seed)| Op::Fusion { rate, angle, seed }),
        (
            1usize..7,
            (0.0..2.0f64, 0.0..2.0f64, 0.0..2.0f64),
            (0.0..std::f64::consts::PI, 0.0..std::f64::consts::TAU),
            any::<bool>()
        )
            .prop_map(|(n, start, axis, anterograde)| Op::Inject {
                n,
                start,
                axis,
                anterograde
            }),
        (0.0..0.4f64, any::<u64>()).prop_map(|(frac, seed)| Op::Remove { frac, seed }),
    ]
}

/// Bonds as unordered pairs of bead ids (stable across removal's re-indexing).
fn bond_set(m: &Mitochondria) -> HashSet<(u64, u64)> {
    m.bonds
        .iter()
        .map(|&[a, b]| {
            let (a, b) = (m.bead_id[a as usize], m.bead_id[b as usize]);
            (a.min(b), a.max(b))
        })
        .collect()
}

fn check(m: &Mitochondria) -> Result<(), TestCaseError> {
    m.check_invariants().map_err(TestCaseError::fail)?;
    let n = m.n_beads();
    let mut count = vec![0usize; n];
    for c in &m.chains {
        prop_assert!(c.beads.len() <= n);
        for &b in &c.beads {
            count[b as usize] += 1;
        }
    }
    prop_assert!(
        count.iter().all(|&k| k == 1),
        "bead not in exactly one chain"
    );
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn random_lifecycle_sequences_keep_the_bookkeeping_sound(
        ops in proptest::collection::vec(op(), 1..40)
    ) {
        let mut m = Mitochondria::new();
        for i in 0..4 {
            m.add_chain(&line(3, 0.5 * i as f64), Direction::Anterograde);
        }
        check(&m)?;
        for op in ops {
            let n0 = m.n_beads();
            let chains0 = m.chains.len();
            let bonds0 = bond_set(&m);
            let pos0 = m.pos.clone();
            let ids0 = m.bead_id.clone();
            match op {
                Op::Fission { p, seed } => {
                    let mut rng = Stream::new(seed, Purpose::Fission);
                    let events = fission::step(&mut m, p, &mut rng);
                    check(&m)?;
                    prop_assert_eq!(m.n_beads(), n0);
                    prop_assert_eq!(&m.pos, &pos0);
                    prop_assert_eq!(&m.bead_id, &ids0);
                    prop_assert_eq!(m.chains.len(), chains0 + events);
                    let bonds = bond_set(&m);
                    prop_assert!(bonds.is_subset(&bonds0));
                    prop_assert_eq!(bonds.len() + events, bonds0.len());
                }
                Op::Fusion { rate, angle, seed } => {
                    let lc = Lifecycle { fusion_rate: rate, fusion_angle: angle, ..Lifecycle::paper() };
                    prop_assert_eq!(fusion::candidates(&m, &lc, R_M), fusion::candidates_all_pairs(&m, &lc, R_M));
                    let mut rng = Stream::new(seed, Purpose::Fusion);
                    let out = fusion::step(&mut m, &lc, R_M, DT, &mut rng);
                    check(&m)?;
                    prop_assert_eq!(m.n_beads(), n0);
                    prop_assert_eq!(&m.pos, &pos0);
                    prop_assert_eq!(&m.bead_id, &ids0);
                    prop_assert!(out.mixed_events <= out.events);
                    prop_assert_eq!(m.chains.len() + out.events, chains0);
                    let bonds = bond_set(&m);
                    prop_assert!(bonds0.is_subset(&bonds));
                    prop_assert_eq!(bonds.len(), bonds0.len() + out.events);
                    // Every new bond joins two beads within r_fusion.
                    let r_fusion = lc.fusion_distance_factor * 2.0 * R_M;
                    for &[a, b] in &m.bonds {
                        let key = {
                            let (x, y) = (m.bead_id[a as usize], m.bead_id[b as usize]);
                            (x.min(y), x.max(y))
                        };
                        if !bonds0.contains(&key) {
                            prop_assert!(m.pos[a as usize].distance(m.pos[b as usize]) <= r_fusion + 1e-12);
                        }
                    }
                }
                Op::Inject { n, start, axis, anterograde } => {
                    let (th, ph) = axis;
                    let u = DVec3::new(th.cos(), th.sin() * ph.cos(), th.sin() * ph.sin());
                    let s = DVec3::new(start.0, start.1, start.2);
                    let pos: Vec<DVec3> = (0..n).map(|i| s + u * (2.0 * R_M * i as f64)).collect();
                    let d = if anterograde { Direction::Anterograde } else { Direction::Retrograde };
                    let ci = m.add_chain(&pos, d);
                    check(&m)?;
                    prop_assert_eq!(m.n_beads(), n0 + n);
                    prop_assert_eq!(m.chains[ci].beads.len(), n);
                }
                Op::Remove { frac, seed } => {
                    let mut rng = Stream::new(seed, Purpose::Injection);
                    let leave: Vec<bool> = (0..n0).map(|_| rng.chance(frac)).collect();
                    let k = leave.iter().filter(|&&l| l).count();
                    prop_assert_eq!(m.remove_beads(&leave), k);
                    check(&m)?;
                    prop_assert_eq!(m.n_beads(), n0 - k);
                    // Surviving bonds are old bonds.
                    prop_assert!(bond_set(&m).is_subset(&bonds0));
                }
            }
        }
    }

    /// The x sweep finds exactly the candidates of the all-pairs test: many chains of 1–4 beads
    /// in a long thin box, on a lattice of half the fusion distance (pairs at exactly r_fusion,
    /// ties in x) or anywhere.
    #[test]
    fn fusion_candidates_equal_the_all_pairs_reference(
        chains in proptest::collection::vec(
            (1usize..5, 0u32..60, 0u32..5, 0u32..5, 0.0..1.0f64, any::<bool>(), any::<bool>()),
            0..120,
        ),
        angle in 0.0..std::f64::consts::FRAC_PI_2,
    ) {
        let lc = Lifecycle { fusion_angle: angle, ..Lifecycle::paper() };
        let step = 0.5 * lc.fusion_distance_factor * 2.0 * R_M;
        let mut m = Mitochondria::new();
        for (n, ix, iy, iz, jitter, on_lattice, anterograde) in chains {
            let j = if on_lattice { 0.0 } else { jitter * step };
            let s = DVec3::new(ix as f64 * step + j, iy as f64 * step - 0.5, iz as f64 * step - 0.5);
            let u = DVec3::new(1.0, jitter - 0.5, 0.3).normalize();
            let pos: Vec<DVec3> = (0..n).map(|i| s + u * (2.0 * R_M * i as f64)).collect();
            let d = if anterograde { Direction::Anterograde } else { Direction::Retrograde };
            m.add_chain(&pos, d);
        }
        prop_assert_eq!(fusion::candidates(&m, &lc, R_M), fusion::candidates_all_pairs(&m, &lc, R_M));
    }
}
