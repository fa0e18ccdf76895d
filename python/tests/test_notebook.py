"""The example notebook runs headless from top to bottom (a failing cell fails the test)."""

from pathlib import Path

from conftest import require

NOTEBOOK = Path(__file__).resolve().parents[2] / "examples" / "axonjam.ipynb"


def test_example_notebook_executes(tmp_path, monkeypatch):
    nbformat = require("nbformat")
    nbclient = require("nbclient")
    # the kernel draws with matplotlib's inline backend (PNG outputs), not a backend from the
    # environment
    monkeypatch.delenv("MPLBACKEND", raising=False)
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(
        nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    )
    client.execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(images) == 4, "the speed, snapshot, sweep and in-process figures"
    assert (tmp_path / "runs" / "dense-default" / "summary.json").is_file()
    assert (tmp_path / "sweeps" / "density" / "conditions.csv").is_file()
