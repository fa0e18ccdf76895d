//! Bead–membrane WCA on the faces (`membrane.contact = "faces"`, deformable axon): the WCA of
//! [`super::wca`] (same φ0, σ = r_m, cutoff 2^(1/6) r_m) on the distance d from a bead to the
//! nearest membrane triangle, so that no hole opens between the nodes however far the mesh
//! stretches. Only the nearest triangle counts (a sum over every triangle in range would grow
//! with the mesh resolution); equal distances go to the lowest triangle index, so the result does
//! not depend on the order of the neighbour lists.
//!
//! The closest point q = w_a a + w_b b + w_c c of the triangle (Ericson, Real-Time Collision
//! Detection §5.1.5) is a minimum over the triangle, so by the envelope theorem ∂d/∂a = −w_a ∂d/∂p
//! (and so on): the bead feels F = −U'(d) (p − q)/d, and the triangle's nodes −w_a F, −w_b F,
//! −w_c F, which is the exact gradient on faces, edges and vertices alike, and sums to zero.

use super::pair::PairPotential;
use super::wca::Wca;
use crate::neighbor::CrossList;
use glam::DVec3;

/// The point of triangle (a, b, c) closest to p, and its barycentric weights (w_a, w_b, w_c),
/// each in [0, 1], summing to 1 (Ericson §5.1.5, with the weights of every region kept).
#[inline]
pub fn closest_point(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> (DVec3, [f64; 3]) {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, [1.0, 0.0, 0.0]);
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (b, [0.0, 1.0, 0.0]);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (a + v * ab, [1.0 - v, v, 0.0]);
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (c, [0.0, 0.0, 1.0]);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (a + w * ac, [1.0 - w, 0.0, w]);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + w * (c - b), [0.0, 1.0 - w, w]);
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    (a + ab * v + ac * w, [1.0 - v - w, v, w])
}

/// The nearest triangle to a bead: its index, the closest point's weights, the bead minus the
/// closest point, and the squared distance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Nearest {
    pub triangle: u32,
    pub weights: [f64; 3],
    pub offset: DVec3,
    pub d2: f64,
}

impl Nearest {
    /// Whether triangle `t` at squared distance `d2` is nearer than `self` (ties: lower index).
    #[inline]
    fn beaten_by(&self, d2: f64, t: u32) -> bool {
        d2 < self.d2 || (d2 == self.d2 && t < self.triangle)
    }
}

/// Bead `p` against triangle `t`.
#[inline]
fn to_triangle(p: DVec3, nodes: &[DVec3], tri: [u32; 3], t: u32) -> Nearest {
    let [a, b, c] = tri.map(|i| nodes[i as usize]);
    let (q, weights) = closest_point(p, a, b, c);
    let offset = p - q;
    Nearest {
        triangle: t,
        weights,
        offset,
        d2: offset.length_squared(),
    }
}

/// The WCA of the nearest triangle on the bead (added to `out_bead`) and on its nodes (into
/// `out_nodes`), if it is within the cutoff; returns its energy (0 beyond it).
#[inline]
fn apply(
    wca: &Wca,
    near: Option<Nearest>,
    tri: &[[u32; 3]],
    out_bead: &mut DVec3,
    out_nodes: &mut [DVec3],
) -> f64 {
    let Some(n) = near else { return 0.0 };
    if n.d2 >= wca.cutoff * wca.cutoff {
        return 0.0;
    }
    let (u, f_over_r) = wca.eval(n.d2);
    let f = n.offset * f_over_r;
    *out_bead += f;
    for (&i, w) in tri[n.triangle as usize].iter().zip(n.weights) {
        out_nodes[i as usize] -= f * w;
    }
    u
}

/// The faces contact of a mesh: its triangles, each node's incident triangles (CSR, from the
/// topology, built once), a stamp per triangle that dedupes the candidates of a bead, and each
/// triangle's and each node's longest edge at the nodes of the last [`FaceContact::measure`].
#[derive(Clone, Debug, Default)]
pub struct FaceContact {
    triangles: Vec<[u32; 3]>,
    start: Vec<u32>,
    incident: Vec<u32>,
    stamp: Vec<u32>,
    epoch: u32,
    /// Longest edge of each triangle, of each node (among the edges it is an end of), and of
    /// all, as last measured (None: not yet).
    edge: Vec<f64>,
    node_edge: Vec<f64>,
    longest: Option<f64>,
}
impl FaceContact {
    /// The contact of a mesh of `n_nodes` nodes and these triangles.
    pub fn new(triangles: &[[u32; 3]], n_nodes: usize) -> Self {
        let mut count = vec![0u32; n_nodes + 1];
        for t in triangles {
            for &i in t {
                count[i as usize + 1] += 1;
            }
        }
        for i in 0..n_nodes {
            count[i + 1] += count[i];
        }
        let start = count;
        let mut fill = start.clone();
        let mut incident = vec![0u32; start[n_nodes] as usize];
        for (k, t) in triangles.iter().enumerate() {
            for &i in t {
                incident[fill[i as usize] as usize] = k as u32;
                fill[i as usize] += 1;
            }
        }
        Self {
            triangles: triangles.to_vec(),
            start,
            incident,
            stamp: vec![0; triangles.len()],
            epoch: 0,
            edge: vec![0.0; triangles.len()],
            node_edge: vec![0.0; n_nodes],
            longest: None,
        }
    }

    /// Whether this contact was built for `triangles` over `n_nodes` nodes.
    pub fn fits(&self, triangles: &[[u32; 3]], n_nodes: usize) -> bool {
        self.start.len() == n_nodes + 1 && self.triangles == triangles
    }

    /// The triangles incident to node `i`, ascending.
    pub fn incident(&self, i: u32) -> &[u32] {
        &self.incident[self.start[i as usize] as usize..self.start[i as usize + 1] as usize]
    }

    /// Measures every triangle's longest edge, and every node's, at `nodes` (every point of a
    /// triangle lies within the longer of its two edges at a vertex of that vertex, the distance
    /// from it being convex); returns the longest of all.
    pub fn measure(&mut self, nodes: &[DVec3]) -> f64 {
        let mut longest = 0.0f64;
        self.node_edge.iter_mut().for_each(|e| *e = 0.0);
        for (e, t) in self.edge.iter_mut().zip(&self.triangles) {
            let [a, b, c] = t.map(|i| nodes[i as usize]);
            let (ab, bc, ca) = (
                a.distance_squared(b),
                b.distance_squared(c),
                c.distance_squared(a),
            );
            for (i, l2) in t.iter().zip([ab.max(ca), ab.max(bc), bc.max(ca)]) {
                let n = &mut self.node_edge[*i as usize];
                *n = n.max(l2);
            }
            *e = ab.max(bc).max(ca).sqrt();
            longest = longest.max(*e);
        }
        self.node_edge.iter_mut().for_each(|e| *e = e.sqrt());
        self.longest = Some(longest);
        longest
    }

    /// The longest edge of the last [`FaceContact::measure`], if the nodes have not moved since
    /// (`moved` false); else measures again.
    pub fn longest_edge(&mut self, nodes: &[DVec3], moved: bool) -> f64 {
        match self.longest {
            Some(l) if !moved => l,
            _ => self.measure(nodes),
        }
    }

    /// Each node's longest edge, as last measured ([`FaceContact::measure`]).
    pub fn node_edges(&self) -> &[f64] {
        &self.node_edge
    }

    /// Forgets the measured edges (the nodes moved outside the integrator's knowledge).
    pub fn forget_edges(&mut self) {
        self.longest = None;
    }

    /// The nearest triangle to `p` within `cutoff` among those incident to the nodes of `listed`
    /// (each triangle tried once), if any: a node farther than `cutoff` plus its longest edge,
    /// and a triangle whose node is farther than `cutoff` (or the nearest distance found so far)
    /// plus the triangle's longest edge (as measured), cannot be nearer and are not tried.
    pub fn nearest(
        &mut self,
        p: DVec3,
        nodes: &[DVec3],
        listed: &[u32],
        cutoff: f64,
    ) -> Option<Nearest> {
        self.epoch = self.epoch.wrapping_add(1);
        if self.epoch == 0 {
            self.stamp.iter_mut().for_each(|s| *s = 0);
            self.epoch = 1;
        }
        let cutoff2 = cutoff * cutoff;
        // Nothing farther than the cutoff, or than the nearest triangle found so far, counts.
        let mut bound = cutoff;
        let mut best: Option<Nearest> = None;
        for &i in listed {
            let r2 = nodes[i as usize].distance_squared(p);
            let reach = cutoff + self.node_edge[i as usize];
            if r2 > reach * reach {
                continue;
            }
            let r = r2.sqrt();
            let (s, e) = (
                self.start[i as usize] as usize,
                self.start[i as usize + 1] as usize,
            );
            for &t in &self.incident[s..e] {
                if self.stamp[t as usize] == self.epoch || r > bound + self.edge[t as usize] {
                    continue;
                }
                self.stamp[t as usize] = self.epoch;
                let n = to_triangle(p, nodes, self.triangles[t as usize], t);
                if n.d2 < cutoff2 && best.is_none_or(|b| b.beaten_by(n.d2, t)) {
                    bound = n.d2.sqrt();
                    best = Some(n);
                }
            }
        }
        best
    }

    /// The faces WCA of every bead against the nearest triangle among its candidates: the
    /// triangles incident to its listed nodes (`list`). Every node within the WCA cutoff plus
    /// its own longest edge (measured at `nodes`, [`FaceContact::measure`]) of a bead must be
    /// listed, for every triangle within the cutoff to be found (each of its vertices is that
    /// near). Forces add to `out_beads` and `out_nodes`; returns the energy (0 unless `ENERGY`).
    pub fn add<const ENERGY: bool>(
        &mut self,
        wca: &Wca,
        beads: &[DVec3],
        nodes: &[DVec3],
        list: &CrossList,
        out_beads: &mut [DVec3],
        out_nodes: &mut [DVec3],
    ) -> f64 {
        let mut e = 0.0;
        for (q, &p) in beads.iter().enumerate() {
            let listed = list.of(q);
            if listed.is_empty() {
                continue;
            }
            let near = self.nearest(p, nodes, listed, wca.cutoff);
            let u = apply(wca, near, &self.triangles, &mut out_beads[q], out_nodes);
            if ENERGY {
                e += u;
            }
        }
        e
    }
}

/// The nearest of all `triangles` to `p` (the reference: no lists, no candidates).
pub fn brute_force_nearest(p: DVec3, nodes: &[DVec3], triangles: &[[u32; 3]]) -> Option<Nearest> {
    let mut best: Option<Nearest> = None;
    for (t, &tri) in triangles.iter().enumerate() {
        let n = to_triangle(p, nodes, tri, t as u32);
        if best.is_none_or(|b| b.beaten_by(n.d2, t as u32)) {
            best = Some(n);
        }
    }
    best
}

/// The faces WCA by brute force over every triangle (the reference of
/// [`FaceContact::add`]); returns the energy.
pub fn brute_force(
    wca: &Wca,
    beads: &[DVec3],
    nodes: &[DVec3],
    triangles: &[[u32; 3]],
    out_beads: &mut [DVec3],
    out_nodes: &mut [DVec3],
) -> f64 {
    beads
        .iter()
        .zip(out_beads.iter_mut())
        .map(|(&p, ob)| {
            apply(
                wca,
                brute_force_nearest(p, nodes, triangles),
                triangles,
                ob,
                out_nodes,
            )
        })
        .sum()
}

/// The energy of bead `p` against the nearest of `triangles` (for finite differences).
pub fn energy(wca: &Wca, p: DVec3, nodes: &[DVec3], triangles: &[[u32; 3]]) -> f64 {
    match brute_force_nearest(p, nodes, triangles) {
        Some(n) if n.d2 < wca.cutoff * wca.cutoff => wca.energy(n.d2),
        _ => 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::force::testing::{assert_gradient, random_points};
    use crate::mesh::Mesh;
    use crate::model::{AxonSpec, ForceParams};
    use crate::neighbor::brute_force_cross;

    fn wca() -> Wca {
        Wca::new(&ForceParams::paper())
    }

    /// A flat square patch in z = 0: (n+1)² nodes `h` apart from the origin, two triangles per
    /// square.
    fn patch(n: u32, h: f64) -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let mut nodes = Vec::new();
        for j in 0..=n {
            for i in 0..=n {
                nodes.push(DVec3::new(f64::from(i) * h, f64::from(j) * h, 0.0));
            }
        }
        let id = |i: u32, j: u32| j * (n + 1) + i;
        let mut tri = Vec::new();
        for j in 0..n {
            for i in 0..n {
                tri.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                tri.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        (nodes, tri)
    }

    /// Forces of the brute-force path on `beads` against the mesh.
    fn forces(beads: &[DVec3], nodes: &[DVec3], tri: &[[u32; 3]]) -> (Vec<DVec3>, Vec<DVec3>, f64) {
        let mut fb = vec![DVec3::ZERO; beads.len()];
        let mut fnodes = vec![DVec3::ZERO; nodes.len()];
        let e = brute_force(&wca(), beads, nodes, tri, &mut fb, &mut fnodes);
        (fb, fnodes, e)
    }

    #[test]
    fn closest_point_of_each_region() {
        let (a, b, c) = (DVec3::ZERO, DVec3::X, DVec3::Y);
        let cases = [
            (
                DVec3::new(0.25, 0.25, 1.0),
                DVec3::new(0.25, 0.25, 0.0),
                [0.5, 0.25, 0.25],
            ),
            (DVec3::new(-1.0, -1.0, 0.5), a, [1.0, 0.0, 0.0]),
            (DVec3::new(2.0, -0.5, 0.0), b, [0.0, 1.0, 0.0]),
            (DVec3::new(-0.5, 2.0, 0.3), c, [0.0, 0.0, 1.0]),
            (
                DVec3::new(0.5, -1.0, 0.0),
                DVec3::new(0.5, 0.0, 0.0),
                [0.5, 0.5, 0.0],
            ),
            (
                DVec3::new(-1.0, 0.25, 0.0),
                DVec3::new(0.0, 0.25, 0.0),
                [0.75, 0.0, 0.25],
            ),
            (
                DVec3::new(1.0, 1.0, 0.0),
                DVec3::new(0.5, 0.5, 0.0),
                [0.0, 0.5, 0.5],
            ),
        ];
        for (p, q, w) in cases {
            let (qq, ww) = closest_point(p, a, b, c);
            assert!((qq - q).length() < 1e-15, "{p}: {qq} vs {q}");
            for k in 0..3 {
                assert!((ww[k] - w[k]).abs() < 1e-15, "{p}: {ww:?} vs {w:?}");
            }
            assert!((ww[0] * a + ww[1] * b + ww[2] * c - qq).length() < 1e-15);
        }
    }

    #[test]
    fn a_bead_above_a_flat_patch_feels_the_wca_of_its_height() {
        let (nodes, tri) = patch(6, 0.1);
        let w = wca();
        for height in [0.22, 0.25, 0.27] {
            let p = DVec3::new(0.2345, 0.3171, height);
            let (fb, fnodes, e) = forces(&[p], &nodes, &tri);
            assert!((e - w.energy(height * height)).abs() <= 1e-15 * e.abs().max(1.0));
            let f = w.force_over_r(height * height) * height;
            assert!(
                (fb[0] - DVec3::new(0.0, 0.0, f)).length() <= 1e-12 * f,
                "{}",
                fb[0]
            );
            let total: DVec3 = fnodes.iter().sum::<DVec3>() + fb[0];
            assert!(total.length() <= 1e-12 * f);
        }
        // Beyond the cutoff: nothing.
        let (fb, fnodes, e) = forces(&[DVec3::new(0.3, 0.3, 0.29)], &nodes, &tri);
        assert_eq!((fb[0], e), (DVec3::ZERO, 0.0));
        assert!(fnodes.iter().all(|f| *f == DVec3::ZERO));
    }

    #[test]
    fn a_bead_beyond_an_edge_or_a_vertex_gets_its_distance_to_it() {
        let (nodes, tri) = patch(4, 0.1);
        let w = wca();
        // Beyond the edge y = 0 (at x = 0.23), 0.1 out and 0.2 up: d = √0.05.
        let edge = DVec3::new(0.23, -0.1, 0.2);
        // Beyond the corner (0.4, 0.4): d = |(0.1, 0.05, 0.2)|.
        let corner = DVec3::new(0.5, 0.45, 0.2);
        for (p, q) in [
            (edge, DVec3::new(0.23, 0.0, 0.0)),
            (corner, DVec3::new(0.4, 0.4, 0.0)),
        ] {
            let near = brute_force_nearest(p, &nodes, &tri).unwrap();
            assert!((near.d2 - p.distance_squared(q)).abs() < 1e-15);
            let (fb, _, e) = forces(&[p], &nodes, &tri);
            let d2 = p.distance_squared(q);
            assert!((e - w.energy(d2)).abs() < 1e-15);
            assert!((fb[0] - (p - q) * w.force_over_r(d2)).length() < 1e-12 * fb[0].length());
        }
        // A ridge (two faces folded along x = 0.2): a bead right above it is nearest the edge.
        let mut folded = nodes.clone();
        for n in &mut folded {
            n.z = -(n.x - 0.2).abs();
        }
        let p = DVec3::new(0.2, 0.17, 0.24);
        let near = brute_force_nearest(p, &folded, &tri).unwrap();
        assert!((near.d2 - 0.24f64 * 0.24).abs() < 1e-15);
    }

    /// Bead 0, then the nodes: U as a function of every position.
    fn energy_of(pos: &[DVec3], tri: &[[u32; 3]]) -> f64 {
        energy(&wca(), pos[0], &pos[1..], tri)
    }

    fn forces_of(pos: &[DVec3], tri: &[[u32; 3]]) -> Vec<DVec3> {
        let (fb, fnodes, _) = forces(&pos[..1], &pos[1..], tri);
        fb.into_iter().chain(fnodes).collect()
    }

    #[test]
    fn forces_are_minus_the_gradient_on_faces_edges_and_vertices() {
        // A bent 3×3 patch, perturbed; beads near a face interior, beyond an edge, beyond a
        // corner, each away from where the nearest point or triangle switches.
        let (mut nodes, tri) = patch(3, 0.1);
        for (n, d) in nodes.iter_mut().zip(random_points(5, 16, 1.0)) {
            n.z += 0.3 * n.x * n.x + (d.z - 0.5) * 0.01;
        }
        for p in [
            DVec3::new(0.14, 0.17, 0.2),
            DVec3::new(0.13, -0.12, 0.12),
            DVec3::new(-0.1, -0.08, 0.15),
            DVec3::new(0.36, 0.25, -0.2),
        ] {
            let near = brute_force_nearest(p, &nodes, &tri).unwrap();
            assert!(near.d2 < wca().cutoff.powi(2), "{p} out of range");
            let pos: Vec<DVec3> = std::iter::once(p).chain(nodes.iter().copied()).collect();
            assert_gradient(&pos, |x| energy_of(x, &tri), |x| forces_of(x, &tri));
        }
    }

    #[test]
    fn forces_sum_to_zero() {
        let m = crate::force::membrane::perturbed_cylinder(3, 0.3, false);
        let beads: Vec<DVec3> = random_points(9, 300, 1.0)
            .into_iter()
            .map(|d| DVec3::new(d.x * 7.6, 1.6 * d.y - 0.8, 1.6 * d.z - 0.8))
            .collect();
        let (fb, fnodes, _) = forces(&beads, &m.nodes, &m.triangles);
        let total: DVec3 = fb.iter().chain(&fnodes).sum();
        let scale = fb.iter().map(|f| f.length()).fold(0.0, f64::max);
        assert!(scale > 0.0);
        assert!(total.length() <= 1e-12 * scale, "{total}");
    }

    /// The nodes of `nodes` within `cutoff` plus their own longest edge of each bead: the
    /// smallest lists [`FaceContact::add`] takes.
    fn per_node_cross(beads: &[DVec3], nodes: &[DVec3], cutoff: f64, edge: &[f64]) -> CrossList {
        CrossList {
            lists: beads
                .iter()
                .map(|p| {
                    (0..nodes.len() as u32)
                        .filter(|&i| {
                            let r = cutoff + edge[i as usize];
                            nodes[i as usize].distance_squared(*p) <= r * r
                        })
                        .collect()
                })
                .collect(),
        }
    }

    /// On a perturbed mesh, and on one with a node pulled out 3 radii (a spike of edges 30 times
    /// the others): the nearest triangle and the forces from the lists within the cutoff plus
    /// the longest edge of all, and from the lists within the cutoff plus each node's own
    /// longest edge, equal the brute force over every triangle, bead for bead and to the bit.
    #[test]
    fn candidates_from_the_node_lists_equal_the_brute_force() {
        let mut spiked = crate::force::membrane::perturbed_cylinder(4, 0.3, false);
        spiked.nodes[45] *= DVec3::new(1.0, 4.0, 4.0);
        for m in [
            crate::force::membrane::perturbed_cylinder(4, 0.3, false),
            spiked,
        ] {
            let mut contact = FaceContact::new(&m.triangles, m.nodes.len());
            let longest = contact.measure(&m.nodes);
            for (i, &e) in contact.node_edges().iter().enumerate() {
                let want = m
                    .triangles
                    .iter()
                    .filter(|t| t.contains(&(i as u32)))
                    .flat_map(|t| t.map(|j| m.nodes[j as usize].distance(m.nodes[i])))
                    .fold(0.0, f64::max);
                assert_eq!(e, want, "node {i}");
            }
            // Beads near the wall, inside and outside it, in a random order.
            let beads: Vec<DVec3> = random_points(17, 2000, 1.0)
                .into_iter()
                .map(|d| {
                    let (th, rho) = (d.y * std::f64::consts::TAU, 0.6 + 0.8 * d.z);
                    DVec3::new(d.x * 8.0 - 0.2, rho * th.cos(), rho * th.sin())
                })
                .collect();
            let cutoff = wca().cutoff;
            let global = brute_force_cross(&beads, &m.nodes, cutoff + longest);
            let own = per_node_cross(&beads, &m.nodes, cutoff, contact.node_edges());
            println!(
                "longest edge {longest:.3}: {} listed pairs within it, {} within each node's own",
                global.pairs(),
                own.pairs()
            );
            assert!(own.pairs() < global.pairs());
            let (rb, rn, re) = forces(&beads, &m.nodes, &m.triangles);
            for list in [&global, &own] {
                let (mut fb, mut fnodes) = (
                    vec![DVec3::ZERO; beads.len()],
                    vec![DVec3::ZERO; m.nodes.len()],
                );
                let e = contact.add::<true>(&wca(), &beads, &m.nodes, list, &mut fb, &mut fnodes);
                let mut touching = 0;
                for (q, &p) in beads.iter().enumerate() {
                    let want = brute_force_nearest(p, &m.nodes, &m.triangles).unwrap();
                    if want.d2 < cutoff.powi(2) {
                        touching += 1;
                        assert_eq!(
                            contact.nearest(p, &m.nodes, list.of(q), cutoff),
                            Some(want),
                            "bead {q}"
                        );
                    }
                }
                assert!(touching > 200, "{touching}");
                assert_eq!(fb, rb);
                assert_eq!(e, re);
                for (a, b) in fnodes.iter().zip(&rn) {
                    assert!((*a - *b).length() <= 1e-12 * (1.0 + b.length()));
                }
            }
        }
    }

    #[test]
    fn incident_lists_hold_each_triangle_at_its_three_nodes() {
        let m = Mesh::cylinder(&AxonSpec {
            columns: 7,
            nodes_per_column: 6,
            ..AxonSpec::paper()
        });
        let c = FaceContact::new(&m.triangles, m.nodes.len());
        let mut seen = 0;
        for i in 0..m.nodes.len() as u32 {
            for &t in c.incident(i) {
                assert!(m.triangles[t as usize].contains(&i));
                seen += 1;
            }
            assert!(c.incident(i).windows(2).all(|w| w[0] < w[1]));
        }
        assert_eq!(seen, 3 * m.triangles.len());
    }

    /// A bead pushed outwards with a constant force through the widest hole of a 6 × 5 mesh
    /// (holes of 510 nm radius, which the node contact lets it through): the faces hold it inside.
    #[test]
    fn a_coarse_mesh_cannot_be_crossed() {
        let spec = AxonSpec {
            nodes_per_column: 6,
            columns: 5,
            ..AxonSpec::paper()
        };
        let m = Mesh::cylinder(&spec);
        let w = wca();
        let dt = 1e-3;
        let run = |faces: bool, push: f64| {
            let mut contact = FaceContact::new(&m.triangles, m.nodes.len());
            contact.measure(&m.nodes);
            let all: Vec<u32> = (0..m.nodes.len() as u32).collect();
            let list = CrossList { lists: vec![all] };
            // Halfway between columns 1 and 2, at the angle halfway between two nodes of each.
            let x = 0.5 * (m.column_x[1] + m.column_x[2]);
            let th = std::f64::consts::PI / 12.0;
            let dir = DVec3::new(0.0, th.cos(), th.sin());
            let mut p = DVec3::new(x, 0.0, 0.0) + 0.3 * dir;
            let mut max_rho = 0.0f64;
            for _ in 0..20_000 {
                let mut f = [DVec3::ZERO];
                let mut fnodes = vec![DVec3::ZERO; m.nodes.len()];
                if faces {
                    contact.add::<false>(&w, &[p], &m.nodes, &list, &mut f, &mut fnodes);
                } else {
                    crate::force::pair::add_cross::<false, _>(
                        &w,
                        &[p],
                        &m.nodes,
                        &list,
                        &mut f,
                        Some(&mut fnodes),
                    );
                }
                p += dt * (f[0] + push * dir);
                max_rho = max_rho.max((p.y * p.y + p.z * p.z).sqrt());
            }
            max_rho
        };
        for push in [1.0, 10.0] {
            let nodes = run(false, push);
            let faces = run(true, push);
            assert!(
                nodes > 2.0,
                "the node contact held at push {push}: ρ = {nodes}"
            );
            // The faces' inner surface is at least R·cos(π/6)·cos(π/12) from the axis.
            assert!(
                faces < spec.radius * (std::f64::consts::PI / 6.0).cos(),
                "push {push}: ρ = {faces}"
            );
        }
    }
}
