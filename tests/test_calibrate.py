"""``pantotaichi.calibration``: the objective, batched launches, and recovering a known value.

The known-optimum test calibrates against statistics the model itself produced at a known
wire-irregularity rms (a direct ``simulate`` run, not the calibration's own path), on a
coarse mesh (2 elements per span) and a short window (0.3 s of running, dt 0.2 ms), so
the whole calibration takes a few seconds; the numbers are not the line test's.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from pantotaichi import simulate
from pantotaichi.calibration import (CalibrationSetup, CalibrationTargets, Case, Target, calibrate, default_seeds,
                                     parse_free)
from pantotaichi.calibration.batching import merge_models, split_candidate
from pantotaichi.calibration.setup import scan_spacing
from pantotaichi.calibration.objective import score
from pantotaichi.config import EngineConfig
from pantotaichi.model import InstanceSpec, Timeline, build_model
from pantotaichi.params import KMH, load

TINY = Timeline(t_end=3.3, window_start=3.1)
CONFIG = EngineConfig(dt=2e-4, snapshot_every=0)
EPS = 2                      # elements per span
STATS = ("min", "max", "mean", "std")


def _specs(seeds, scenario="baseline"):
    return [InstanceSpec(speed=80 * KMH, scenario=scenario, height_seed=s, friction_seed=s) for s in seeds]


def test_objective_by_hand():
    # two targets, measured 100 and 20, weights 1 and 3; two seeds
    case = Case("c", 20.0, targets=(Target("mean", 100.0, 1.0), Target("std", 20.0, 3.0)))
    stats = np.array([[110.0, 100.0], [18.0, 20.0]])          # seed means 105, 19
    e = np.array([0.05, -0.05])
    out = score([case], [stats])
    assert out["rms"] == pytest.approx(math.sqrt((1 * e[0] ** 2 + 3 * e[1] ** 2) / 4), rel=1e-12)
    assert out["worst"] == pytest.approx(0.05, rel=1e-12)
    # per seed, weights scaled by 1/max w: seed 1 max(0.10 · 1/3, 0.10 · 3/3) = 0.10; seed 2: 0
    assert out["mean-max"] == pytest.approx(0.05, rel=1e-12)
    assert score([case], [np.array([[math.nan, 1.0], [1.0, 1.0]])])["rms"] == math.inf


def test_merged_launch_equals_separate_launches():
    """Candidates that differ in array-only fields (irregularity bands, support stiffness, friction)
    share one launch; every instance's statistics equal its own launch's (same arithmetic)."""
    base = load().params
    cands = [{"line": {"wire_irregularity_rms": 1e-3, "wire_irregularity_correlation": 3.0}},
             {"line": {"support_stiffness": 6e4}, "friction": {"adverse_mu0": 0.5}},
             {"line": {"support_stiffness": 6e7, "wire_irregularity_rms": 3.5e-3}},
             {"line": {"wire_irregularity2_rms": 3e-3, "wire_irregularity2_wavelength": 12.0,
                       "wire_irregularity2_correlation": 16.0}}]
    models = []
    for ov in cands:
        _, model_params, spec_kw, key = split_candidate(base, ov, "test")
        assert key == base
        models.append(build_model(_specs((2026, 1), "adverse"), model_params, elements_per_span=EPS, timeline=TINY))
    merged = simulate(merge_models(models), "taichi", CONFIG, extended=True)
    separate = [r for m in models for r in simulate(m, "taichi", CONFIG, extended=True)]
    for a, b in zip(separate, merged):
        for k in (*STATS, "lp20_std", "eta_phi", "eta_U"):
            assert b.indices[k] == pytest.approx(a.indices[k], rel=1e-9, abs=1e-9)
    assert len({round(r.indices["std"], 6) for r in merged}) == len(merged)   # really different instances


def test_spec_routed_parameter_is_not_a_model_change():
    base = load().params
    full, model_params, spec_kw, key = split_candidate(base, {"pantograph": {"spring_box_stiffness": 3000.0}}, "t")
    assert model_params == base and key == base and spec_kw == {"kb": 3000.0}
    assert full.pantograph.spring_box_stiffness == 3000.0


def test_recovers_a_known_irregularity_rms():
    """Targets made by the model at rms = 1.6 mm: the calibration must find it within the
    scan's resolution (4 mm / 8 points), and the refinement must bring J near 0."""
    start = load()
    truth = replace(start.params, line=replace(start.params.line, wire_irregularity_rms=1.6e-3))
    seeds = default_seeds(2)
    res = simulate(build_model(_specs(seeds), truth, elements_per_span=EPS, timeline=TINY), "taichi", CONFIG,
                   extended=True)
    measured = {k: float(np.mean([r.indices[k] for r in res])) for k in STATS}
    case = Case("synthetic", 80 * KMH, "baseline", TINY, tuple(Target(k, v) for k, v in measured.items()))
    free = (parse_free("line.wire_irregularity_rms=0:4e-3"),)
    setup = CalibrationSetup(CalibrationTargets((case,), "synthetic"), free, start, n_seeds=2, n_scan=8,
                             profile_points=5, config=CONFIG, elements_per_span=EPS)
    out = calibrate(setup)
    found = out.values()["line.wire_irregularity_rms"]
    resolution = scan_spacing(8, 1) * 4e-3
    assert abs(found - 1.6e-3) <= resolution
    assert abs(found - 1.6e-3) <= 0.1e-3          # the refinement goes well below the scan's spacing
    assert out.J < 0.01 and out.start.J("rms") > out.J
    rows = out.residuals()
    assert [r["statistic"] for r in rows] == list(STATS)
    assert all(abs(r["rel_error"]) < 0.02 for r in rows)
    ident = out.identified()["line.wire_irregularity_rms"]
    assert ident["lo"] <= found <= ident["hi"] and not ident["at_lower_bound"]
    # every candidate ran its 2 seeds; nothing was run twice
    assert out.cost["instances"] == 2 * out.cost["candidates"]
    assert len({c.u for c in out.candidates}) == len(out.candidates)
