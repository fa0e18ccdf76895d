"""Config: defaults, set/get, errors as the command line words them, round trips."""

import pickle
import subprocess

import pytest

import axonjam


def test_default_values_are_the_papers():
    c = axonjam.Config()
    assert c["run.dt_s"] == 1e-3
    assert c["run.t_max_s"] == 30.0
    assert c["mitochondria.beads_per_mitochondrion"] == 5
    assert c["axon.deformable"] is False
    assert c["seed"] == 1
    assert c.overrides() == {}
    assert len(c) == len(c.keys()) == len(list(c)) > 50
    assert "run.t_max_s" in c and "run.t_max" not in c


def test_set_chains_and_item_access():
    c = axonjam.Config().set("run.t_max_s", 5).set("protocol.exit", "far")
    c["axon.deformable"] = True
    assert c["run.t_max_s"] == 5.0 and isinstance(c["run.t_max_s"], float)
    assert c["protocol.exit"] == "far"
    assert c["axon.deformable"] is True
    assert c.overrides() == {"run.t_max_s": 5, "protocol.exit": "far", "axon.deformable": True}
    c.set("run.t_max_s", None)
    assert c["run.t_max_s"] == 30.0
    assert c.get("no.such_key", 7) == 7


def test_numpy_scalars_are_accepted():
    import numpy as np
    c = axonjam.Config().set("run.t_max_s", np.float64(2.5)).set("seed", np.int64(3))
    assert c["run.t_max_s"] == 2.5 and c["seed"] == 3


@pytest.mark.parametrize(
    "key, value, message",
    [
        ("run.t_max", 3, "unknown key `run.t_max` (allowed in [run]: dt_s, t_max_s,"),
        ("nosection.x", 3, "unknown key `nosection`"),
        ("run.t_max_s", "x", 'run.t_max_s = "x": expected a number'),
        ("axon.deformable", 1, "axon.deformable = 1: expected true or false"),
        ("protocol.exit", "sideways", 'protocol.exit = "sideways": expected one of'),
    ],
)
def test_set_refuses_with_the_cli_message(key, value, message):
    c = axonjam.Config()
    with pytest.raises(axonjam.ConfigError) as e:
        c.set(key, value)
    assert message in str(e.value)
    assert isinstance(e.value, ValueError)
    assert c.overrides() == {}, "a refused set changes nothing"


def test_unknown_key_lookup_is_a_key_error():
    with pytest.raises(KeyError, match="unknown key"):
        axonjam.Config()["run.t_max"]


def test_set_refuses_a_value_that_is_no_config_value():
    with pytest.raises(TypeError, match="run.t_max_s: a list"):
        axonjam.Config().set("run.t_max_s", [1, 2])


def test_ranges_are_checked_by_validate_with_the_cli_message(cli):
    c = axonjam.Config().set("run.dt_s", -1)
    with pytest.raises(axonjam.ConfigError) as e:
        c.validate()
    out = subprocess.run(
        [cli, "run", "--set", "run.dt_s=-1", "--out", "/nonexistent/never"],
        capture_output=True,
        text=True,
    )
    assert out.returncode != 0
    assert out.stderr.strip() == f"error: {e.value}"


def test_file_errors_name_the_file(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("[run]\nt_max_s = true\n")
    with pytest.raises(axonjam.ConfigError, match=r"bad.toml: run.t_max_s = true: expected a number"):
        axonjam.Config.from_file(str(p))
    with pytest.raises(axonjam.ConfigError, match="TOML syntax error at line 1"):
        axonjam.Config("[run")


def test_toml_round_trip_and_file_name(tmp_path):
    c = axonjam.Config().set("run.t_max_s", 4).set("lifecycle.fission_rate_per_s", 0.1)
    text = c.to_toml()
    back = axonjam.Config(text)
    assert back == c and back.to_dict() == c.to_dict()
    p = tmp_path / "dense.toml"
    p.write_text(text)
    f = axonjam.Config.from_file(str(p))
    assert f == c and f.name == "dense"
    commented = c.to_toml(comments=True)
    assert commented.count("#") > len(c) // 2 and axonjam.Config(commented) == c


def test_default_toml_is_the_cli_default(cli):
    printed = subprocess.run([cli, "config"], capture_output=True, text=True, check=True).stdout
    assert axonjam.Config(printed) == axonjam.Config()


def test_pickle_keeps_keys_and_name():
    c = axonjam.Config().set("run.t_max_s", 4)
    c.name = "mine"
    d = pickle.loads(pickle.dumps(c))
    assert d == c and d.name == "mine"


def test_describe_gives_the_keys_documentation():
    assert "s" in axonjam.Config.describe("run.dt_s")
    with pytest.raises(axonjam.ConfigError):
        axonjam.Config.describe("run.nope")


def test_del_puts_a_key_back_and_a_file_name_gets_a_hint():
    c = axonjam.Config().set("run.t_max_s", 4)
    del c["run.t_max_s"]
    assert c["run.t_max_s"] == 30.0 and c.overrides() == {}
    with pytest.raises(axonjam.ConfigError, match=r'for a file: Config.from_file\("my.toml"\)'):
        axonjam.Config("my.toml")


def test_repr_shows_name_and_keys_set():
    c = axonjam.Config().set("run.t_max_s", 3)
    assert repr(c) == "Config(name=\"default\", set={'run.t_max_s': 3})"
