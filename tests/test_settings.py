"""One settings model and one run path (issue 15, items 3 and 4).

- ``EngineConfig`` is the one settings type: every range comes from its field metadata and
  is checked when the object is made; f32 runs only on the taichi engine.
- Sweeps, studies and calibrations compose it (no copied fields).
- ``dt = "auto"`` is resolved by ``engines.simulate`` for a direct caller and once per
  ensemble by the runner, so every chunk runs with one step.
- One ``run`` checks its settings once and builds its step plan once.
- io writes and reads; it does not run (no io module imports the engines or the runner).
- The index keys and the backend list have one home each.
"""
from __future__ import annotations

import ast
import dataclasses
import math
from pathlib import Path

import pytest
from typer.testing import CliRunner

import pantotaichi
from pantotaichi.config import BACKENDS, ENGINES, EngineConfig
from pantotaichi.engines import simulate
from pantotaichi.ensemble import EnsembleSetup, prepare, run_model
from pantotaichi.model import InstanceSpec, Timeline, build_model

PACKAGE = Path(pantotaichi.__file__).parent
RANGED = [f for f in dataclasses.fields(EngineConfig) if f.metadata.get("range") is not None]


@pytest.mark.parametrize("name", [f.name for f in RANGED])
def test_every_ranged_setting_refuses_non_finite_and_out_of_range_values(name):
    f = next(f for f in RANGED if f.name == name)
    valid = f.metadata["range"]
    bad = [math.nan, math.inf, -math.inf, "x", True]
    if valid.lo is not None:
        bad.append(valid.lo - 1 if not valid.lo_open else valid.lo)
    if valid.hi is not None:
        bad.append(valid.hi + 1 if not valid.hi_open else valid.hi)
    for value in bad:
        if name == "dt" and value == "x":
            continue     # dt takes text ("auto" or a number): covered below
        with pytest.raises(ValueError, match=name):
            EngineConfig(**{name: value})


def test_dt_is_a_number_or_auto():
    assert EngineConfig(dt=" AUTO ").auto_dt and EngineConfig(dt="2e-4").dt == 2e-4
    with pytest.raises(ValueError, match="not a number or 'auto'"):
        EngineConfig(dt="soon")
    with pytest.raises(ValueError, match="lanes must be a whole number"):
        EngineConfig(lanes=2.5)


def test_f32_only_on_the_taichi_engine():
    f32 = EngineConfig(precision="f32")
    f32.check_engine("taichi")
    for engine in set(ENGINES) - {"taichi"}:
        with pytest.raises(ValueError, match=f"precision f32 needs the taichi engine; {engine} runs in f64"):
            EnsembleSetup(engine=engine, config=f32)
    with pytest.raises(ValueError, match="did you mean 'numpy'"):
        EnsembleSetup(engine="nunpy")


def test_settings_are_composed_not_copied():
    """Sweeps, studies and calibrations hold an EngineConfig (or an EnsembleSetup holding one)
    and none repeats one of its fields."""
    from pantotaichi.calibration import CalibrationSetup
    from pantotaichi.studies.runner import StudyConfig
    from pantotaichi.sweep.plan import RunSettings
    engine_fields = {f.name for f in dataclasses.fields(EngineConfig)}
    for cls in (RunSettings, StudyConfig, CalibrationSetup, EnsembleSetup):
        names = {f.name for f in dataclasses.fields(cls)}
        assert not names & (engine_fields | {"batch_size", "dt_auto"}), (cls.__name__, names & engine_fields)
        kinds = {str(f.type) for f in dataclasses.fields(cls)}
        assert any("EngineConfig" in k or "EnsembleSetup" in k for k in kinds), cls.__name__
    assert StudyConfig().batch_size == EngineConfig().chunk_size


def _literals(path: Path):
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Tuple) and all(isinstance(e, ast.Constant) for e in node.elts):
            yield tuple(e.value for e in node.elts)


def _spells(tup: tuple, keys: tuple) -> bool:
    return any(tup[i:i + len(keys)] == keys for i in range(len(tup) - len(keys) + 1))


def test_index_keys_and_backends_have_one_home():
    """No module but indices.py spells out the headline index keys (η_φ, η_σ, η_U in their
    order), none but config.py the backends."""
    homes = {"indices.py": ("eta_phi", "eta_sigma", "eta_U"), "config.py": ("gpu", "cuda", "vulkan")}
    for path in sorted(PACKAGE.rglob("*.py")) + sorted((PACKAGE.parent / "cli").glob("*.py")):
        for tup in _literals(path):
            for home, keys in homes.items():
                if path.name != home:
                    assert not _spells(tup, keys), f"{path.relative_to(PACKAGE.parent)} retypes {tup}"
    assert BACKENDS == ("cpu", "gpu", "cuda", "vulkan", "auto")


def test_io_writes_and_reads_but_does_not_run():
    """No io module imports the engines or the ensemble runner."""
    for path in sorted((PACKAGE / "io").glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom):
                target = ("." * node.level) + (node.module or "")
                assert not any(w in target for w in ("engines", "ensemble")), f"{path.name} imports {target}"
        assert "simulate(" not in path.read_text(encoding="utf-8"), path.name


SHORT = Timeline(t_end=3.2, window_start=3.1)


def test_simulate_and_the_runner_resolve_dt_auto_once_per_ensemble():
    """A direct ``simulate`` and a run in chunks of one instance choose the same step, and
    every chunk runs with it (the step is chosen on the whole ensemble, not per chunk)."""
    model = build_model([InstanceSpec(speed=100 / 3.6), InstanceSpec(speed=140 / 3.6, kb=3500.0)], timeline=SHORT)
    auto = EngineConfig(dt="auto", tolerance=1e-3, snapshot_every=0, chunk_size=1)
    run = prepare(EnsembleSetup.for_model(model, "numpy", auto), [model])
    assert run.dt_choice is not None and run.setup.config.dt == run.dt_choice.dt and run.plan.dt == run.dt_choice.dt
    direct = simulate(model, "numpy", auto)
    chunked = run_model(EnsembleSetup.for_model(model, "numpy", auto), model)
    assert {r.meta["dt"] for r in direct} == {r.meta["dt"] for r in chunked} == {run.dt_choice.dt}
    for a, b in zip(direct, chunked):      # one chunk or two: bitwise the same instance
        assert a.indices == b.indices


def test_one_run_checks_its_settings_once_and_plans_once(monkeypatch, tmp_path):
    import pantotaichi.engines.common as common
    from pantotaichi_cli.main import app
    calls = {"validate": 0, "step_plan": 0}
    validate, step_plan = EngineConfig.validate, common.step_plan

    def counted_validate(self):
        calls["validate"] += 1
        return validate(self)

    def counted_plan(*a, **k):
        calls["step_plan"] += 1
        return step_plan(*a, **k)

    monkeypatch.setattr(EngineConfig, "validate", counted_validate)
    monkeypatch.setattr(common, "step_plan", counted_plan)
    res = CliRunner().invoke(app, ["run", "--engine", "numpy", "--dt", "2e-4", "--t-end", "3.02",
                                   "--window-start", "3.01", "--mcap", str(tmp_path / "r.mcap"), "--json"])
    assert res.exit_code == 0, res.output
    assert calls == {"validate": 1, "step_plan": 1}
