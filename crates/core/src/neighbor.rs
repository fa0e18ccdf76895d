//! Neighbour search: a sweep along x for bead pairs, a uniform cell grid and the regular lattice
//! of a fixed axon for bead–node pairs, and Verlet lists built from them.
//!
//! Lists hold every pair within `cutoff + skin` (the step's bead-pair list without the bonded
//! pairs, [`VerletLists::update_with`]) and are rebuilt when the largest displacement since
//! the last build could have brought an unlisted pair inside `cutoff`. Lists are kept sorted
//! (pairs lexicographically, node lists ascending), so the forces summed over them do not depend on
//! when the last rebuild happened: the contributing pairs, and their order, are the same.
//! Membrane nodes that never move and lie on a column × angle lattice, each column a circle of
//! its own radius (a fixed cylinder, or a pearled or swollen axon; [`Lattice`]), are found by arithmetic instead of through the grid, with the same lists, and
//! each bead's listed nodes are also kept as coordinate chunks for the WCA's SIMD lanes
//! ([`NodeChunk`], lane by node, so that those sums too are independent of the list).
//! [`brute_force_pairs`] and [`brute_force_cross`] are the reference paths used by tests.

use glam::DVec3;
use serde::{Deserialize, Serialize};

/// A uniform grid of cubic-ish cells over a bounding box; points outside are clamped into the
/// border cells (correct, only slower, for points that wander out).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CellGrid {
    origin: DVec3,
    inv_cell: DVec3,
    dims: [usize; 3],
    /// CSR: cell_start[c]..cell_start[c+1] indexes `items`.
    cell_start: Vec<u32>,
    items: Vec<u32>,
}

impl CellGrid {
    /// Bins `points` into cells of side ≥ `cell` (at most `max_cells_per_axis` per axis).
    pub fn new(points: &[DVec3], cell: f64) -> Self {
        let (lo, hi) = bounds(points);
        let span = (hi - lo).max(DVec3::splat(cell));
        let dims = [0, 1, 2].map(|a| ((span[a] / cell).floor() as usize).clamp(1, 512));
        let inv_cell = DVec3::new(
            dims[0] as f64 / span.x,
            dims[1] as f64 / span.y,
            dims[2] as f64 / span.z,
        );
        let mut grid = Self {
            origin: lo,
            inv_cell,
            dims,
            cell_start: Vec::new(),
            items: Vec::new(),
        };
        let n_cells = dims[0] * dims[1] * dims[2];
        let cells: Vec<usize> = points.iter().map(|&p| grid.cell_index(p)).collect();
        let mut counts = vec![0u32; n_cells + 1];
        for &c in &cells {
            counts[c + 1] += 1;
        }
        for c in 0..n_cells {
            counts[c + 1] += counts[c];
        }
        let mut fill = counts.clone();
        let mut items = vec![0u32; points.len()];
        for (i, &c) in cells.iter().enumerate() {
            items[fill[c] as usize] = i as u32;
            fill[c] += 1;
        }
        grid.cell_start = counts;
        grid.items = items;
        grid
    }

    #[inline]
    fn coords(&self, p: DVec3) -> [usize; 3] {
        // `as usize` saturates (negative and NaN give 0) and truncates, which for v ≥ 0 is the
        // floor: no `f64::floor`, a libm call on baseline x86-64, and no `[0, 1, 2].map(..)`,
        // which is not inlined here. Together they made binning the 9,648 membrane nodes cost
        // 17 ns a node.
        let q = (p - self.origin) * self.inv_cell;
        [
            (q.x as usize).min(self.dims[0] - 1),
            (q.y as usize).min(self.dims[1] - 1),
            (q.z as usize).min(self.dims[2] - 1),
        ]
    }

    fn cell_index(&self, p: DVec3) -> usize {
        let [x, y, z] = self.coords(p);
        (x * self.dims[1] + y) * self.dims[2] + z
    }

    /// Calls `f(item)` for every binned point in the cells that intersect the ball of radius
    /// `range` around `p` (a superset of the points within `range`), cell by cell. Works for any
    /// cell size; small cells prune better on thin shells such as the membrane.
    pub fn for_each_within(&self, p: DVec3, range: f64, mut f: impl FnMut(u32)) {
        let lo = self.coords(p - DVec3::splat(range));
        let hi = self.coords(p + DVec3::splat(range));
        let cell = DVec3::ONE / self.inv_cell;
        let r2 = range * range;
        for x in lo[0]..=hi[0] {
            let bx = self.origin.x + x as f64 * cell.x;
            let dx = (bx - p.x).max(p.x - (bx + cell.x)).max(0.0);
            for y in lo[1]..=hi[1] {
                let by = self.origin.y + y as f64 * cell.y;
                let dy = (by - p.y).max(p.y - (by + cell.y)).max(0.0);
                if dx * dx + dy * dy > r2 {
                    continue;
                }
                for z in lo[2]..=hi[2] {
                    let bz = self.origin.z + z as f64 * cell.z;
                    let dz = (bz - p.z).max(p.z - (bz + cell.z)).max(0.0);
                    // Border cells also hold clamped points from outside the box: never prune them.
                    let border = [x, y, z]
                        .iter()
                        .zip(self.dims)
                        .any(|(&c, d)| c == 0 || c + 1 == d);
                    if !border && dx * dx + dy * dy + dz * dz > r2 {
                        continue;
                    }
                    let c = (x * self.dims[1] + y) * self.dims[2] + z;
                    let (s, e) = (self.cell_start[c], self.cell_start[c + 1]);
                    for &item in &self.items[s as usize..e as usize] {
                        f(item);
                    }
                }
            }
        }
    }
}

fn bounds(points: &[DVec3]) -> (DVec3, DVec3) {
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for &p in points {
        if p.is_finite() {
            lo = lo.min(p);
            hi = hi.max(p);
        }
    }
    if !lo.is_finite() {
        return (DVec3::ZERO, DVec3::ONE);
    }
    (lo, hi)
}

/// All pairs i < j within `range`, sorted. A sweep along x: the points in x order, each checked
/// against those after it within `range` in x, then the pairs bucketed by their first index. An
/// axon is long and thin, so the x window is the whole neighbourhood a cell grid would visit,
/// and each pair is checked once instead of from both ends. Points with a NaN x find no pair.
pub fn pairs_within(pos: &[DVec3], range: f64) -> Vec<[u32; 2]> {
    let n = pos.len();
    let r2 = range * range;
    let mut order: Vec<u32> = (0..n as u32).collect();
    order.sort_unstable_by(|&a, &b| pos[a as usize].x.total_cmp(&pos[b as usize].x));
    let xs: Vec<f64> = order.iter().map(|&i| pos[i as usize].x).collect();
    let mut found = Vec::new();
    let mut start = vec![0u32; n + 1];
    for (a, (&ia, &xa)) in order.iter().zip(&xs).enumerate() {
        let pa = pos[ia as usize];
        for (&ib, &xb) in order[a + 1..].iter().zip(&xs[a + 1..]) {
            // A NaN gap (a NaN x) also ends the window.
            let gap = xb - xa;
            if gap > range || gap.is_nan() {
                break;
            }
            // |a − b|² = |b − a|² bit for bit: the test does not depend on the sweep's order.
            if pos[ib as usize].distance_squared(pa) <= r2 {
                let pair = if ia < ib { [ia, ib] } else { [ib, ia] };
                start[pair[0] as usize + 1] += 1;
                found.push(pair);
            }
        }
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut pairs = vec![[0u32; 2]; found.len()];
    let mut fill = start.clone();
    for pair in found {
        let slot = &mut fill[pair[0] as usize];
        pairs[*slot as usize] = pair;
        *slot += 1;
    }
    for i in 0..n {
        pairs[start[i] as usize..start[i + 1] as usize].sort_unstable_by_key(|p| p[1]);
    }
    pairs
}

/// Reference: all pairs i < j within `range`, O(N²).
pub fn brute_force_pairs(pos: &[DVec3], range: f64) -> Vec<[u32; 2]> {
    let r2 = range * range;
    let mut pairs = Vec::new();
    for i in 0..pos.len() {
        for j in i + 1..pos.len() {
            if pos[i].distance_squared(pos[j]) <= r2 {
                pairs.push([i as u32, j as u32]);
            }
        }
    }
    pairs
}

/// For each query point, the sorted indices of `targets` within `range`. One vector per query so
/// that single queries can be refreshed (see [`VerletLists::update`]).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CrossList {
    pub lists: Vec<Vec<u32>>,
}

impl CrossList {
    /// An empty list for each of `n` queries.
    pub fn empty(n: usize) -> Self {
        Self {
            lists: vec![Vec::new(); n],
        }
    }
    pub fn of(&self, q: usize) -> &[u32] {
        &self.lists[q]
    }
    pub fn len(&self) -> usize {
        self.lists.len()
    }
    pub fn is_empty(&self) -> bool {
        self.lists.is_empty()
    }
    /// Total number of listed pairs.
    pub fn pairs(&self) -> usize {
        self.lists.iter().map(Vec::len).sum()
    }
}

/// SIMD width of the bead–node lanes ([`NodeChunk`]): eight f64, one AVX-512 register, two AVX2
/// ones; fixed, so that every instruction set sums the same lanes.
pub const LANES: usize = 8;

/// The lane of node `t` in a bead's [`NodeChunk`]s: a function of the node alone, so that a
/// lane's sum runs over the same contributing nodes in the same order whatever else the list
/// holds (a thicker skin, a brute-force list): the forces do not depend on when lists were
/// rebuilt. The mix spreads a bead's nodes (a few neighbouring angles of a dozen neighbouring
/// columns) over the lanes: chunks per bead of the jammed dense default 1.27× the densest packing.
#[inline]
pub fn lane_of(t: u32) -> usize {
    ((t + 3 * (t >> 4)) % LANES as u32) as usize
}

/// The coordinates of up to [`LANES`] listed nodes of one bead, each in its lane
/// ([`lane_of`]); unused lanes hold [`NodeChunk::PAD`], far from every bead, which no cutoff
/// reaches.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NodeChunk {
    pub x: [f64; LANES],
    pub y: [f64; LANES],
    pub z: [f64; LANES],
}

impl NodeChunk {
    /// Where unused lanes sit (reduced length): 1e6 from anything in an axon.
    pub const PAD: f64 = 1e6;
    const EMPTY: NodeChunk = NodeChunk {
        x: [Self::PAD; LANES],
        y: [Self::PAD; LANES],
        z: [Self::PAD; LANES],
    };

    /// The chunks of the nodes `list` (ascending) of `nodes`: node t goes to lane
    /// [`lane_of`]`(t)` of the first chunk whose lane is free, so each lane holds its nodes in
    /// ascending order.
    pub fn of(list: &[u32], nodes: &[DVec3], out: &mut Vec<NodeChunk>) {
        out.clear();
        let mut fill = [0usize; LANES];
        for &t in list {
            let l = lane_of(t);
            if fill[l] == out.len() {
                out.push(Self::EMPTY);
            }
            let c = &mut out[fill[l]];
            let p = nodes[t as usize];
            (c.x[l], c.y[l], c.z[l]) = (p.x, p.y, p.z);
            fill[l] += 1;
        }
    }
}

/// The regular node lattice of a membrane that does not move: `per_ring` nodes per column, node
/// `c·per_ring + k` at x = `column_x[c]`, angle `theta0[c] + k·dθ` (dθ = 2π/per_ring) and radius
/// `radius[c]`, each within `tol` of that ideal place (the membrane of a fixed axon,
/// `Mesh::cylinder`, whose columns sit on the axon's R(x)).
/// A bead's candidate nodes follow from its (x, ρ, θ) by arithmetic: the columns within range
/// along x, and in each the angles within range on the ring, as one or two runs of indices (two
/// when the run crosses θ = 0), with no grid query and no sort ([`Lattice::query_into`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Lattice {
    per_ring: usize,
    column_x: Vec<f64>,
    theta0: Vec<f64>,
    radius: Vec<f64>,
    /// The smallest and largest column radius.
    radius_range: (f64, f64),
    tol: f64,
}

impl Lattice {
    /// The lattice the nodes lie on, if they do: columns of equal x (the count of leading nodes
    /// sharing node 0's x), at least 3 nodes a ring, x increasing from column to column, each
    /// column on a circle about the axis (its radius that of its first node), and every node
    /// within 1e-9 (relative to the largest radius) of its ideal place. Anything else (a moved
    /// membrane, another mesh) gives `None`, and the cell grid serves.
    pub fn detect(nodes: &[DVec3]) -> Option<Self> {
        let first = *nodes.first()?;
        let per_ring = nodes.iter().take_while(|p| p.x == first.x).count();
        if per_ring < 3 || !nodes.len().is_multiple_of(per_ring) {
            return None;
        }
        let rings = nodes.len() / per_ring;
        let radius: Vec<f64> = nodes
            .chunks_exact(per_ring)
            .map(|ring| (ring[0].y * ring[0].y + ring[0].z * ring[0].z).sqrt())
            .collect();
        if !radius.iter().all(|&r| r > 0.0 && r.is_finite()) {
            return None;
        }
        let lo = radius.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = radius.iter().copied().fold(0.0, f64::max);
        let tol = 1e-9 * hi;
        let dtheta = std::f64::consts::TAU / per_ring as f64;
        let mut column_x = Vec::with_capacity(rings);
        let mut theta0 = Vec::with_capacity(rings);
        for (ring, &r) in nodes.chunks_exact(per_ring).zip(&radius) {
            let (x, t0) = (ring[0].x, ring[0].z.atan2(ring[0].y));
            if column_x.last().is_some_and(|&last| x <= last) || !x.is_finite() {
                return None;
            }
            for (k, p) in ring.iter().enumerate() {
                let th = t0 + k as f64 * dtheta;
                let ideal = DVec3::new(x, r * th.cos(), r * th.sin());
                let off = p.distance(ideal);
                if off.is_nan() || off > tol {
                    return None;
                }
            }
            column_x.push(x);
            theta0.push(t0);
        }
        Some(Self {
            per_ring,
            column_x,
            theta0,
            radius,
            radius_range: (lo, hi),
            tol,
        })
    }

    /// Fills `out` with the sorted indices of `nodes` (the nodes this lattice was detected on)
    /// within `range` of `q`: the list the grid query (`query_into`) gives.
    pub fn query_into(&self, q: DVec3, nodes: &[DVec3], range: f64, out: &mut Vec<u32>) {
        out.clear();
        let r2 = range * range;
        // Every node within `range` of q lies within `reach` of q's ideal place, with room for
        // the rounding of the bounds below.
        let reach = range + 2.0 * self.tol;
        let rho = (q.y * q.y + q.z * q.z).sqrt();
        let (lo, hi) = self.radius_range;
        // `!(a <= b)`: a NaN ρ is out too.
        if !(rho >= lo - reach && rho <= hi + reach && q.x.is_finite()) {
            return;
        }
        let n = self.per_ring as i64;
        let dtheta = std::f64::consts::TAU / self.per_ring as f64;
        let per_dtheta = self.per_ring as f64 / std::f64::consts::TAU;
        let theta = q.z.atan2(q.y);
        let c0 = self.column_x.partition_point(|&x| x < q.x - reach);
        let c1 = self.column_x.partition_point(|&x| x <= q.x + reach);
        for c in c0..c1 {
            let radial = rho - self.radius[c];
            if radial.abs() > reach {
                continue;
            }
            let per_chord = 1.0 / (2.0 * (rho * self.radius[c]).sqrt());
            let dx = q.x - self.column_x[c];
            // |q − node|² = dx² + (ρ − R)² + 4ρR sin²(Δθ/2): within reach iff
            // sin(Δθ/2) ≤ w/(2√(ρR)) with w² = reach² − dx² − (ρ − R)².
            let w2 = reach * reach - dx * dx - radial * radial;
            if w2 < 0.0 {
                continue;
            }
            let y = w2.sqrt() * per_chord;
            let base = (c * self.per_ring) as u32;
            let push = |k: i64, out: &mut Vec<u32>| {
                let t = base + k as u32;
                if nodes[t as usize].distance_squared(q) <= r2 {
                    out.push(t);
                }
            };
            // An upper bound on the half-width 2·asin(y), and a little more for rounding (which
            // also covers the rounding of the products by 1/dθ below): for y ≤ 0.5,
            // asin(y) ≤ y(1 + 0.19 y²) ((asin(y)/y − 1)/y² grows with y, to 0.1888 at 0.5);
            // below 0.9, asin(y) ≤ y/√(1 − y²) (tan ≥ sin).
            let half = if y <= 0.5 {
                2.0 * y * (1.0 + 0.19 * y * y) + 1e-9
            } else if y < 0.9 {
                2.0 * y / (1.0 - y * y).sqrt() + 1e-9
            } else {
                f64::INFINITY
            };
            // Node k is at θ0 + k·dθ: the ks of the window [θ − half, θ + half], one more at
            // the low end (floor, not ceil). A window as wide as the ring takes it all.
            // (`half` is never NaN: y < 0.9 fails for a NaN y.)
            if 2.0 * half >= (n - 1) as f64 * dtheta {
                (0..n).for_each(|k| push(k, out));
                continue;
            }
            let lo = floor_i64((theta - half - self.theta0[c]) * per_dtheta);
            let hi = floor_i64((theta + half - self.theta0[c]) * per_dtheta);
            if hi - lo + 1 >= n {
                (0..n).for_each(|k| push(k, out));
                continue;
            }
            let (lo, hi) = (lo.rem_euclid(n), hi.rem_euclid(n));
            if lo <= hi {
                (lo..=hi).for_each(|k| push(k, out));
            } else {
                // The run crosses θ = 0: its low indices first, ascending.
                (0..=hi).for_each(|k| push(k, out));
                (lo..n).for_each(|k| push(k, out));
            }
        }
    }
}

/// ⌊v⌋ for finite v of moderate size (`f64::floor` is a libm call on baseline x86-64).
#[inline]
fn floor_i64(v: f64) -> i64 {
    let t = v as i64;
    if (t as f64) > v {
        t - 1
    } else {
        t
    }
}

/// Fills `out` with the sorted targets within `range` of `q`.
fn query_into(q: DVec3, grid: &CellGrid, targets: &[DVec3], range: f64, out: &mut Vec<u32>) {
    let r2 = range * range;
    out.clear();
    grid.for_each_within(q, range, |t| {
        if targets[t as usize].distance_squared(q) <= r2 {
            out.push(t);
        }
    });
    out.sort_unstable();
}

/// Cross list through a grid of the targets. `skip(q)` lets the caller prune queries that cannot
/// have neighbours (beads far from the membrane).
pub fn cell_cross(
    queries: &[DVec3],
    grid: &CellGrid,
    targets: &[DVec3],
    range: f64,
    skip: impl Fn(DVec3) -> bool,
) -> CrossList {
    let mut list = CrossList::empty(queries.len());
    for (q, out) in queries.iter().zip(&mut list.lists) {
        if !skip(*q) {
            query_into(*q, grid, targets, range, out);
        }
    }
    list
}

/// Reference cross list, O(N·M).
pub fn brute_force_cross(queries: &[DVec3], targets: &[DVec3], range: f64) -> CrossList {
    let r2 = range * range;
    CrossList {
        lists: queries
            .iter()
            .map(|q| {
                (0..targets.len() as u32)
                    .filter(|&t| targets[t as usize].distance_squared(*q) <= r2)
                    .collect()
            })
            .collect(),
    }
}

/// Verlet lists of a simulation: bead–bead pairs, and per bead the membrane nodes near it.
///
/// The bead–pair list is rebuilt as a whole (it is cheap: a few hundred beads). Node lists are
/// refreshed bead by bead: a bead's list is rebuilt only when that bead, plus the farthest-moved
/// node, has moved more than `node_skin` since its list was built. In a jam most beads barely
/// move, so few lists need work per step.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct VerletLists {
    /// Skin of the bead–bead list.
    pub skin: f64,
    /// Skin of the bead–node lists.
    pub node_skin: f64,
    pub bead_pairs: Vec<[u32; 2]>,
    /// Whether `bead_pairs` leaves out the bonded pairs ([`VerletLists::update_with`]),
    /// so that the steric loop need not test them.
    pub pairs_exclude_bonded: bool,
    pub bead_nodes: CrossList,
    built_beads: Vec<DVec3>,
    /// Position of each bead when its node list was built (NaN: never).
    node_built_at: Vec<DVec3>,
    /// Node count when the node grid was built.
    built_node_count: usize,
    /// Upper bound on how far any node has moved since the node grid was built: the sum of the
    /// bounds passed to [`VerletLists::update`] (by the triangle inequality), so no pass over the
    /// nodes is needed (scanning 9,648 nodes against a copy cost ~35 µs a step, memory bound).
    node_motion: f64,
    /// Grid of the nodes, rebuilt when nodes have moved.
    node_grid: Option<CellGrid>,
    /// The nodes' regular lattice, when they never move and lie on one: it replaces the grid
    /// queries. Derived from the nodes, so not serialized; `lattice_checked` says whether it was
    /// looked for since the nodes were last binned.
    #[serde(skip)]
    lattice: Option<Lattice>,
    #[serde(skip)]
    lattice_checked: bool,
    /// With a lattice (nodes that never move): each bead's listed nodes as [`NodeChunk`]s, kept
    /// with its list, for the WCA lanes. Empty otherwise. Derived, so not serialized.
    #[serde(skip)]
    node_chunks: Vec<Vec<NodeChunk>>,
    rho_min: f64,
    /// Per-node reach ([`VerletLists::update_with`]): how much farther than the uniform
    /// range each node is listed, as passed when the node grid was built (empty: uniform), the
    /// part of it every grid query covers, and the nodes that reach farther (scanned one by one).
    /// Not serialized: a restored state asked for a per-node reach builds its grid and lists
    /// again (the faces contact's forces do not depend on which complete lists it is given).
    #[serde(skip)]
    node_extra: Vec<f64>,
    #[serde(skip)]
    short_extra: f64,
    #[serde(skip)]
    long_nodes: Vec<u32>,
    pub builds: u64,
    pub node_list_builds: u64,
}

impl VerletLists {
    pub fn new(skin: f64, node_skin: f64) -> Self {
        Self {
            skin,
            node_skin,
            ..Self::default()
        }
    }

    /// Each bead's listed nodes as [`NodeChunk`]s, when the lists keep them (nodes on a lattice
    /// that never move); `None` otherwise.
    pub fn node_chunks(&self) -> Option<&[Vec<NodeChunk>]> {
        (self.lattice.is_some() && self.node_chunks.len() == self.bead_nodes.len())
            .then_some(&self.node_chunks[..])
    }

    /// Marks every list stale.
    pub fn invalidate(&mut self) {
        self.built_beads.clear();
        self.node_built_at.clear();
        // Nodes may have been moved outside the integrator: the grid cannot be trusted.
        self.node_grid = None;
        self.lattice_checked = false;
        self.node_chunks.clear();
    }

    /// Beads were removed (`leave[i]`): drop their pairs and node lists and renumber the rest.
    /// The renumbering is monotone, so the pair list stays sorted, and the remaining beads have
    /// not moved, so the lists stay valid.
    pub fn remove_beads(&mut self, leave: &[bool]) {
        if self.built_beads.len() == leave.len() {
            let mut remap = vec![u32::MAX; leave.len()];
            let mut next = 0u32;
            for (i, &l) in leave.iter().enumerate() {
                if !l {
                    remap[i] = next;
                    next += 1;
                }
            }
            self.bead_pairs.retain_mut(|[a, b]| {
                let (na, nb) = (remap[*a as usize], remap[*b as usize]);
                (*a, *b) = (na, nb);
                na != u32::MAX && nb != u32::MAX
            });
            retain_kept(&mut self.built_beads, leave);
        } else {
            self.built_beads.clear();
        }
        if self.node_built_at.len() == leave.len() {
            retain_kept(&mut self.node_built_at, leave);
            retain_kept(&mut self.bead_nodes.lists, leave);
            if self.node_chunks.len() == leave.len() {
                retain_kept(&mut self.node_chunks, leave);
            } else {
                self.node_chunks.clear();
            }
        } else {
            self.node_built_at.clear();
        }
    }

    /// Beads were appended: they get lists at the next update.
    pub fn append_beads(&mut self, n: usize) {
        self.built_beads.clear();
        for _ in 0..n {
            self.node_built_at.push(DVec3::NAN);
            self.bead_nodes.lists.push(Vec::new());
            if !self.node_chunks.is_empty() {
                self.node_chunks.push(Vec::new());
            }
        }
    }

    /// Bonds changed from `old` to `new` (each bead's two bonded neighbours, an index past the
    /// last bead for none, as `Mitochondria::bonded`; fission, fusion): a pair list that leaves out bonded pairs gets the pair of every
    /// broken bond (at its sorted place, whatever its distance: a listed pair beyond the cutoff
    /// adds nothing) and loses the pair of every new bond, so that it holds the pairs a rebuild
    /// would hold, in the same order, plus at most some beyond the cutoff.
    pub fn rebond(&mut self, old: &[[u32; 2]], new: &[[u32; 2]]) {
        if !self.pairs_exclude_bonded || self.built_beads.len() != new.len() {
            return;
        }
        let beads = new.len() as u32;
        for (a, (o, n)) in old.iter().zip(new).enumerate() {
            let a = a as u32;
            for &b in o {
                if b < beads && b > a && !n.contains(&b) {
                    if let Err(at) = self.bead_pairs.binary_search(&[a, b]) {
                        self.bead_pairs.insert(at, [a, b]);
                    }
                }
            }
            for &b in n {
                if b < beads && b > a && !o.contains(&b) {
                    if let Ok(at) = self.bead_pairs.binary_search(&[a, b]) {
                        self.bead_pairs.remove(at);
                    }
                }
            }
        }
    }

    /// Brings both lists up to date (see the type's docs); the bead-pair list is rebuilt when
    /// twice the largest bead displacement exceeds its skin. `node_motion`: `None` if the nodes
    /// never move; `Some(d)` if no node has moved farther than `d` since the previous call (the
    /// integrator's largest node step). Returns whether the pair list or any node list was
    /// rebuilt.
    pub fn update(
        &mut self,
        beads: &[DVec3],
        nodes: &[DVec3],
        node_motion: Option<f64>,
        bead_cutoff: f64,
        node_cutoff: f64,
    ) -> bool {
        self.update_with(
            beads,
            nodes,
            node_motion,
            bead_cutoff,
            node_cutoff,
            None,
            None,
        )
    }

    /// [`VerletLists::update`], with two options:
    /// - `node_extra`: node i is listed for a bead within `node_cutoff` + `node_extra[i]` (plus
    ///   the skin), one value per node, read when the node grid is built (values that grow by at
    ///   most a node skin until then keep every list complete for the values of now). The grid
    ///   query covers the extra of most nodes (twice the median); the few nodes that reach
    ///   farther are tried one by one, so one long reach does not widen every bead's query.
    /// - `bonded`: the pair list is built without the bonded pairs, given each bead's two bonded
    ///   neighbours (as for [`VerletLists::rebond`]); bonds that change later go through
    ///   [`VerletLists::rebond`].
    #[allow(clippy::too_many_arguments)]
    pub fn update_with(
        &mut self,
        beads: &[DVec3],
        nodes: &[DVec3],
        node_motion: Option<f64>,
        bead_cutoff: f64,
        node_cutoff: f64,
        node_extra: Option<&[f64]>,
        bonded: Option<&[[u32; 2]]>,
    ) -> bool {
        let mut rebuilt = false;
        if self.built_beads.len() != beads.len()
            || beads.is_empty()
            || 2.0 * max_displacement2(&self.built_beads, beads).sqrt() > self.skin
        {
            self.bead_pairs = pairs_within(beads, bead_cutoff + self.skin);
            if let Some(bonded) = bonded {
                self.bead_pairs
                    .retain(|&[a, b]| !bonded[a as usize].contains(&b));
            }
            self.pairs_exclude_bonded = bonded.is_some();
            self.built_beads = beads.to_vec();
            self.builds += 1;
            rebuilt = true;
        }
        if self.node_built_at.len() != beads.len() {
            self.node_built_at = vec![DVec3::NAN; beads.len()];
            self.node_chunks.clear();
            self.bead_nodes = CrossList::empty(beads.len());
        }
        let range = node_cutoff + self.node_skin;
        if nodes.is_empty() {
            return rebuilt;
        }
        // Node motion since the grid was built counts against every bead's skin; once it uses
        // up half the skin, rebuild the grid and every list.
        self.node_motion += node_motion.unwrap_or(0.0);
        let mut node_moved = self.node_motion;
        let extra_stale = match node_extra {
            Some(e) => e.len() != nodes.len() || self.node_extra.len() != nodes.len(),
            None => !self.node_extra.is_empty(),
        };
        if self.node_grid.is_none()
            || self.built_node_count != nodes.len()
            || node_moved > 0.5 * self.node_skin
            || extra_stale
        {
            self.set_node_extra(node_extra.filter(|e| e.len() == nodes.len()));
            // Cells of half the range: on a thin shell of nodes small cells keep the candidates
            // close to the ball (CellGrid::for_each_within); smaller ones cost more in cell
            // visits. Callgrind, dense default, 10 s: range/3 → 2.66e9, range/2 → 2.54e9,
            // range/1.5 → 2.50e9, range → 2.50e9 instructions; range/2 was fastest in wall time.
            self.node_grid = Some(CellGrid::new(nodes, (range + self.short_extra) / 2.0));
            self.built_node_count = nodes.len();
            self.rho_min = nodes
                .iter()
                .map(|p| (p.y * p.y + p.z * p.z).sqrt())
                .fold(f64::INFINITY, f64::min);
            self.node_built_at.iter_mut().for_each(|p| *p = DVec3::NAN);
            self.node_motion = 0.0;
            node_moved = 0.0;
            self.lattice_checked = false;
        }
        if !self.lattice_checked {
            self.lattice = node_motion
                .is_none()
                .then(|| Lattice::detect(nodes))
                .flatten();
            self.lattice_checked = true;
            self.node_chunks.clear();
        }
        if self.lattice.is_some() && self.node_chunks.len() != beads.len() {
            // (Re)derive every bead's chunks from its list (after a restore, or a renumbering
            // that could not keep them).
            self.node_chunks = self
                .bead_nodes
                .lists
                .iter()
                .map(|l| {
                    let mut c = Vec::new();
                    NodeChunk::of(l, nodes, &mut c);
                    c
                })
                .collect();
        }
        let grid = self.node_grid.as_ref().expect("grid built above");
        let budget2 = (self.node_skin - node_moved).powi(2);
        let farthest = range + self.node_extra.iter().copied().fold(0.0, f64::max);
        for (q, &p) in beads.iter().enumerate() {
            let built = self.node_built_at[q];
            // NaN (never built) compares false and falls through to a rebuild.
            if built.distance_squared(p) <= budget2 {
                continue;
            }
            let out = &mut self.bead_nodes.lists[q];
            if (p.y * p.y + p.z * p.z).sqrt() < self.rho_min - farthest {
                out.clear();
            } else if !self.node_extra.is_empty() {
                let extra = &self.node_extra;
                let within = |t: u32, d2: f64| {
                    let r = range + extra[t as usize];
                    d2 <= r * r
                };
                let short = range + self.short_extra;
                let short2 = short * short;
                out.clear();
                grid.for_each_within(p, short, |t| {
                    let d2 = nodes[t as usize].distance_squared(p);
                    if d2 <= short2 && within(t, d2) {
                        out.push(t);
                    }
                });
                for &t in &self.long_nodes {
                    let d2 = nodes[t as usize].distance_squared(p);
                    if d2 > short2 && within(t, d2) {
                        out.push(t);
                    }
                }
                out.sort_unstable();
            } else if let Some(lattice) = &self.lattice {
                lattice.query_into(p, nodes, range, out);
            } else {
                query_into(p, grid, nodes, range, out);
            }
            if self.lattice.is_some() {
                NodeChunk::of(out, nodes, &mut self.node_chunks[q]);
            }
            self.node_built_at[q] = p;
            self.node_list_builds += 1;
            rebuilt = true;
        }
        rebuilt
    }
}

impl VerletLists {
    /// Keeps the per-node extra reach (`None`: uniform) and splits it: the grid queries cover
    /// twice the median, the nodes beyond are listed as long.
    fn set_node_extra(&mut self, extra: Option<&[f64]>) {
        self.node_extra.clear();
        self.long_nodes.clear();
        self.short_extra = 0.0;
        let Some(extra) = extra else { return };
        self.node_extra.extend_from_slice(extra);
        if extra.is_empty() {
            return;
        }
        let mut sorted = extra.to_vec();
        let mid = sorted.len() / 2;
        let (_, median, _) = sorted.select_nth_unstable_by(mid, f64::total_cmp);
        // A NaN extra (a node gone to NaN) is long: tried one by one, never listed.
        self.short_extra = (2.0 * *median).max(0.0);
        let short = self.short_extra;
        self.long_nodes = (0..extra.len() as u32)
            .filter(|&i| extra[i as usize] > short || extra[i as usize].is_nan())
            .collect();
    }
}

/// Drops the entries `i` of `v` with `leave[i]` (`v` and `leave` of one length), keeping the
/// order of the rest.
fn retain_kept<T>(v: &mut Vec<T>, leave: &[bool]) {
    let mut kept = leave.iter();
    v.retain(|_| !kept.next().copied().unwrap_or(false));
}

/// The largest squared distance between paired points (NaN distances are ignored, as by
/// `f64::max`). Four running maxima, so that the loop is not one chain of dependent maxima; the
/// maximum does not depend on the order.
fn max_displacement2(a: &[DVec3], b: &[DVec3]) -> f64 {
    let mut m = [0.0f64; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (pa, pb) in ca.zip(cb) {
        for k in 0..4 {
            let d = pa[k].distance_squared(pb[k]);
            m[k] = if d > m[k] { d } else { m[k] };
        }
    }
    for (p, q) in ra.iter().zip(rb) {
        let d = p.distance_squared(*q);
        m[0] = if d > m[0] { d } else { m[0] };
    }
    m.into_iter().fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn cloud(seed: u64, n: usize, size: f64) -> Vec<DVec3> {
        let mut r = crate::rng::Stream::new(seed, crate::rng::Purpose::Injection);
        (0..n)
            .map(|_| DVec3::new(r.uniform(), r.uniform(), r.uniform()) * size)
            .collect()
    }

    proptest! {
        #[test]
        fn pairs_within_equal_brute_force(seed in 0u64..1000, n in 0usize..300, range in 0.05f64..1.5) {
            let pos = cloud(seed, n, 3.0);
            prop_assert_eq!(pairs_within(&pos, range), brute_force_pairs(&pos, range));
        }

        #[test]
        fn cell_cross_equals_brute_force(seed in 0u64..1000, n in 1usize..200, range in 0.05f64..1.0) {
            let q = cloud(seed, n, 3.0);
            let t = cloud(seed + 1, 2 * n, 3.0);
            let grid = CellGrid::new(&t, range);
            prop_assert_eq!(cell_cross(&q, &grid, &t, range, |_| false), brute_force_cross(&q, &t, range));
        }
    }

    /// The paper's cylinder (201 columns of 48, odd columns turned half a step).
    #[test]
    fn pairs_within_skips_points_that_are_not_finite() {
        let mut pos = cloud(3, 40, 1.0);
        pos[5].x = f64::NAN;
        pos[17] = DVec3::new(f64::INFINITY, 0.5, 0.5);
        pos[30].y = f64::NAN;
        let pairs = pairs_within(&pos, 0.4);
        assert!(!pairs.is_empty());
        assert_eq!(pairs, brute_force_pairs(&pos, 0.4));
        assert!(pairs
            .iter()
            .all(|p| ![5, 17, 30].contains(&p[0]) && ![5, 17, 30].contains(&p[1])));
    }

    /// Per-node reach: the lists of moving nodes with an extra reach per node (most under 0.1,
    /// a few of 2 and 4) hold exactly the nodes within the cutoff plus the node's extra plus
    /// the skin when built, and every node within the cutoff plus its extra as nodes and beads
    /// move (through grid builds and bead-by-bead refreshes); the same once the extra is
    /// dropped (the uniform range).
    #[test]
    fn lists_with_a_reach_per_node_equal_the_brute_force() {
        let mut nodes = paper_nodes();
        let extra: Vec<f64> = cloud(8, nodes.len(), 1.0)
            .iter()
            .enumerate()
            .map(|(i, d)| match i % 1000 {
                7 => 2.0,
                500 => 4.0,
                _ => 0.1 * d.x,
            })
            .collect();
        let mut beads = beads_around(4, 300, 7.6);
        let mut lists = VerletLists::new(0.1, 0.05);
        let cutoff = 0.3;
        let mut r = crate::rng::Stream::new(9, crate::rng::Purpose::Injection);
        for round in 0..6 {
            let motion = if round == 0 { 0.0 } else { 0.01 };
            for n in &mut nodes {
                n.y *= 1.0 + motion * (r.uniform() - 0.5);
            }
            for b in &mut beads {
                b.x += 0.03 * (r.uniform() - 0.5);
            }
            let with = round < 4;
            lists.update_with(
                &beads,
                &nodes,
                Some(motion),
                0.5,
                cutoff,
                with.then_some(&extra[..]),
                None,
            );
            // Fresh lists hold the nodes within the reach plus the skin; lists kept since, at
            // least those within the reach.
            let skin = if round == 0 { 0.05 } else { 0.0 };
            for (q, b) in beads.iter().enumerate() {
                let near = |i: &u32| {
                    let reach = cutoff + if with { extra[*i as usize] } else { 0.0 } + skin;
                    nodes[*i as usize].distance_squared(*b) <= reach * reach
                };
                let want: Vec<u32> = (0..nodes.len() as u32).filter(near).collect();
                let listed = lists.bead_nodes.of(q);
                if round == 0 {
                    assert_eq!(listed, &want[..], "bead {q}");
                }
                let got: Vec<u32> = listed.iter().copied().filter(near).collect();
                assert_eq!(got, want, "round {round}, bead {q}");
            }
        }
        assert!(lists
            .bead_nodes
            .lists
            .iter()
            .any(|l| l.contains(&7) || l.contains(&500)));
    }

    fn paper_nodes() -> Vec<DVec3> {
        crate::mesh::Mesh::cylinder(&crate::model::Model::paper().axon).nodes
    }

    /// Beads at random (x, ρ, θ) around the membrane, beyond both ends, and on the seam θ = 0 /
    /// ±π and on node angles exactly.
    fn beads_around(seed: u64, n: usize, length: f64) -> Vec<DVec3> {
        let mut r = crate::rng::Stream::new(seed, crate::rng::Purpose::Injection);
        let dtheta = std::f64::consts::TAU / 48.0;
        let special = [
            0.0,
            1e-15,
            -1e-15,
            std::f64::consts::PI,
            -std::f64::consts::PI,
            dtheta,
        ];
        (0..n)
            .map(|i| {
                let x = -0.6 + (length + 1.2) * r.uniform();
                let rho = 0.4 + 0.75 * r.uniform();
                let theta = match i % 4 {
                    0 => special[(r.uniform() * special.len() as f64) as usize % special.len()],
                    1 => (r.uniform() * 96.0).floor() * 0.5 * dtheta,
                    _ => std::f64::consts::TAU * (r.uniform() - 0.5),
                };
                DVec3::new(x, rho * theta.cos(), rho * theta.sin())
            })
            .collect()
    }

    /// A fixed pearled or swollen axon (`axon.shape`), its columns on the circles of R(x).
    fn shaped_nodes(pearled: bool) -> Vec<DVec3> {
        use crate::model::{AxonShape, AxonSpec};
        let shape = if pearled {
            AxonShape::Pearled {
                amplitude: 0.3,
                wavelength: 3.8,
            }
        } else {
            AxonShape::Swelling {
                height: 0.5,
                width: 0.6,
                position: 3.8,
            }
        };
        let spec = AxonSpec {
            shape,
            ..AxonSpec::paper()
        };
        crate::mesh::Mesh::cylinder_nodes(&spec).nodes
    }

    /// The nodes of the paper's cylinder, of a pearled and of a swollen fixed axon.
    fn lattice_meshes() -> [Vec<DVec3>; 3] {
        [paper_nodes(), shaped_nodes(true), shaped_nodes(false)]
    }

    proptest! {
        /// The lattice finds exactly the nodes within range that a scan of every node finds,
        /// for beads anywhere around the axon, near its ends and on the seam: on the cylinder,
        /// and with one radius per column on a pearled and a swollen axon (beads in the pearls,
        /// the necks and outside).
        #[test]
        fn lattice_query_equals_brute_force(seed in 0u64..1000, range in 0.02f64..1.3) {
            for nodes in lattice_meshes() {
                let lattice = Lattice::detect(&nodes).expect("a fixed axon is a lattice");
                let beads = beads_around(seed, 40, 7.6);
                let mut out = Vec::new();
                let brute = brute_force_cross(&beads, &nodes, range);
                for (q, b) in beads.iter().enumerate() {
                    lattice.query_into(*b, &nodes, range, &mut out);
                    prop_assert_eq!(&out, &brute.lists[q], "bead {} at {:?}", q, b);
                }
            }
        }
    }

    /// The lists of a fixed axon (cylinder, pearled, swollen) come from the lattice and equal
    /// the grid's and the brute-force scan's, necks and bulges included.
    #[test]
    fn fixed_axon_lists_use_the_lattice_and_match_the_grid() {
        for nodes in lattice_meshes() {
            let beads = beads_around(11, 400, 7.6);
            let mut fixed = VerletLists::new(0.1, 0.02);
            fixed.update(&beads, &nodes, None, 0.5, 0.28);
            assert!(fixed.lattice.is_some());
            // Nodes that may move: the grid.
            let mut moving = VerletLists::new(0.1, 0.02);
            moving.update(&beads, &nodes, Some(0.0), 0.5, 0.28);
            assert!(moving.lattice.is_none());
            assert_eq!(fixed.bead_nodes, moving.bead_nodes);
            assert_eq!(fixed.bead_nodes, brute_force_cross(&beads, &nodes, 0.30));
            assert!(fixed.bead_nodes.pairs() > 1000);
        }
    }

    /// Chains along a line, their bonded neighbours (`u32::MAX` for none) as
    /// `Mitochondria::bonded` gives them.
    fn chain_bonds(chains: &[Vec<u32>], n: usize) -> Vec<[u32; 2]> {
        let mut bonded = vec![[u32::MAX; 2]; n];
        for c in chains {
            for w in c.windows(2) {
                bonded[w[0] as usize][1] = w[1];
                bonded[w[1] as usize][0] = w[0];
            }
        }
        bonded
    }

    proptest! {
        /// A pair list without bonded pairs, patched after bonds break and form, holds the
        /// pairs within range that a fresh build holds, in its order (sorted); the rest of it
        /// lies beyond the range; with bonds, the build drops exactly the bonded pairs.
        #[test]
        fn rebond_gives_the_pairs_of_a_fresh_build(seed in 0u64..500) {
            let pos = cloud(seed, 60, 2.0);
            let n = pos.len() as u32;
            let old: Vec<Vec<u32>> = (0..n).collect::<Vec<_>>().chunks(5).map(|c| c.to_vec()).collect();
            // Every chain split in two, and the pieces joined into other chains.
            let mut new: Vec<Vec<u32>> = Vec::new();
            for c in &old {
                new.push(c[..2].to_vec());
                new.push(c[2..].to_vec());
            }
            let (a, b) = (new.remove(0), new.remove(0));
            new[0].extend(a.iter().rev());
            new[1].extend(b);
            let (old_b, new_b) = (chain_bonds(&old, pos.len()), chain_bonds(&new, pos.len()));
            let nodes: Vec<DVec3> = Vec::new();
            let mut lists = VerletLists::new(0.1, 0.02);
            lists.update_with(&pos, &nodes, None, 0.5, 0.28, None, Some(&old_b));
            let all = pairs_within(&pos, 0.6);
            let kept: Vec<[u32; 2]> = all
                .iter()
                .copied()
                .filter(|&[i, j]| !old_b[i as usize].contains(&j))
                .collect();
            prop_assert_eq!(&lists.bead_pairs, &kept);
            prop_assert!(lists.pairs_exclude_bonded);
            lists.rebond(&old_b, &new_b);
            let mut fresh = VerletLists::new(0.1, 0.02);
            fresh.update_with(&pos, &nodes, None, 0.5, 0.28, None, Some(&new_b));
            let within = |p: &[[u32; 2]]| -> Vec<[u32; 2]> {
                p.iter()
                    .copied()
                    .filter(|&[i, j]| pos[i as usize].distance_squared(pos[j as usize]) <= 0.36)
                    .collect()
            };
            prop_assert_eq!(within(&lists.bead_pairs), fresh.bead_pairs.clone());
            prop_assert!(lists.bead_pairs.windows(2).all(|w| w[0] < w[1]));
            prop_assert!(lists.bead_pairs.iter().all(|&[i, j]| !new_b[i as usize].contains(&j)));
        }
    }

    /// A node off its lattice place, a cloud, a single ring of two: no lattice.
    #[test]
    fn irregular_nodes_have_no_lattice() {
        let mut nodes = paper_nodes();
        nodes[5000].y += 1e-6;
        assert!(Lattice::detect(&nodes).is_none());
        assert!(Lattice::detect(&cloud(1, 300, 1.0)).is_none());
        assert!(Lattice::detect(&[DVec3::Y, -DVec3::Y]).is_none());
        assert!(Lattice::detect(&[]).is_none());
    }

    /// Points far outside the grid's box are clamped into border cells and still found.
    #[test]
    fn queries_outside_the_grid_are_still_correct() {
        let t = cloud(3, 100, 1.0);
        let grid = CellGrid::new(&t, 0.3);
        let q = vec![DVec3::new(-0.2, 0.5, 0.5), DVec3::new(1.1, 1.1, 1.1)];
        assert_eq!(
            cell_cross(&q, &grid, &t, 0.3, |_| false),
            brute_force_cross(&q, &t, 0.3)
        );
    }
}
