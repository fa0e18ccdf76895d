//! The axon membrane: a triangulated cylinder with its spectrin lattice and actin rings.
//!
//! Layout (docs/design.md "Axon membrane mesh"): an equilateral-ish triangular lattice with one lattice
//! direction along the axon. Column `c` (of `columns`) sits at x_c = c·L/(columns − 1) and holds
//! `nodes_per_column` nodes on the circle of radius R(x_c) ([`AxonSpec::radius_at`]: R0 on the
//! paper's cylinder, the pearls or the swelling of `axon.shape` otherwise), odd columns rotated by
//! half an angular step. Triangles, bonds and hinges join the same node indices whatever the
//! shape; their rest lengths and angles are those of the built mesh.
//! Triangles join nodes (c, k) and (c + 2, k) (axial edge, 38 nm) with the two nodes of column c + 1
//! between them (diagonal edges, 37.84 nm). Every triangle edge is a spectrin bond. Actin rings are
//! extra bonds between consecutive nodes of every `actin_ring_every`-th column (65.4 nm chords).
//! For the paper's 201 × 48 layout this gives 9,648 nodes, 19,104 triangles, 28,752 spectrin bonds,
//! 1,008 actin bonds and 21 rings.

use crate::model::AxonSpec;
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// A Hookean bond of the membrane skeleton between nodes `i` and `j` with rest length `rest`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MeshBond {
    pub i: u32,
    pub j: u32,
    pub rest: f64,
}

/// An interior edge i–j shared by triangles (i, j, k) and (j, i, l), with its constant weight and
/// rest dihedral angle (see `force::membrane::bending`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Hinge {
    pub i: u32,
    pub j: u32,
    pub k: u32,
    pub l: u32,
    pub weight: f64,
    pub phi0: f64,
}

/// The membrane: node positions and all topology. Any triangulated surface can be held here
/// (the force check feeds other layouts); [`Mesh::cylinder`] builds the paper's.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Mesh {
    pub nodes: Vec<DVec3>,
    /// Triangles with outward normals (counter-clockwise seen from outside).
    pub triangles: Vec<[u32; 3]>,
    pub spectrin: Vec<MeshBond>,
    pub actin: Vec<MeshBond>,
    pub hinges: Vec<Hinge>,
    /// Total area of the initial mesh, A0.
    pub area0: f64,
    /// Whether each node is clamped (never moves).
    pub clamped: Vec<bool>,
    /// Initial positions (for displacement observables); empty in [`Mesh::cylinder_nodes`].
    pub rest_nodes: Vec<DVec3>,
    /// Column of each node for the cylinder layout (used by radius profiles); empty otherwise.
    pub column_of: Vec<u32>,
    /// Column x positions for the cylinder layout.
    pub column_x: Vec<f64>,
    /// Axon radius R0 the mesh was built with.
    pub radius0: f64,
    /// Rest radius R(x_c) of each column (the layouts of [`Mesh::cylinder`]); empty otherwise,
    /// where every node's rest radius is `radius0` ([`Mesh::rest_radius`]).
    #[serde(default)]
    pub column_radius: Vec<f64>,
}

impl Mesh {
    /// The mesh a run of `spec` uses: the whole [`Mesh::cylinder`] for a deformable axon, only
    /// its nodes ([`Mesh::cylinder_nodes`]) for a fixed one, whose membrane exerts nothing but
    /// the bead–node WCA.
    pub fn for_axon(spec: &AxonSpec) -> Self {
        if spec.deformable {
            Self::cylinder(spec)
        } else {
            Self::cylinder_nodes(spec)
        }
    }

    /// The nodes of [`Mesh::cylinder`] (the same positions, columns and clamps) without its
    /// topology: no triangles, bonds or hinges, zero area and no rest positions. What a fixed
    /// axon needs: the bead–node WCA, the leak check and the trajectory read only the nodes.
    pub fn cylinder_nodes(spec: &AxonSpec) -> Self {
        let n = spec.nodes_per_column;
        let cols = spec.columns;
        let dx = spec.length / (cols - 1) as f64;
        let dtheta = std::f64::consts::TAU / n as f64;
        let mut nodes = Vec::with_capacity(n * cols);
        let mut column_of = Vec::with_capacity(n * cols);
        let column_radius: Vec<f64> = (0..cols).map(|c| spec.radius_at(c as f64 * dx)).collect();
        for (c, &radius) in column_radius.iter().enumerate() {
            let offset = if c % 2 == 1 { 0.5 } else { 0.0 };
            for k in 0..n {
                let theta = (k as f64 + offset) * dtheta;
                nodes.push(DVec3::new(
                    c as f64 * dx,
                    radius * theta.cos(),
                    radius * theta.sin(),
                ));
                column_of.push(c as u32);
            }
        }
        let clamped = column_of
            .iter()
            .map(|&c| {
                let c = c as usize;
                c < spec.clamped_columns || c + spec.clamped_columns >= cols
            })
            .collect();
        let column_x = (0..cols).map(|c| c as f64 * dx).collect();
        Self {
            nodes,
            clamped,
            column_of,
            column_x,
            radius0: spec.radius,
            column_radius,
            ..Self::default()
        }
    }

    /// The cylinder of docs/design.md for `spec`.
    pub fn cylinder(spec: &AxonSpec) -> Self {
        let Self {
            nodes,
            clamped,
            column_of,
            column_x,
            column_radius,
            ..
        } = Self::cylinder_nodes(spec);
        let n = spec.nodes_per_column;
        let cols = spec.columns;
        let id = |c: usize, k: usize| (c * n + (k % n)) as u32;
        // Node (c+1, k') lies between (c, k) and (c, k+1) at angle (k + 1/2)·dθ when c is even:
        // k' = k. When c is odd, (c, k) is at k + 1/2, so the nodes of column c+1 beside it are k
        // and k + 1.
        let mut triangles = Vec::with_capacity(2 * n * cols);
        for c in 0..cols.saturating_sub(2) {
            for k in 0..n {
                let (a, b) = (id(c, k), id(c + 2, k));
                let (left, right) = if c % 2 == 0 {
                    (id(c + 1, k + n - 1), id(c + 1, k))
                } else {
                    (id(c + 1, k), id(c + 1, k + 1))
                };
                triangles.push([a, b, left]);
                triangles.push([a, right, b]);
            }
        }
        // Orient every triangle outward (normal · radial > 0; on any surface of revolution
        // R(x) > 0 the outward normal has a positive radial part, whatever the slope R'(x)).
        for t in &mut triangles {
            let [p0, p1, p2] = t.map(|i| nodes[i as usize]);
            let normal = (p1 - p0).cross(p2 - p0);
            let centre = (p0 + p1 + p2) / 3.0;
            let radial = DVec3::new(0.0, centre.y, centre.z);
            if normal.dot(radial) < 0.0 {
                t.swap(1, 2);
            }
        }
        let literal = spec.literal_rest_lengths;
        let mut spectrin = Vec::new();
        for (i, j) in unique_edges(&triangles) {
            let rest = match literal {
                Some((s, _)) => s,
                None => nodes[i as usize].distance(nodes[j as usize]),
            };
            spectrin.push(MeshBond { i, j, rest });
        }
        let mut actin = Vec::new();
        for c in (0..cols).step_by(spec.actin_ring_every.max(1)) {
            for k in 0..n {
                let (i, j) = (id(c, k), id(c, k + 1));
                let rest = match literal {
                    Some((_, a)) => a,
                    None => nodes[i as usize].distance(nodes[j as usize]),
                };
                actin.push(MeshBond { i, j, rest });
            }
        }
        let mut mesh = Self {
            area0: 0.0,
            rest_nodes: nodes.clone(),
            nodes,
            triangles,
            spectrin,
            actin,
            hinges: Vec::new(),
            clamped,
            column_of,
            column_x,
            radius0: spec.radius,
            column_radius,
        };
        mesh.area0 = mesh.area();
        mesh.hinges = build_hinges(&mesh.nodes, &mesh.triangles, spec.rest_dihedral);
        mesh
    }

    /// The rest radius of node `i`: R(x) of its column, or `radius0` for a mesh without
    /// column radii.
    #[inline]
    pub fn rest_radius(&self, i: usize) -> f64 {
        match self.column_of.get(i) {
            Some(&c) if !self.column_radius.is_empty() => self.column_radius[c as usize],
            _ => self.radius0,
        }
    }

    /// The smallest rest radius of the mesh (`radius0` without column radii).
    pub fn min_rest_radius(&self) -> f64 {
        self.column_radius
            .iter()
            .copied()
            .reduce(f64::min)
            .unwrap_or(self.radius0)
    }

    /// Total area of the current triangles.
    pub fn area(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.nodes[i as usize]);
                0.5 * (b - a).cross(c - a).length()
            })
            .sum()
    }

    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }
}

/// Unique undirected edges of a triangle list, each as (min, max), sorted.
pub fn unique_edges(triangles: &[[u32; 3]]) -> Vec<(u32, u32)> {
    let mut edges: Vec<(u32, u32)> = triangles
        .iter()
        .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
        .map(|(a, b)| (a.min(b), a.max(b)))
        .collect();
    edges.sort_unstable();
    edges.dedup();
    edges
}

/// Hinges of every edge shared by two triangles. For an edge, the triangle that traverses it as
/// i→j supplies k; the other (traversing j→i) supplies l, so (i, j, k) and (j, i, l) are both
/// oriented like the mesh. Weight w_e = 2|e|²/(A1 + A2) on the given (rest) positions; φ0 is the
/// current dihedral if `rest_dihedral`, else 0.
pub fn build_hinges(nodes: &[DVec3], triangles: &[[u32; 3]], rest_dihedral: bool) -> Vec<Hinge> {
    use std::collections::HashMap;
    // Directed edge (a→b) → the opposite vertex.
    let mut opposite: HashMap<(u32, u32), u32> = HashMap::with_capacity(triangles.len() * 3);
    for t in triangles {
        for e in 0..3 {
            let (a, b, c) = (t[e], t[(e + 1) % 3], t[(e + 2) % 3]);
            opposite.insert((a, b), c);
        }
    }
    let mut hinges = Vec::new();
    for (i, j) in unique_edges(triangles) {
        let (Some(&k), Some(&l)) = (opposite.get(&(i, j)), opposite.get(&(j, i))) else {
            continue;
        };
        let p = |n: u32| nodes[n as usize];
        let e2 = p(j).distance_squared(p(i));
        let a1 = 0.5 * (p(j) - p(i)).cross(p(k) - p(i)).length();
        let a2 = 0.5 * (p(i) - p(j)).cross(p(l) - p(j)).length();
        let weight = 2.0 * e2 / (a1 + a2);
        let phi0 = if rest_dihedral {
            dihedral(p(i), p(j), p(k), p(l))
        } else {
            0.0
        };
        hinges.push(Hinge {
            i,
            j,
            k,
            l,
            weight,
            phi0,
        });
    }
    hinges
}

/// Signed dihedral of edge i–j between triangles (i, j, k) and (j, i, l):
/// n1 = (r_j − r_i)×(r_k − r_i), n2 = (r_i − r_j)×(r_l − r_j), φ = atan2((n1×n2)·ê, n1·n2).
pub fn dihedral(ri: DVec3, rj: DVec3, rk: DVec3, rl: DVec3) -> f64 {
    let n1 = (rj - ri).cross(rk - ri);
    let n2 = (ri - rj).cross(rl - rj);
    let e = (rj - ri).normalize();
    n1.cross(n2).dot(e).atan2(n1.dot(n2))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::AxonShape;

    #[test]
    fn paper_layout_counts_and_lengths() {
        let m = Mesh::cylinder(&AxonSpec::paper());
        assert_eq!(m.nodes.len(), 9648);
        assert_eq!(m.triangles.len(), 19104);
        assert_eq!(m.spectrin.len(), 28752);
        assert_eq!(m.actin.len(), 1008);
        assert_eq!(m.actin.len() / 48, 21);
        assert_eq!(m.clamped.iter().filter(|&&c| c).count(), 4 * 48);
        // Euler characteristic of an open cylinder: V − E + F = 0.
        assert_eq!(
            m.nodes.len() as i64 - m.spectrin.len() as i64 + m.triangles.len() as i64,
            0
        );
        // Interior edges: all but the zig-zag boundary diagonals of both ends (2 × 96).
        assert_eq!(m.hinges.len(), 28752 - 192);
        // Spectrin: axial 38.0 nm, diagonal 37.84 nm; actin chords 65.4 nm (1 = 500 nm).
        let mut lengths: Vec<f64> = m.spectrin.iter().map(|b| b.rest * 500.0).collect();
        lengths.sort_by(f64::total_cmp);
        assert!((lengths[0] - 37.84).abs() < 0.01, "{}", lengths[0]);
        assert!((lengths[lengths.len() - 1] - 38.0).abs() < 1e-9);
        for b in &m.actin {
            assert!((b.rest * 500.0 - 65.4).abs() < 0.05);
        }
    }

    /// A fixed axon's mesh is the cylinder's nodes, columns and clamps, without topology.
    #[test]
    fn cylinder_nodes_are_the_cylinders_nodes() {
        for deformable in [false, true] {
            let spec = AxonSpec {
                deformable,
                ..AxonSpec::paper()
            };
            let (full, nodes) = (Mesh::cylinder(&spec), Mesh::cylinder_nodes(&spec));
            assert_eq!(nodes.nodes, full.nodes);
            assert_eq!(nodes.rest_nodes, Vec::<DVec3>::new());
            assert_eq!(full.rest_nodes, full.nodes);
            assert_eq!(
                (&nodes.column_of, &nodes.column_x, &nodes.clamped),
                (&full.column_of, &full.column_x, &full.clamped)
            );
            assert_eq!(nodes.radius0, full.radius0);
            assert!(nodes.triangles.is_empty() && nodes.spectrin.is_empty());
            assert!(nodes.actin.is_empty() && nodes.hinges.is_empty());
            let run = Mesh::for_axon(&spec);
            assert_eq!(run.triangles.len(), if deformable { 19104 } else { 0 });
            assert_eq!(run.nodes, full.nodes);
        }
    }

    #[test]
    fn triangles_point_outward_and_cover_the_cylinder() {
        let spec = AxonSpec::paper();
        let m = Mesh::cylinder(&spec);
        for t in &m.triangles {
            let [a, b, c] = t.map(|i| m.nodes[i as usize]);
            let n = (b - a).cross(c - a);
            let centre = (a + b + c) / 3.0;
            assert!(n.dot(DVec3::new(0.0, centre.y, centre.z)) > 0.0);
        }
        // Area of the polygonal cylinder between the first and last column.
        let n = spec.nodes_per_column as f64;
        let exact = n * 2.0 * (std::f64::consts::PI / n).sin() * spec.length * (1.0 - 1.0 / 200.0);
        assert!(
            (m.area0 - exact).abs() / exact < 1e-2,
            "{} vs {}",
            m.area0,
            exact
        );
    }

    fn pearled(amplitude: f64) -> AxonShape {
        AxonShape::Pearled {
            amplitude,
            wavelength: 3.8,
        }
    }

    /// A pearled and a swollen mesh: every node on the circle of its column's R(x_c) (to 1e-12
    /// relative), the column radii those of R(x) (the ends of the two-pearl axon at R0, its
    /// crests and necks at R0·(1 ± a)), triangles outward, rest lengths and area from the built
    /// mesh.
    #[test]
    fn shaped_meshes_put_each_column_on_its_radius() {
        let shapes = [
            pearled(0.3),
            AxonShape::Swelling {
                height: 0.5,
                width: 0.6,
                position: 2.0,
            },
        ];
        for shape in shapes {
            let spec = AxonSpec {
                shape,
                deformable: true,
                ..AxonSpec::paper()
            };
            let m = Mesh::cylinder(&spec);
            for (i, p) in m.nodes.iter().enumerate() {
                let want = spec.radius_at(m.column_x[m.column_of[i] as usize]);
                let rho = p.y.hypot(p.z);
                assert!(
                    (rho - want).abs() <= 1e-12 * want,
                    "{shape:?} node {i}: {rho} vs {want}"
                );
                assert_eq!(m.rest_radius(i), want);
            }
            for t in &m.triangles {
                let [a, b, c] = t.map(|i| m.nodes[i as usize]);
                let centre = (a + b + c) / 3.0;
                assert!(
                    (b - a)
                        .cross(c - a)
                        .dot(DVec3::new(0.0, centre.y, centre.z))
                        > 0.0
                );
            }
            for b in &m.spectrin {
                let d = m.nodes[b.i as usize].distance(m.nodes[b.j as usize]);
                assert_eq!(b.rest, d);
            }
            assert_eq!(m.area0, m.area());
            let (lo, hi) = spec.radius_range();
            let min = m
                .nodes
                .iter()
                .map(|p| p.y.hypot(p.z))
                .fold(f64::INFINITY, f64::min);
            let max = m.nodes.iter().map(|p| p.y.hypot(p.z)).fold(0.0, f64::max);
            assert!(
                min >= lo * (1.0 - 1e-12) && max <= hi * (1.0 + 1e-12),
                "{shape:?}"
            );
            assert!(max > 1.2 * spec.radius);
        }
        // The two-pearl axon (λ = 3.8, 1.9 µm): R0 at both ends, crests 1.3 R0 at x = λ/4 and
        // 5λ/4, necks 0.7 R0 at 3λ/4 and 7λ/4 (columns 25, 125, 75 and 175, 0.038 apart).
        let spec = AxonSpec {
            shape: pearled(0.3),
            ..AxonSpec::paper()
        };
        let m = Mesh::cylinder_nodes(&spec);
        let r = &m.column_radius;
        assert!((r[0] - 1.0).abs() < 1e-15 && (r[200] - 1.0).abs() < 1e-12);
        assert!((r[25] - 1.3).abs() < 1e-12 && (r[75] - 0.7).abs() < 1e-12);
        assert!((r[125] - 1.3).abs() < 1e-12 && (r[175] - 0.7).abs() < 1e-12);
        let (lo, hi) = spec.radius_range();
        assert!(
            (lo - 0.7).abs() < 1e-12 && (hi - 1.3).abs() < 1e-12,
            "{lo} {hi}"
        );
        assert_eq!(m.min_rest_radius(), r[75].min(r[175]));
        // The cylinder: every column at R0 exactly.
        let c = Mesh::cylinder_nodes(&AxonSpec::paper());
        assert!(c.column_radius.iter().all(|&x| x == 1.0));
    }

    /// The hole bound of a shaped axon (the chord at the largest radius, the column spacing
    /// along the steepest wall) covers the sampled holes of the built mesh.
    #[test]
    fn mesh_hole_radius_bounds_the_holes_of_shaped_meshes() {
        for shape in [
            pearled(0.4),
            AxonShape::Swelling {
                height: 1.0,
                width: 0.3,
                position: 1.2,
            },
        ] {
            let spec = AxonSpec {
                nodes_per_column: 16,
                columns: 41,
                length: 2.4,
                shape,
                ..AxonSpec::paper()
            };
            let m = Mesh::cylinder(&spec);
            let bound = spec.mesh_hole_radius();
            let got = sampled_hole_radius(&m, 32);
            assert!(
                got <= bound && got > 0.5 * bound,
                "{shape:?}: sampled {got}, bound {bound}"
            );
            let flat = AxonSpec {
                shape: AxonShape::Cylinder,
                ..spec.clone()
            };
            assert!(got > flat.mesh_hole_radius(), "{shape:?}");
        }
    }

    #[test]
    fn hinge_dihedral_is_zero_on_a_flat_pair_and_signed_on_a_fold() {
        let (i, j) = (DVec3::ZERO, DVec3::X);
        let k = DVec3::new(0.5, 1.0, 0.0);
        let l_flat = DVec3::new(0.5, -1.0, 0.0);
        assert!(dihedral(i, j, k, l_flat).abs() < 1e-15);
        let up = dihedral(i, j, k, DVec3::new(0.5, -1.0, 0.3));
        let down = dihedral(i, j, k, DVec3::new(0.5, -1.0, -0.3));
        assert!((up + down).abs() < 1e-12 && up.abs() > 0.1);
    }

    /// The farthest a point of the mesh's triangles lies from every node, sampled on a
    /// barycentric grid of each triangle (a lower bound of the true value, converging to it).
    fn sampled_hole_radius(m: &Mesh, grid: usize) -> f64 {
        let mut worst = 0.0f64;
        for t in &m.triangles {
            let [a, b, c] = t.map(|i| m.nodes[i as usize]);
            let centre = (a + b + c) / 3.0;
            let reach = 3.0 * a.distance(b).max(b.distance(c)).max(c.distance(a));
            let near: Vec<DVec3> = m
                .nodes
                .iter()
                .copied()
                .filter(|q| q.distance(centre) < reach)
                .collect();
            for i in 0..=grid {
                for j in 0..=grid - i {
                    let (u, v) = (i as f64 / grid as f64, j as f64 / grid as f64);
                    let p = a + (b - a) * u + (c - a) * v;
                    let d = near
                        .iter()
                        .map(|q| q.distance_squared(p))
                        .fold(f64::INFINITY, f64::min);
                    worst = worst.max(d.sqrt());
                }
            }
        }
        worst
    }

    #[test]
    fn mesh_hole_radius_matches_the_largest_gap_of_the_built_mesh() {
        // Columns closer than the half-step chord (acute triangles: the circumradius) and farther
        // (obtuse: the gap sits on the axial edge); the paper's layout is the first kind.
        for (n, cols) in [(12, 41), (12, 21), (16, 31), (6, 9)] {
            let spec = AxonSpec {
                nodes_per_column: n,
                columns: cols,
                ..AxonSpec::paper()
            };
            let m = Mesh::cylinder(&spec);
            let want = spec.mesh_hole_radius();
            let got = sampled_hole_radius(&m, 64);
            assert!(
                got <= want * (1.0 + 1e-9) && got > want * 0.99,
                "{n} x {cols}: sampled {got}, formula {want}"
            );
        }
        // The paper's layout: 21.88 nm (Δx = 19 nm, q = 32.7 nm), far below r_m = 125 nm.
        let paper = AxonSpec::paper().mesh_hole_radius() * 500.0;
        assert!((paper - 21.88).abs() < 0.01, "{paper}");
    }
}
