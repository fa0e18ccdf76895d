"""The README's Python example runs as written."""

import re
from pathlib import Path

from conftest import require

README = Path(__file__).resolve().parents[2] / "README.md"


def test_readme_python_example_runs(tmp_path, monkeypatch):
    require("matplotlib")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.chdir(tmp_path)
    blocks = re.findall(r"^```python\n(.*?)^```", README.read_text(), re.S | re.M)
    assert blocks, "README.md has a ```python block"
    code = blocks[0]
    assert len(code.strip().splitlines()) == 5
    scope: dict = {}
    exec(compile(code, "README.md", "exec"), scope)
    assert scope["run"].summary["steps"] == 10000
    assert (tmp_path / "runs" / "ten" / "summary.json").is_file()
    assert scope["sim"].steps == 1000
