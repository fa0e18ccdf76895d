//! Observables (docs/design.md "Observables"), each a pure function with a case of known answer in the
//! tests below.

use crate::mesh::Mesh;
use crate::state::{Direction, Mitochondria};
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// Mean of |v_x| and of |v| over beads, overall and per direction; `None` for a mean over no
/// beads (an empty axon, or no bead of that direction).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Speeds {
    pub mean_abs_vx: Option<f64>,
    pub mean_speed: Option<f64>,
    pub mean_abs_vx_antero: Option<f64>,
    pub mean_abs_vx_retro: Option<f64>,
}

pub fn speeds(velocity: &[DVec3], direction: &[Direction]) -> Speeds {
    let mean = |it: &mut dyn Iterator<Item = f64>| {
        let (s, n) = it.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
        (n > 0).then(|| s / n as f64)
    };
    let by_dir = |d: Direction| {
        mean(
            &mut velocity
                .iter()
                .zip(direction)
                .filter(move |(_, &dd)| dd == d)
                .map(|(v, _)| v.x.abs()),
        )
    };
    Speeds {
        mean_abs_vx: mean(&mut velocity.iter().map(|v| v.x.abs())),
        mean_speed: mean(&mut velocity.iter().map(|v| v.length())),
        mean_abs_vx_antero: by_dir(Direction::Anterograde),
        mean_abs_vx_retro: by_dir(Direction::Retrograde),
    }
}

/// Nematic order along x: S_x = mean over intra-chain bonds of (3cos²θ − 1)/2, θ the bond's angle
/// to x̂; 0 when there are no bonds.
pub fn nematic_order(pos: &[DVec3], bonds: &[[u32; 2]]) -> f64 {
    if bonds.is_empty() {
        return 0.0;
    }
    let sum: f64 = bonds
        .iter()
        .map(|&[a, b]| {
            let d = pos[b as usize] - pos[a as usize];
            let l2 = d.length_squared();
            if l2 == 0.0 {
                return 0.0;
            }
            let c2 = d.x * d.x / l2;
            1.5 * c2 - 0.5
        })
        .sum();
    sum / bonds.len() as f64
}

/// Shape factor SF = (1/N_chains) Σ_i (1/n_i²) Σ_j (|r_j − r_com,i| / 2r_m)²: 0 for a single bead,
/// 0.4 for a straight 5-bead chain at rest; 0 when there are no chains.
pub fn shape_factor(m: &Mitochondria, r_m: f64) -> f64 {
    if m.chains.is_empty() {
        return 0.0;
    }
    let d2 = (2.0 * r_m) * (2.0 * r_m);
    let sum: f64 = m
        .chains
        .iter()
        .map(|c| {
            let n = c.beads.len() as f64;
            let com = c.beads.iter().map(|&b| m.pos[b as usize]).sum::<DVec3>() / n;
            let s: f64 = c
                .beads
                .iter()
                .map(|&b| m.pos[b as usize].distance_squared(com) / d2)
                .sum();
            s / (n * n)
        })
        .sum();
    sum / m.chains.len() as f64
}

/// Beads per mitochondrion; 0 when there are none.
pub fn mean_chain_length(m: &Mitochondria) -> f64 {
    if m.chains.is_empty() {
        0.0
    } else {
        m.n_beads() as f64 / m.chains.len() as f64
    }
}

/// Number of chains of each length 1..=max_len; longer chains are counted in the last bin.
pub fn chain_length_histogram(m: &Mitochondria, max_len: usize) -> Vec<u32> {
    let mut h = vec![0u32; max_len];
    for c in &m.chains {
        let k = c.beads.len().clamp(1, max_len);
        h[k - 1] += 1;
    }
    h
}

/// Radial distance from the axon's axis (the x axis).
#[inline]
pub fn radial(p: DVec3) -> f64 {
    (p.y * p.y + p.z * p.z).sqrt()
}

/// Max over nodes of ρ/R0 − 1 (0 for the undisturbed mesh).
pub fn max_dilation(mesh: &Mesh) -> f64 {
    mesh.nodes
        .iter()
        .map(|&p| radial(p) / mesh.radius0 - 1.0)
        .fold(f64::NEG_INFINITY, f64::max)
        .max(0.0)
}

/// Number of beads whose centre lies outside the local membrane radius ([`leaked`]).
pub fn leaked_beads(pos: &[DVec3], mesh: &Mesh, deformable: bool) -> usize {
    leaked(pos, mesh, deformable).count()
}

/// A bead outside the membrane: its index, its radial distance ρ and the local membrane radius
/// it is outside of.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Leak {
    pub bead: usize,
    pub rho: f64,
    pub membrane_rho: f64,
}

/// The beads whose centre lies outside the local membrane radius, in index order: the radius
/// of the node, among those of the mesh column nearest in x, whose angle about the axis is
/// nearest the bead's (R0 for meshes without columns). A bead there has crossed the membrane:
/// report it, never lose it silently. Using the node at the bead's own angle (not the column's
/// mean radius) keeps a bead in a one-sided bulge from counting as leaked.
///
/// The cost is O(beads): each bead looks at the nodes of one column. On a fixed axon
/// (`deformable` false: the nodes are those of [`Mesh::cylinder`], at ρ = R0 to rounding) a
/// bead inside R0·(1 − 1e-12) cannot be outside any node and is skipped without looking.
pub fn leaked<'a>(
    pos: &'a [DVec3],
    mesh: &'a Mesh,
    deformable: bool,
) -> impl Iterator<Item = Leak> + 'a {
    let columns = mesh.column_x.len() >= 2;
    let dx = if columns {
        mesh.column_x[1] - mesh.column_x[0]
    } else {
        1.0
    };
    let last = mesh.column_x.len().saturating_sub(1);
    let per_column = mesh.nodes.len() / mesh.column_x.len().max(1);
    // No bead inside every node can be outside the membrane: skip those cheaply.
    let rho_min = if !columns {
        mesh.radius0
    } else if deformable {
        0.0
    } else {
        mesh.radius0 * (1.0 - FIXED_NODE_RADIUS_TOLERANCE)
    };
    pos.iter().enumerate().filter_map(move |(bead, p)| {
        let rho = radial(*p);
        if rho <= rho_min {
            return None;
        }
        if !columns {
            return Some(Leak {
                bead,
                rho,
                membrane_rho: mesh.radius0,
            });
        }
        let c = ((p.x - mesh.column_x[0]) / dx).round();
        let c = (c.max(0.0) as usize).min(last);
        // Columns are stored contiguously (see Mesh::cylinder). The node nearest in angle
        // maximises cos Δθ = (y_b y_n + z_b z_n)/(ρ_b ρ_n); ρ_b is common to all.
        let nodes = &mesh.nodes[c * per_column..(c + 1) * per_column];
        let (_, rho_node) = nodes
            .iter()
            .map(|q| {
                let r = radial(*q);
                ((p.y * q.y + p.z * q.z) / r, r)
            })
            .fold(
                (f64::NEG_INFINITY, 0.0),
                |a, b| if b.0 > a.0 { b } else { a },
            );
        (rho > rho_node).then_some(Leak {
            bead,
            rho,
            membrane_rho: rho_node,
        })
    })
}

/// How far below R0 a node of the undeformed cylinder may lie through rounding, relative: its ρ
/// is computed from R0·cos θ and R0·sin θ, a few ulps (1e-16) from R0.
const FIXED_NODE_RADIUS_TOLERANCE: f64 = 1e-12;

/// Radius profile along the axon: for each segment of `columns_per_bin` columns (an actin period),
/// (x of the segment centre, mean ρ, max ρ) over its nodes.
pub fn radius_profile(mesh: &Mesh, columns_per_bin: usize) -> Vec<(f64, f64, f64)> {
    let n_cols = mesh.column_x.len();
    let per = columns_per_bin.max(1);
    let n_bins = n_cols.div_ceil(per);
    let mut sum = vec![0.0; n_bins];
    let mut max = vec![0.0f64; n_bins];
    let mut count = vec![0usize; n_bins];
    for (p, &c) in mesh.nodes.iter().zip(&mesh.column_of) {
        let b = c as usize / per;
        let r = radial(*p);
        sum[b] += r;
        max[b] = max[b].max(r);
        count[b] += 1;
    }
    (0..n_bins)
        .map(|b| {
            let first = b * per;
            let last = ((b + 1) * per).min(n_cols) - 1;
            let x = 0.5 * (mesh.column_x[first] + mesh.column_x[last]);
            (x, sum[b] / count[b].max(1) as f64, max[b])
        })
        .collect()
}

/// The relief threshold of ⟨|v_x|⟩ as a fraction of the reference speed v0: a run is jammed
/// if ⟨|v_x|⟩ falls below 0.95 v0 ([`jammed`]) and relieved once it is back at 0.95 v0 after
/// its minimum ([`relief_time`]).
pub const RELIEF_FRACTION: f64 = 0.95;

/// Whether a run jammed: ⟨|v_x|⟩ < threshold ([`RELIEF_FRACTION`]·v0) at some sample of
/// `mean_abs_vx`. The caller passes the samples after t = 0 that have beads: at t = 0 the
/// velocities are the free ones by construction.
pub fn jammed(mean_abs_vx: &[f64], threshold: f64) -> bool {
    mean_abs_vx.iter().any(|&v| v < threshold)
}

/// Relief time: the first time after the minimum of ⟨|v_x|⟩(t) at which ⟨|v_x|⟩ ≥ threshold
/// ([`RELIEF_FRACTION`]·v0). `None` if the run never jammed ([`jammed`]: a run that never
/// slowed down has nothing to be relieved of), or never recovers after its minimum.
pub fn relief_time(t: &[f64], mean_abs_vx: &[f64], threshold: f64) -> Option<f64> {
    if !jammed(mean_abs_vx, threshold) {
        return None;
    }
    let i_min = argmin(mean_abs_vx)?;
    (i_min..t.len())
        .find(|&i| mean_abs_vx[i] >= threshold)
        .map(|i| t[i])
}

/// Index of the first minimum (NaNs never win).
pub fn argmin(xs: &[f64]) -> Option<usize> {
    let mut best: Option<usize> = None;
    for (i, &x) in xs.iter().enumerate() {
        if x.is_nan() {
            continue;
        }
        if best.is_none_or(|b| x < xs[b]) {
            best = Some(i);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::AxonSpec;

    fn straight(n: usize, y: f64) -> Vec<DVec3> {
        (0..n).map(|i| DVec3::new(0.5 * i as f64, y, 0.0)).collect()
    }

    #[test]
    fn shape_factor_of_straight_five_chain_is_0_4() {
        let mut m = Mitochondria::new();
        m.add_chain(&straight(5, 0.0), Direction::Anterograde);
        assert!((shape_factor(&m, 0.25) - 0.4).abs() < 1e-12);
        m.add_chain(&straight(1, 0.5), Direction::Retrograde);
        // Mean of 0.4 and 0.
        assert!((shape_factor(&m, 0.25) - 0.2).abs() < 1e-12);
        assert!((mean_chain_length(&m) - 3.0).abs() < 1e-12);
        assert_eq!(chain_length_histogram(&m, 5), vec![1, 0, 0, 0, 1]);
    }

    #[test]
    fn nematic_order_known_cases() {
        let along_x = straight(3, 0.0);
        assert!((nematic_order(&along_x, &[[0, 1], [1, 2]]) - 1.0).abs() < 1e-15);
        let along_y = vec![DVec3::ZERO, DVec3::Y];
        assert!((nematic_order(&along_y, &[[0, 1]]) + 0.5).abs() < 1e-15);
        // One bond along x, one along y: (1 − 0.5)/2.
        let mixed = vec![DVec3::ZERO, DVec3::X, DVec3::ZERO, DVec3::Y];
        assert!((nematic_order(&mixed, &[[0, 1], [2, 3]]) - 0.25).abs() < 1e-15);
        // Magic angle: cos²θ = 1/3.
        let magic = vec![DVec3::ZERO, DVec3::new(1.0, 2f64.sqrt(), 0.0)];
        assert!(nematic_order(&magic, &[[0, 1]]).abs() < 1e-15);
        assert_eq!(nematic_order(&magic, &[]), 0.0);
    }

    #[test]
    fn speeds_known_values() {
        let v = vec![DVec3::new(1.0, 0.0, 0.0), DVec3::new(-0.5, 0.0, 1.2)];
        let d = vec![Direction::Anterograde, Direction::Retrograde];
        let s = speeds(&v, &d);
        assert!((s.mean_abs_vx.unwrap() - 0.75).abs() < 1e-15);
        assert!((s.mean_speed.unwrap() - 0.5 * (1.0 + 1.3)).abs() < 1e-15);
        assert_eq!(
            (s.mean_abs_vx_antero, s.mean_abs_vx_retro),
            (Some(1.0), Some(0.5))
        );
        // A mean over no beads is no value, not 0.
        assert_eq!(speeds(&[], &[]), Speeds::default());
        assert_eq!(speeds(&[], &[]).mean_abs_vx, None);
        let only_retro = speeds(&v[1..], &d[1..]);
        assert_eq!(only_retro.mean_abs_vx_antero, None);
        assert_eq!(only_retro.mean_abs_vx_retro, Some(0.5));
    }

    #[test]
    fn relief_time_known_series() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        // Early value above threshold must not count: relief is after the minimum.
        let v = [1.0, 0.5, 0.2, 0.6, 0.96, 1.0];
        assert_eq!(relief_time(&t, &v, 0.95), Some(4.0));
        assert_eq!(relief_time(&t, &[1.0, 0.5, 0.2, 0.3, 0.4, 0.5], 0.95), None);
        assert_eq!(relief_time(&[], &[], 0.95), None);
        // Never below the threshold: never jammed, so no relief time (not the time of the
        // minimum, which is where the old rule put it).
        let never = [1.0, 0.993, 0.999, 1.0, 1.0, 1.0];
        assert!(!jammed(&never, 0.95));
        assert_eq!(relief_time(&t, &never, 0.95), None);
        assert!(jammed(&v, 0.95));
        // Exactly at the threshold is not jammed.
        assert!(!jammed(&[0.95, 1.0], 0.95));
    }

    #[test]
    fn dilation_and_profile_of_a_swollen_ring() {
        let spec = AxonSpec {
            columns: 21,
            nodes_per_column: 12,
            ..AxonSpec::paper()
        };
        let mut mesh = Mesh::cylinder(&spec);
        assert!(max_dilation(&mesh).abs() < 1e-15);
        for (p, &c) in mesh.nodes.iter_mut().zip(&mesh.column_of) {
            if c == 10 {
                p.y *= 1.3;
                p.z *= 1.3;
            }
        }
        assert!((max_dilation(&mesh) - 0.3).abs() < 1e-12);
        let prof = radius_profile(&mesh, 10);
        assert_eq!(prof.len(), 3);
        assert!((prof[1].2 - 1.3).abs() < 1e-12 && (prof[0].2 - 1.0).abs() < 1e-12);
        // Mean of 10 columns of which one is at 1.3.
        assert!((prof[1].1 - 1.03).abs() < 1e-12);
        let beads = vec![
            DVec3::new(mesh.column_x[10], 1.2, 0.0),
            DVec3::new(0.5, 1.05, 0.0),
        ];
        assert_eq!(leaked_beads(&beads, &mesh, true), 1);
        let leaks: Vec<Leak> = leaked(&beads, &mesh, true).collect();
        assert_eq!(leaks.len(), 1);
        assert_eq!(leaks[0].bead, 1);
        assert!((leaks[0].rho - 1.05).abs() < 1e-12 && (leaks[0].membrane_rho - 1.0).abs() < 1e-12);
    }

    /// Every node scanned for the innermost one, then the bead's column: the leak check as it
    /// was first written, the oracle of [`leaked`].
    fn leaked_brute(pos: &[DVec3], mesh: &Mesh) -> Vec<Leak> {
        let dx = mesh.column_x[1] - mesh.column_x[0];
        let per_column = mesh.nodes.len() / mesh.column_x.len();
        let rho_min = mesh
            .nodes
            .iter()
            .map(|q| radial(*q))
            .fold(f64::INFINITY, f64::min);
        let mut out = Vec::new();
        for (bead, p) in pos.iter().enumerate() {
            let rho = radial(*p);
            if rho <= rho_min {
                continue;
            }
            let c = ((p.x - mesh.column_x[0]) / dx).round();
            let c = (c.max(0.0) as usize).min(mesh.column_x.len() - 1);
            let (_, rho_node) = mesh.nodes[c * per_column..(c + 1) * per_column]
                .iter()
                .map(|q| ((p.y * q.y + p.z * q.z) / radial(*q), radial(*q)))
                .fold(
                    (f64::NEG_INFINITY, 0.0),
                    |a, b| if b.0 > a.0 { b } else { a },
                );
            if rho > rho_node {
                out.push(Leak {
                    bead,
                    rho,
                    membrane_rho: rho_node,
                });
            }
        }
        out
    }

    /// Beads scattered across the membrane (about half outside it), on the fixed cylinder and
    /// on a mesh whose nodes moved in and out: the same leaks as the full scan, bead for bead,
    /// including beads exactly on a node's radius and beyond the ends.
    #[test]
    fn leak_check_matches_the_full_scan() {
        use crate::force::testing::random_points;
        let spec = AxonSpec {
            columns: 41,
            nodes_per_column: 16,
            ..AxonSpec::paper()
        };
        let fixed = Mesh::cylinder_nodes(&spec);
        let mut moved = Mesh::cylinder(&spec);
        for (q, d) in moved.nodes.iter_mut().zip(random_points(3, 16 * 41, 1.0)) {
            let f = 0.8 + 0.4 * d.x;
            q.y *= f;
            q.z *= f;
            q.x += 0.05 * (d.y - 0.5);
        }
        let mut beads: Vec<DVec3> = random_points(7, 4000, 1.0)
            .into_iter()
            .map(|u| {
                let (theta, rho) = (std::f64::consts::TAU * u.y, 0.7 + 0.6 * u.z);
                DVec3::new(-0.5 + 8.6 * u.x, rho * theta.cos(), rho * theta.sin())
            })
            .collect();
        beads.extend(fixed.nodes.iter().step_by(7).copied());
        beads.extend(moved.nodes.iter().step_by(5).copied());
        for (mesh, deformable) in [(&fixed, false), (&fixed, true), (&moved, true)] {
            let want = leaked_brute(&beads, mesh);
            let got: Vec<Leak> = leaked(&beads, mesh, deformable).collect();
            assert!(want.len() > 1000 && want.len() < 3000, "{}", want.len());
            assert_eq!(got, want, "deformable = {deformable}");
            assert_eq!(leaked_beads(&beads, mesh, deformable), want.len());
        }
    }
}
