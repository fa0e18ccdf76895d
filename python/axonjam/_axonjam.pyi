"""Type stubs of the extension module (crates/py). Users import these names from ``axonjam``."""

import os
from pathlib import Path
from typing import Any, Callable, Dict, Iterator, List, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

class ConfigError(ValueError):
    """A configuration axonjam refuses: the message names the key, the value and what is
    allowed (the command line's message)."""

class RunError(RuntimeError):
    """A run, sweep or reproduction that failed (the message says where and why)."""

Value = Union[bool, int, float, str, None]

class Config:
    """A configuration: the keys set (by a file or ``set``) over the embedded default (the
    paper's dense fixed axon). Dict-like: ``cfg["run.t_max_s"]``, ``cfg["run.t_max_s"] = 5``,
    ``del cfg[key]``, ``"seed" in cfg``, iteration over the dotted keys, ``items()``,
    ``to_dict()``.

    Keys and types are checked when set; ranges and the rules between keys when the
    configuration is used (``validate()``, ``run``, ``Simulation``), as the command line
    checks a file and its ``--set``."""

    name: str
    """Names the default run directory, ``runs/<name>-<hash>-seed<seed>``: the file's stem,
    or "default"."""

    def __init__(self, toml: Optional[str] = None) -> None:
        """The default, or the configuration in the TOML text ``toml``."""
    @staticmethod
    def from_file(path: Union[str, "os.PathLike[str]"]) -> "Config":
        """The configuration in a TOML file (errors name the file)."""
    def set(self, key: str, value: Value) -> "Config":
        """Sets a dotted key to a number, bool or str (None: back to its default); returns
        the config, so calls chain. Raises ConfigError for an unknown key or a wrong type."""
    def __getitem__(self, key: str) -> Any:
        """The value of a key, defaults filled in (None for an absent optional key); KeyError
        for an unknown key."""
    def __setitem__(self, key: str, value: Value) -> None: ...
    def __delitem__(self, key: str) -> None:
        """Puts a key back to its default (as ``set(key, None)``)."""
    def get(self, key: str, default: Any = None) -> Any: ...
    def __contains__(self, key: str) -> bool: ...
    def __iter__(self) -> Iterator[str]: ...
    def __len__(self) -> int: ...
    def keys(self) -> List[str]:
        """Every dotted key, in the order of ``axonjam config``."""
    def items(self) -> List[Tuple[str, Value]]: ...
    def to_dict(self) -> Dict[str, Value]:
        """``{dotted key: value}`` for every key."""
    def overrides(self) -> Dict[str, Value]:
        """The keys set explicitly (by the file or ``set``)."""
    def to_toml(self, comments: bool = False) -> str:
        """Every key as TOML (``Config(text)`` reads it back); ``comments``: one per key."""
    def validate(self) -> None:
        """Checks ranges and the rules between keys; raises ConfigError."""
    @staticmethod
    def describe(key: str) -> str:
        """The documentation of a key: meaning, unit, source."""
    def copy(self) -> "Config": ...
    def __eq__(self, other: object) -> bool: ...

class Simulation:
    """The engine stepped in-process. Every array is a fresh copy (writable; changing it
    changes nothing in the simulation), in µm, µm/s, N, J and s, x from the entrance."""

    def __init__(self, config: Optional[Config] = None, seed: Optional[int] = None) -> None:
        """At t = 0 with the first injection done; ``seed`` overrides the config's."""
    def step(self, n: int = 1) -> None:
        """Advances n steps with the GIL released (Ctrl-C checked every 1,000 steps). Raises
        RunError if the forces blow up (the state is then the step before's)."""
    @property
    def time(self) -> float:
        """Simulated time (s)."""
    @property
    def steps(self) -> int:
        """Steps done since t = 0."""
    @property
    def dt(self) -> float:
        """Time step (s)."""
    @property
    def finished(self) -> bool:
        """Whether a run would stop here (t ≥ t_max, or emptied)."""
    @property
    def config(self) -> Config: ...
    @property
    def n_beads(self) -> int: ...
    @property
    def n_mitochondria(self) -> int: ...
    @property
    def positions(self) -> npt.NDArray[np.float64]:
        """(N, 3) bead positions, µm."""
    @property
    def velocities(self) -> npt.NDArray[np.float64]:
        """(N, 3) bead velocities of the last step, µm/s."""
    @property
    def chain_ids(self) -> npt.NDArray[np.uint64]:
        """(N,) id of each bead's mitochondrion."""
    @property
    def bead_ids(self) -> npt.NDArray[np.uint64]:
        """(N,) id of each bead."""
    @property
    def directions(self) -> npt.NDArray[np.int8]:
        """(N,) +1 anterograde, −1 retrograde."""
    @property
    def motion(self) -> List[str]:
        """Each bead's motion: "run", "pause" or "docked"."""
    @property
    def bonds(self) -> npt.NDArray[np.uint32]:
        """(M, 2) bonded bead indices."""
    @property
    def membrane_nodes(self) -> npt.NDArray[np.float64]:
        """(M, 3) membrane node positions, µm."""
    @property
    def membrane_triangles(self) -> npt.NDArray[np.uint32]:
        """(T, 3) node indices of the membrane's triangles."""
    def forces(self) -> Dict[str, Dict[str, Any]]:
        """Per-term forces (N) and energies (J) on the current state, as ``axonjam forces``:
        ``{"beads": {spring, bend, steric, wca, tether: (N, 3)}, "membrane": {bending, area,
        spectrin, actin, wca: (M, 3)}, "energy": {term: float}}``."""
    def observe(self) -> Dict[str, Union[int, float]]:
        """The observables now, as a row of timeseries.csv (speeds in units of v0 = 0.5 µm/s)."""
    def state_json(self) -> str:
        """The state as the force-check JSON of ``axonjam forces`` (reduced units)."""

class Trajectory:
    path: Path
    def __init__(self, run_dir: str) -> None: ...
    def __len__(self) -> int: ...
    def frame(self, i: int) -> Dict[str, Any]: ...

ProgressCallback = Optional[Callable[[int, int], Any]]

def run(
    config: Config,
    out: Optional[str],
    seed: Optional[int],
    trajectory: bool,
    force: bool,
    jobs: Optional[int],
    progress: ProgressCallback,
) -> str: ...
def resume(dir: str, jobs: Optional[int], progress: ProgressCallback) -> str: ...
def extend(dir: str, t_max_s: float, jobs: Optional[int], progress: ProgressCallback) -> str: ...
def sweep(
    spec: Union[str, Dict[str, Any]],
    out: Optional[str],
    jobs: Optional[int],
    trajectory: bool,
    aggregate_only: bool,
    progress: ProgressCallback,
) -> str: ...
def reproduce(args: List[str]) -> None: ...
def membrane_frame_times(dir: str) -> List[Tuple[float, Path]]: ...
def read_membrane(path: str) -> Dict[str, Any]: ...
