"""sweep → the conditions.csv DataFrame; the same sweep from a dict, TOML text and a file."""

import pandas as pd
import pytest

import axonjam

SPEC = {
    "name": "tiny",
    "replicates": 2,
    "base": {"run.t_max_s": 1},
    "axes": {"mitochondria.density_fraction": [0.3, 0.9]},
}

TEXT = """name = "tiny"
replicates = 2
[base]
"run.t_max_s" = 1
[axes]
"mitochondria.density_fraction" = [0.3, 0.9]
"""


def test_sweep_from_a_dict_gives_one_row_per_run(tmp_path):
    seen = []
    df = axonjam.sweep(SPEC, out=tmp_path / "s", jobs=2, trajectory=False,
                       progress=lambda done, total: seen.append((done, total)))
    assert isinstance(df, pd.DataFrame) and len(df) == 4
    assert seen[-1] == (4, 4) and all(t == 4 for _, t in seen)
    assert "mitochondria.density_fraction" in df.columns
    assert sorted(df["mitochondria.density_fraction"]) == [0.3, 0.3, 0.9, 0.9]
    assert df.attrs["dir"] == str(tmp_path / "s")
    # a rerun skips the complete runs and gives the same table
    again = axonjam.sweep(SPEC, out=tmp_path / "s", jobs=2, trajectory=False)
    pd.testing.assert_frame_equal(df, again)


def test_the_summary_line_is_printed_through_python_only_with_progress(tmp_path, capsys):
    axonjam.sweep(SPEC, out=tmp_path / "q", trajectory=False, progress=False)
    assert capsys.readouterr().out == ""
    axonjam.sweep(SPEC, out=tmp_path / "q", trajectory=False, progress=lambda d, t: None)
    assert "4 runs (2 points × 2 replicates): 4 complete" in capsys.readouterr().out


def test_text_and_file_give_the_dicts_runs(tmp_path):
    a = axonjam.sweep(SPEC, out=tmp_path / "a", trajectory=False)
    b = axonjam.sweep(TEXT, out=tmp_path / "b", trajectory=False)
    f = tmp_path / "tiny.toml"
    f.write_text(TEXT)
    c = axonjam.sweep(f, out=tmp_path / "c", trajectory=False)
    odd = tmp_path / "with=sign"
    odd.mkdir()
    (odd / "tiny.toml").write_text(TEXT)
    for given in (odd / "tiny.toml", str(odd / "tiny.toml")):
        d = axonjam.sweep(given, out=tmp_path / "d", trajectory=False, progress=False)
        assert len(d) == 4
    cols = [k for k in a.columns if k not in ("wall_s", "dir")]
    pd.testing.assert_frame_equal(a[cols], b[cols])
    pd.testing.assert_frame_equal(a[cols], c[cols])


def test_a_bad_sweep_names_the_key(tmp_path):
    with pytest.raises(axonjam.ConfigError, match="run.t_maxx"):
        axonjam.sweep({"replicates": 1, "base": {"run.t_maxx": 1}}, out=tmp_path / "x")


def test_reproduce_rejects_an_unknown_target(tmp_path):
    with pytest.raises(ValueError, match="fig9") as e:
        axonjam.reproduce("fig9", out=tmp_path / "r")
    assert "possible values: fig2" in str(e.value) and "\n" not in str(e.value)
    assert "--help" not in str(e.value)
