"""axonjam: mitochondrial traffic in axons (Noerr et al.), from Python.

The simulator is the Rust engine of the ``axonjam`` command; this package calls the same code, so
a run from Python writes the same files, byte for byte, as ``axonjam run`` with the same
configuration and seed.

>>> import axonjam
>>> cfg = axonjam.Config().set("run.t_max_s", 5)
>>> run = axonjam.run(cfg, out="runs/quick")
>>> run.timeseries[["t_s", "mean_abs_vx"]].tail(1)   # mean |v_x| in units of v0
>>> run.summary["relief_time_s"]

Units: physical (µm, s, µm/s, N, J), with one exception kept from the files: the speed
observables of ``timeseries.csv``, ``summary.json``, ``conditions.csv`` and
``Simulation.observe()`` (``mean_abs_vx``, ``mean_speed``, …) are in units of the free speed
v0 = 0.5 µm/s. Positions have x measured from the entrance (0 … L along the axon), as in
``tracks.csv`` and the membrane files.

Arrays are fresh copies (writable, owned by you): changing one changes nothing in a simulation
or a file.

Long calls (``run``, ``resume``, ``extend``, ``sweep``, ``reproduce``, ``Simulation.step``)
release the GIL, so runs in threads proceed together; Ctrl-C (``KeyboardInterrupt``) makes a run
write its checkpoint and stop (``resume`` continues it).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterator, List, Mapping, Optional, Sequence, Union, overload

import numpy as np
import pandas as pd

from . import _axonjam
from ._axonjam import Config, ConfigError, RunError, __version__

__all__ = [
    "Config",
    "ConfigError",
    "Frame",
    "Membrane",
    "Run",
    "RunError",
    "Simulation",
    "Trajectory",
    "__version__",
    "extend",
    "reproduce",
    "resume",
    "run",
    "sweep",
]

PathLike = Union[str, "os.PathLike[str]"]
Progress = Union[bool, Callable[[int, int], Any], None]


def __dir__() -> List[str]:
    return sorted(__all__)


def _config_from_state(text: str, name: str) -> Config:
    """Rebuilds a pickled Config (``Config.__reduce__``)."""
    c = Config(text)
    c.name = name
    return c


def _as_config(config: Union[Config, PathLike, Mapping[str, Any], None]) -> Config:
    """A Config from a Config, a TOML file, a ``{dotted key: value}`` mapping or None (the
    default)."""
    if config is None:
        return Config()
    if isinstance(config, Config):
        return config
    if isinstance(config, Mapping):
        c = Config()
        for k, v in config.items():
            c.set(k, v)
        return c
    return Config.from_file(os.fspath(config))


class Simulation(_axonjam.Simulation):
    """The engine stepped in-process, without files.

    ``Simulation(config=None, seed=None)``: ``config`` as for ``run`` (a Config, a TOML file, a
    ``{dotted key: value}`` mapping, or None for the default); ``seed`` overrides the config's.
    It starts at t = 0 with its first injection done; ``step(n)`` advances it with the GIL
    released (Ctrl-C checked every 1,000 steps on the main thread).

    Arrays (``positions``, ``velocities``, ``chain_ids``, ``bead_ids``, ``directions``,
    ``bonds``, ``membrane_nodes``, ``membrane_triangles``) are fresh copies, in µm and µm/s with
    x from the entrance; ``forces()`` gives every term in N and J, ``observe()`` a row of
    ``timeseries.csv`` (speeds in units of v0), ``state_json()`` the force-check JSON."""

    def __new__(cls, config=None, seed: Optional[int] = None):
        return super().__new__(cls, None if config is None else _as_config(config),
                               _check_seed(seed))


def _check_seed(seed: Optional[int]) -> Optional[int]:
    """The seed as given, or a ValueError naming it."""
    if seed is None:
        return None
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed = {seed!r}: expected an integer >= 0")
    return int(seed)


class _Bar:
    """A tqdm bar fed by ``(done, total)`` callbacks, drawn at the first one (so it knows its
    total, and a call refused before it starts draws nothing); nothing when ``progress`` is
    False; a callable ``progress`` is called instead."""

    def __init__(self, progress: Progress, unit: str, desc: Optional[str] = None):
        self.bar = None
        self.tqdm = None
        self.unit, self.desc = unit, desc
        self.user: Optional[Callable[[int, int], Any]] = None
        if callable(progress):
            self.user = progress
        elif progress:
            try:
                from tqdm.auto import tqdm
            except ImportError:  # tqdm is a dependency; a stripped environment shows nothing
                tqdm = None
            self.tqdm = tqdm
        self.callback = self._update if (self.tqdm is not None or self.user) else None

    def _update(self, done: int, total: int) -> None:
        if self.user is not None:
            self.user(done, total)
            return
        if self.bar is None:
            self.bar = self.tqdm(total=total, unit=self.unit, desc=self.desc)
        if self.bar.total != total:
            self.bar.total = total
        self.bar.n = done
        self.bar.refresh()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


@dataclass(frozen=True)
class Frame:
    """One trajectory frame. ``positions`` (N, 3) float64 µm; ``chain_ids`` (N,) uint32 (the
    low 32 bits of each bead's mitochondrion id); ``directions`` (N,) int8, +1 anterograde,
    −1 retrograde; ``bonds`` (M, 2) uint32 bead indices; ``diameter`` (N,) float32 µm.
    Positions are stored in the file as float32."""

    time_s: float
    step: int
    positions: np.ndarray
    chain_ids: np.ndarray
    directions: np.ndarray
    bonds: np.ndarray
    diameter: np.ndarray


class Trajectory(Sequence[Frame]):
    """The frames of a run's ``trajectory.gsd``: ``len``, indexing (negative from the end),
    slices and iteration, each frame read on access."""

    def __init__(self, run_dir: PathLike):
        self._t = _axonjam.Trajectory(os.fspath(run_dir))
        self.path = Path(self._t.path)

    def __len__(self) -> int:
        return len(self._t)

    @overload
    def __getitem__(self, i: int) -> Frame: ...

    @overload
    def __getitem__(self, i: slice) -> List[Frame]: ...

    def __getitem__(self, i):
        if isinstance(i, slice):
            return [self[k] for k in range(*i.indices(len(self)))]
        return Frame(**self._t.frame(int(i)))

    def __iter__(self) -> Iterator[Frame]:
        for k in range(len(self)):
            yield self[k]

    @property
    def times(self) -> np.ndarray:
        """The frame times (s)."""
        return np.array([f.time_s for f in self])

    def __repr__(self) -> str:
        return f"Trajectory({str(self.path)!r}, {len(self)} frames)"


@dataclass(frozen=True)
class Membrane:
    """One membrane frame of a deformable axon. ``nodes`` (M, 3) float64 µm; ``triangles``
    (T, 3) uint32; ``actin`` (A, 2) uint32 (the actin ring bonds); ``dilation`` (M,) float64,
    ρ/R(x) − 1 of each node; ``displacement`` (M, 3) float64 µm from its rest position."""

    time_s: float
    nodes: np.ndarray
    triangles: np.ndarray
    actin: np.ndarray
    dilation: np.ndarray
    displacement: np.ndarray


class Run:
    """A run directory: its files as pandas tables, dicts and numpy arrays.

    ``Run(dir)`` (or ``Run.open(dir)``) opens a complete run, or a partial one (stopped or
    running; then ``complete`` is False and the tables hold what was written by the last
    checkpoint)."""

    def __init__(self, dir: PathLike):
        self.dir = Path(dir)
        if not (self.dir / "config.toml").is_file():
            raise FileNotFoundError(f"{self.dir}: no config.toml (is this a run directory?)")

    @classmethod
    def open(cls, dir: PathLike) -> "Run":
        return cls(dir)

    @property
    def complete(self) -> bool:
        """Whether the run finished (``summary.json`` exists)."""
        return (self.dir / "summary.json").is_file()

    def _file(self, name: str) -> Path:
        for p in (self.dir / name, self.dir / (name + ".part")):
            if p.is_file():
                return p
        raise FileNotFoundError(f"{self.dir}: no {name}")

    def _csv(self, name: str) -> pd.DataFrame:
        return pd.read_csv(self._file(name))

    @property
    def summary(self) -> dict:
        """``summary.json`` (relief time, counts, wall time, track metrics …)."""
        with open(self._file("summary.json")) as f:
            return json.load(f)

    @property
    def config(self) -> Config:
        """The resolved configuration the run used (``config.toml``)."""
        return Config.from_file(os.fspath(self.dir / "config.toml"))

    @property
    def timeseries(self) -> pd.DataFrame:
        """``timeseries.csv``: one row per sample (t_s, n_beads, mean_abs_vx, nematic_order …)."""
        return self._csv("timeseries.csv")

    @property
    def chain_lengths(self) -> pd.DataFrame:
        """``chain_lengths.csv``: t_s, length (beads), count of mitochondria of that length."""
        return self._csv("chain_lengths.csv")

    @property
    def tracks(self) -> pd.DataFrame:
        """``tracks.csv``: one row per mitochondrion per frame (x_um, v_x_um_per_s, state,
        motion …)."""
        return self._csv("tracks.csv")

    @property
    def lineage(self) -> pd.DataFrame:
        """``lineage.csv``: fission, fusion and exit-split events with parent and child ids."""
        return self._csv("lineage.csv")

    @property
    def radius_profile(self) -> pd.DataFrame:
        """``radius_profile.csv`` (deformable axon): mean and max radius and dilation along x."""
        return self._csv("radius_profile.csv")

    @property
    def density_profile(self) -> pd.DataFrame:
        """``density_profile.csv`` (steady traffic)."""
        return self._csv("density_profile.csv")

    @property
    def jams(self) -> pd.DataFrame:
        """``jams.csv`` (steady traffic)."""
        return self._csv("jams.csv")

    @property
    def trajectory(self) -> Trajectory:
        """The trajectory frames (``trajectory.gsd``)."""
        return Trajectory(self.dir)

    @property
    def membrane_times(self) -> np.ndarray:
        """The membrane frame times (s) of a deformable axon (empty for a fixed one)."""
        return np.array([t for t, _ in _axonjam.membrane_frame_times(os.fspath(self.dir))])

    def membrane(self, frame: int = -1) -> Membrane:
        """Membrane frame ``frame`` (negative from the end) of a deformable axon."""
        files = _axonjam.membrane_frame_times(os.fspath(self.dir))
        if not files:
            raise FileNotFoundError(
                f"{self.dir}: no membrane frames (membrane.pvd; only a deformable axon has them)"
            )
        if not -len(files) <= frame < len(files):
            raise IndexError(f"membrane frame {frame}: the run has {len(files)} membrane frames")
        _, path = files[frame]
        return Membrane(**_axonjam.read_membrane(os.fspath(path)))

    def __repr__(self) -> str:
        state = "complete" if self.complete else "partial"
        return f"Run({str(self.dir)!r}, {state})"


def run(
    config: Union[Config, PathLike, Mapping[str, Any], None] = None,
    out: Optional[PathLike] = None,
    seed: Optional[int] = None,
    progress: Progress = True,
    trajectory: bool = True,
    force: bool = False,
    jobs: Optional[int] = None,
) -> Run:
    """Runs one simulation into its directory, as ``axonjam run`` does, and returns the Run.

    ``config``: a Config, a TOML file, a ``{dotted key: value}`` mapping, or None (the embedded
    default, the paper's dense fixed axon). ``out``: the run directory (default
    ``runs/<name>-<hash of the resolved config>-seed<seed>``, as the command line's). ``seed``
    overrides the config's. ``progress``: a progress bar (tqdm), False for none, or a callable
    ``f(step, total)``. ``trajectory``: write ``trajectory.gsd``. ``force``: replace a run already
    in ``out`` (every file of it is removed); without it a directory holding a run is refused.
    ``jobs``: threads for the membrane forces (results do not depend on it; default all cores).

    Raises ConfigError for a refused configuration, RunError for a failed run,
    KeyboardInterrupt (after writing the checkpoint) on Ctrl-C."""
    cfg = _as_config(config)
    seed = _check_seed(seed)
    bar = _Bar(progress, "step", "axonjam run")
    try:
        d = _axonjam.run(
            cfg,
            None if out is None else os.fspath(out),
            seed,
            trajectory,
            force,
            jobs,
            bar.callback,
        )
    finally:
        bar.close()
    return Run(d)


def resume(dir: PathLike, progress: Progress = True, jobs: Optional[int] = None) -> Run:
    """Continues the stopped, killed or failed run in ``dir`` from its checkpoint; the finished
    directory is the one an uninterrupted run writes."""
    bar = _Bar(progress, "step", "axonjam resume")
    try:
        d = _axonjam.resume(os.fspath(dir), jobs, bar.callback)
    finally:
        bar.close()
    return Run(d)


def extend(
    dir: PathLike, t_max_s: float, progress: Progress = True, jobs: Optional[int] = None
) -> Run:
    """Continues the complete run in ``dir`` to the later end ``t_max_s`` (the result is the run
    a direct run to ``t_max_s`` writes)."""
    t_max_s = float(t_max_s)
    bar = _Bar(progress, "step", "axonjam extend")
    try:
        d = _axonjam.extend(os.fspath(dir), t_max_s, jobs, bar.callback)
    finally:
        bar.close()
    return Run(d)


def sweep(
    spec: Union[PathLike, str, Mapping[str, Any]],
    out: Optional[PathLike] = None,
    jobs: Optional[int] = None,
    trajectory: bool = True,
    progress: Progress = True,
) -> pd.DataFrame:
    """Runs a sweep (replicates × a parameter grid; docs/sweeps.md) and returns its
    ``conditions.csv``: one row per complete run, the swept keys and the run's observables.

    ``spec``: a sweep file, its TOML text, or the same as a dict, e.g.
    ``{"replicates": 3, "base": {"run.t_max_s": 5},
    "axes": {"mitochondria.density_fraction": [0.3, 0.9]}}``. ``out``: the sweep directory
    (default ``sweeps/<name>``); a rerun skips complete runs and continues partial ones.
    ``jobs``: runs in parallel (default all cores). ``progress``: a bar of the runs (tqdm),
    False, or a callable ``f(runs done, runs in all)``. The DataFrame's ``attrs["dir"]`` is
    the sweep directory."""
    if isinstance(spec, Mapping):
        arg: Any = dict(spec)
    elif isinstance(spec, str) and not os.path.isfile(spec) and ("\n" in spec or "=" in spec):
        arg = spec
    else:
        arg = Path(spec)
    bar = _Bar(progress, "run", "axonjam sweep")
    try:
        d = _axonjam.sweep(
            arg, None if out is None else os.fspath(out), jobs, trajectory, False, bar.callback
        )
    finally:
        bar.close()
    df = pd.read_csv(Path(d) / "conditions.csv")
    df.attrs["dir"] = d
    return df


def reproduce(
    targets: Union[str, Sequence[str]] = "all",
    out: PathLike = "reproduction",
    replicates: Optional[int] = None,
    jobs: Optional[int] = None,
    adaptive: bool = False,
) -> Path:
    """Reruns the paper (``axonjam reproduce``): the presets as resumable sweeps under ``out``,
    the figures, and ``out/REPRODUCTION.md``. ``targets``: fig2, fig3, fig4, fig5, fig6, s2,
    s3, protocol, all, movies, atlas, fundamental, biology (one or several). Returns ``out``."""
    if replicates is not None and (isinstance(replicates, bool) or int(replicates) < 1):
        raise ValueError(f"replicates = {replicates!r}: expected an integer >= 1")
    if jobs is not None and (isinstance(jobs, bool) or int(jobs) < 1):
        raise ValueError(f"jobs = {jobs!r}: expected an integer >= 1")
    args = [targets] if isinstance(targets, str) else list(targets)
    args += ["--out", os.fspath(out)]
    if replicates is not None:
        args += ["--replicates", str(int(replicates))]
    if jobs is not None:
        args += ["--jobs", str(int(jobs))]
    if adaptive:
        args.append("--adaptive")
    _axonjam.reproduce(args)
    return Path(out)
