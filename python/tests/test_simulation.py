"""Simulation: in-process stepping agrees with a run; arrays, forces and the state JSON."""

import json
import subprocess

import numpy as np
import pytest

import axonjam


def test_step_agrees_with_a_run_of_the_same_length(tmp_path, short):
    r = axonjam.run(short, out=tmp_path / "r", progress=False)
    sim = axonjam.Simulation(short)
    assert sim.time == 0 and sim.steps == 0 and not sim.finished
    sim.step(1500)
    sim.step(500)
    assert sim.steps == 2000 and sim.time == pytest.approx(2.0) and sim.finished
    last = r.trajectory[-1]
    assert (sim.positions.astype(np.float32) == last.positions.astype(np.float32)).all() or \
        np.allclose(sim.positions, last.positions, atol=1e-6)
    assert (sim.directions == last.directions).all()
    assert (sim.chain_ids.astype(np.uint32) == last.chain_ids).all()
    assert (sim.bonds == last.bonds).all()
    row = r.timeseries.iloc[-1].to_dict()
    obs = sim.observe()
    assert list(obs) == list(row)
    for k in row:
        assert obs[k] == pytest.approx(row[k], abs=1e-12), k


def test_step_one_at_a_time_is_the_same_as_many(short):
    a, b = axonjam.Simulation(short, seed=3), axonjam.Simulation(short, seed=3)
    a.step(300)
    for _ in range(300):
        b.step()
    assert (a.positions == b.positions).all() and (a.velocities == b.velocities).all()


def test_arrays_have_shapes_dtypes_and_are_copies(short):
    sim = axonjam.Simulation(short)
    sim.step(500)
    n = sim.n_beads
    assert sim.positions.shape == (n, 3) and sim.positions.dtype == np.float64
    assert sim.velocities.shape == (n, 3) and sim.velocities.dtype == np.float64
    assert sim.chain_ids.shape == (n,) and sim.chain_ids.dtype == np.uint64
    assert sim.bead_ids.shape == (n,) and sim.bead_ids.dtype == np.uint64
    assert sim.directions.dtype == np.int8 and sim.motion == ["run"] * n
    assert sim.bonds.shape == (n - sim.n_mitochondria, 2) and sim.bonds.dtype == np.uint32
    nodes = sim.membrane_nodes
    assert nodes.ndim == 2 and nodes.shape[1] == 3 and nodes.dtype == np.float64
    assert sim.membrane_triangles.max() < len(nodes)
    p = sim.positions
    p[:] = 0
    p.flags.writeable  # a fresh array, owned by the caller
    assert sim.positions.any()
    # free-running beads move at v0 = 0.5 µm/s along x in the propulsion direction
    v = sim.velocities
    assert np.median(np.abs(v[:, 0])) == pytest.approx(0.5, rel=0.2)


def test_forces_match_the_cli_force_check_of_the_exported_state(tmp_path, short, cli):
    sim = axonjam.Simulation(short)
    sim.step(1500)
    f = sim.forces()
    n = sim.n_beads
    assert set(f["beads"]) == {"spring", "bend", "steric", "wca", "tether"}
    assert all(a.shape == (n, 3) for a in f["beads"].values())
    state = tmp_path / "state.json"
    state.write_text(sim.state_json())
    report = json.loads(
        subprocess.run([cli, "forces", str(state)], capture_output=True, text=True,
                       check=True).stdout
    )
    force_n = 5e-7  # the force unit γ_m v0 (N)
    # The JSON's decimal positions read back within an ulp (serde_json), so the forces agree
    # to rounding: 1e-9 of the term's largest force.
    for term, arr in f["beads"].items():
        ref = np.array(report["beads"][term]).reshape(-1, 3) * force_n
        assert np.abs(arr - ref).max() <= 1e-9 * max(np.abs(ref).max(), 1e-300), term
    for term, e in report["energy"].items():
        assert f["energy"][term] == pytest.approx(e * 2.5e-13, rel=1e-9, abs=1e-40), term
    assert np.abs(f["beads"]["steric"]).max() > 0 and not f["beads"]["tether"].any()


def test_a_bad_config_is_refused_on_construction():
    with pytest.raises(axonjam.ConfigError, match="run.dt_s"):
        axonjam.Simulation(axonjam.Config().set("run.dt_s", -1))


def test_repr_names_time_and_beads(short):
    s = axonjam.Simulation(short)
    assert "t = 0.000 s" in repr(s) and "beads" in repr(s)


def test_config_may_be_a_mapping_or_a_file(tmp_path, short):
    p = tmp_path / "short.toml"
    p.write_text(short.to_toml())
    for given in ({"run.t_max_s": 2}, p, str(p), short):
        s = axonjam.Simulation(given)
        assert s.config["run.t_max_s"] == 2.0 and isinstance(s, axonjam.Simulation)
    with pytest.raises(ValueError, match="seed = -1"):
        axonjam.Simulation(short, seed=-1)
    assert "in-process" in axonjam.Simulation.__doc__ and axonjam.Config.__doc__
