"""Calibrating on a recorded force (issue 19, item 5): a record case, its statistics, bad files.

The recording is the model's own run at a known wire-irregularity rms (a direct ``simulate``,
per strip, written to the last bit), so its statistics are the model's: the case's targets must
equal that run's indices exactly, and a coarse calibration (one free parameter, 4 scan points,
one seed, the CLI test's tiny protocol) must find the known value inside its profile range.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from typer.testing import CliRunner

from pantotaichi import simulate
from pantotaichi.calibration import CalibrationSetup, calibrate, parse_free
from pantotaichi.calibration.targets import load_targets
from pantotaichi.config import EngineConfig
from pantotaichi.model import InstanceSpec, Timeline, build_model
from pantotaichi.params import KMH, load
from pantotaichi_cli.main import app

TINY = Timeline(t_end=3.3, window_start=3.1)
CONFIG = EngineConfig(dt=2e-4, snapshot_every=0)
TRUTH = 2e-3
CASE = """[[case]]
name = "recorded"
speed = 80
t_end = 3.3
window_start = 3.1
record = "force.csv"
"""


def recorded_run():
    base = load().params
    truth = replace(base, line=replace(base.line, wire_irregularity_rms=TRUTH))
    model = build_model([InstanceSpec(speed=80 * KMH)], truth, elements_per_span=2, timeline=TINY)
    return simulate(model, "taichi", CONFIG, extended=True)[0]


def write_record(path, t, force, header="t_s,f1_n,f2_n"):
    rows = [",".join(repr(float(v)) for v in (ti, *fi)) for ti, fi in zip(t, force)]
    path.write_text(header + "\n" + "\n".join(rows) + "\n")


def test_record_case_targets_are_the_models_statistics_and_calibration_recovers_it(tmp_path):
    r = recorded_run()
    write_record(tmp_path / "force.csv", r.t, r.strip_force)
    (tmp_path / "targets.toml").write_text(CASE + "psd_bands = [[0, 5], [5, 20]]\n")
    targets = load_targets(tmp_path / "targets.toml")
    case = targets.cases[0]
    by_key = {t.key: t.measured for t in case.targets}
    for k in ("mean", "std", "min", "max", "lp20_mean", "lp20_std", "lp20_min", "lp20_max", "eta_U"):
        assert by_key[k] == r.indices[k], k
    assert {"psd_rms[0-5 Hz]", "psd_rms[5-20 Hz]"} <= set(by_key)
    assert case.record["sample_rate_hz"] == 1000.0 and case.record["n_strips"] == 2
    free = (parse_free("line.wire_irregularity_rms=0:4e-3"),)
    setup = CalibrationSetup(targets, free, load(), n_seeds=1, n_scan=4, refine=False, profile_points=3,
                             config=CONFIG, elements_per_span=2)
    out = calibrate(setup)
    found = out.values()["line.wire_irregularity_rms"]
    ident = out.identified()["line.wire_irregularity_rms"]
    assert ident["lo"] <= TRUTH <= ident["hi"] and abs(found - TRUTH) <= 1e-12
    assert out.J < 1e-9          # the same instance, the same arithmetic: the recording's own numbers


def test_total_force_record(tmp_path):
    """A record of the total force only (force_n): the force statistics, no η_U."""
    r = recorded_run()
    write_record(tmp_path / "force.csv", r.t, r.strip_force.sum(axis=1)[:, None], "t_s,force_n")
    (tmp_path / "targets.toml").write_text(CASE)
    case = load_targets(tmp_path / "targets.toml").cases[0]
    assert [t.key for t in case.targets] == ["mean", "std", "min", "max", "lp20_mean", "lp20_std", "lp20_min",
                                             "lp20_max"]
    assert case.targets[1].measured == r.indices["std"]


def _t(n=2001, rate=1000.0, t0=3.0):
    return [float(v) for v in t0 + np.arange(n) / rate]


BAD = [
    ("t_s,force_n\n3.0,100\n3.0,100\n3.1,100\n", "t_s must increase strictly"),
    ("3.0,100\n3.001,100\n", "missing header row"),
    ("t_s,f1_n\n3.0,50\n3.001,50\n", "needs the column(s) force_n or f1_n+f2_n"),
    ("\n".join(["t_s,force_n"] + [f"{3000 + i},{100}" for i in range(2001)]), "t_s in ms?"),
    ("\n".join(["t_s,force_n"] + [f"{t!r},0.1" for t in _t()]), "given in kN?"),
    ("\n".join(["t_s,force_n"] + [f"{t!r},100" for t in _t(300)]), "covers 3–3.299 s; the case's window is 3.1–3.3 s"),
    ("\n".join(["t_s,force_n"] + [f"{t!r},{'nan' if i == 5 else 100}" for i, t in enumerate(_t())]),
     "every value must be a finite number"),
]


@pytest.mark.parametrize("text,match", BAD)
def test_bad_record_is_refused_with_one_line(tmp_path, text, match):
    (tmp_path / "force.csv").write_text(text + "\n")
    (tmp_path / "targets.toml").write_text(CASE)
    res = CliRunner().invoke(app, ["calibrate", str(tmp_path / "targets.toml"), "--free",
                                   "line.wire_irregularity_rms=0:4e-3", "--out", str(tmp_path / "out")])
    lines = res.stderr.strip().splitlines()
    assert res.exit_code == 2 and len(lines) == 1 and match in lines[0], res.stderr
    assert not (tmp_path / "out").exists()


def test_record_case_keys_are_checked(tmp_path):
    (tmp_path / "force.csv").write_text("\n".join(["t_s,force_n"] + [f"{t!r},100" for t in _t()]) + "\n")
    for extra, match in (('[case.statistics]\nstd = 20.0\n', "give [case.statistics] or record, not both"),
                         ('record_statistics = ["eta_phi"]\n', "unknown statistic of a recording 'eta_phi'"),
                         ('record_statistics = ["eta_U"]\n', "eta_U needs the per-strip columns"),
                         ('psd_bands = [[5, 2]]\n', "must satisfy 0 ≤ lo < hi ≤ 500 Hz")):
        text = CASE + extra if extra.startswith("[") else CASE.replace('record = "force.csv"\n',
                                                                       f'record = "force.csv"\n{extra}')
        (tmp_path / "targets.toml").write_text(text)
        with pytest.raises(ValueError, match=match.replace("[", r"\[").replace("]", r"\]")):
            load_targets(tmp_path / "targets.toml")
