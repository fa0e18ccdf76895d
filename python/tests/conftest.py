"""Shared fixtures: the `axonjam` binary for the comparisons with the command line, and a
short configuration."""

import os
import shutil
from pathlib import Path

import pytest

import axonjam

REPO = Path(__file__).resolve().parents[2]


def cli_binary() -> str:
    """The command-line binary: $AXONJAM_BIN, else the workspace's newest build (release or
    debug), else the PATH's."""
    env = os.environ.get("AXONJAM_BIN")
    if env:
        return env
    built = [REPO / "target" / p / "axonjam" for p in ("release", "debug")]
    built = [p for p in built if p.is_file()]
    if built:
        return str(max(built, key=lambda p: p.stat().st_mtime))
    found = shutil.which("axonjam")
    if found is None:
        pytest.fail("no axonjam binary: set AXONJAM_BIN or run `cargo build --release`")
    return found


def require(module: str):
    """Imports a test tool; a missing one skips the test, or fails it under
    AXONJAM_REQUIRE_PYTHON=1 (as scripts/test sets), so CI cannot pass by skipping."""
    if os.environ.get("AXONJAM_REQUIRE_PYTHON") == "1":
        return __import__(module)
    return pytest.importorskip(module)


@pytest.fixture
def cli() -> str:
    return cli_binary()


@pytest.fixture
def short() -> axonjam.Config:
    """The dense default for 2 s (2,000 steps, 211 beads at the end)."""
    return axonjam.Config().set("run.t_max_s", 2)
