#!/usr/bin/env python3
"""Independent check of every force term of `axonjam forces`, written only from docs/design.md.

Usage:
    independent_forces.py STATE.json BINARY [--shuffle SEED] [--no-structure] [--no-self-check]
    independent_forces.py --make-test-state OUT.json [--seed N] [--from STATE.json] [--faces]

--make-test-state writes a small hand-made state (perturbed 24 x 16 cylinder, five chains, some
hinges with phi0 != 0); with --from, the beads and chains of STATE.json inside the full mesh of
docs/design.md (201 x 48 nodes) built by this script, nodes perturbed by 0.01; with --faces, the
bead-membrane WCA on the faces (`"contact": "faces"`: on the distance to the nearest triangle, by
brute force over every triangle; the nearest point found from the geometry, below, not from the
program's region tests).

The first form evaluates every term of STATE.json here (numpy, brute force over all pairs, no
neighbour lists), runs `BINARY forces STATE.json`, and compares:

  * forces per bead / per node: max_i |F_ref,i - F_bin,i| <= FORCE_RTOL * max(max_i |F_ref,i|,
    1e-12) + 1e-14 (the last term admits rounding residue of terms that are zero in the state);
    FORCE_RTOL = 1e-10, the figure README.md and docs/design.md quote (scripts/check-docs keeps
    them equal). Measured on the states of crates/cli/tests/independent_forces.rs: at most 2e-11
    (the bending of the folded deformable example state, where nearly flat triangles amplify
    rounding), every other term at most 3e-12.
  * energies: |E_ref - E_bin| <= 1e-12 * |E_ref| + 1e-14 (measured: at most 1.3e-13, the area
    energy of the hand-made states)

The binary's note on which membrane evaluation it ran (column path for nodes numbered ring by ring,
as in a run; block path otherwise) is printed with each comparison.

With --shuffle SEED it also permutes the bead indices, the chain order and the direction in which
each chain is listed, the node indices (remapping triangles, with their vertices rotated
cyclically so orientation is kept, bonds with i/j swapped at random, and hinges, each possibly
rewritten as the equivalent (j, i, l, k)), runs the binary on the shuffled state and checks that its
forces are the original ones permuted (1e-9 relative, same floor) and its energies unchanged.

Gradients are analytic (derived below, not ported from the Rust code). Before comparing, the script
checks its own analytic gradients against central differences of its own energies on a few
hundred randomly chosen beads / nodes: step h = 1e-5 (reduced length), truncation error O(h^2 U''')
~ 1e-10 relative, round-off ~ eps*U/h ~ 1e-11 relative; the self-check tolerance is 1e-6 of the
term's largest force plus 1e-8 (the truncation error of a nearly relaxed stiff spring, which does not
shrink with its force). For the area term the self-check uses the per-node total energy
and is equally accurate.

Exit status: 0 if everything agrees, 1 on any failure, 2 on usage / execution errors.
"""

import copy
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

FORCE_RTOL = 1e-10
FORCE_FLOOR = 1e-12
# Absolute allowance for a term that is zero up to rounding in the state (e.g. spectrin and actin
# of an undeformed mesh: (|r_ij| - l0) is ~1e-17, not 0): far below any physical force here.
FORCE_ATOL = 1e-14
ENERGY_RTOL = 1e-12
ENERGY_FLOOR = 1e-14
PERM_RTOL = 1e-9
# Central-difference truncation error h^2/6 |U'''| does not shrink with the force: for the stiffest
# spring (k = 100, r ~ 2 r_m) it is ~ h^2 k / r / 6 ~ 1e-8 at h = 1e-5, hence this absolute floor
# of the self-check (only; the comparison with the binary uses FORCE_FLOOR).
SELF_CHECK_FLOOR = 1e-8
# The self-check's relative tolerance: central differences are good to ~1e-10 relative at best.
SELF_CHECK_RTOL = 1e-6

BEAD_TERMS = ["spring", "bend", "steric", "wca", "tether"]
MEMBRANE_TERMS = ["bending", "area", "spectrin", "actin", "wca"]
ENERGY_TERMS = ["spring", "bend", "steric", "wca", "tether", "bending", "area", "spectrin", "actin"]


# ----------------------------------------------------------------------------------------------
# State parsing
# ----------------------------------------------------------------------------------------------


class State:
    def __init__(self, d):
        self.raw = d
        p = d["params"]
        self.p = {k: float(v) for k, v in p.items()}
        self.beads = np.asarray(d["beads"], dtype=float).reshape(-1, 3)
        self.chains = [(int(c["direction"]), [int(i) for i in c["beads"]]) for c in d["chains"]]
        # docked chains: one anchor point per bead (absent: the chain is motile)
        self.anchored = []
        self.anchors = []
        for c in d["chains"]:
            for i, a in zip(c["beads"], c.get("anchors") or []):
                self.anchored.append(int(i))
                self.anchors.append([float(v) for v in a])
        self.anchored = np.asarray(self.anchored, dtype=np.int64)
        self.anchors = np.asarray(self.anchors, dtype=float).reshape(-1, 3)
        # k_tether is optional in the state (the program's default, 100 N/m, when absent)
        self.k_tether = float(p.get("k_tether", 100.0))
        m = d.get("membrane")
        self.has_membrane = m is not None
        if m is not None:
            self.nodes = np.asarray(m["nodes"], dtype=float).reshape(-1, 3)
            self.tris = np.asarray(m["triangles"], dtype=np.int64).reshape(-1, 3)
            sp = np.asarray(m["spectrin"], dtype=float).reshape(-1, 3)
            ac = np.asarray(m["actin"], dtype=float).reshape(-1, 3)
            self.spectrin = (sp[:, 0].astype(np.int64), sp[:, 1].astype(np.int64), sp[:, 2])
            self.actin = (ac[:, 0].astype(np.int64), ac[:, 1].astype(np.int64), ac[:, 2])
            self.area0 = float(m["area0"])
            h = np.asarray(m["hinges"], dtype=float).reshape(-1, 6)
            self.hinges = h[:, :4].astype(np.int64)
            self.hinge_w = h[:, 4].copy()
            self.hinge_phi0 = h[:, 5].copy()
        else:
            self.nodes = np.zeros((0, 3))
        # `membrane.contact`: the bead-membrane WCA on each node ("nodes") or on the distance to
        # the nearest triangle ("faces")
        self.contact = d.get("contact", "nodes")

    def chain_bonds(self):
        """Consecutive (i, j) pairs of every chain."""
        pairs = [(c[k], c[k + 1]) for _, c in self.chains for k in range(len(c) - 1)]
        return np.asarray(pairs, dtype=np.int64).reshape(-1, 2)

    def chain_triples(self):
        """(j, i, k): interior bead i with its neighbours j (before) and k (after)."""
        t = [(c[k - 1], c[k], c[k + 1]) for _, c in self.chains for k in range(1, len(c) - 1)]
        return np.asarray(t, dtype=np.int64).reshape(-1, 3)


def norm(v):
    return np.sqrt(np.einsum("...k,...k->...", v, v))


def scatter(n, idx, vals):
    out = np.zeros((n, 3))
    np.add.at(out, idx, vals)
    return out


# ----------------------------------------------------------------------------------------------
# Terms: each returns (energy, force array on beads or nodes); F = -grad U
# ----------------------------------------------------------------------------------------------


def hookean(pos, i, j, k, rest):
    """U = k/2 (|r_ij| - rest)^2 per bond; r_ij = r_i - r_j."""
    n = len(pos)
    if len(i) == 0:
        return 0.0, np.zeros((n, 3))
    d = pos[i] - pos[j]
    r = norm(d)
    ext = r - rest
    e = 0.5 * k * np.sum(ext**2)
    # dU/dr_i = k ext d/r
    g = (k * ext / r)[:, None] * d
    f = scatter(n, i, -g) + scatter(n, j, g)
    return e, f


def spring(s, pos=None):
    pos = s.beads if pos is None else pos
    b = s.chain_bonds()
    return hookean(pos, b[:, 0], b[:, 1], s.p["k_s_mito"], 2.0 * s.p["r_m"])


def tether(s, pos=None):
    """U = k_t/2 |r_i - a_i|^2 for each bead i of a docked chain, a_i its anchor;
    F_i = -k_t (r_i - a_i)."""
    pos = s.beads if pos is None else pos
    n = len(pos)
    d = pos[s.anchored] - s.anchors
    e = 0.5 * s.k_tether * float(np.sum(d**2))
    return e, scatter(n, s.anchored, -s.k_tether * d)


def bend(s, pos=None):
    """U = K theta^2 / 2, K = k_b_mito / (4 r_m), theta = angle between t1 = r_i - r_j and
    t2 = r_k - r_i.  With c = cos(theta), s = sin(theta):
      d theta / d t1 = -(1/s) [t2/(|t1||t2|) - c t1/|t1|^2]
      d theta / d t2 = -(1/s) [t1/(|t1||t2|) - c t2/|t2|^2]
    and dU = K theta d theta, with theta/s -> 1 + theta^2/6 for small theta."""
    pos = s.beads if pos is None else pos
    n = len(pos)
    t = s.chain_triples()
    if len(t) == 0:
        return 0.0, np.zeros((n, 3))
    K = s.p["k_b_mito"] / (4.0 * s.p["r_m"])
    j, i, k = t[:, 0], t[:, 1], t[:, 2]
    t1 = pos[i] - pos[j]
    t2 = pos[k] - pos[i]
    l1, l2 = norm(t1), norm(t2)
    cr = norm(np.cross(t1, t2))
    dt = np.einsum("ij,ij->i", t1, t2)
    theta = np.arctan2(cr, dt)
    e = 0.5 * K * np.sum(theta**2)
    sn = cr / (l1 * l2)
    c = dt / (l1 * l2)
    small = sn < 1e-6
    ratio = np.where(small, 1.0 + theta**2 / 6.0, theta / np.where(small, 1.0, sn))
    g1 = -(K * ratio)[:, None] * (t2 / (l1 * l2)[:, None] - (c / l1**2)[:, None] * t1)
    g2 = -(K * ratio)[:, None] * (t1 / (l1 * l2)[:, None] - (c / l2**2)[:, None] * t2)
    # t1 = r_i - r_j, t2 = r_k - r_i
    grad = scatter(n, i, g1 - g2) + scatter(n, j, -g1) + scatter(n, k, g2)
    return e, -grad


def steric(s, pos=None):
    """U = k_M/2 (|r_ij| - 2 r_m)^2 for |r_ij| < 2 r_m, every pair not consecutive in a chain."""
    pos = s.beads if pos is None else pos
    n = len(pos)
    if n < 2:
        return 0.0, np.zeros((n, 3))
    sigma = 2.0 * s.p["r_m"]
    kM = s.p["k_M"]
    iu, ju = np.triu_indices(n, 1)
    d = pos[iu] - pos[ju]
    r = norm(d)
    mask = r < sigma
    excl = np.zeros((n, n), dtype=bool)
    b = s.chain_bonds()
    if len(b):
        excl[b[:, 0], b[:, 1]] = True
        excl[b[:, 1], b[:, 0]] = True
    mask &= ~excl[iu, ju]
    iu, ju, d, r = iu[mask], ju[mask], d[mask], r[mask]
    ext = r - sigma
    e = 0.5 * kM * np.sum(ext**2)
    g = (kM * ext / r)[:, None] * d
    f = scatter(n, iu, -g) + scatter(n, ju, g)
    return e, f


def wca(s, pos=None, nodes=None):
    """U = 4 phi0 [(r_m/r)^12 - (r_m/r)^6] + phi0 for r < 2^(1/6) r_m, bead-node, all pairs.
    Returns (energy, force on beads, force on nodes)."""
    pos = s.beads if pos is None else pos
    nodes = s.nodes if nodes is None else nodes
    nb, nn = len(pos), len(nodes)
    fb = np.zeros((nb, 3))
    fn = np.zeros((nn, 3))
    if nb == 0 or nn == 0:
        return 0.0, fb, fn
    rm, phi0 = s.p["r_m"], s.p["phi0"]
    rc = 2.0 ** (1.0 / 6.0) * rm
    e = 0.0
    chunk = max(1, 2_000_000 // max(nn, 1))
    for a in range(0, nb, chunk):
        d = pos[a : a + chunk, None, :] - nodes[None, :, :]
        r2 = np.einsum("ijk,ijk->ij", d, d)
        bi, ni = np.nonzero(r2 < rc * rc)
        if len(bi) == 0:
            continue
        dd = d[bi, ni]
        r = np.sqrt(r2[bi, ni])
        x6 = (rm / r) ** 6
        e += np.sum(4.0 * phi0 * (x6 * x6 - x6) + phi0)
        # dU/dr = 4 phi0 (-12 x12 + 6 x6) / r ;  F_bead = -dU/dr * d / r
        dudr = 4.0 * phi0 * (-12.0 * x6 * x6 + 6.0 * x6) / r
        f = (-dudr / r)[:, None] * dd
        np.add.at(fb, bi + a, f)
        np.add.at(fn, ni, -f)
    return e, fb, fn


def closest_on_triangles(p, a, b, c):
    """The point of each triangle (a, b, c: arrays (T, 3)) nearest p, as barycentric weights
    (T, 3), and its squared distance. The foot of the perpendicular on the triangle's plane when
    it falls inside the triangle; otherwise the nearest point of its three sides (each side the
    segment, its parameter clamped to [0, 1])."""
    ab, ac, ap = b - a, c - a, p - a
    d00 = np.einsum("ij,ij->i", ab, ab)
    d01 = np.einsum("ij,ij->i", ab, ac)
    d11 = np.einsum("ij,ij->i", ac, ac)
    d20 = np.einsum("ij,ij->i", ap, ab)
    d21 = np.einsum("ij,ij->i", ap, ac)
    det = d00 * d11 - d01 * d01
    ok = det > 1e-300 * np.maximum(d00 * d11, 1e-300)
    safe = np.where(ok, det, 1.0)
    v = (d11 * d20 - d01 * d21) / safe
    w = (d00 * d21 - d01 * d20) / safe
    inside = ok & (v >= 0) & (w >= 0) & (v + w <= 1)
    best_w = np.stack([1 - v - w, v, w], axis=1)
    q = a + v[:, None] * ab + w[:, None] * ac
    best_d2 = np.where(inside, np.einsum("ij,ij->i", p - q, p - q), np.inf)
    best_w = np.where(inside[:, None], best_w, 0.0)
    for (i, j, u0, u1) in ((0, 1, a, b), (1, 2, b, c), (0, 2, a, c)):
        e = u1 - u0
        ee = np.einsum("ij,ij->i", e, e)
        t = np.clip(np.einsum("ij,ij->i", p - u0, e) / np.where(ee > 0, ee, 1.0), 0.0, 1.0)
        t = np.where(ee > 0, t, 0.0)
        qq = u0 + t[:, None] * e
        d2 = np.einsum("ij,ij->i", p - qq, p - qq)
        better = ~inside & (d2 < best_d2)
        ww = np.zeros((len(a), 3))
        ww[:, i] = 1 - t
        ww[:, j] = t
        best_w = np.where(better[:, None], ww, best_w)
        best_d2 = np.where(better, d2, best_d2)
    return best_w, best_d2


def faces(s, pos=None, nodes=None, beads_of=None):
    """The faces contact (`"contact": "faces"`): per bead the WCA of its distance d to the nearest
    membrane triangle (the lowest index among equal distances), on the bead along p - q (q the
    nearest point), and minus that force on the triangle's three nodes weighted by q's barycentric
    weights (d is the minimum over the triangle, so its gradient in a node is the weight times
    minus its gradient in p). `beads_of`: only these beads (all by default). Returns (energy,
    force on beads, force on nodes, per bead (d, second nearest distance of a different point))."""
    pos = s.beads if pos is None else pos
    nodes = s.nodes if nodes is None else nodes
    nb, nn = len(pos), len(nodes)
    fb = np.zeros((nb, 3))
    fn = np.zeros((nn, 3))
    near = {}
    if nb == 0 or nn == 0 or len(s.tris) == 0:
        return 0.0, fb, fn, near
    rm, phi0 = s.p["r_m"], s.p["phi0"]
    rc = 2.0 ** (1.0 / 6.0) * rm
    t_all = s.tris
    # Every point of a triangle lies within its longest side of each of its nodes, so a triangle
    # within the cutoff (plus the margin of the self-check's kink test) has all its nodes within
    # that plus the longest side of the mesh: only those triangles are tried (a sharp prefilter,
    # the nearest one among them being the nearest of all whenever it is within the cutoff).
    longest = max(float(np.max(norm(nodes[t_all[:, i]] - nodes[t_all[:, j]])))
                  for i, j in ((0, 1), (1, 2), (0, 2)))
    reach = rc + 1e-3 + longest
    e = 0.0
    for bi in range(nb) if beads_of is None else beads_of:
        p = pos[bi]
        close = norm(nodes - p) <= reach
        sel = np.nonzero(close[t_all[:, 0]])[0]
        if len(sel) == 0:
            continue
        t = t_all[sel]
        a, b, c = nodes[t[:, 0]], nodes[t[:, 1]], nodes[t[:, 2]]
        w, d2 = closest_on_triangles(p, a, b, c)
        k = int(np.argmin(d2))
        r = float(np.sqrt(d2[k]))
        q = w[k] @ np.stack([a[k], b[k], c[k]])
        qs = np.einsum("ij,ijk->ik", w, np.stack([a, b, c], axis=1))
        other = norm(qs - q) > 1e-9
        near[bi] = (r, float(np.sqrt(np.min(d2[other]))) if np.any(other) else np.inf)
        if r >= rc or r == 0.0:
            continue
        x6 = (rm / r) ** 6
        e += 4.0 * phi0 * (x6 * x6 - x6) + phi0
        dudr = 4.0 * phi0 * (-12.0 * x6 * x6 + 6.0 * x6) / r
        f = (-dudr / r) * (p - q)
        fb[bi] += f
        for m in range(3):
            fn[t[k, m]] -= w[k, m] * f
    return e, fb, fn, near


def dihedral(x, h):
    """Signed dihedral of hinges h = (i, j, k, l) as in docs/design.md ("Forces"), and its gradient.
    n1 = (x_j - x_i) x (x_k - x_i), n2 = (x_i - x_j) x (x_l - x_j), e = x_j - x_i,
    phi = atan2((n1 x n2) . e/|e|, n1 . n2).
    Gradient (derived for this convention; signs fixed by the central-difference self-check):
      dphi/dx_k = -|e| n1/|n1|^2,  dphi/dx_l = -|e| n2/|n2|^2,
      dphi/dx_i = -[(1 - a_k) dphi/dx_k + (1 - a_l) dphi/dx_l],
      dphi/dx_j = -[a_k dphi/dx_k + a_l dphi/dx_l],
    a_q = (x_q - x_i).e/|e|^2 the position of q's foot point along the edge (0 at i, 1 at j)."""
    i, j, k, l = h[:, 0], h[:, 1], h[:, 2], h[:, 3]
    xi, xj, xk, xl = x[i], x[j], x[k], x[l]
    e = xj - xi
    n1 = np.cross(e, xk - xi)
    n2 = np.cross(xi - xj, xl - xj)
    el = norm(e)
    eh = e / el[:, None]
    phi = np.arctan2(np.einsum("ij,ij->i", np.cross(n1, n2), eh), np.einsum("ij,ij->i", n1, n2))
    gk = -(el / np.einsum("ij,ij->i", n1, n1))[:, None] * n1
    gl = -(el / np.einsum("ij,ij->i", n2, n2))[:, None] * n2
    ak = np.einsum("ij,ij->i", xk - xi, e) / el**2
    al = np.einsum("ij,ij->i", xl - xi, e) / el**2
    gi = -((1 - ak)[:, None] * gk + (1 - al)[:, None] * gl)
    gj = -(ak[:, None] * gk + al[:, None] * gl)
    return phi, gi, gj, gk, gl


def membrane_bending(s, x=None):
    """E_e = k_b w_e (1 - cos(phi_e - phi0_e))."""
    x = s.nodes if x is None else x
    n = len(x)
    h = s.hinges
    if len(h) == 0:
        return 0.0, np.zeros((n, 3))
    kb = s.p["k_b"]
    phi, gi, gj, gk, gl = dihedral(x, h)
    dphi = phi - s.hinge_phi0
    e = np.sum(kb * s.hinge_w * (1.0 - np.cos(dphi)))
    c = (kb * s.hinge_w * np.sin(dphi))[:, None]
    grad = scatter(n, h[:, 0], c * gi) + scatter(n, h[:, 1], c * gj)
    grad += scatter(n, h[:, 2], c * gk) + scatter(n, h[:, 3], c * gl)
    return e, -grad


def total_area(x, tris):
    a, b, c = x[tris[:, 0]], x[tris[:, 1]], x[tris[:, 2]]
    return 0.5 * np.sum(norm(np.cross(b - a, c - a)))


def area(s, x=None):
    """E = k_AE/2 (A/A0 - 1)^2.  For a triangle (a, b, c), n = (b-a)x(c-a), A_f = |n|/2:
    dA_f/da = (b - c) x n^/2, dA_f/db = (c - a) x n^/2, dA_f/dc = (a - b) x n^/2."""
    x = s.nodes if x is None else x
    n = len(x)
    t = s.tris
    if len(t) == 0:
        return 0.0, np.zeros((n, 3))
    kae, a0 = s.p["k_AE"], s.area0
    a, b, c = x[t[:, 0]], x[t[:, 1]], x[t[:, 2]]
    nv = np.cross(b - a, c - a)
    nl = norm(nv)
    A = 0.5 * np.sum(nl)
    nh = nv / nl[:, None]
    ga = 0.5 * np.cross(b - c, nh)
    gb = 0.5 * np.cross(c - a, nh)
    gc = 0.5 * np.cross(a - b, nh)
    grad_a = scatter(n, t[:, 0], ga) + scatter(n, t[:, 1], gb) + scatter(n, t[:, 2], gc)
    strain = A / a0 - 1.0
    e = 0.5 * kae * strain**2
    return e, -(kae / a0) * strain * grad_a


def spectrin(s, x=None):
    x = s.nodes if x is None else x
    i, j, r = s.spectrin
    return hookean(x, i, j, s.p["k_S"], r)


def actin(s, x=None):
    x = s.nodes if x is None else x
    i, j, r = s.actin
    return hookean(x, i, j, s.p["k_A"], r)


def reference(s):
    """All terms: {'beads': {...}, 'membrane': {...}, 'energy': {...}} as numpy arrays."""
    out = {"beads": {}, "membrane": {}, "energy": {}}
    for name, fn in [("spring", spring), ("bend", bend), ("steric", steric), ("tether", tether)]:
        e, f = fn(s)
        out["beads"][name] = f
        out["energy"][name] = e
    if s.contact == "faces":
        e, fb, fn_, _ = faces(s)
    else:
        e, fb, fn_ = wca(s)
    out["beads"]["wca"] = fb
    out["energy"]["wca"] = e
    if s.has_membrane:
        for name, fn in [
            ("bending", membrane_bending),
            ("area", area),
            ("spectrin", spectrin),
            ("actin", actin),
        ]:
            e, f = fn(s)
            out["membrane"][name] = f
            out["energy"][name] = e
        out["membrane"]["wca"] = fn_
    else:
        for name in ["bending", "area", "spectrin", "actin"]:
            out["energy"][name] = 0.0
            out["membrane"][name] = np.zeros((0, 3))
        out["membrane"]["wca"] = np.zeros((0, 3))
    return out


# ----------------------------------------------------------------------------------------------
# Self-check of the analytic gradients against central differences of the energies above
# ----------------------------------------------------------------------------------------------


def self_check(s, ref, rng, h=1e-5, samples=60):
    """Returns a list of (term, max deviation, scale, ok)."""
    rows = []

    skipped = {}

    def fd_rows(term, coords, energy_of, forces, valid=lambda a: True):
        scale = max(float(np.max(norm(forces))) if len(forces) else 0.0, FORCE_FLOOR)
        if len(coords) == 0:
            rows.append((term, 0.0, scale, True))
            return
        mags = norm(forces)
        # the beads/nodes with the largest forces, plus random ones
        idx = list(np.argsort(-mags)[: samples // 2])
        idx += list(rng.choice(len(coords), size=min(samples // 2, len(coords)), replace=False))
        dev = 0.0
        for a in sorted(set(int(v) for v in idx)):
            if not valid(a):
                skipped[term] = skipped.get(term, 0) + 1
                continue
            g = np.zeros(3)
            e_a = energy_of(a)
            for c in range(3):
                xp = coords.copy()
                xp[a, c] += h
                xm = coords.copy()
                xm[a, c] -= h
                g[c] = (e_a(xp) - e_a(xm)) / (2 * h)
            dev = max(dev, float(norm(-g - forces[a])))
        rows.append((term, dev, scale, dev <= SELF_CHECK_RTOL * scale + SELF_CHECK_FLOOR))

    # energy_of(a) returns a function of the coordinates giving every part of the energy that
    # depends on bead / node a (the elements not touching a are dropped, which leaves the
    # derivative with respect to a unchanged and keeps the check fast on the full mesh)
    for name, fn in [("spring", spring), ("bend", bend), ("steric", steric), ("tether", tether)]:
        fd_rows("beads." + name, s.beads, lambda a, fn=fn: (lambda x: fn(s, x)[0]), ref["beads"][name])
    # A central difference straddling the WCA cutoff (U'' jumps there) has an error ~ h U''(r_c),
    # and one across a nearly degenerate triangle (height ~ h) is meaningless: such samples are
    # skipped and counted.
    rc = 2.0 ** (1.0 / 6.0) * s.p["r_m"]

    def away_from_cutoff(p, others):
        return len(others) == 0 or not np.any(np.abs(norm(others - p) - rc) < 4 * h)

    if s.contact == "faces":
        # The nearest distance has a kink where two different nearest points are equally near,
        # and U'' jumps at the cutoff: samples within 4h of either are skipped.
        _, _, _, near = faces(s)

        def smooth(bi):
            d, second = near.get(bi, (np.inf, np.inf))
            return abs(d - rc) > 4 * h and second - d > 4 * h

        fd_rows("beads.wca", s.beads,
                lambda a: (lambda x: faces(s, pos=x, beads_of=[a])[0]), ref["beads"]["wca"],
                smooth)
    else:
        fd_rows("beads.wca", s.beads,
                lambda a: (lambda x: wca(s, pos=x[a : a + 1])[0]), ref["beads"]["wca"],
                lambda a: away_from_cutoff(s.beads[a], s.nodes))
    if s.has_membrane:
        x = s.nodes
        hi, hj, hk, hl = (s.hinges[:, q] for q in range(4)) if len(s.hinges) else [np.zeros(0, int)] * 4
        el = norm(x[hj] - x[hi]) if len(s.hinges) else np.zeros(0)
        h1 = norm(np.cross(x[hj] - x[hi], x[hk] - x[hi])) / el if len(el) else el
        h2 = norm(np.cross(x[hi] - x[hj], x[hl] - x[hj])) / el if len(el) else el
        thin = np.zeros(len(x), dtype=bool)
        bad_h = np.minimum(h1, h2) < 1e3 * h if len(el) else np.zeros(0, dtype=bool)
        for q in (hi, hj, hk, hl):
            thin[q[bad_h]] = True

        def local(a):
            loc = copy.copy(s)
            keep = np.any(s.hinges == a, axis=1)
            loc.hinges, loc.hinge_w, loc.hinge_phi0 = s.hinges[keep], s.hinge_w[keep], s.hinge_phi0[keep]
            for key in ("spectrin", "actin"):
                i, j, r = getattr(s, key)
                keep = (i == a) | (j == a)
                setattr(loc, key, (i[keep], j[keep], r[keep]))
            return loc

        fd_rows("membrane.bending", s.nodes,
                lambda a: (lambda x, loc=local(a): membrane_bending(loc, x)[0]),
                ref["membrane"]["bending"], lambda a: not thin[a])
        for name, fn in [("spectrin", spectrin), ("actin", actin)]:
            fd_rows("membrane." + name, s.nodes,
                    lambda a, fn=fn: (lambda x, loc=local(a): fn(loc, x)[0]), ref["membrane"][name])
        fd_rows("membrane.area", s.nodes, lambda a: (lambda x: area(s, x)[0]), ref["membrane"]["area"])
        if s.contact == "faces":
            t = s.tris
            edge = max(float(np.max(norm(x[t[:, i]] - x[t[:, j]]))) for i, j in ((0, 1), (1, 2), (0, 2)))

            def beads_near(a):
                # a bead whose nearest triangle has node a is within the cutoff plus an edge of it
                return [int(v) for v in np.nonzero(norm(s.beads - x[a]) < rc + edge + 1e-9)[0]]

            fd_rows("membrane.wca", s.nodes,
                    lambda a: (lambda xx, bs=beads_near(a): faces(s, nodes=xx, beads_of=bs)[0]),
                    ref["membrane"]["wca"],
                    lambda a: all(smooth(bi) for bi in beads_near(a)))
        else:
            fd_rows("membrane.wca", s.nodes,
                    lambda a: (lambda x: wca(s, nodes=x[a : a + 1])[0]), ref["membrane"]["wca"],
                    lambda a: away_from_cutoff(s.nodes[a], s.beads))
    return rows, skipped


# ----------------------------------------------------------------------------------------------
# Structure checks (docs/design.md: outward normals; hinges on triangles; every interior edge hinged)
# ----------------------------------------------------------------------------------------------


def structure_check(s):
    """Returns a list of (description, ok)."""
    if not s.has_membrane or len(s.tris) == 0:
        return []
    rows = []
    x, t = s.nodes, s.tris
    a, b, c = x[t[:, 0]], x[t[:, 1]], x[t[:, 2]]
    nv = np.cross(b - a, c - a)
    cen = (a + b + c) / 3.0
    axis_y, axis_z = np.mean(x[:, 1]), np.mean(x[:, 2])
    radial = np.stack([np.zeros(len(t)), cen[:, 1] - axis_y, cen[:, 2] - axis_z], axis=1)
    outward = np.einsum("ij,ij->i", nv, radial) > 0
    # The convention is checked on the majority; a deformed mesh may have folded (inverted)
    # triangles, which is reported, not failed.
    n_in = int((~outward).sum())
    rows.append((f"triangles with outward normal: {int(outward.sum())}/{len(t)}"
                 + (f" (WARNING: {n_in} currently inverted: the mesh is folded)" if n_in else ""),
                 bool(outward.mean() > 0.5)))
    # directed edges of triangles
    directed = {}
    for f, (p, q, r) in enumerate(t.tolist()):
        for u, v, w in ((p, q, r), (q, r, p), (r, p, q)):
            directed[(u, v)] = w
    undirected = {}
    for (u, v) in directed:
        undirected.setdefault((min(u, v), max(u, v)), 0)
        undirected[(min(u, v), max(u, v))] += 1
    interior = {e for e, cnt in undirected.items() if cnt == 2}
    bad = 0
    seen = {}
    for i, j, k, l in s.hinges.tolist():
        if directed.get((i, j)) != k or directed.get((j, i)) != l:
            bad += 1
        seen[(min(i, j), max(i, j))] = seen.get((min(i, j), max(i, j)), 0) + 1
    rows.append((f"hinges whose (i,j,k), (j,i,l) are triangles: {len(s.hinges) - bad}/{len(s.hinges)}", bad == 0))
    missing = len(interior - set(seen))
    dup = sum(1 for v in seen.values() if v > 1)
    rows.append((f"interior edges without a hinge: {missing}, edges with >1 hinge: {dup}", missing == 0 and dup == 0))
    return rows


# ----------------------------------------------------------------------------------------------
# Running the binary and comparing
# ----------------------------------------------------------------------------------------------


def run_binary(binary, state_path):
    p = subprocess.run([binary, "forces", state_path], capture_output=True, text=True)
    if p.returncode != 0:
        sys.stderr.write(f"`{binary} forces {state_path}` failed ({p.returncode}):\n{p.stderr}")
        sys.exit(2)
    for line in p.stderr.splitlines():
        print(f"binary on {os.path.basename(state_path)}: {line}")
    o = json.loads(p.stdout)
    out = {"beads": {}, "membrane": {}, "energy": {}}
    for t in BEAD_TERMS:
        out["beads"][t] = np.asarray(o["beads"][t], dtype=float).reshape(-1, 3)
    for t in MEMBRANE_TERMS:
        out["membrane"][t] = np.asarray(o["membrane"][t], dtype=float).reshape(-1, 3)
    for t in ENERGY_TERMS:
        out["energy"][t] = float(o["energy"][t])
    return out


def compare(ref, got, rtol_f, rtol_e, label):
    """Prints a table; returns True when everything agrees."""
    ok_all = True
    print(f"\n== {label}")
    print(f"{'term':<20}{'n':>7}{'max|F_ref|':>14}{'max|dF|':>13}{'rel':>11}  ok")
    for group, terms in (("beads", BEAD_TERMS), ("membrane", MEMBRANE_TERMS)):
        for t in terms:
            a, b = ref[group][t], got[group][t]
            name = f"{group}.{t}"
            if a.shape != b.shape:
                print(f"{name:<20} shape mismatch: reference {a.shape}, binary {b.shape}  FAIL")
                ok_all = False
                continue
            mag = float(np.max(norm(a))) if len(a) else 0.0
            dev = float(np.max(norm(a - b))) if len(a) else 0.0
            scale = max(mag, FORCE_FLOOR)
            ok = dev <= rtol_f * scale + FORCE_ATOL and np.all(np.isfinite(b))
            ok_all &= bool(ok)
            print(f"{name:<20}{len(a):>7}{mag:>14.6e}{dev:>13.3e}{dev / scale:>11.2e}  {'ok' if ok else 'FAIL'}")
    print(f"{'energy':<20}{'':>7}{'E_ref':>14}{'|dE|':>13}{'rel':>11}")
    for t in ENERGY_TERMS:
        a, b = ref["energy"][t], got["energy"][t]
        dev = abs(a - b)
        ok = dev <= rtol_e * abs(a) + ENERGY_FLOOR and np.isfinite(b)
        ok_all &= bool(ok)
        rel = dev / abs(a) if a != 0 else dev
        print(f"{'energy.' + t:<20}{'':>7}{a:>14.6e}{dev:>13.3e}{rel:>11.2e}  {'ok' if ok else 'FAIL'}")
    return ok_all


def nonzero_report(ref):
    zero = [f"beads.{t}" for t in BEAD_TERMS if not np.any(ref["beads"][t])]
    zero += [f"membrane.{t}" for t in MEMBRANE_TERMS if not np.any(ref["membrane"][t])]
    if zero:
        print("note: terms identically zero in this state (checked only trivially): " + ", ".join(zero))


# ----------------------------------------------------------------------------------------------
# Shuffling
# ----------------------------------------------------------------------------------------------


def shuffle_state(d, rng):
    """Returns (shuffled state dict, bead permutation, node permutation): new index = perm[old]."""
    d = json.loads(json.dumps(d))
    nb = len(d["beads"])
    pb = rng.permutation(nb)
    beads = [None] * nb
    for old, new in enumerate(pb):
        beads[new] = d["beads"][old]
    d["beads"] = beads
    chains = []
    for c in d["chains"]:
        b = [int(pb[i]) for i in c["beads"]]
        a = c.get("anchors")
        if rng.random() < 0.5:
            b = b[::-1]  # the same chain listed from the other end
            a = a[::-1] if a is not None else None
        chain = {"direction": c["direction"], "beads": b}
        if a is not None:
            chain["anchors"] = a
        chains.append(chain)
    order = rng.permutation(len(chains))
    d["chains"] = [chains[i] for i in order]
    pn = np.arange(0)
    m = d.get("membrane")
    if m is not None:
        nn = len(m["nodes"])
        pn = rng.permutation(nn)
        nodes = [None] * nn
        for old, new in enumerate(pn):
            nodes[new] = m["nodes"][old]
        m["nodes"] = nodes
        tris = []
        for t in m["triangles"]:
            t = [int(pn[i]) for i in t]
            r = int(rng.integers(3))
            tris.append(t[r:] + t[:r])
        m["triangles"] = [tris[i] for i in rng.permutation(len(tris))]
        for key in ("spectrin", "actin"):
            bonds = []
            for i, j, rest in m[key]:
                i, j = int(pn[int(i)]), int(pn[int(j)])
                if rng.random() < 0.5:
                    i, j = j, i
                bonds.append([i, j, rest])
            m[key] = [bonds[k] for k in rng.permutation(len(bonds))]
        hinges = []
        for i, j, k, l, w, p0 in m["hinges"]:
            i, j, k, l = (int(pn[int(v)]) for v in (i, j, k, l))
            if rng.random() < 0.5:
                i, j, k, l = j, i, l, k  # same edge, same dihedral
            hinges.append([i, j, k, l, w, p0])
        m["hinges"] = [hinges[k] for k in rng.permutation(len(hinges))]
    return d, pb, pn


def permuted(out, pb, pn):
    """Forces of the original state rearranged into the shuffled numbering."""
    res = {"beads": {}, "membrane": {}, "energy": dict(out["energy"])}
    for t in BEAD_TERMS:
        a = out["beads"][t]
        b = np.zeros_like(a)
        if len(a):
            b[pb] = a
        res["beads"][t] = b
    for t in MEMBRANE_TERMS:
        a = out["membrane"][t]
        b = np.zeros_like(a)
        if len(a):
            b[pn] = a
        res["membrane"][t] = b
    return res


# ----------------------------------------------------------------------------------------------
# A hand-made test state: a small perturbed cylinder with bent, overlapping chains pressed on it
# ----------------------------------------------------------------------------------------------


def make_test_state(seed=7):
    rng = np.random.default_rng(seed)
    R, cols, per = 1.0, 24, 16
    dtheta = 2 * np.pi / per
    edge = R * dtheta  # roughly equilateral
    # circumferential edges within a column, diagonal ones to the next column (a layout unlike
    # the program's, where triangles span columns c, c+1, c+2)
    dx = edge * np.sqrt(3) / 2
    nid = lambda c, k: c * per + (k % per)
    nodes = []
    for c in range(cols):
        off = 0.5 if c % 2 else 0.0
        for k in range(per):
            th = (k + off) * dtheta
            nodes.append([c * dx, R * np.cos(th), R * np.sin(th)])
    nodes = np.array(nodes)
    tris = []
    for c in range(cols - 1):
        for k in range(per):
            if c % 2 == 0:
                # (c,k), (c,k+1) and (c+1,k) between them; (c+1,k-1),(c+1,k) and (c,k)
                tris.append([nid(c, k), nid(c, k + 1), nid(c + 1, k)])
                tris.append([nid(c + 1, k - 1), nid(c, k), nid(c + 1, k)])
            else:
                tris.append([nid(c, k), nid(c, k + 1), nid(c + 1, k + 1)])
                tris.append([nid(c + 1, k), nid(c, k), nid(c + 1, k + 1)])
    # orient outward
    for t in tris:
        a, b, c_ = nodes[t[0]], nodes[t[1]], nodes[t[2]]
        n = np.cross(b - a, c_ - a)
        cen = (a + b + c_) / 3
        if n[1] * cen[1] + n[2] * cen[2] < 0:
            t[1], t[2] = t[2], t[1]
    tris = np.array(tris)
    directed = {}
    for t in tris.tolist():
        for u, v, w in ((t[0], t[1], t[2]), (t[1], t[2], t[0]), (t[2], t[0], t[1])):
            directed[(u, v)] = w
    edges = sorted({(min(u, v), max(u, v)) for (u, v) in directed})
    rest_area = lambda q: 0.5 * norm(np.cross(nodes[q[1]] - nodes[q[0]], nodes[q[2]] - nodes[q[0]]))
    hinges = []
    for (u, v) in edges:
        if (u, v) in directed and (v, u) in directed:
            i, j = (u, v) if rng.random() < 0.5 else (v, u)
            k, l = directed[(i, j)], directed[(j, i)]
            a1, a2 = rest_area((i, j, k)), rest_area((j, i, l))
            w = 2 * float(np.sum((nodes[j] - nodes[i]) ** 2)) / (a1 + a2)
            # phi0: zero for most (the default), a rest-dihedral-like value for some
            p0 = 0.0 if rng.random() < 0.7 else float(rng.normal(0, 0.2))
            hinges.append([i, j, k, l, w, p0])
    spectrin = [[u, v, float(norm(nodes[u] - nodes[v]) * (1 + 0.05 * rng.normal()))] for u, v in edges]
    actin = []
    for c in range(0, cols, 5):
        for k in range(per):
            u, v = nid(c, k), nid(c, k + 1)
            actin.append([u, v, float(norm(nodes[u] - nodes[v]) * (1 + 0.05 * rng.normal()))])
    area_rest = total_area(nodes, tris)
    # deform: random displacement plus a bulge
    x = nodes + 0.03 * rng.normal(size=nodes.shape)
    bulge = 1 + 0.08 * np.exp(-((nodes[:, 0] - 0.35 * cols * dx) ** 2) / 0.3)
    x[:, 1] *= bulge
    x[:, 2] *= bulge
    # beads: a bent chain hugging the wall at +y, an overlapping one, a single bead, a straight one
    rm = 0.25
    beads, chains = [], []

    def add_chain(pts, direction, anchor_offset=None):
        idx = list(range(len(beads), len(beads) + len(pts)))
        beads.extend([list(map(float, p)) for p in pts])
        chains.append({"direction": direction, "beads": idx})
        if anchor_offset is not None:
            # docked: each bead pulled towards an anchor a little away from it
            chains[-1]["anchors"] = [
                [float(v) for v in np.asarray(p) + np.asarray(anchor_offset) * (1 + 0.3 * q)]
                for q, p in enumerate(pts)
            ]

    add_chain([[1.0 + 0.46 * q, 0.76 + 0.03 * (q % 2), 0.08 * q] for q in range(6)], 1)
    add_chain([[1.2 + 0.42 * q, 0.62, 0.25 - 0.05 * q] for q in range(4)], -1)
    add_chain([[2.0, -0.78, 0.05]], 1)
    add_chain([[0.9 + 0.5 * q, -0.1, -0.3] for q in range(5)], -1)  # straight: zero bending
    add_chain([[1.5 + 0.47 * q, 0.1 * q, -0.80 + 0.02 * q * q] for q in range(3)], 1)
    # a hairpin: beads 0 and 2 of one chain overlap (steric within a chain, large bending angle)
    add_chain([[2.8, 0.0, 0.3], [3.2, 0.3, 0.3], [2.85, 0.45, 0.32], [2.6, 0.2, 0.1]], -1)
    add_chain([[3.3, -0.4, 0.5], [3.75, -0.42, 0.52]], 1)  # two beads: a spring, no bending
    # a docked chain, each bead off its anchor
    add_chain([[4.2, 0.1, -0.2], [4.68, 0.12, -0.18], [5.15, 0.2, -0.1]], -1, [0.02, -0.015, 0.01])
    # shuffle the listing so chains are not contiguous in index space
    perm = rng.permutation(len(beads))
    nb = [None] * len(beads)
    for old, new in enumerate(perm):
        nb[new] = beads[old]
    chains = [dict(c, beads=[int(perm[i]) for i in c["beads"]]) for c in chains]
    params = {
        "r_m": rm, "k_s_mito": 100.0, "k_b_mito": 0.8, "k_M": 40.0, "phi0": 0.02,
        # membrane moduli raised above the paper's so every term is well above round-off
        "k_b": 2e-3, "k_AE": 4e-3, "k_S": 2.06e-2, "k_A": 0.26,
        "v_a": 1.0, "v_r": 1.0, "gamma_m": 1.0, "gamma_a": 1.0, "k_tether": 80.0,
    }
    return {
        "params": params,
        "beads": nb,
        "chains": chains,
        "membrane": {
            "nodes": x.tolist(),
            "triangles": tris.tolist(),
            "spectrin": spectrin,
            "actin": actin,
            "area0": float(area_rest),
            "hinges": hinges,
        },
    }


def design_mesh(rng, cols=201, per=48, R=1.0, length=7.6, ring_every=10, noise=0.01):
    """The axon mesh of docs/design.md ("Axon membrane mesh"), built here from its description:
    `cols` columns `length/(cols-1)` apart, `per` nodes per column on the circle of radius R, odd
    columns rotated by half an angular step; triangles (c,k)-(c+2,k) plus a node of column c+1;
    spectrin = triangle edges, actin = circumferential chords in every `ring_every`-th column; rest
    lengths and weights from the unperturbed mesh, then nodes displaced by `noise` (Gaussian) so
    every term is non-zero."""
    dth = 2 * np.pi / per
    dx = length / (cols - 1)
    c_idx, k_idx = np.meshgrid(np.arange(cols), np.arange(per), indexing="ij")
    th = (k_idx + 0.5 * (c_idx % 2)) * dth
    nodes = np.stack([c_idx * dx, R * np.cos(th), R * np.sin(th)], axis=-1).reshape(-1, 3)
    nid = lambda c, k: c * per + (k % per)
    tris = []
    for c in range(cols - 2):
        for k in range(per):
            a, b = nid(c, k), nid(c + 2, k)
            left, right = (nid(c + 1, k - 1), nid(c + 1, k)) if c % 2 == 0 else (nid(c + 1, k), nid(c + 1, k + 1))
            tris.append([a, b, left])
            tris.append([a, right, b])
    tris = np.array(tris)
    a, b, c_ = nodes[tris[:, 0]], nodes[tris[:, 1]], nodes[tris[:, 2]]
    nv = np.cross(b - a, c_ - a)
    cen = (a + b + c_) / 3
    flip = nv[:, 1] * cen[:, 1] + nv[:, 2] * cen[:, 2] < 0
    tris[flip] = tris[flip][:, [0, 2, 1]]
    directed = {}
    for t in tris.tolist():
        for u, v, w in ((t[0], t[1], t[2]), (t[1], t[2], t[0]), (t[2], t[0], t[1])):
            directed[(u, v)] = w
    edges = sorted({(min(u, v), max(u, v)) for (u, v) in directed})
    tri_area = lambda p, q, r: 0.5 * norm(np.cross(nodes[q] - nodes[p], nodes[r] - nodes[p]))
    hinges = []
    for (u, v) in edges:
        if (u, v) in directed and (v, u) in directed:
            k, l = directed[(u, v)], directed[(v, u)]
            w = 2 * float(np.sum((nodes[v] - nodes[u]) ** 2)) / (tri_area(u, v, k) + tri_area(v, u, l))
            hinges.append([u, v, k, l, w, 0.0])
    spectrin = [[u, v, float(norm(nodes[u] - nodes[v]))] for u, v in edges]
    actin = [[nid(c, k), nid(c, k + 1), float(norm(nodes[nid(c, k)] - nodes[nid(c, k + 1)]))]
             for c in range(0, cols, ring_every) for k in range(per)]
    area0 = float(total_area(nodes, tris))
    x = nodes + noise * rng.normal(size=nodes.shape)
    return {"nodes": x.tolist(), "triangles": tris.tolist(), "spectrin": spectrin, "actin": actin,
            "area0": area0, "hinges": hinges}


# ----------------------------------------------------------------------------------------------


def main(argv):
    args = argv[1:]
    if args and args[0] == "--make-test-state":
        if len(args) < 2:
            print(__doc__)
            return 2
        seed = int(args[args.index("--seed") + 1]) if "--seed" in args else 7
        if "--from" in args:
            # the beads and chains of another state inside the docs/design.md mesh built here
            with open(args[args.index("--from") + 1]) as f:
                st = json.load(f)
            st["membrane"] = design_mesh(np.random.default_rng(seed))
        else:
            st = make_test_state(seed)
        if "--faces" in args:
            st["contact"] = "faces"
        with open(args[1], "w") as f:
            json.dump(st, f)
        return 0
    pos = [a for a in args if not a.startswith("--")]
    shuffle_seed = None
    if "--shuffle" in args:
        shuffle_seed = int(args[args.index("--shuffle") + 1])
        pos = [a for a in pos if a != args[args.index("--shuffle") + 1]]
    if len(pos) != 2:
        print(__doc__)
        return 2
    state_path, binary = pos
    with open(state_path) as f:
        d = json.load(f)
    s = State(d)
    print(f"state {state_path}: {len(s.beads)} beads, {len(s.chains)} chains, "
          + (f"{len(s.nodes)} nodes, {len(s.tris)} triangles, {len(s.hinges)} hinges"
             if s.has_membrane else "no membrane") + f", contact {s.contact}")
    ref = reference(s)
    nonzero_report(ref)
    ok = True
    rng = np.random.default_rng(12345)
    if "--no-self-check" not in args:
        print("\n== self-check: analytic gradients vs central differences (h = 1e-5) of this script's energies")
        rows, skipped = self_check(s, ref, rng)
        for term, dev, scale, good in rows:
            note = f"  ({skipped[term]} samples skipped)" if term in skipped else ""
            print(f"{term:<20} max|dF| {dev:10.3e}  rel {dev / scale:9.2e}  {'ok' if good else 'FAIL'}{note}")
            ok &= good
    if "--no-structure" not in args:
        rows = structure_check(s)
        if rows:
            print("\n== membrane structure (docs/design.md)")
        for desc, good in rows:
            print(f"{desc}  {'ok' if good else 'FAIL'}")
            ok &= good
    got = run_binary(binary, state_path)
    ok &= compare(ref, got, FORCE_RTOL, ENERGY_RTOL, f"independent vs `{os.path.basename(binary)} forces`")
    if shuffle_seed is not None:
        sd, pb, pn = shuffle_state(d, np.random.default_rng(shuffle_seed))
        with tempfile.TemporaryDirectory() as tmp:
            sp = os.path.join(tmp, "shuffled.json")
            with open(sp, "w") as f:
                json.dump(sd, f)
            got2 = run_binary(binary, sp)
            ref2 = reference(State(sd))
        ok &= compare(permuted(got, pb, pn), got2, PERM_RTOL, PERM_RTOL,
                      f"binary on shuffled state (seed {shuffle_seed}) vs binary's forces permuted")
        ok &= compare(ref2, got2, FORCE_RTOL, ENERGY_RTOL, "independent vs binary, shuffled state")
    print("\nRESULT: " + ("PASS" if ok else "FAIL"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
