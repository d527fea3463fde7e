"""Optimisation and robustness plumbing with a fake engine (no simulation).

``run_specs`` is replaced by an analytic response of the design: indices that are
quadratic in r with a known minimiser, so the whole study chain (specs → launch →
indices → J → search) is checked exactly, including one launch per pass and the
handling of diverged instances.
"""
import math

import numpy as np
import pytest

from pantotaichi.result import Result
from pantotaichi.studies import optimisation, robustness
from pantotaichi.studies.objective import WEIGHT_SETS
from pantotaichi.studies.runner import StudyConfig, baseline_design

X0 = baseline_design()
TARGET = np.array([0.0, -0.30, -0.30, 0.05])


def fake_result(s, diverge=False):
    r = np.array([(getattr(s, k) if getattr(s, k) is not None else X0[k]) / X0[k] - 1
                  for k in ("l0", "lk", "kb", "cb")])
    q = 1.0 + float(np.sum((r - TARGET) ** 2))
    ind = {"eta_phi": 1.0 * q, "eta_sigma": 50.0 * q, "eta_U": 20.0 * q, "mean": 110.0,
           "max": 250.0, "min": 0.0, "std": 50.0 * q, "pearson_pitch_diff": -0.5, "xcorr_max": 0.6,
           "xcorr_lag": 0.01}
    if diverge:
        ind = {k: math.nan for k in ind}
    e = np.empty(0)
    return Result(e, np.empty((0, 2)), e, np.empty((0, 2)), np.empty((0, 2)), np.empty((0, 2)), e,
                  np.empty((0, 0)), e, ind, {}, "diverged" if diverge else "ok")


@pytest.fixture
def launches(monkeypatch):
    calls = []

    def fake_run_specs(cfg, specs, progress=None):
        calls.append(len(specs))
        # designs with kb below −25 % "diverge": the search must route around them
        return [fake_result(s, diverge=s.kb is not None and s.kb < 0.74 * X0["kb"]) for s in specs]
    monkeypatch.setattr(optimisation, "run_specs", fake_run_specs)
    monkeypatch.setattr(robustness, "run_specs", fake_run_specs)
    return calls


def test_one_launch_per_pass_and_diverged_is_infeasible(launches):
    out = optimisation.run_optimisation(StudyConfig(engine="numpy"))
    s = out["summary"]
    hist = s["search"]["history"]
    assert launches[0] == 1 and len(launches) == 1 + len(hist)      # baseline, then one per pass
    assert all(n <= 8 for n in launches[1:])
    assert s["r"]["lk"] == pytest.approx(-0.30) and s["r"]["cb"] == pytest.approx(0.05)
    assert s["r"]["kb"] == pytest.approx(-0.25)                       # −0.30 diverges (J = inf)
    assert any(math.isinf(j) for p in hist for j in p["J"])
    assert s["table4"]["kb"]["optimised"] == pytest.approx(0.75 * 3500.0)
    assert s["table5"]["improvement_pct"]["eta_phi"] > 0


def test_weights_table_reduction_is_weighted_ratio():
    before = {"eta_phi": 1.0, "eta_sigma": 50.0, "eta_U": 20.0, "mean": 110.0, "max": 250.0, "min": 0.0}
    after = dict(before, eta_phi=0.6, eta_sigma=40.0, eta_U=10.0)
    t7 = robustness.weights_table(before, after)
    for name, w in WEIGHT_SETS.items():
        j = w[0] * 0.6 + w[1] * 0.8 + w[2] * 0.5
        assert t7[name]["J0"] == pytest.approx(1.0) and t7[name]["J_opt"] == pytest.approx(j, rel=1e-12)
        assert t7[name]["reduction_pct"] == pytest.approx(100 * (1 - j), rel=1e-12)


def test_seed_study_layout(launches):
    out = robustness.run_seeds(StudyConfig(engine="numpy"), (0.0, -0.3, -0.2, 0.05), seeds=(1, 2))
    assert launches == [12]                                           # 2 seeds × 6 instances, one launch
    assert [p["seed"] for p in out["per_seed"]] == [1, 2]
    rk = out["per_seed"][0]["ranking"]["eta_phi"]
    # +10 % leaves cb as far from its target (0.05) as before and moves lk, kb 0.1 further
    # away (tie, broken by the order l0, lk, kb, cb): lk first, cb last
    assert rk["order"][0] == "lk" and rk["order"][-1] == "cb"
    assert out["first_ranked_counts"]["eta_phi"]["first"]["lk"] == 2


def test_convergence_cases_are_the_papers(monkeypatch):
    from pantotaichi.studies import response
    seen = []

    def fake(cfg, specs, progress=None):
        seen.append((cfg.elements_per_span, cfg.engine_config.dt))
        return [fake_result(s) for s in specs]
    monkeypatch.setattr(response, "run_specs", fake)
    out = response.run_convergence(StudyConfig(engine="numpy"))
    dt = StudyConfig().engine_config.dt
    assert seen == [(4, dt), (8, dt), (8, dt / 2)]
    assert out["max_abs_change_pct"] == 0.0          # the fake does not depend on the mesh
