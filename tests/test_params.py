"""Parameter files, presets, hashes and valid ranges (issue 10, items 1 and 4)."""
import dataclasses
import os

import pytest
from typer.testing import CliRunner

from pantotaichi.params import (DEFAULT_PRESET, GROUPS, Parameters, field_info, load, params_hash, preset_names,
                                to_toml)
from pantotaichi_cli.main import app

SHORT = ["--engine", "numpy", "--dt", "2e-4", "--t-end", "3.05", "--window-start", "3.0"]


def test_default_preset_is_the_builtin_set():
    eff = load()
    assert eff.label == DEFAULT_PRESET == "line-test"
    assert eff.params == Parameters() and eff.origins == {}
    assert load("line-test").hash == params_hash(Parameters())


def test_every_field_has_unit_source_and_a_range_holding_its_default():
    p = Parameters()
    for group in GROUPS:
        for f in dataclasses.fields(getattr(p, group)):
            info = field_info(group, f.name)
            assert info["unit"] and info["source"], f"{group}.{f.name}"
            value = getattr(getattr(p, group), f.name)
            if info["range"] is None:      # a data file (default: none) or a word among its choices
                assert ("file" in info and value is None) or value in info["choices"], f"{group}.{f.name}"
                continue
            for v in (value if isinstance(value, tuple) else (value,)):
                assert info["range"].contains(float(v)), f"{group}.{f.name} = {v}"


def test_toml_round_trip_keeps_every_value(tmp_path):
    for name in preset_names():
        eff = load(name)
        path = tmp_path / f"{name}.toml"
        path.write_text(to_toml(eff))
        back = load(str(path))
        assert back.params == eff.params and back.hash == eff.hash


def test_partial_file_on_a_preset_keeps_the_rest(tmp_path):
    path = tmp_path / "myline.toml"
    path.write_text('preset = "span-8.5"\n[line]\nbending_stiffness = 1.7e5\n[contact]\nstiffness = 5e4\n')
    eff = load(str(path))
    base = load("span-8.5").params
    assert eff.params.line.bending_stiffness == 1.7e5 and eff.params.contact.stiffness == 5e4
    assert eff.params.line.span == 8.5 and eff.params.line.support_stiffness == base.line.support_stiffness
    assert eff.params.pantograph == base.pantograph
    assert eff.origin("line", "bending_stiffness") == str(path)
    assert eff.origin("line", "span") == "preset span-8.5"
    assert eff.origin("line", "mass_per_length") == "default"
    assert eff.hash != load("span-8.5").hash


@pytest.mark.parametrize("text, match", [
    ("[lin]\nspan = 8\n", "unknown table in bad.toml 'lin' (did you mean 'line'?)"),
    ("[line]\nspam = 8\n", "unknown parameter of [line] 'spam' (did you mean 'span'?)"),
    ("[line]\nspan = 'long'\n", "line.span: 'long' is not a number"),
    ('preset = "span-85"\n', "unknown parameter preset 'span-85' (did you mean 'span-8.5'?)"),
    ("[line\n", "malformed TOML"),
    ("[lumped]\nmasses = [1.0, 2.0]\n", "lumped.masses needs a list of 3 numbers"),
    ("[friction]\nmu_min = 0.9\n", "friction.mu_min = 0.9 is above friction.mu_max = 0.78"),
])
def test_malformed_parameter_files(tmp_path, text, match):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ValueError) as err:
        load(str(path))
    assert match in str(err.value) and "\n" not in str(err.value)


# one out-of-range value per parameter group: the error names the value, the range and the file
@pytest.mark.parametrize("group, line, match", [
    ("line", "support_stiffness = -5.0", "line.support_stiffness = -5 N/m is outside the valid range [1000, 1e+09] N/m"),
    ("contact", "stiffness = 0.0", "contact.stiffness = 0 N/m is outside the valid range [1000, 1e+08] N/m"),
    ("pantograph", "strip_mass = 0.0", "pantograph.strip_mass = 0 kg is outside the valid range [0.05, 50] kg"),
    ("lumped", "masses = [10.0, -1.0, 15.0]", "lumped.masses = (10.0, -1.0, 15.0) kg is outside the valid range"),
    ("friction", "baseline_mu = 2.5", "friction.baseline_mu = 2.5 is outside the valid range [0, 2]"),
    ("support", "height_amplitude = 0.5", "support.height_amplitude = 0.5 m is outside the valid range [0, 0.05] m"),
])
def test_out_of_range_value_in_each_group(tmp_path, group, line, match):
    path = tmp_path / "p.toml"
    path.write_text(f"[{group}]\n{line}\n")
    with pytest.raises(ValueError, match=None) as err:
        load(str(path))
    assert match in str(err.value) and str(path) in str(err.value)


def _one_line_error(res, match):
    assert res.exit_code == 2, res.output
    lines = [x for x in res.stderr.splitlines() if x.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: ") and match in lines[0], res.stderr


OUT = {"run": ["--mcap", "out.mcap"], "sweep": ["--csv", "out.csv", "--no-progress"], "validate": []}


@pytest.mark.parametrize("args, match", [
    (["run", "--speed", "5000"], "speed = 5000 km/h is outside the valid range (0, 400] km/h (--speed)"),
    (["sweep", "--set", "speed=5000"], "speed = 5000 km/h is outside the valid range (0, 400] km/h (--set speed)"),
    (["sweep", "--set", "line.support_stiffness=6e4,-1"],
     "line.support_stiffness = -1 N/m is outside the valid range [1000, 1e+09] N/m (--set line.support_stiffness)"),
    (["sweep", "--set", "friction_seed=-1"], "friction_seed = -1 is outside the valid range"),
    (["sweep", "--param", "friction.mu_max=3"], "friction.mu_max = 3 is outside the valid range [0, 2] (--param)"),
    (["run", "--params", "nope"], "unknown parameter preset (or a .toml file) 'nope'"),
    (["validate", "--params", "missing.toml"], "parameter file not found: missing.toml"),
])
def test_bad_values_are_refused_before_anything_runs(tmp_path, monkeypatch, args, match):
    monkeypatch.chdir(tmp_path)
    extra = [*SHORT, *OUT[args[0]]] if args[0] != "validate" else []
    _one_line_error(CliRunner().invoke(app, [*args, *extra]), match)
    assert os.listdir(tmp_path) == []


def test_params_command_toml_then_run_with_it(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    res = CliRunner().invoke(app, ["params", "--params", "span-8.5", "--toml"])
    assert res.exit_code == 0, res.output
    (tmp_path / "myline.toml").write_text(res.stdout.replace("bending_stiffness = 220000.0",
                                                             "bending_stiffness = 180000.0"))
    eff = load("myline.toml")
    assert eff.params.line.span == 8.5 and eff.params.line.bending_stiffness == 1.8e5
    res = CliRunner().invoke(app, ["run", *SHORT, "--params", "myline.toml", "--json"])
    assert res.exit_code == 0, res.output
    import json
    out = json.loads(res.stdout)
    assert out["params"]["hash"] == eff.hash and out["instances"][0]["status"] == "ok"
    res = CliRunner().invoke(app, ["params", "--params", "myline.toml", "--json"])
    data = json.loads(res.stdout)
    row = next(r for r in data["rows"] if r["name"] == "bending_stiffness")
    assert row["origin"] == "myline.toml" and row["unit"] == "N m^2" and data["hash"] == eff.hash
