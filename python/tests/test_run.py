"""run → Run: tables, arrays and files; the same bytes as `axonjam run`; resume and extend."""

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import axonjam


def files_of(d: Path) -> dict:
    """Every file of a run directory (the lock file aside), summary.json without its wall
    time, as bytes."""
    out = {}
    for p in sorted(d.rglob("*")):
        if p.is_file() and p.name != "axonjam.lock":
            data = p.read_bytes()
            if p.name == "summary.json":
                s = json.loads(data)
                s.pop("wall_s")
                data = json.dumps(s, sort_keys=True).encode()
            out[str(p.relative_to(d))] = data
    return out


def test_python_and_cli_write_the_same_bytes(tmp_path, cli):
    c = axonjam.Config().set("run.t_max_s", 2).set("lifecycle.fission_rate_per_s", 0.2)
    c.set("lifecycle.fusion_rate_per_s", 0.2)
    py = axonjam.run(c, out=tmp_path / "py", seed=7, progress=False)
    subprocess.run(
        [cli, "run", "--out", str(tmp_path / "cli"), "--seed", "7", "--set", "run.t_max_s=2",
         "--set", "lifecycle.fission_rate_per_s=0.2", "--set", "lifecycle.fusion_rate_per_s=0.2"],
        check=True,
        capture_output=True,
    )
    a, b = files_of(py.dir), files_of(tmp_path / "cli")
    assert sorted(a) == sorted(b)
    assert "trajectory.gsd" in a and "checkpoint.bin" in a
    for name in a:
        assert a[name] == b[name], name
    assert py.summary["fissions"] > 0


def test_default_directory_is_the_clis(tmp_path, cli, short, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = axonjam.run(short, progress=False, trajectory=False)
    out = subprocess.run(
        [cli, "run", "--set", "run.t_max_s=2", "--no-trajectory", "--force"],
        capture_output=True, text=True, check=True,
    ).stdout
    assert out.startswith(str(r.dir) + ":"), (out, r.dir)
    assert r.dir.parent.name == "runs" and r.dir.name.startswith("default-")


def test_run_tables_have_the_files_columns_and_types(tmp_path, short):
    r = axonjam.run(short, out=tmp_path / "r", progress=False)
    assert r.complete
    ts = r.timeseries
    header = (r.dir / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert list(ts.columns) == header
    assert len(ts) == r.summary["samples"] == 41
    assert ts["t_s"].dtype == np.float64 and ts["n_beads"].dtype == np.int64
    assert ts["t_s"].iloc[-1] == pytest.approx(2.0)
    cl = r.chain_lengths
    assert list(cl.columns) == ["t_s", "length", "count"]
    last = cl[cl["t_s"] == cl["t_s"].max()]
    assert (last["length"] * last["count"]).sum() == ts["n_beads"].iloc[-1]
    assert {"id", "direction", "x_um", "motion"} <= set(r.tracks.columns)
    s = r.summary
    assert s["steps"] == 2000 and s["beads_remaining"] == ts["n_beads"].iloc[-1]
    assert r.config["run.t_max_s"] == 2.0


def test_trajectory_frames_are_numpy_arrays(tmp_path, short):
    r = axonjam.run(short, out=tmp_path / "r", progress=False)
    tr = r.trajectory
    assert len(tr) == r.summary["frames"] == 21
    f = tr[-1]
    n = r.summary["beads_remaining"]
    assert f.positions.shape == (n, 3) and f.positions.dtype == np.float64
    assert f.chain_ids.shape == (n,) and f.chain_ids.dtype == np.uint32
    assert f.directions.dtype == np.int8 and set(np.unique(f.directions)) <= {-1, 1}
    assert f.bonds.dtype == np.uint32 and f.bonds.shape[1] == 2
    assert f.time_s == pytest.approx(2.0) and f.step == 2000
    # x from the entrance: every bead inside the axon 0 … L
    L = r.config["axon.length_um"]
    assert (f.positions[:, 0] > -0.5).all() and (f.positions[:, 0] < L + 0.5).all()
    # frames agree with tracks.csv (one row per mitochondrion per frame)
    tracks = r.tracks
    last = tracks[np.isclose(tracks["t_s"], 2.0)]
    assert len(last) == len(np.unique(f.chain_ids))
    assert np.allclose(np.sort(last["x_um"].to_numpy()),
                       np.sort([f.positions[f.chain_ids == i, 0].mean()
                                for i in np.unique(f.chain_ids)]), atol=1e-5)
    assert [g.step for g in tr[:3]] == [0, 100, 200]
    # copies: writing into one frame's array does not change the next read
    f.positions[:] = 0
    assert tr[-1].positions.any()


def test_an_existing_run_is_refused_unless_forced(tmp_path, short):
    axonjam.run(short, out=tmp_path / "r", progress=False)
    with pytest.raises(axonjam.RunError, match="holds a complete run") as e:
        axonjam.run(short, out=tmp_path / "r", progress=False)
    assert "from Python: axonjam.extend(dir, t_max_s) continues it; force=True replaces it" \
        in str(e.value)
    r = axonjam.run(short.copy().set("run.t_max_s", 1), out=tmp_path / "r", force=True,
                    progress=False)
    assert r.summary["steps"] == 1000


def test_a_refused_config_raises_config_error_before_any_file(tmp_path):
    with pytest.raises(axonjam.ConfigError, match="run.dt_s"):
        axonjam.run({"run.dt_s": 0}, out=tmp_path / "r", progress=False)
    assert not (tmp_path / "r").exists()


def test_extend_equals_a_direct_run(tmp_path, short):
    direct = axonjam.run(short.copy().set("run.t_max_s", 3), out=tmp_path / "d", progress=False)
    r = axonjam.run(short, out=tmp_path / "e", progress=False)
    axonjam.extend(r.dir, 3, progress=False)
    a, b = files_of(direct.dir), files_of(r.dir)
    for name in ("timeseries.csv", "tracks.csv", "trajectory.gsd", "chain_lengths.csv"):
        assert a[name] == b[name], name


def test_progress_callback_sees_the_steps(tmp_path, short):
    seen = []
    axonjam.run(short, out=tmp_path / "r", progress=lambda s, t: seen.append((s, t)))
    assert seen and seen[-1] == (2000, 2000)
    assert all(t == 2000 for _, t in seen) and [s for s, _ in seen] == sorted(s for s, _ in seen)


def test_a_failing_progress_callback_stops_the_run_with_its_error(tmp_path):
    def boom(step, total):
        raise RuntimeError("enough")

    with pytest.raises(RuntimeError, match="enough"):
        axonjam.run({"run.t_max_s": 30}, out=tmp_path / "r", progress=boom)
    r = axonjam.Run(tmp_path / "r")
    assert not r.complete and (r.dir / "checkpoint.bin").is_file()
    done = axonjam.resume(r.dir, progress=False)
    assert done.complete and done.summary["steps"] == 30000


def test_runs_in_threads_proceed_together(tmp_path):
    """With the GIL held during a run, one run would finish before the other began."""
    events = []
    lock = threading.Lock()

    def go(name):
        def cb(step, total):
            with lock:
                events.append(name)

        axonjam.run({"run.t_max_s": 60}, out=tmp_path / name, progress=cb, jobs=1)

    threads = [threading.Thread(target=go, args=(n,)) for n in ("a", "b")]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert events.count("a") >= 3 and events.count("b") >= 3
    first_b, last_b = events.index("b"), len(events) - 1 - events[::-1].index("b")
    assert "a" in events[first_b:last_b], "the runs did not overlap"
    assert axonjam.Run(tmp_path / "a").complete and axonjam.Run(tmp_path / "b").complete


INTERRUPTED = r"""
import sys, axonjam
def cb(step, total):
    if step > 0:
        print("started", flush=True)
try:
    axonjam.run({"run.t_max_s": 60}, out=sys.argv[1], progress=cb)
except KeyboardInterrupt as e:
    print("interrupted:", e, flush=True)
    sys.exit(3)
"""


def test_ctrl_c_checkpoints_and_resume_gives_the_uninterrupted_bytes(tmp_path):
    out = tmp_path / "stopped"
    p = subprocess.Popen([sys.executable, "-c", INTERRUPTED, str(out)], stdout=subprocess.PIPE,
                         text=True)
    assert p.stdout.readline().strip() == "started"
    p.send_signal(signal.SIGINT)
    rest, _ = p.communicate(timeout=120)
    assert p.returncode == 3, rest
    assert "checkpoint written" in rest and "axonjam.resume(" in rest
    r = axonjam.Run(out)
    assert not r.complete
    axonjam.resume(out, progress=False)
    direct = axonjam.run({"run.t_max_s": 60}, out=tmp_path / "direct", progress=False)
    a, b = files_of(direct.dir), files_of(out)
    assert sorted(a) == sorted(b)
    for name in a:
        assert a[name] == b[name], name


def test_membrane_frames_of_a_deformable_run(tmp_path):
    c = axonjam.Config().set("axon.deformable", True).set("run.t_max_s", 0.3)
    c.set("run.membrane_frame_interval_s", 0.1)
    r = axonjam.run(c, out=tmp_path / "d", progress=False, jobs=1)
    times = r.membrane_times
    assert np.allclose(times, [0.0, 0.1, 0.2, 0.3])
    m = r.membrane(-1)
    sim = axonjam.Simulation(c)
    sim.step(300)
    assert m.nodes.shape == sim.membrane_nodes.shape and m.nodes.dtype == np.float64
    assert np.allclose(m.nodes, sim.membrane_nodes, atol=1e-9)
    assert m.triangles.shape == sim.membrane_triangles.shape
    assert (m.triangles == sim.membrane_triangles).all()
    assert m.dilation.shape == (len(m.nodes),) and m.displacement.shape == m.nodes.shape
    R = c["axon.radius_nm"] * 1e-3
    rho = np.hypot(m.nodes[:, 1], m.nodes[:, 2])
    assert np.allclose(m.dilation, rho / R - 1, atol=1e-9)
    assert m.actin.shape[1] == 2 and len(m.actin) > 0
    assert m.time_s == pytest.approx(0.3)
    with pytest.raises(FileNotFoundError, match="deformable"):
        axonjam.run({"run.t_max_s": 0.1}, out=tmp_path / "f", progress=False).membrane()


THREADS_INTERRUPTED = r"""
import sys, threading, time, axonjam
out = sys.argv[1]
caught, started = {}, set()
def go(name):
    try:
        axonjam.run({"run.t_max_s": 600}, out=f"{out}/{name}", jobs=1,
                    progress=lambda s, t: started.add(name))
        caught[name] = "finished"
    except KeyboardInterrupt as e:
        caught[name] = "KeyboardInterrupt: " + str(e)
ts = [threading.Thread(target=go, args=(n,)) for n in ("a", "b")]
for t in ts:
    t.start()
try:
    while any(t.is_alive() for t in ts):
        if len(started) == 2:
            print("started", flush=True)
            started.clear()
        time.sleep(0.02)
except KeyboardInterrupt:
    pass
for t in ts:
    t.join()
for n in ("a", "b"):
    print(n, caught[n], flush=True)
"""


def test_ctrl_c_stops_runs_on_every_thread_with_their_checkpoints(tmp_path):
    p = subprocess.Popen([sys.executable, "-c", THREADS_INTERRUPTED, str(tmp_path)],
                         stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "started"
    p.send_signal(signal.SIGINT)
    rest, _ = p.communicate(timeout=120)
    assert p.returncode == 0, rest
    lines = dict(line.split(" ", 1) for line in rest.strip().splitlines() if line[:2] in ("a ", "b "))
    for n in ("a", "b"):
        assert lines[n].startswith("KeyboardInterrupt: interrupted at t = "), rest
        assert "checkpoint written" in lines[n]
        r = axonjam.Run(tmp_path / n)
        assert not r.complete and (r.dir / "checkpoint.bin").is_file()
    # the stop is over: a new run in the same process goes to its end
    assert axonjam.run({"run.t_max_s": 0.5}, out=tmp_path / "after", progress=False).complete


def test_bad_arguments_name_themselves(tmp_path, short):
    with pytest.raises(ValueError, match=r"seed = -3: expected an integer >= 0"):
        axonjam.run(short, out=tmp_path / "r", seed=-3, progress=False)
    with pytest.raises(ValueError, match=r"replicates = 0: expected an integer >= 1"):
        axonjam.reproduce("fig2", out=tmp_path / "p", replicates=0)
    assert not (tmp_path / "r").exists() and not (tmp_path / "p").exists()


def test_a_leak_under_leak_policy_warn_is_a_python_warning(tmp_path):
    """The dense default on a deformable axon loses its first bead through the membrane at
    3.25 s (docs/deformable-axon.md); with leak_policy = "warn" the run goes on."""
    c = axonjam.Config().set("axon.deformable", True).set("run.t_max_s", 4)
    c.set("run.leak_policy", "warn")
    with pytest.warns(RuntimeWarning, match=r"t = 3.250 s: bead \d+ .* outside the membrane"):
        r = axonjam.run(c, out=tmp_path / "d", progress=False, trajectory=False)
    assert r.complete and r.summary["max_leaked_beads"] > 0


def test_membrane_frames_of_a_stopped_run(tmp_path):
    def stop(step, total):
        if step > 300:
            raise RuntimeError("stop here")

    c = {"axon.deformable": True, "run.t_max_s": 2, "run.membrane_frame_interval_s": 0.1}
    with pytest.raises(RuntimeError, match="stop here"):
        axonjam.run(c, out=tmp_path / "p", progress=stop)
    r = axonjam.Run(tmp_path / "p")
    assert not r.complete
    times = r.membrane_times
    assert len(times) >= 4 and times[0] == 0.0 and times[3] == pytest.approx(0.3)
    assert r.membrane(-1).nodes.shape[1] == 3
    with pytest.raises(IndexError, match="membrane frame 99: the run has"):
        r.membrane(99)
