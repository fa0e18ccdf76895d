//! The loops over lanes of the column path ([`super::columns`]): the lane kernels (hinge,
//! triangle, bond), the gather passes, the window fill and the lane doubling. Lanes come in groups
//! of [`LANES`] = 8 (one AVX-512 register of f64).
//!
//! Bits: the kernels spell out, component by component, the glam expressions of the scalar
//! functions they copy ([`bending::hinge_forces_energy`], [`area::triangle_area_gradient`],
//! [`bond_force_energy`](super::bonds::bond_force_energy); dot = (x·x + y·y) + z·z,
//! cross = (a_y b_z − b_y a_z, …), vector times scalar per component), so that each lane is the
//! same bits as the scalar function (tested lane by lane, degenerate elements included).
//!
//! Vectorisation: nothing but the shape of this code makes LLVM vectorise it, and a scalarised
//! kernel still gives the right bits, only slower (two scalar hinge kernels make the evaluation
//! 2.7 times slower). `scripts/check-vectorised` checks the compiled AVX2 and AVX-512 code (CI
//! runs it); run it after touching this file or `ColumnEvaluator::rings`. Rules the code keeps
//! to, most of them learnt from a change that scalarised it:
//! - A kernel reads its inputs as lane groups (`x[i][g]`, through [`lane_groups`]), computes one
//!   group into local arrays and stores it with [`store_group`], so that LLVM has no aliasing
//!   between a dozen input and output slices to disprove.
//! - Coordinate differences are spelled out (`jx[g][h] - ix[g][h]`), not computed by a helper
//!   indexing the inputs; lane groups are not read through `[..].map`; the kernels' input array is
//!   built with `std::array::from_fn`, not a loop.
//! - Degenerate elements are handled by selects, not branches: they compute NaNs that a final
//!   `if degenerate { 0.0 } else { v }` discards, as the scalar functions do.
//! - The bond kernel is three loops over the group (lengths, scales, forces), not one.
//! - No closure in `ColumnEvaluator::rings` (doubling the lanes after the kernels, filling a
//!   window row): functions or methods instead.
//! - The gather adds by value (`*a = from_fn(|h| a[h] + b[h])`) after checking all bounds
//!   ([`pass_sources`]); an in-place `+=` on an array, or bounds checks between the adds, keep
//!   the accumulators in memory, one scalar add at a time.
//! - Copies of a run-time length are memmove calls: copy whole lane groups or fixed-size passes.

use super::bending;
#[cfg(doc)]
use crate::force::area;
use glam::DVec3;

/// Lane arrays are padded to a multiple of this (one AVX-512 register of f64). The energy
/// reduction of `ColumnEvaluator::rings` is written for 8.
pub(super) const LANES: usize = 8;
/// One group of lanes.
pub(super) type Lane = [f64; LANES];
/// Lane groups one gather pass sums at once: 2 groups × 3 coordinates = 6 independent chains of
/// adds, enough to hide the add latency, few enough to stay in registers with AVX2.
pub(super) const GATHER_GROUPS: usize = 2;

/// Writes node ring `ring` (n nodes) into the window row at `at` of each coordinate: its lanes
/// three times (lanes 0..n, n..2n, 2n..2n + n_pad), so that every rotation is one contiguous
/// slice. Every coordinate goes to its three places in one loop (extending the rows and copying
/// within them would take two memmove calls per ring and coordinate).
#[inline(always)]
pub(super) fn fill_window_row(window: &mut [Vec<f64>; 3], at: usize, ring: &[DVec3], n_pad: usize) {
    let n = ring.len();
    for (d, w) in window.iter_mut().enumerate() {
        let row = &mut w[at..at + 2 * n + n_pad];
        let (first, rest) = row.split_at_mut(n);
        let (second, third) = rest.split_at_mut(n);
        for (((a, b), c), p) in first
            .iter_mut()
            .zip(&mut *second)
            .zip(&mut *third)
            .zip(ring)
        {
            let v = p[d];
            (*a, *b, *c) = (v, v, v);
        }
        // Padded lanes (none on the paper mesh, whose n = 48 is whole groups).
        third[n..n_pad].copy_from_slice(&first[..n_pad - n]);
    }
}

/// `block[n + i] = block[i]` for i < block.len() − n, one lane group at a time (a copy of a
/// run-time length is a call to memmove, and this runs for every shifted output of every ring).
/// Where the two ranges overlap (n < n_pad) the lanes written are the values already there:
/// padded lane n + i holds element i mod n too.
#[inline(always)]
pub(super) fn double_lanes(block: &mut [f64], n: usize) {
    let len = block.len() - n;
    for g in 0..len / LANES {
        let v: Lane = block[g * LANES..][..LANES].try_into().expect("lane group");
        block[n + g * LANES..][..LANES].copy_from_slice(&v);
    }
    for i in len / LANES * LANES..len {
        block[n + i] = block[i];
    }
}

/// Lanes one gather pass sums.
pub(super) const PASS: usize = GATHER_GROUPS * LANES;

/// The PASS lanes at `s` of each coordinate. All bounds are checked before any add, which is
/// what lets LLVM keep the accumulators in vector registers (checked between the adds, it keeps
/// them in memory, one scalar add at a time, for the panic path's sake).
#[inline(always)]
fn pass_sources<'r>(ring: [&'r [f64]; 3], s: usize) -> [&'r [f64; PASS]; 3] {
    let [x, y, z] = ring;
    let get = |r: &'r [f64]| -> &'r [f64; PASS] { r[s..s + PASS].try_into().expect("gather pass") };
    [get(x), get(y), get(z)]
}

/// One gather pass's accumulators: lane group g of coordinate d is `acc[d·GATHER_GROUPS + g]`.
pub(super) type PassSums = [Lane; 3 * GATHER_GROUPS];

/// `acc += ring[.][s ..]` for one gather pass. Each group is a value (`a + b` lane by lane, a
/// new array) rather than an in-place `+=` on an array the caller later slices: that shape keeps
/// the accumulators in vector registers across the loop over sources; the in-place one is
/// scalarised, with every lane stored to the stack after every add.
#[inline(always)]
pub(super) fn add_pass(acc: &mut PassSums, ring: [&[f64]; 3], s: usize) {
    let src = pass_sources(ring, s);
    for (i, a) in acc.iter_mut().enumerate() {
        let b = lane_group(src[i / GATHER_GROUPS], i % GATHER_GROUPS);
        *a = std::array::from_fn(|h| a[h] + b[h]);
    }
}

/// `acc −= ring[.][s ..]` (see [`add_pass`]).
#[inline(always)]
pub(super) fn sub_pass(acc: &mut PassSums, ring: [&[f64]; 3], s: usize) {
    let src = pass_sources(ring, s);
    for (i, a) in acc.iter_mut().enumerate() {
        let b = lane_group(src[i / GATHER_GROUPS], i % GATHER_GROUPS);
        *a = std::array::from_fn(|h| a[h] - b[h]);
    }
}

/// Lane group g of a pass's lanes.
#[inline(always)]
fn lane_group(pass: &[f64; PASS], g: usize) -> &Lane {
    pass[g * LANES..(g + 1) * LANES]
        .try_into()
        .expect("lane group")
}

/// `v` as groups of LANES lanes (its length is a multiple of LANES). The kernels read inputs
/// through these and compute into local arrays, which LLVM vectorises without alias checks
/// between a dozen input and output slices.
#[inline(always)]
pub(super) fn lane_groups(v: &[f64]) -> &[Lane] {
    v.as_chunks::<LANES>().0
}

/// Writes lane group g of a kernel's K outputs and of its energies.
#[inline(always)]
fn store_group<const K: usize>(
    outs: &mut [&mut [f64]; K],
    o: &[Lane; K],
    e: &mut [f64],
    en: &Lane,
    g: usize,
) {
    let lanes = g * LANES..(g + 1) * LANES;
    for (dst, src) in outs.iter_mut().zip(o) {
        dst[lanes.clone()].copy_from_slice(src);
    }
    e[lanes].copy_from_slice(en);
}

/// Lane k of `e` into partial sum k mod LANES.
#[inline(always)]
pub(super) fn add_partial(acc: &mut Lane, e: &[f64]) {
    let (whole, rest) = e.as_chunks::<LANES>();
    for g in whole {
        for (a, x) in acc.iter_mut().zip(g) {
            *a += x;
        }
    }
    for (a, x) in acc.iter_mut().zip(rest) {
        *a += x;
    }
}

/// The spectrin bond on a hinge's edge, for [`hinge_lanes`] with `BOND`: its constant, rest
/// lengths, force on node i (the hinge's i; j gets the negative) and energies.
pub(super) struct EdgeBond<'a> {
    pub k: f64,
    pub rest: &'a [f64],
    pub outs: [&'a mut [f64]; 3],
    pub e: &'a mut [f64],
}

impl EdgeBond<'_> {
    /// For a hinge kernel without its bond (never read).
    pub(super) fn none() -> Self {
        EdgeBond {
            k: 0.0,
            rest: &[],
            outs: [&mut [], &mut [], &mut []],
            e: &mut [],
        }
    }
}

/// [`bending::hinge_forces_energy`] in lanes: `x[q·3 + d]` is coordinate d of slot q
/// (i, j, k, l); writes the force on slot q to `out[(q·3 + d)·len + h]` and the energy to `e[h]`.
#[inline(always)]
pub(super) fn hinge_lanes<const ENERGY: bool, const BOND: bool>(
    k_b: f64,
    p: [&[f64]; 3],
    x: &[&[Lane]; 12],
    mut outs: [&mut [f64]; 12],
    e: &mut [f64],
    bond: EdgeBond<'_>,
) {
    let len = e.len();
    let (w, cp0, sp0) = (lane_groups(p[0]), lane_groups(p[1]), lane_groups(p[2]));
    let [ix, iy, iz, jx, jy, jz, kx, ky, kz, lx, ly, lz] = *x;
    let EdgeBond {
        k: k_s,
        rest,
        outs: mut bond_outs,
        e: bond_e,
    } = bond;
    let rest = lane_groups(rest);
    // Initialised once, overwritten by every group (zeroed per group, they cost a memset call
    // each).
    let mut o = [[0.0; LANES]; 12];
    let mut en = [0.0; LANES];
    let mut bo = [[0.0; LANES]; 3];
    let mut ben = [0.0; LANES];
    for g in 0..len / LANES {
        let [fix, fiy, fiz, fjx, fjy, fjz, fkx, fky, fkz, flx, fly, flz] = &mut o;
        let [bfx, bfy, bfz] = &mut bo;
        for h in 0..LANES {
            let c = k_b * w[g][h];
            // e = rj − ri, n1 = e × (rk − ri), n2 = (ri − rj) × (rl − rj)
            let (ex, ey, ez) = (
                jx[g][h] - ix[g][h],
                jy[g][h] - iy[g][h],
                jz[g][h] - iz[g][h],
            );
            let (ax, ay, az) = (
                kx[g][h] - ix[g][h],
                ky[g][h] - iy[g][h],
                kz[g][h] - iz[g][h],
            );
            let (n1x, n1y, n1z) = (ey * az - ay * ez, ez * ax - az * ex, ex * ay - ax * ey);
            let (bx, by, bz) = (
                ix[g][h] - jx[g][h],
                iy[g][h] - jy[g][h],
                iz[g][h] - jz[g][h],
            );
            let (dx, dy, dz) = (
                lx[g][h] - jx[g][h],
                ly[g][h] - jy[g][h],
                lz[g][h] - jz[g][h],
            );
            let (n2x, n2y, n2z) = (by * dz - dy * bz, bz * dx - dz * bx, bx * dy - dx * by);
            let e2 = ex * ex + ey * ey + ez * ez;
            let n1sq = n1x * n1x + n1y * n1y + n1z * n1z;
            let n2sq = n2x * n2x + n2y * n2y + n2z * n2z;
            let pp = n1sq * n2sq;
            let degenerate = e2 == 0.0 || pp == 0.0;
            let elen = e2.sqrt();
            let n1n2 = pp.sqrt();
            let r = 1.0 / (elen * n1n2);
            let inv_n1n2 = r * elen;
            let inv_elen = r * n1n2;
            let inv_e2 = inv_elen * inv_elen;
            let inv_p = inv_n1n2 * inv_n1n2;
            let (cx, cy, cz) = (
                n1y * n2z - n2y * n1z,
                n1z * n2x - n2z * n1x,
                n1x * n2y - n2x * n1y,
            );
            let s = (cx * ex + cy * ey + cz * ez) * r;
            let co = (n1x * n2x + n1y * n2y + n1z * n2z) * inv_n1n2;
            let ck = elen * n2sq * inv_p;
            let cl = elen * n1sq * inv_p;
            let ak = (ax * ex + ay * ey + az * ez) * inv_e2;
            let (gx, gy, gz) = (
                lx[g][h] - ix[g][h],
                ly[g][h] - iy[g][h],
                lz[g][h] - iz[g][h],
            );
            let al = (gx * ex + gy * ey + gz * ez) * inv_e2;
            let sin_d = s * cp0[g][h] - co * sp0[g][h];
            let cos_d = co * cp0[g][h] + s * sp0[g][h];
            let a = c * sin_d;
            let (ack, acl) = (a * ck, a * cl);
            let (kfx, kfy, kfz) = (n1x * ack, n1y * ack, n1z * ack);
            let (lfx, lfy, lfz) = (n2x * acl, n2y * acl, n2z * acl);
            let (jfx, jfy, jfz) = (
                -(kfx * ak + lfx * al),
                -(kfy * ak + lfy * al),
                -(kfz * ak + lfz * al),
            );
            let (ifx, ify, ifz) = (-(kfx + lfx + jfx), -(kfy + lfy + jfy), -(kfz + lfz + jfz));
            let keep = |v: f64| if degenerate { 0.0 } else { v };
            (fix[h], fiy[h], fiz[h]) = (keep(ifx), keep(ify), keep(ifz));
            (fjx[h], fjy[h], fjz[h]) = (keep(jfx), keep(jfy), keep(jfz));
            (fkx[h], fky[h], fkz[h]) = (keep(kfx), keep(kfy), keep(kfz));
            (flx[h], fly[h], flz[h]) = (keep(lfx), keep(lfy), keep(lfz));
            if ENERGY {
                en[h] = keep(c * bending::one_minus_cos(sin_d, cos_d));
            }
            if BOND {
                // `bond_force_energy` on (i, j): r = ri − rj = b, |r| = √e2 = elen (the same
                // bits: (ri − rj)² = (rj − ri)² exactly), so only its division is left.
                let d = elen - rest[g][h];
                let sb = -k_s * d / elen;
                let keep_b = |v: f64| if elen == 0.0 { 0.0 } else { v };
                (bfx[h], bfy[h], bfz[h]) = (keep_b(bx * sb), keep_b(by * sb), keep_b(bz * sb));
                if ENERGY {
                    ben[h] = 0.5 * k_s * d * d;
                }
            }
        }
        store_group(&mut outs, &o, e, &en, g);
        if BOND {
            store_group(&mut bond_outs, &bo, bond_e, &ben, g);
        }
    }
}

/// [`crate::force::area::triangle_area_gradient`] in lanes: gradients on slots 0–2 and the areas.
#[inline(always)]
pub(super) fn triangle_lanes(x: &[&[Lane]; 12], mut outs: [&mut [f64]; 9], e: &mut [f64]) {
    let len = e.len();
    let [ix, iy, iz, jx, jy, jz, kx, ky, kz, ..] = *x;
    // Initialised once, overwritten by every group (zeroed per group, they cost a memset call
    // each).
    let mut o = [[0.0; LANES]; 9];
    let mut en = [0.0; LANES];
    for g in 0..len / LANES {
        let [gix, giy, giz, gjx, gjy, gjz, gkx, gky, gkz] = &mut o;
        for h in 0..LANES {
            // n = (rj − ri) × (rk − ri)
            let (ax, ay, az) = (
                jx[g][h] - ix[g][h],
                jy[g][h] - iy[g][h],
                jz[g][h] - iz[g][h],
            );
            let (bx, by, bz) = (
                kx[g][h] - ix[g][h],
                ky[g][h] - iy[g][h],
                kz[g][h] - iz[g][h],
            );
            let (nx, ny, nz) = (ay * bz - by * az, az * bx - bz * ax, ax * by - bx * ay);
            let l = (nx * nx + ny * ny + nz * nz).sqrt();
            let f = 0.5 / l;
            let (hx, hy, hz) = (nx * f, ny * f, nz * f);
            // gi = ½n̂ × (rk − rj), gj = ½n̂ × (ri − rk), gk = −(gi + gj)
            let (ux, uy, uz) = (
                kx[g][h] - jx[g][h],
                ky[g][h] - jy[g][h],
                kz[g][h] - jz[g][h],
            );
            let (ix_, iy_, iz_) = (hy * uz - uy * hz, hz * ux - uz * hx, hx * uy - ux * hy);
            let (vx, vy, vz) = (
                ix[g][h] - kx[g][h],
                iy[g][h] - ky[g][h],
                iz[g][h] - kz[g][h],
            );
            let (jx_, jy_, jz_) = (hy * vz - vy * hz, hz * vx - vz * hx, hx * vy - vx * hy);
            let degenerate = l == 0.0;
            let keep = |v: f64| if degenerate { 0.0 } else { v };
            (gix[h], giy[h], giz[h]) = (keep(ix_), keep(iy_), keep(iz_));
            (gjx[h], gjy[h], gjz[h]) = (keep(jx_), keep(jy_), keep(jz_));
            (gkx[h], gky[h], gkz[h]) = (keep(-(ix_ + jx_)), keep(-(iy_ + jy_)), keep(-(iz_ + jz_)));
            en[h] = keep(0.5 * l);
        }
        store_group(&mut outs, &o, e, &en, g);
    }
}

/// [`bond_force_energy`](super::bonds::bond_force_energy) in lanes: the force on node 0 and the energy.
#[inline(always)]
pub(super) fn bond_lanes<const ENERGY: bool>(
    k: f64,
    rest: &[f64],
    x: &[&[Lane]; 12],
    mut outs: [&mut [f64]; 3],
    e: &mut [f64],
) {
    let len = e.len();
    let rest = lane_groups(rest);
    let [ix, iy, iz, jx, jy, jz, ..] = *x;
    // Initialised once, overwritten by every group (zeroed per group, they cost a memset call
    // each).
    let mut o = [[0.0; LANES]; 3];
    let mut en = [0.0; LANES];
    let mut rr = [0.0; LANES];
    let mut s = [0.0; LANES];
    for g in 0..len / LANES {
        let [fx, fy, fz] = &mut o;
        for h in 0..LANES {
            let (rx, ry, rz) = (
                ix[g][h] - jx[g][h],
                iy[g][h] - jy[g][h],
                iz[g][h] - jz[g][h],
            );
            rr[h] = (rx * rx + ry * ry + rz * rz).sqrt();
        }
        for h in 0..LANES {
            let d = rr[h] - rest[g][h];
            s[h] = -k * d / rr[h];
            if ENERGY {
                en[h] = 0.5 * k * d * d;
            }
        }
        for h in 0..LANES {
            let (rx, ry, rz) = (
                ix[g][h] - jx[g][h],
                iy[g][h] - jy[g][h],
                iz[g][h] - jz[g][h],
            );
            let keep = |v: f64| if rr[h] == 0.0 { 0.0 } else { v };
            (fx[h], fy[h], fz[h]) = (keep(rx * s[h]), keep(ry * s[h]), keep(rz * s[h]));
        }
        store_group(&mut outs, &o, e, &en, g);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::force::area;
    use crate::force::membrane::bonds::bond_force_energy;
    use crate::force::testing::random_points;

    /// The first K arrays of `len` lanes of `out`.
    fn arrays<const K: usize>(out: &mut [f64], len: usize) -> [&mut [f64]; K] {
        let mut chunks = out.chunks_mut(len);
        std::array::from_fn(|_| chunks.next().unwrap())
    }

    /// Bits of the lane kernels against the scalar functions, including degenerate elements
    /// (coincident nodes) in some lanes.
    #[test]
    fn lane_kernels_are_the_scalar_functions_bit_for_bit() {
        let len = 24;
        let pts = random_points(7, 4 * len, 2.0);
        let mut coords: Vec<Vec<f64>> = (0..12)
            .map(|i| {
                (0..len)
                    .map(|h| pts[(i / 3) * len + h].to_array()[i % 3])
                    .collect()
            })
            .collect();
        // Lane 3: i = j (zero-length edge); lane 5: k on the edge (flat wing).
        for d in 0..3 {
            coords[3 + d][3] = coords[d][3];
            coords[6 + d][5] = 0.5 * (coords[d][5] + coords[3 + d][5]);
        }
        let x: [&[Lane]; 12] = std::array::from_fn(|i| lane_groups(&coords[i]));
        let c = |i: usize, h: usize| coords[i][h];
        let node = |q: usize, h: usize| DVec3::new(c(q * 3, h), c(q * 3 + 1, h), c(q * 3 + 2, h));
        let w: Vec<f64> = (0..len).map(|h| 0.5 + h as f64 * 0.1).collect();
        let phi0: Vec<f64> = (0..len).map(|h| 0.3 - h as f64 * 0.05).collect();
        let (cp, sp): (Vec<f64>, Vec<f64>) = phi0.iter().map(|p| (p.cos(), p.sin())).unzip();
        let mut out = vec![f64::NAN; 12 * len];
        let mut e = vec![f64::NAN; len];
        hinge_lanes::<true, false>(
            1.7,
            [&w, &cp, &sp],
            &x,
            arrays(&mut out, len),
            &mut e,
            EdgeBond::none(),
        );
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits();
        for h in 0..len {
            let (f, en) = bending::hinge_forces_energy(
                1.7 * w[h],
                cp[h],
                sp[h],
                node(0, h),
                node(1, h),
                node(2, h),
                node(3, h),
            );
            assert!(same(e[h], en), "hinge energy, lane {h}");
            for q in 0..4 {
                for d in 0..3 {
                    assert!(
                        same(out[(q * 3 + d) * len + h], f[q].to_array()[d]),
                        "hinge {h} {q} {d}"
                    );
                }
            }
        }
        // With the edge's spectrin bond: the same hinge bits, and the bond's bits are
        // `bond_force_energy`'s on (i, j).
        let (mut hinge_out, mut bond_out) = (vec![f64::NAN; 12 * len], vec![f64::NAN; 3 * len]);
        let (mut hinge_e, mut bond_e) = (vec![f64::NAN; len], vec![f64::NAN; len]);
        let bond = EdgeBond {
            k: 2.3,
            rest: &w,
            outs: arrays(&mut bond_out, len),
            e: &mut bond_e,
        };
        let hinge_arrays = arrays(&mut hinge_out, len);
        hinge_lanes::<true, true>(1.7, [&w, &cp, &sp], &x, hinge_arrays, &mut hinge_e, bond);
        assert!(hinge_out.iter().zip(&out).all(|(a, b)| same(*a, *b)));
        assert!(hinge_e.iter().zip(&e).all(|(a, b)| same(*a, *b)));
        for h in 0..len {
            let (f, en) = bond_force_energy(2.3, w[h], node(0, h), node(1, h));
            assert!(same(bond_e[h], en), "edge bond energy, lane {h}");
            for d in 0..3 {
                assert!(
                    same(bond_out[d * len + h], f.to_array()[d]),
                    "edge bond {h}"
                );
            }
        }
        triangle_lanes(&x, arrays(&mut out, len), &mut e);
        for h in 0..len {
            let (g, a) = area::triangle_area_gradient(node(0, h), node(1, h), node(2, h));
            assert!(same(e[h], a), "triangle area, lane {h}");
            for q in 0..3 {
                for d in 0..3 {
                    assert!(
                        same(out[(q * 3 + d) * len + h], g[q].to_array()[d]),
                        "triangle {h}"
                    );
                }
            }
        }
        bond_lanes::<true>(2.3, &w, &x, arrays(&mut out, len), &mut e);
        for h in 0..len {
            let (f, en) = bond_force_energy(2.3, w[h], node(0, h), node(1, h));
            assert!(same(e[h], en), "bond energy, lane {h}");
            for d in 0..3 {
                assert!(same(out[d * len + h], f.to_array()[d]), "bond {h}");
            }
        }
        assert!(e.iter().all(|x| x.is_finite()));
    }
}
