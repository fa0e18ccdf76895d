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

/// The dilation of node `i`: ρ over the node's own rest radius, − 1 (ρ/R(x) − 1; ρ/R0 − 1 on
/// the cylinder).
#[inline]
pub fn dilation(mesh: &Mesh, i: usize) -> f64 {
    radial(mesh.nodes[i]) / mesh.rest_radius(i) - 1.0
}

/// Max over nodes of their [`dilation`] (0 for the undisturbed mesh, whatever its shape).
pub fn max_dilation(mesh: &Mesh) -> f64 {
    (0..mesh.nodes.len())
        .map(|i| dilation(mesh, i))
        .fold(f64::NEG_INFINITY, f64::max)
        .max(0.0)
}

/// Number of beads outside the membrane ([`leaked`]).
pub fn leaked_beads(pos: &[DVec3], mesh: &Mesh, deformable: bool) -> usize {
    leaked(pos, mesh, deformable).len()
}

/// A bead outside the membrane: its index, its radial distance ρ and the radius of the
/// membrane it is outside of (on a deformable axon, where the segment from the axis to the bead
/// last crosses the membrane).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Leak {
    pub bead: usize,
    pub rho: f64,
    pub membrane_rho: f64,
}

/// The beads outside the membrane, in index order. A bead there has crossed the membrane:
/// report it, never lose it silently. On a deformable axon (a mesh with triangles) a bead is
/// outside when the segment from the axis point (x, 0, 0) to it crosses the membrane's triangles
/// an odd number of times ([`Enclosure`]); on a fixed axon, when it lies farther from the axis
/// than the node of its column nearest its angle ([`leaked_at_nodes`]).
pub fn leaked(pos: &[DVec3], mesh: &Mesh, deformable: bool) -> Vec<Leak> {
    if deformable && !mesh.triangles.is_empty() {
        Enclosure::new(mesh).leaked(pos)
    } else {
        leaked_at_nodes(pos, mesh, deformable).collect()
    }
}

/// The beads whose centre lies outside the local membrane radius, in index order: the radius
/// of the node, among those of the mesh column nearest in x, whose angle about the axis is
/// nearest the bead's (R0 for meshes without columns). Using the node at the bead's own angle
/// (not the column's mean radius) keeps a bead in a one-sided bulge from counting as leaked.
///
/// The cost is O(beads): each bead looks at the nodes of one column. On a fixed axon
/// (`deformable` false: the nodes are those of [`Mesh::cylinder`], at their column's rest
/// radius R(x_c) to rounding) a bead inside R_min·(1 − 1e-12), R_min the smallest column
/// radius (R0 on the cylinder), cannot be outside any node and is skipped without looking.
pub fn leaked_at_nodes<'a>(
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
        mesh.min_rest_radius() * (1.0 - FIXED_NODE_RADIUS_TOLERANCE)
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

/// Angular sectors of [`Enclosure`]'s buckets.
const SECTORS: usize = 64;

/// The membrane as a closed surface for the crossing parity of [`leaked`]: the mesh's triangles,
/// the triangles that close the notches of its two rims (the tube's triangles span three
/// columns, so next to each end column its rim is a zigzag one column deep; each notch, between
/// two neighbouring nodes of the end column and the node of the next column between them, gets
/// its triangle), and beyond the end columns (from the x of the first of their nodes) the prism of
/// the end ring (the end column's nodes in angle order, seen along x).
///
/// The segment from (x, 0, 0) to a bead lies in the plane x = const, so it crosses a triangle
/// when it crosses the triangle's slice by that plane: the segment between the points where two
/// of its edges meet the plane. The tie rules make the count that of a surface in general
/// position, so a segment through an edge or a vertex counts once where it passes through the
/// membrane and twice (or not at all) where it only touches it:
/// - a node lies above the plane if its x is greater, else below (on the plane counts as below);
///   a triangle's slice joins the points of its two edges with one node on each side, each point
///   computed from the edge's lower node index, so the two triangles of an edge share its bits;
/// - a slice point lies left of the bead's line if its cross product with the bead's (y, z) is
///   positive, else right (on the line counts as right); a slice crosses the line when its ends
///   lie on different sides;
/// - it crosses the segment when the axis point and the bead lie on different sides of the
///   slice's line, or the bead on it (a bead on the membrane is outside; an axis point on the
///   membrane is not a crossing).
///
/// The triangles are bucketed by x (one column spacing a bin) and by angle about the axis (the
/// arc their nodes span, or every sector for a triangle around the axis), so a bead tries the
/// few triangles of one bucket whose x-range holds its x.
pub struct Enclosure<'a> {
    nodes: &'a [DVec3],
    triangles: Vec<[u32; 3]>,
    /// Each triangle's smallest and largest node x.
    x_range: Vec<[f64; 2]>,
    /// The end rings (node indices in angle order) and the x beyond which each holds.
    rings: Option<([Vec<u32>; 2], [f64; 2])>,
    x0: f64,
    inv_bin: f64,
    bins: usize,
    start: Vec<u32>,
    items: Vec<u32>,
}

/// Whether (y, z) point `v` lies left of the line from the origin through `p` (else right).
#[inline]
fn left_of(p: [f64; 2], v: [f64; 2]) -> bool {
    p[0] * v[1] - p[1] * v[0] > 0.0
}

/// Whether the 2-D segment e1–e2 crosses the segment from the origin to `p` (the rules of
/// [`Enclosure`]); if so, the fraction of the way to `p` at which it does.
#[inline]
fn crossing(p: [f64; 2], e1: [f64; 2], e2: [f64; 2]) -> Option<f64> {
    if left_of(p, e1) == left_of(p, e2) {
        return None;
    }
    let (dy, dz) = (e2[0] - e1[0], e2[1] - e1[1]);
    let a = dy * -e1[1] - dz * -e1[0];
    let b = dy * (p[1] - e1[1]) - dz * (p[0] - e1[0]);
    (a != 0.0 && (b == 0.0 || (a > 0.0) != (b > 0.0))).then(|| a / (a - b))
}

impl<'a> Enclosure<'a> {
    /// The closed membrane of `mesh` at its current nodes.
    pub fn new(mesh: &'a Mesh) -> Self {
        let nodes = &mesh.nodes[..];
        let mut triangles = mesh.triangles.clone();
        let rings = rim_fills(mesh, &mut triangles);
        let x_range: Vec<[f64; 2]> = triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| nodes[i as usize].x);
                [a.min(b).min(c), a.max(b).max(c)]
            })
            .collect();
        let lo = x_range.iter().map(|r| r[0]).fold(f64::INFINITY, f64::min);
        let hi = x_range
            .iter()
            .map(|r| r[1])
            .fold(f64::NEG_INFINITY, f64::max);
        let spacing = if mesh.column_x.len() >= 2 {
            (mesh.column_x[mesh.column_x.len() - 1] - mesh.column_x[0])
                / (mesh.column_x.len() - 1) as f64
        } else {
            (hi - lo) / 64.0
        };
        let span = hi - lo;
        let bins = if span > 0.0 && spacing > 0.0 && span.is_finite() {
            ((span / spacing) as usize + 1).clamp(1, 1 << 14)
        } else {
            1
        };
        let inv_bin = if span > 0.0 && span.is_finite() {
            bins as f64 / span
        } else {
            0.0
        };
        let mut e = Self {
            nodes,
            triangles,
            x_range,
            rings,
            x0: lo,
            inv_bin,
            bins,
            start: Vec::new(),
            items: Vec::new(),
        };
        e.bucket();
        e
    }

    #[inline]
    fn bin(&self, x: f64) -> usize {
        // `as usize` saturates: below x0 (and NaN) is bin 0.
        (((x - self.x0) * self.inv_bin) as usize).min(self.bins - 1)
    }

    /// Files every triangle under the buckets of its x-range and its angular arc.
    fn bucket(&mut self) {
        let theta: Vec<Option<f64>> = self
            .nodes
            .iter()
            .map(|p| (p.y != 0.0 || p.z != 0.0).then(|| p.z.atan2(p.y)))
            .collect();
        let per_rad = SECTORS as f64 / std::f64::consts::TAU;
        let sector = |th: f64| ((th + std::f64::consts::PI) * per_rad).floor() as i64;
        let all = (0i64, SECTORS as i64 - 1);
        let spans: Vec<(usize, usize, i64, i64)> = self
            .triangles
            .iter()
            .zip(&self.x_range)
            .map(|(t, r)| {
                let (b0, b1) = (self.bin(r[0]), self.bin(r[1]));
                let arc = match t.map(|i| theta[i as usize]) {
                    [Some(a), Some(b), Some(c)] => {
                        let mut th = [a, b, c];
                        th.sort_by(f64::total_cmp);
                        let tau = std::f64::consts::TAU;
                        let gaps = [th[1] - th[0], th[2] - th[1], th[0] + tau - th[2]];
                        let (g, &widest) = gaps
                            .iter()
                            .enumerate()
                            .max_by(|x, y| x.1.total_cmp(y.1))
                            .unwrap();
                        // A triangle whose nodes span half a turn or more may surround the axis.
                        if widest.is_nan() || widest < std::f64::consts::PI + 1e-6 {
                            all
                        } else {
                            let (s, e) = match g {
                                0 => (th[1], th[0] + tau),
                                1 => (th[2], th[1] + tau),
                                _ => (th[0], th[2]),
                            };
                            (sector(s - 1e-9), sector(e + 1e-9))
                        }
                    }
                    _ => all,
                };
                (b0, b1, arc.0, arc.1)
            })
            .collect();
        let cells = self.bins * SECTORS;
        let mut count = vec![0u32; cells + 1];
        let for_cells = |&(b0, b1, s0, s1): &(usize, usize, i64, i64), f: &mut dyn FnMut(usize)| {
            let s1 = s1.min(s0 + SECTORS as i64 - 1);
            for b in b0..=b1 {
                for s in s0..=s1 {
                    f(b * SECTORS + s.rem_euclid(SECTORS as i64) as usize);
                }
            }
        };
        for span in &spans {
            for_cells(span, &mut |c| count[c + 1] += 1);
        }
        for c in 0..cells {
            count[c + 1] += count[c];
        }
        let mut fill = count.clone();
        let mut items = vec![0u32; count[cells] as usize];
        for (t, span) in spans.iter().enumerate() {
            for_cells(span, &mut |c| {
                items[fill[c] as usize] = t as u32;
                fill[c] += 1;
            });
        }
        self.start = count;
        self.items = items;
    }

    /// Where the segment from (x, 0, 0) to `p` crosses triangle `t` (as a fraction of the way
    /// to `p`), if it does (the rules of [`Enclosure`]).
    #[inline]
    fn crosses(&self, t: usize, p: DVec3) -> Option<f64> {
        let [xmin, xmax] = self.x_range[t];
        // A slice needs a node above the plane and one on or below it.
        if !(xmax > p.x && xmin <= p.x) {
            return None;
        }
        let tri = self.triangles[t];
        let up = tri.map(|i| self.nodes[i as usize].x > p.x);
        let lone = if up[0] != up[1] && up[0] != up[2] {
            0
        } else if up[1] != up[0] {
            1
        } else {
            2
        };
        let (o1, o2) = (tri[(lone + 1) % 3], tri[(lone + 2) % 3]);
        let (o1, o2) = (o1.min(o2), o1.max(o2));
        let e1 = self.edge_point(tri[lone], o1, p.x);
        let e2 = self.edge_point(tri[lone], o2, p.x);
        crossing([p.y, p.z], e1, e2)
    }

    /// The (y, z) point where edge i–j (one node above the plane x = `x`, one not) meets it,
    /// computed from the lower index.
    #[inline]
    fn edge_point(&self, i: u32, j: u32, x: f64) -> [f64; 2] {
        let (a, b) = (self.nodes[i.min(j) as usize], self.nodes[i.max(j) as usize]);
        let t = (x - a.x) / (b.x - a.x);
        [a.y + t * (b.y - a.y), a.z + t * (b.z - a.z)]
    }

    /// The crossings of the segment from the axis to `p` with the end ring `ring` seen along x.
    fn ring_crossings(&self, ring: &[u32], p: DVec3, mut each: impl FnMut(f64)) {
        let yz = |i: u32| {
            let q = self.nodes[i as usize];
            [q.y, q.z]
        };
        for k in 0..ring.len() {
            let (i, j) = (ring[k], ring[(k + 1) % ring.len()]);
            let (i, j) = (i.min(j), i.max(j));
            if let Some(s) = crossing([p.y, p.z], yz(i), yz(j)) {
                each(s);
            }
        }
    }

    /// Calls `each` with the fraction of the way to `p` of every crossing of the segment from
    /// (x, 0, 0) to `p` with the closed membrane, trying only `p`'s bucket (`bucketed`) or every
    /// triangle.
    fn for_each_crossing(&self, p: DVec3, bucketed: bool, mut each: impl FnMut(f64)) {
        if let Some((rings, [lo, hi])) = &self.rings {
            if p.x < *lo {
                return self.ring_crossings(&rings[0], p, each);
            }
            if p.x >= *hi {
                return self.ring_crossings(&rings[1], p, each);
            }
        }
        if bucketed {
            let th = p.z.atan2(p.y);
            let s = ((th + std::f64::consts::PI) * (SECTORS as f64 / std::f64::consts::TAU)).floor()
                as i64;
            let c = self.bin(p.x) * SECTORS + s.rem_euclid(SECTORS as i64) as usize;
            for &t in &self.items[self.start[c] as usize..self.start[c + 1] as usize] {
                if let Some(s) = self.crosses(t as usize, p) {
                    each(s);
                }
            }
        } else {
            for t in 0..self.triangles.len() {
                if let Some(s) = self.crosses(t, p) {
                    each(s);
                }
            }
        }
    }

    /// The beads outside, in index order, each with the radius of its segment's last crossing.
    fn leaked_with(&self, pos: &[DVec3], bucketed: bool) -> Vec<Leak> {
        let mut out = Vec::new();
        for (bead, &p) in pos.iter().enumerate() {
            if p.y == 0.0 && p.z == 0.0 {
                continue;
            }
            let (mut n, mut last) = (0usize, 0.0f64);
            self.for_each_crossing(p, bucketed, |s| {
                n += 1;
                last = last.max(s);
            });
            if n % 2 == 1 {
                let rho = radial(p);
                out.push(Leak {
                    bead,
                    rho,
                    membrane_rho: last * rho,
                });
            }
        }
        out
    }

    /// The beads outside the closed membrane, in index order.
    pub fn leaked(&self, pos: &[DVec3]) -> Vec<Leak> {
        self.leaked_with(pos, true)
    }

    /// [`Enclosure::leaked`] with every triangle tried for every bead (the reference of the
    /// buckets).
    pub fn leaked_brute_force(&self, pos: &[DVec3]) -> Vec<Leak> {
        self.leaked_with(pos, false)
    }

    /// The number of crossings of the segment from (p.x, 0, 0) to `p` with the closed membrane.
    pub fn crossings(&self, p: DVec3) -> usize {
        let mut n = 0;
        self.for_each_crossing(p, true, |_| n += 1);
        n
    }
}

/// Appends to `triangles` one triangle per notch of each rim of a cylinder mesh (a node pair
/// (k, k + 1) of an end column and the node of the next column joined to both), and returns the
/// end rings and the x beyond which each holds: below the first column's largest x, and from the
/// last column's smallest on (between them a plane x = const has the whole first ring on or
/// below it and the whole last ring above it, so it cuts the tube in closed curves). `None` (and nothing appended) for a mesh without columns.
fn rim_fills(mesh: &Mesh, triangles: &mut Vec<[u32; 3]>) -> Option<([Vec<u32>; 2], [f64; 2])> {
    let cols = mesh.column_x.len();
    if cols < 3
        || mesh.column_of.len() != mesh.nodes.len()
        || !mesh.nodes.len().is_multiple_of(cols)
    {
        return None;
    }
    let per = mesh.nodes.len() / cols;
    let ring = |c: usize| {
        (c * per..(c + 1) * per)
            .map(|i| i as u32)
            .collect::<Vec<u32>>()
    };
    let rings = [ring(0), ring(cols - 1)];
    if rings
        .iter()
        .zip([0, cols - 1])
        .any(|(r, c)| r.iter().any(|&i| mesh.column_of[i as usize] as usize != c))
    {
        return None;
    }
    // The neighbours in the next column of each end-column node.
    let mut next: Vec<Vec<u32>> = vec![Vec::new(); mesh.nodes.len()];
    let column = |i: u32| mesh.column_of[i as usize] as usize;
    for t in &mesh.triangles {
        for k in 0..3 {
            let (i, j) = (t[k], t[(k + 1) % 3]);
            for (a, b) in [(i, j), (j, i)] {
                let pair = (column(a), column(b));
                if (pair == (0, 1) || pair == (cols - 1, cols - 2))
                    && !next[a as usize].contains(&b)
                {
                    next[a as usize].push(b);
                }
            }
        }
    }
    let mut fills = Vec::new();
    for r in &rings {
        for k in 0..per {
            let (u, w) = (r[k], r[(k + 1) % per]);
            let common: Vec<u32> = next[u as usize]
                .iter()
                .copied()
                .filter(|m| next[w as usize].contains(m))
                .collect();
            if let [m] = common[..] {
                fills.push([u, w, m]);
            }
        }
    }
    triangles.extend(fills);
    let x = |i: &u32| mesh.nodes[*i as usize].x;
    let lo = rings[0].iter().map(x).fold(f64::NEG_INFINITY, f64::max);
    let hi = rings[1].iter().map(x).fold(f64::INFINITY, f64::min);
    Some((rings, [lo, hi]))
}

/// How far below its rest radius R a node of the undeformed mesh may lie through rounding,
/// relative: its ρ is computed from R·cos θ and R·sin θ, a few ulps (1e-16) from R.
const FIXED_NODE_RADIUS_TOLERANCE: f64 = 1e-12;

/// One bin of [`radius_profile`]: an actin period of the mesh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProfileBin {
    /// x of the segment centre.
    pub x: f64,
    /// Mean and largest ρ over its nodes.
    pub mean_radius: f64,
    pub max_radius: f64,
    /// Mean and largest [`dilation`] over its nodes (ρ over each node's rest radius, − 1).
    pub mean_dilation: f64,
    pub max_dilation: f64,
}

/// Radius profile along the axon: for each segment of `columns_per_bin` columns (an actin
/// period), the mean and largest ρ and [`dilation`] over its nodes.
pub fn radius_profile(mesh: &Mesh, columns_per_bin: usize) -> Vec<ProfileBin> {
    let n_cols = mesh.column_x.len();
    let per = columns_per_bin.max(1);
    let n_bins = n_cols.div_ceil(per);
    let mut sum = vec![0.0; n_bins];
    let mut max = vec![0.0f64; n_bins];
    let mut sum_d = vec![0.0; n_bins];
    let mut max_d = vec![f64::NEG_INFINITY; n_bins];
    let mut count = vec![0usize; n_bins];
    for (i, (p, &c)) in mesh.nodes.iter().zip(&mesh.column_of).enumerate() {
        let b = c as usize / per;
        let r = radial(*p);
        let d = dilation(mesh, i);
        sum[b] += r;
        max[b] = max[b].max(r);
        sum_d[b] += d;
        max_d[b] = max_d[b].max(d);
        count[b] += 1;
    }
    (0..n_bins)
        .map(|b| {
            let first = b * per;
            let last = ((b + 1) * per).min(n_cols) - 1;
            let n = count[b].max(1) as f64;
            ProfileBin {
                x: 0.5 * (mesh.column_x[first] + mesh.column_x[last]),
                mean_radius: sum[b] / n,
                max_radius: max[b],
                mean_dilation: sum_d[b] / n,
                max_dilation: if count[b] > 0 { max_d[b] } else { 0.0 },
            }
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
        assert!(
            (prof[1].max_radius - 1.3).abs() < 1e-12 && (prof[0].max_radius - 1.0).abs() < 1e-12
        );
        // Mean of 10 columns of which one is at 1.3.
        assert!((prof[1].mean_radius - 1.03).abs() < 1e-12);
        assert!((prof[1].max_dilation - 0.3).abs() < 1e-12 && prof[0].max_dilation.abs() < 1e-12);
        assert!((prof[1].mean_dilation - 0.03).abs() < 1e-12);
        let beads = vec![
            DVec3::new(mesh.column_x[10], 1.2, 0.0),
            DVec3::new(0.5, 1.05, 0.0),
        ];
        assert_eq!(leaked_beads(&beads, &mesh, true), 1);
        let leaks: Vec<Leak> = leaked_at_nodes(&beads, &mesh, true).collect();
        assert_eq!(leaks.len(), 1);
        assert_eq!(leaks[0].bead, 1);
        assert!((leaks[0].rho - 1.05).abs() < 1e-12 && (leaks[0].membrane_rho - 1.0).abs() < 1e-12);
        // By the parity the membrane there is a chord between nodes (12 around: ρ ≥ cos 15°).
        let leaks = leaked(&beads, &mesh, true);
        assert_eq!(leaks.len(), 1);
        assert_eq!(leaks[0].bead, 1);
        let m = leaks[0].membrane_rho;
        assert!(
            m <= 1.0 + 1e-12 && m >= (std::f64::consts::PI / 12.0).cos() - 1e-12,
            "{m}"
        );
    }

    /// The leak check on a pearled axon (a = 0.3, two pearls): beads just inside and just
    /// outside the wall in the pearls, at the necks, on the slopes and at the ends. On the fixed
    /// axon (the nodes of each column, [`leaked_at_nodes`]) at a column's x, 1e-6 inside or
    /// outside R(x_c) at any angle: a neck's bead just outside lies well inside R0 and must
    /// still be seen. On the deformable one (crossing parity, [`Enclosure`]) between columns,
    /// 1 % inside or outside R(x) (the chords of 48 nodes around lie within 0.2 % of R).
    #[test]
    fn leaks_on_a_pearled_axon_follow_its_radius() {
        let spec = AxonSpec {
            shape: crate::model::AxonShape::Pearled {
                amplitude: 0.3,
                wavelength: 3.8,
            },
            ..AxonSpec::paper()
        };
        let columns = [0usize, 10, 25, 50, 75, 100, 125, 150, 175, 190, 200];
        let at = |x: f64, rho: f64, k: usize| {
            let th = 0.37 + 1.3 * k as f64;
            DVec3::new(x, rho * th.cos(), rho * th.sin())
        };
        let fixed = Mesh::cylinder_nodes(&spec);
        for (inside, f) in [(true, 1.0 - 1e-6), (false, 1.0 + 1e-6)] {
            let beads: Vec<DVec3> = columns
                .iter()
                .enumerate()
                .map(|(k, &c)| {
                    let x = fixed.column_x[c];
                    at(x, spec.radius_at(x) * f, k)
                })
                .collect();
            let n = leaked_at_nodes(&beads, &fixed, false).count();
            assert_eq!(
                n,
                if inside { 0 } else { beads.len() },
                "fixed, inside {inside}"
            );
            assert_eq!(leaked_beads(&beads, &fixed, false), n);
        }
        let deformable = Mesh::cylinder(&AxonSpec {
            deformable: true,
            ..spec.clone()
        });
        let enclosure = Enclosure::new(&deformable);
        for (inside, f) in [(true, 0.99), (false, 1.01)] {
            let beads: Vec<DVec3> = columns
                .iter()
                .enumerate()
                .map(|(k, &c)| {
                    let x = deformable.column_x[c.min(199)] + 0.4 * deformable.column_x[1];
                    at(x, spec.radius_at(x) * f, k)
                })
                .collect();
            let got = enclosure.leaked(&beads);
            assert_eq!(got, enclosure.leaked_brute_force(&beads));
            assert_eq!(
                got.len(),
                if inside { 0 } else { beads.len() },
                "parity, inside {inside}"
            );
            assert_eq!(leaked_beads(&beads, &deformable, true), got.len());
        }
        // The dilation of the undisturbed pearled mesh is 0 at every node (ρ over each node's
        // own rest radius), not ±0.3 (ρ over R0).
        assert!(max_dilation(&deformable).abs() < 1e-12);
        assert!((0..deformable.len()).all(|i| dilation(&deformable, i).abs() < 1e-12));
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
            let got: Vec<Leak> = leaked_at_nodes(&beads, mesh, deformable).collect();
            assert!(want.len() > 1000 && want.len() < 3000, "{}", want.len());
            assert_eq!(got, want, "deformable = {deformable}");
        }
        // The fixed axon counts by the nodes.
        assert_eq!(
            leaked_beads(&beads, &fixed, false),
            leaked_brute(&beads, &fixed).len()
        );
    }

    /// Whether the segment o–p crosses triangle (a, b, c) (Möller–Trumbore): an independent
    /// test, exact away from edges and vertices.
    fn segment_crosses(o: DVec3, p: DVec3, [a, b, c]: [DVec3; 3]) -> bool {
        let (e1, e2, dir) = (b - a, c - a, p - o);
        let h = dir.cross(e2);
        let det = e1.dot(h);
        if det.abs() < 1e-300 {
            return false;
        }
        let s = (o - a) / det;
        let u = s.dot(h);
        let q = s.cross(e1);
        let v = dir.dot(q);
        let t = e2.dot(q);
        u >= 0.0 && v >= 0.0 && u + v <= 1.0 && (0.0..=1.0).contains(&t)
    }

    fn spec(columns: usize, nodes_per_column: usize) -> AxonSpec {
        AxonSpec {
            columns,
            nodes_per_column,
            ..AxonSpec::paper()
        }
    }

    /// Beads at random x and angles, at ρ = `rho` (a fraction of R0).
    fn ring_of_beads(seed: u64, n: usize, rho: f64, length: f64) -> Vec<DVec3> {
        crate::force::testing::random_points(seed, n, 1.0)
            .into_iter()
            .map(|u| {
                let th = std::f64::consts::TAU * u.y;
                DVec3::new(length * u.x, rho * th.cos(), rho * th.sin())
            })
            .collect()
    }

    /// A mesh whose nodes moved in and out by up to 10 % and along x by a tenth of a column:
    /// beads at 0.8 R0 are all inside, at 1.25 R0 all outside, also at the rims and beyond the
    /// ends.
    #[test]
    fn parity_known_answers_on_a_perturbed_mesh() {
        use crate::force::testing::random_points;
        let s = spec(41, 16);
        let mut mesh = Mesh::cylinder(&s);
        let dx = mesh.column_x[1];
        for (q, d) in mesh.nodes.iter_mut().zip(random_points(5, 41 * 16, 1.0)) {
            let f = 0.9 + 0.2 * d.x;
            q.y *= f;
            q.z *= f;
            q.x += 0.1 * dx * (d.y - 0.5);
        }
        let mut beads = ring_of_beads(11, 2000, 0.8, s.length);
        beads.extend(ring_of_beads(12, 2000, 1.25, s.length));
        beads.extend(
            ring_of_beads(13, 50, 0.8, 0.3)
                .iter()
                .map(|p| *p - 0.1 * DVec3::X),
        );
        beads.extend(
            ring_of_beads(14, 50, 1.25, 0.3)
                .iter()
                .map(|p| *p - 0.1 * DVec3::X),
        );
        let shift = DVec3::X * (s.length - 0.2);
        beads.extend(ring_of_beads(15, 50, 0.8, 0.3).iter().map(|p| *p + shift));
        beads.extend(ring_of_beads(16, 50, 1.25, 0.3).iter().map(|p| *p + shift));
        let got: Vec<usize> = leaked(&beads, &mesh, true).iter().map(|l| l.bead).collect();
        let want: Vec<usize> = (0..beads.len())
            .filter(|&i| radial(beads[i]) > 1.0)
            .collect();
        assert_eq!(got, want);
        // On the axis: inside.
        assert_eq!(leaked_beads(&[DVec3::new(3.0, 0.0, 0.0)], &mesh, true), 0);
    }

    /// A tent: one node pulled out to 2 R0 and a bead beside it at 1.2 R0, nearer the column
    /// before (whose nodes nearest its angle stay at R0). The triangles around the node hold it
    /// inside; the node rule calls it outside. At 2.1 R0 it is outside both.
    #[test]
    fn a_bead_in_a_tent_between_nodes_is_inside() {
        let s = spec(41, 16);
        let mut mesh = Mesh::cylinder(&s);
        let (c, k) = (21, 5);
        let apex = c * 16 + k;
        mesh.nodes[apex].y *= 2.0;
        mesh.nodes[apex].z *= 2.0;
        let a = mesh.nodes[apex];
        let x = mesh.column_x[c] - 0.55 * (mesh.column_x[c] - mesh.column_x[c - 1]);
        let th = a.z.atan2(a.y);
        let at = |rho: f64, th: f64| DVec3::new(x, rho * th.cos(), rho * th.sin());
        // At the node's own angle (its edge to the column two before lies in that plane, so the
        // segment meets an edge), and 0.02 rad off it.
        for dth in [0.0, 0.02] {
            let (tent, out) = (at(1.2, th + dth), at(2.1, th + dth));
            assert_eq!(leaked_at_nodes(&[tent], &mesh, true).count(), 1);
            let leaks = leaked(&[tent, out], &mesh, true);
            assert_eq!(leaks.iter().map(|l| l.bead).collect::<Vec<_>>(), [1]);
            assert!(
                leaks[0].membrane_rho > 1.2 && leaks[0].membrane_rho < 2.0,
                "{leaks:?}"
            );
        }
        let count = |p: DVec3| {
            let o = DVec3::new(p.x, 0.0, 0.0);
            let on = |t: &&[u32; 3]| segment_crosses(o, p, t.map(|i| mesh.nodes[i as usize]));
            mesh.triangles.iter().filter(on).count()
        };
        assert_eq!(count(at(1.2, th + 0.02)) % 2, 0);
        assert_eq!(count(at(2.1, th + 0.02)) % 2, 1);
    }

    /// Segments exactly through the vertices and the edge midpoints of the undeformed cylinder
    /// (beads at x of a column, at a node's angle; and at an edge's midpoint, scaled about the
    /// axis), on both end columns too: outside at 1.5×, inside at 0.5×.
    #[test]
    fn segments_through_vertices_and_edges_count_by_the_tie_rules() {
        let mesh = Mesh::cylinder(&spec(21, 12));
        let scaled = |p: DVec3, f: f64| DVec3::new(p.x, f * p.y, f * p.z);
        let mut points: Vec<DVec3> = mesh.nodes.clone();
        for t in &mesh.triangles {
            for k in 0..3 {
                let (a, b) = (
                    mesh.nodes[t[k] as usize],
                    mesh.nodes[t[(k + 1) % 3] as usize],
                );
                points.push(0.5 * (a + b));
            }
        }
        for f in [1.5, 0.5] {
            let beads: Vec<DVec3> = points.iter().map(|&p| scaled(p, f)).collect();
            let n = leaked_beads(&beads, &mesh, true);
            let e = Enclosure::new(&mesh);
            assert_eq!(e.leaked(&beads), e.leaked_brute_force(&beads));
            assert_eq!(n, if f > 1.0 { beads.len() } else { 0 }, "at {f}×");
        }
        // A bead on the membrane (at a node, on an edge) counts as outside.
        assert_eq!(leaked_beads(&mesh.nodes, &mesh, true), mesh.nodes.len());
    }

    /// Buckets against every triangle, on meshes perturbed by 0.3 and 1 edge (folded, crossing
    /// itself), bead for bead with their crossing radii; and against Möller–Trumbore away from
    /// the rims.
    #[test]
    fn parity_buckets_equal_every_triangle_on_perturbed_meshes() {
        use crate::force::testing::random_points;
        let s = spec(41, 16);
        for (seed, amp) in [(1u64, 0.3), (2, 1.0)] {
            let mut mesh = Mesh::cylinder(&s);
            let edge = mesh.column_x[2];
            for (q, d) in mesh.nodes.iter_mut().zip(random_points(seed, 41 * 16, 1.0)) {
                *q += (d - DVec3::splat(0.5)) * (2.0 * amp * edge);
            }
            let beads: Vec<DVec3> = random_points(seed + 7, 4000, 1.0)
                .into_iter()
                .map(|u| {
                    let (th, rho) = (std::f64::consts::TAU * u.y, 0.6 + 0.8 * u.z);
                    DVec3::new(
                        -0.3 + (s.length + 0.6) * u.x,
                        rho * th.cos(),
                        rho * th.sin(),
                    )
                })
                .collect();
            let e = Enclosure::new(&mesh);
            let got = e.leaked(&beads);
            assert_eq!(got, e.leaked_brute_force(&beads), "amplitude {amp}");
            assert!(got.len() > 1000 && got.len() < 3000, "{}", got.len());
            let (x0, x1) = (mesh.column_x[2] + edge, mesh.column_x[38] - edge);
            let mut compared = 0;
            for (i, &p) in beads.iter().enumerate() {
                if p.x < x0 || p.x > x1 {
                    continue;
                }
                let o = DVec3::new(p.x, 0.0, 0.0);
                let mt = mesh
                    .triangles
                    .iter()
                    .filter(|t| segment_crosses(o, p, t.map(|i| mesh.nodes[i as usize])))
                    .count();
                assert_eq!(mt, e.crossings(p), "bead {i} at {p}, amplitude {amp}");
                compared += 1;
            }
            assert!(compared > 2500, "{compared}");
        }
    }
}
