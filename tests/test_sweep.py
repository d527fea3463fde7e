"""Sweep grammar, TOML files, chunked execution and Ctrl-C (pantotaichi.sweep*, issue 6)."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from pantotaichi import engines
from pantotaichi.ensemble import chunks
from pantotaichi.params import KMH
from pantotaichi.studies.search import validate_change_ratio
from pantotaichi.sweep import load_sweep_file, make_plan, parse_axis, run_sweep

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "sweeps"
SHORT = {"engine": "numpy", "dt": 2e-4, "t_end": 3.05}   # 250 steps per instance


class ListSink:
    def __init__(self):
        self.rows = []

    def write(self, rows):
        self.rows.extend(rows)


def test_grid_is_inclusive_linspace():
    # 2450:4550:7 is the paper's kb range in steps of 350 N/m.
    assert parse_axis("kb", "2450:4550:7") == pytest.approx([2450, 2800, 3150, 3500, 3850, 4200, 4550],
                                                           abs=1e-9)
    assert parse_axis("speed", "100,120") == [100.0, 120.0]
    assert parse_axis("friction_seed", "0:6:4") == [0, 2, 4, 6]
    assert parse_axis("scenario", "baseline,adverse") == ["baseline", "adverse"]


def test_cartesian_product_order_and_units():
    plan = make_plan(["kb=2450:4550:7", "speed=100,120"], settings=SHORT)
    assert plan.n_instances == 14
    specs = list(plan.iter_specs())
    # first axis slowest, last fastest; speed converted km/h -> m/s
    assert (specs[1].kb, specs[1].speed) == (2450.0, pytest.approx(120 * KMH, rel=1e-15))
    assert (specs[2].kb, specs[2].speed) == (pytest.approx(2800.0), pytest.approx(100 * KMH, rel=1e-15))


def test_toml_file_matches_set_grammar():
    from_file = make_plan(sweep_file=EXAMPLES / "spring_box.toml")
    from_cli = make_plan(["kb=2450:4550:7", "speed=100,120"],
                         settings={"engine": "numpy", "dt": 2e-4, "t_end": 3.3, "window_start": 3.1,
                                   "chunk_size": 8})
    assert list(from_file.iter_specs()) == list(from_cli.iter_specs())
    assert from_file.settings == from_cli.settings


def test_command_line_overrides_file():
    plan = make_plan(["speed=80"], EXAMPLES / "spring_box.toml", {"t_end": 3.2, "engine": None})
    assert plan.axes["speed"] == [80.0] and len(plan.axes["kb"]) == 7
    assert plan.settings.t_end == 3.2 and plan.settings.engine == "numpy"


def test_every_example_file_loads():
    files = sorted(EXAMPLES.glob("*.toml"))
    assert len(files) >= 2
    for f in files:
        plan = make_plan(sweep_file=f)
        assert plan.n_instances == math.prod(len(v) for v in plan.axes.values()) >= 2   # the cartesian product
    counts = {f.name: make_plan(sweep_file=f).n_instances for f in files}
    assert counts["adverse_seeds.toml"] == 1 * 3 * 4 and counts["spring_box.toml"] == 7 * 2    # the files' axes
    adverse = load_sweep_file(EXAMPLES / "adverse_seeds.toml")
    assert adverse.axes["l0"] == pytest.approx([0.12, 0.15, 0.18])
    assert adverse.params == {"line": {"trail_spans": 3}}


def test_default_window_start_fits_short_runs():
    assert make_plan(settings={"engine": "numpy", "t_end": 3.3}).settings.timeline().window_start == 3.15
    assert make_plan(settings={"engine": "numpy"}).settings.timeline().window_start == 3.2


def test_did_you_mean():
    with pytest.raises(ValueError, match=r"unknown sweep parameter 'kbb' \(did you mean 'kb'\?\)"):
        make_plan(["kbb=3000"], settings=SHORT)
    with pytest.raises(ValueError, match="did you mean 'engine'"):
        make_plan(settings={"engin": "numpy"})
    with pytest.raises(ValueError, match=r"unknown scenario 'adverce' \(did you mean 'adverse'\?\)"):
        make_plan(["scenario=baseline,adverce"], settings=SHORT)
    with pytest.raises(ValueError, match="did you mean 'lead_spans'"):
        make_plan(settings=SHORT, param_args=["line.lead_span=2"])


@pytest.mark.parametrize("r, ok", [(0.0, True), (0.3, True), (-0.3, True), (0.3000001, False),
                                   (-0.31, False), (float("nan"), False)])
def test_validate_change_ratio(r, ok):
    if ok:
        assert validate_change_ratio(r) == r
    else:
        with pytest.raises(ValueError, match="outside ±30 %"):
            validate_change_ratio(r)


def test_chunks_cover_the_sweep_in_order():
    plan = make_plan(["kb=3000:4000:5"], settings=dict(SHORT, chunk_size=2))
    got = [(first, [s.kb for s in block]) for first, block in chunks(plan.iter_specs(), plan.settings.chunk_size)]
    assert [g[0] for g in got] == [0, 2, 4]
    assert [len(g[1]) for g in got] == [2, 2, 1]
    assert sum((g[1] for g in got), []) == pytest.approx(list(np.linspace(3000, 4000, 5)))


def test_chunked_run_equals_one_chunk():
    """An instance's indices must not depend on the chunk it ran in: every chunk builds the
    line of the whole sweep (pantotaichi.ensemble). 300 km/h over 0.1 s needs one more span
    than 60 km/h, so without that padding the 60 km/h instance alone gets a shorter line
    and its η_σ moves by ~1 % (measured); with it they agree to round-off."""
    axes = ["speed=300,60"]
    settings = dict(SHORT, t_end=3.1)
    one = ListSink()
    run_sweep(make_plan(axes, settings=dict(settings, chunk_size=2)), one)
    many = ListSink()
    out = run_sweep(make_plan(axes, settings=dict(settings, chunk_size=1)), many)
    assert out.n_chunks == 2 and out.n_done == 2 and not out.interrupted
    assert [r["instance"] for r in many.rows] == [0, 1]
    for a, b in zip(one.rows, many.rows):
        assert a["status"] == b["status"] == "ok"
        for key in ("eta_phi", "eta_sigma", "eta_U", "mean"):
            assert b[key] == pytest.approx(a[key], rel=1e-9, abs=1e-12)
    assert one.rows[0]["eta_sigma"] != pytest.approx(one.rows[1]["eta_sigma"], rel=1e-3)


def test_ctrl_c_keeps_finished_chunks(monkeypatch):
    real = engines.simulate
    calls = []

    def interrupt_second_chunk(model, **kw):
        calls.append(model.n_instances)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(model, **kw)

    monkeypatch.setattr(engines, "simulate", interrupt_second_chunk)
    sink = ListSink()
    out = run_sweep(make_plan(["kb=3000:4000:5"], settings=dict(SHORT, chunk_size=2)), sink)
    assert out.interrupted and out.n_done == 2 and out.n_chunks == 1
    assert [r["instance"] for r in sink.rows] == [0, 1]
    monkeypatch.setattr(engines, "simulate", real)
    whole = ListSink()                   # the kept chunk is the one an uninterrupted sweep gives
    run_sweep(make_plan(["kb=3000:4000:5"], settings=dict(SHORT, chunk_size=2)), whole)
    assert [r["eta_sigma"] for r in sink.rows] == [r["eta_sigma"] for r in whole.rows[:2]]


def test_progress_counts_instance_steps():
    seen = []
    plan = make_plan(["kb=3000,4000,5000"], settings=dict(SHORT, chunk_size=2))
    run_sweep(plan, ListSink(), lambda done, total: seen.append((done, total)))
    total = 3 * 250
    assert all(t == total for _, t in seen)
    assert [d for d, _ in seen] == sorted(d for d, _ in seen)
    assert seen[-1][0] == total


def test_shared_parameter_axis_is_one_ensemble_per_set(tmp_path):
    """--set line.support_stiffness=... beside a per-instance axis: shared axes vary slowest,
    each distinct set is one block (one ensemble, run chunk by chunk), results in one table,
    and each block equals the same instances run with that value as a plain override."""
    axes = ["kb=3000,4000", "line.support_stiffness=6e4,6e5"]   # the shared axis is moved first
    plan = make_plan(axes, settings=dict(SHORT, chunk_size=1))
    assert list(plan.axes) == ["line.support_stiffness", "kb"] and plan.n_instances == 4
    assert [b.shared for b in plan.blocks()] == [{"line.support_stiffness": 6e4}, {"line.support_stiffness": 6e5}]
    sink = ListSink()
    out = run_sweep(plan, sink)
    assert out.n_done == 4 and out.n_chunks == 4
    assert [(r["instance"], r["line.support_stiffness"], r["kb"]) for r in sink.rows] == [
        (0, 6e4, 3000.0), (1, 6e4, 4000.0), (2, 6e5, 3000.0), (3, 6e5, 4000.0)]
    assert sink.rows[0]["params_hash"] != sink.rows[2]["params_hash"]
    alone = ListSink()
    run_sweep(make_plan(["kb=3000,4000"], settings=SHORT, param_args=["line.support_stiffness=6e5"]), alone)
    for a, b in zip(sink.rows[2:], alone.rows):
        assert a["params_hash"] == b["params_hash"]
        for key in ("eta_phi", "eta_sigma", "eta_U", "mean"):
            assert a[key] == pytest.approx(b[key], rel=1e-12)
    assert sink.rows[0]["eta_sigma"] != pytest.approx(sink.rows[2]["eta_sigma"], rel=1e-6)
    # the same grammar in a TOML sweep file
    f = tmp_path / "s.toml"
    f.write_text('[sweep]\nkb = [3000, 4000]\n"line.support_stiffness" = {start = 6e4, stop = 6e5, num = 2}\n'
                 '"contact.stiffness" = "5e4,8e4"\n')
    plan = make_plan(sweep_file=f, settings=SHORT)
    assert list(plan.axes) == ["line.support_stiffness", "contact.stiffness", "kb"] and plan.n_instances == 8
