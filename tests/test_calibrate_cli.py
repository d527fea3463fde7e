"""``pantotaichi calibrate`` from the command line: its outputs, and bad input.

Bad input (issue 10 item 3): one ``error:`` line on stderr, exit code 2, nothing on stdout
and nothing in ``--out`` — checked before anything runs. The one real run is tiny (2
elements per span, 0.3 s of running, 4 scan points, 1 seed, no refinement) and fits
statistics the model produced at a known rms (a direct ``simulate``, not the calibration's
path) that lies on the profile's grid, so the command must return exactly that value.
"""
from __future__ import annotations

import csv
import json
import os

from dataclasses import replace

import pytest
from typer.testing import CliRunner

from pantotaichi import simulate
from pantotaichi.config import EngineConfig
from pantotaichi.model import InstanceSpec, Timeline, build_model
from pantotaichi.params import KMH, load
from pantotaichi_cli.main import app

TARGETS = """name = "tiny"
[[case]]
name = "80 km/h"
speed = 80
t_end = 3.3
window_start = 3.1
[case.statistics]
min = 69.64
max = 165.83
mean = 104.03
std = { value = 21.03, weight = 2 }
lp20_std = 18.0
"""
FAST = ["--dt", "2e-4", "--elements-per-span", "2", "--seeds", "1", "--n-scan", "4", "--no-refine",
        "--profile-points", "3", "--no-progress"]
FREE = ["--free", "line.wire_irregularity_rms=0:4e-3"]


TRUTH = 2e-3
"""The rms [m] the synthetic targets come from: the middle of ``FREE``'s box, one of the three
profile points (0, 2, 4 mm), and not the start (the default 2.5 mm)."""
STATS = ("min", "max", "mean", "std", "lp20_std")


@pytest.fixture
def targets(tmp_path):
    path = tmp_path / "targets.toml"
    path.write_text(TARGETS)
    return path


def synthetic_targets() -> dict:
    """TARGETS' statistics as the model gives them at rms = TRUTH: the one seed the command
    runs (2026), its dt and mesh, Taichi with the command's defaults."""
    base = load().params
    truth = replace(base, line=replace(base.line, wire_irregularity_rms=TRUTH))
    model = build_model([InstanceSpec(speed=80 * KMH, height_seed=2026, friction_seed=2026)], truth,
                        elements_per_span=2, timeline=Timeline(t_end=3.3, window_start=3.1))
    res = simulate(model, "taichi", EngineConfig(dt=2e-4, snapshot_every=0), extended=True)[0]
    return {k: float(res.indices[k]) for k in STATS}


def test_recovers_a_known_value_and_writes_its_outputs(tmp_path):
    """The command returns TRUTH exactly with J = 0: a candidate's statistics are bitwise those
    of the same instance run alone (fast math off, per-instance arithmetic independent of the
    batch, tests/test_calibrate.py), and TOML round-trips a float's repr exactly."""
    measured = synthetic_targets()
    text = TARGETS.split("[case.statistics]")[0] + "[case.statistics]\n" + "".join(
        f"{k} = {{ value = {v!r}, weight = 2 }}\n" if k == "std" else f"{k} = {v!r}\n" for k, v in measured.items())
    targets = tmp_path / "targets.toml"
    targets.write_text(text)
    out = tmp_path / "calib"
    res = CliRunner().invoke(app, ["calibrate", str(targets), *FREE, *FAST, "--out", str(out), "--json"])
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert sorted(os.listdir(out)) == sorted(["calibration.json", "calibrated.toml", "residuals.csv",
                                              "candidates.csv", "profile.png"])
    assert data["best"]["values"] == {"line.wire_irregularity_rms": TRUTH}
    assert data["best"]["J"] == 0.0
    # the calibrated file loads back to the same parameter set
    eff = load(str(out / "calibrated.toml"))
    assert eff.hash == data["params"]["hash"]
    assert eff.params.line.wire_irregularity_rms == data["best"]["values"]["line.wire_irregularity_rms"]
    rows = list(csv.DictReader(open(out / "residuals.csv")))
    assert [r["statistic"] for r in rows] == ["min", "max", "mean", "std", "lp20_std"]
    assert [float(r["measured"]) for r in rows] == pytest.approx(list(measured.values()), rel=1e-5)  # %.6g
    assert [float(r["rel_error"]) for r in rows] == [0.0] * 5
    # start + 4 scan points + 3 profile points (the best point's own value is one of them or added)
    assert 1 + 4 + 3 <= data["cost"]["candidates"] == len(data["candidates"]) <= 1 + 4 + 4
    assert (out / "profile.png").stat().st_size > 10_000
    assert json.loads((out / "calibration.json").read_text())["params"]["hash"] == eff.hash


def one_line_error(result, match: str) -> None:
    assert result.exit_code == 2, result.output
    lines = [ln for ln in result.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    assert match in lines[0], lines[0]
    assert result.stdout == "" and "Traceback" not in result.output


BAD_FREE = [
    ("line.wire_iregularity_rms=0:4e-3", "did you mean 'wire_irregularity_rms'"),
    ("lines.span=6:10", "did you mean 'line'"),
    ("line.wire_irregularity_rms=0:0.05", "line.wire_irregularity_rms = 0.05 m is outside the valid range [0, 0.02] m"),
    ("line.support_stiffness=1e7:6e4", "lower bound 1e+07 must be below the upper bound 60000"),
    ("line.support_stiffness=0:1e7:log", "outside the valid range"),
    ("line.wire_irregularity_rms=0:4e-3:log", "a log axis needs bounds > 0"),
    ("line.wire_irregularity_rms=0", "--free needs NAME=LO:HI"),
    ("line.lead_spans=1:3", "only real-valued parameters"),
]


@pytest.mark.parametrize("free,match", BAD_FREE)
def test_bad_free_parameter(tmp_path, targets, free, match):
    out = tmp_path / "out"
    out.mkdir()
    res = CliRunner().invoke(app, ["calibrate", str(targets), "--free", free, *FAST, "--out", str(out)])
    one_line_error(res, match)
    assert os.listdir(out) == []


BAD_FILES = [
    (TARGETS.replace("lp20_std", "lp20_sdt"), "targets.toml: case 80 km/h: unknown statistic 'lp20_sdt' "
                                              "(did you mean 'lp20_std'?)"),
    (TARGETS.replace("[case.statistics]", "[case.statistics"), "malformed TOML"),
    (TARGETS.replace("speed = 80", "sped = 80"), "did you mean 'speed'"),
    (TARGETS.replace("speed = 80", "speed = 900"), "case 80 km/h: speed = 900 km/h is outside the valid range"),
    (TARGETS.replace("min = 69.64", "min = 0"), "relative errors need a non-zero measured value or an explicit scale"),
    (TARGETS.replace("weight = 2", "weight = -1"), "must be a finite number ≥ 0"),
    (TARGETS.replace('name = "80 km/h"', 'name = "80 km/h"\nscenario = "adverce"'), "did you mean 'adverse'"),
    (TARGETS.replace("window_start = 3.1", "window_start = 3.4"), "window_start < t_end"),
    ('name = "no cases"\n', "needs at least one [[case]]"),
]


@pytest.mark.parametrize("text,match", BAD_FILES)
def test_bad_targets_file(tmp_path, text, match):
    path = tmp_path / "targets.toml"
    path.write_text(text)
    out = tmp_path / "out"
    out.mkdir()
    res = CliRunner().invoke(app, ["calibrate", str(path), *FREE, *FAST, "--out", str(out)])
    one_line_error(res, match)
    assert os.listdir(out) == []


def test_missing_files_and_bad_options(tmp_path, targets):
    runner = CliRunner()
    one_line_error(runner.invoke(app, ["calibrate", str(tmp_path / "nope.toml"), *FREE, *FAST]),
                   "targets file not found")
    one_line_error(runner.invoke(app, ["calibrate", str(targets), *FREE, *FAST, "--params", "line-tset"]),
                   "did you mean 'line-test'")
    one_line_error(runner.invoke(app, ["calibrate", str(targets), *FREE, *FAST, "--params", str(tmp_path / "p.toml")]),
                   "not found")
    one_line_error(runner.invoke(app, ["calibrate", str(targets), *FAST]), "name at least one free parameter")
    one_line_error(runner.invoke(app, ["calibrate", str(targets), *FREE, *FAST, "--objective", "rmse"]),
                   "did you mean 'rms'")
    one_line_error(runner.invoke(app, ["calibrate", str(targets), *FREE, *FAST, "--out", str(tmp_path / "a" / "b")]),
                   "does not exist")
    one_line_error(runner.invoke(app, ["calibrate", str(targets), *FREE, *FREE, *FAST]), "given twice")
    assert sorted(os.listdir(tmp_path)) == ["targets.toml"]


def test_interrupt_while_writing_leaves_nothing(tmp_path, targets, monkeypatch):
    """Ctrl-C after the calibration, while its files are being written: no output folder,
    no staging folder left behind."""
    import pantotaichi.calibration.outputs as outputs
    written = []

    def interrupted(result, path):
        written.append(path)          # the other files are in the staging folder by now
        raise KeyboardInterrupt

    monkeypatch.setattr(outputs, "profile_figure", interrupted)
    res = CliRunner().invoke(app, ["calibrate", str(targets), *FREE, *FAST, "--out", str(tmp_path / "calib")])
    assert len(written) == 1 and res.exit_code != 0 and res.stdout == ""
    assert sorted(os.listdir(tmp_path)) == ["targets.toml"]
