"""LAMMPS side of scripts/bench-lammps: steps axonjam's jammed state with an analytic wall.

Usage: bench_lammps.py TRAJECTORY_GSD STEPS SKIN WORKDIR

Reads the last frame of an axonjam trajectory.gsd (the dense default's jammed state), writes it as
a LAMMPS data file in WORKDIR, and steps it with the same bead force field as axonjam's: harmonic
bonds (k = 100, rest 2 r_m), bending K theta^2/2 (K = 0.8), Hookean overlap (k_M = 40, contact
2 r_m, 1-2 neighbours excluded), propulsion +-1 along x, overdamped (fix brownian without noise,
gamma 1), dt 1e-3, in reduced units (r_m = 0.25, 500 nm = 1). The wall is `fix wall/region lj126`
on the cylinder of radius 1: the WCA of axonjam's bead-node term (eps 0.02, sigma 0.25, cut at
2^(1/6) sigma, shifted) against the nearest point of the surface instead of 9,648 nodes. Beads
that leave the box (3 beyond either end) are dropped, as axonjam's exits drop them.

Prints one line: `lammps STEPS_PER_S` for the timed `run STEPS` (after 100 warm-up steps).
"""
import os
import sys
import time

import gsd.hoomd
from lammps import lammps

gsd_path, nstep, skin, workdir = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
L = 7.6  # axon length, reduced
UM_PER_REDUCED = 0.5

frame = gsd.hoomd.open(gsd_path)[-1]
pos = frame.particles.position.astype(float) / UM_PER_REDUCED
pos[:, 0] += L / 2  # axonjam's GSD is centred on the axon
chain = frame.log["particles/chain_id"].astype(int)
dirn = frame.log["particles/direction"].astype(float)
bonds = [tuple(map(int, b)) for b in frame.bonds.group]
neighbours = {i: [] for i in range(len(pos))}
for i, j in bonds:
    neighbours[i].append(j)
    neighbours[j].append(i)
angles = [(n[0], i, n[1]) for i, n in neighbours.items() if len(n) == 2]

data = os.path.join(workdir, "state.data")
with open(data, "w") as f:
    f.write("axonjam jammed state\n\n")
    f.write(f"{len(pos)} atoms\n{len(bonds)} bonds\n{len(angles)} angles\n")
    f.write("2 atom types\n1 bond types\n1 angle types\n\n")
    f.write(f"-3.0 {L + 3.0} xlo xhi\n-1.1 1.1 ylo yhi\n-1.1 1.1 zlo zhi\n\n")
    f.write("Masses\n\n1 1.0\n2 1.0\n\nAtoms # molecular\n\n")
    for i, (x, y, z) in enumerate(pos):
        t = 1 if dirn[i] > 0 else 2
        f.write(f"{i + 1} {chain[i] + 1} {t} {x:.17g} {y:.17g} {z:.17g}\n")
    f.write("\nBonds\n\n")
    f.write("".join(f"{b + 1} 1 {i + 1} {j + 1}\n" for b, (i, j) in enumerate(bonds)))
    f.write("\nAngles\n\n")
    f.write("".join(f"{a + 1} 1 {i + 1} {j + 1} {k + 1}\n" for a, (i, j, k) in enumerate(angles)))

rc = 2 ** (1 / 6) * 0.25
# LAMMPS's harmonic bond and angle styles are K (r - r0)^2 and K (theta - theta0)^2: half of
# axonjam's k/2 (r - r0)^2 and K theta^2/2.
script = f"""
units lj
atom_style molecular
boundary f f f
read_data {data}
bond_style harmonic
bond_coeff 1 50.0 0.5
angle_style harmonic
angle_coeff 1 0.4 180.0
pair_style harmonic/cut
pair_coeff * * 20.0 0.5
special_bonds lj 0.0 1.0 1.0
neighbor {skin} bin
neigh_modify every 1 delay 0 check yes
group antero type 1
group retro type 2
region cyl cylinder x 0 0 1.0 INF INF side in units box
fix wall all wall/region cyl lj126 0.02 0.25 {rc:.15f}
fix fa antero addforce 1.0 0.0 0.0
fix fr retro addforce -1.0 0.0 0.0
fix bd all brownian 1.0 12345 gamma_t 1.0 rng none
thermo_modify lost ignore lost/bond ignore
timestep 0.001
thermo 0
"""
lmp = lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
lmp.commands_string(script)
lmp.command("run 100")
t0 = time.perf_counter()
lmp.command(f"run {nstep}")
t1 = time.perf_counter()
print(f"lammps {nstep / (t1 - t0):.1f} atoms={lmp.get_natoms()}")
