"""Reads a run's membrane.gsd with the `gsd` package or with OVITO and compares it with what
the run's VTK membrane frames hold (EXPECTED.json, written by crates/cli/tests/membrane_gsd.rs:
node count, actin bonds, triangles, and per frame the time and the dilation to f32).

usage: check_membrane_gsd.py gsd|ovito MEMBRANE.gsd EXPECTED.json

gsd: gsd.hoomd (C reader) and gsd.pygsd (pure Python) give every frame with N nodes of type
`node`, the dilation, a displacement per node, the actin bonds (type `actin`) and the time; the
triangles chunk `axonjam/triangles` is read with gsd.fl.
ovito: ovito.io.import_file gives every frame with N particles, a `dilation` property equal to
the VTK's, a `displacement` property of 3 components and the actin bonds; prints the time the
import and the computation of every frame took.

Prints RESULT: PASS when every check holds (an assertion error otherwise).
"""

import json
import sys
import time

import numpy as np


def check_gsd(path, exp):
    import gsd.fl
    import gsd.hoomd
    import gsd.pygsd

    n = exp["nodes"]
    bonds = np.array(exp["bonds"], dtype=np.uint32)
    frames = exp["frames"]

    def check(traj, reader):
        assert len(traj) == len(frames), (reader, len(traj), len(frames))
        last = -1
        for k, (f, e) in enumerate(zip(traj, frames)):
            where = f"{reader} frame {k}"
            assert f.particles.N == n, (where, f.particles.N, n)
            assert f.particles.types == ["node"], (where, f.particles.types)
            assert np.all(f.particles.typeid == 0), where
            assert f.particles.position.shape == (n, 3), where
            assert f.configuration.step > last, where
            last = f.configuration.step
            dil = np.asarray(f.log["particles/dilation"])
            assert dil.dtype == np.float32 and dil.shape == (n,), (where, dil.dtype, dil.shape)
            assert np.array_equal(dil, np.array(e["dilation"], dtype=np.float32)), where
            disp = np.asarray(f.log["particles/displacement"])
            assert disp.shape == (n, 3), (where, disp.shape)
            assert float(np.asarray(f.log["time_s"]).reshape(-1)[0]) == e["time_s"], where
            assert f.bonds.N == len(bonds), (where, f.bonds.N, len(bonds))
            assert f.bonds.types == ["actin"], (where, f.bonds.types)
            assert np.array_equal(np.asarray(f.bonds.group), bonds), where
            clamped = np.asarray(f.log["particles/clamped"])
            assert clamped.shape == (n,) and 0 < clamped.sum() < n, where
        print(f"{reader}: {len(traj)} frames of {n} nodes and {len(bonds)} actin bonds")

    with gsd.hoomd.open(path, "r") as traj:
        check(traj, "gsd.hoomd")
    with open(path, "rb") as fh:
        check(gsd.hoomd.HOOMDTrajectory(gsd.pygsd.GSDFile(fh)), "gsd.pygsd")
    with gsd.fl.open(path, "r") as fl:
        tri = fl.read_chunk(0, "axonjam/triangles")
        assert tri.dtype == np.uint32, tri.dtype
        assert np.array_equal(tri, np.array(exp["triangles"], dtype=np.uint32)), "triangles"
        assert not fl.chunk_exists(1, "axonjam/triangles"), "triangles in frame 1"
    print(f"gsd.fl: {len(tri)} triangles in frame 0")


def check_ovito(path, exp):
    import ovito
    from ovito.io import import_file

    print(f"ovito {ovito.version_string}")
    n = exp["nodes"]
    frames = exp["frames"]
    start = time.perf_counter()
    pipeline = import_file(path)
    assert pipeline.source.num_frames == len(frames), (pipeline.source.num_frames, len(frames))
    for k, e in enumerate(frames):
        data = pipeline.compute(k)
        where = f"ovito frame {k}"
        assert data.particles.count == n, (where, data.particles.count, n)
        assert "dilation" in data.particles, (where, list(data.particles.keys()))
        dil = np.asarray(data.particles["dilation"])
        assert np.array_equal(dil.astype(np.float32), np.array(e["dilation"], dtype=np.float32)), where
        disp = np.asarray(data.particles["displacement"])
        assert disp.shape == (n, 3), (where, disp.shape)
        assert data.particles.bonds is not None, where
        assert data.particles.bonds.count == len(exp["bonds"]), (where, data.particles.bonds.count)
        topo = np.asarray(data.particles.bonds.topology)
        assert np.array_equal(topo, np.array(exp["bonds"])), where
        assert data.attributes["time_s"] == e["time_s"], (where, data.attributes.get("time_s"))
    elapsed = time.perf_counter() - start
    print(f"ovito: {len(frames)} frames of {n} particles and {len(exp['bonds'])} bonds, "
          f"imported and computed in {elapsed:.3f} s")


def main():
    mode, path, expected = sys.argv[1:4]
    with open(expected) as f:
        exp = json.load(f)
    {"gsd": check_gsd, "ovito": check_ovito}[mode](path, exp)
    print("RESULT: PASS")


if __name__ == "__main__":
    main()
