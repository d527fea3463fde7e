"""One-factor sensitivity: the exact perturbation set, the trend definition, the lk rule."""
import math

import numpy as np
import pytest

from pantotaichi.model import build_model
from pantotaichi.studies.runner import StudyConfig, baseline_design, spec
from pantotaichi.studies.sensitivity import LEVELS, analyse, mean_trend, sensitivity_cases

X0 = {"l0": 0.150, "lk": 0.1506, "kb": 3500.0, "cb": 80.0, "F0": 40.0}   # Table 4 + F0 default


def test_baseline_design_is_table4():
    assert baseline_design() == pytest.approx(X0, rel=1e-15)


def test_builds_exactly_the_25_perturbations():
    cfg = StudyConfig(engine="numpy")
    cases = sensitivity_cases(cfg, include_f0=False)
    assert len(cases) == 25
    assert cases[0]["param"] is None and cases[0]["spec"].lk is None
    seen = set()
    for c in cases[1:]:
        s = c["spec"]
        assert s.scenario == "adverse" and s.speed == pytest.approx(120 / 3.6, rel=1e-15)
        assert s.friction_seed == 2026 and s.height_seed == 2026
        set_fields = {k: getattr(s, k) for k in ("l0", "lk", "kb", "cb", "F0") if getattr(s, k) is not None}
        assert list(set_fields) == [c["param"]]              # one factor at a time
        assert set_fields[c["param"]] == pytest.approx(X0[c["param"]] * (1 + c["level"]), rel=1e-14)
        seen.add((c["param"], round(c["level"], 9)))
    assert seen == {(p, round(lev, 9)) for p in ("l0", "lk", "kb", "cb") for lev in LEVELS}
    assert len(sensitivity_cases(cfg)) == 31                  # + F0 ±10..30 %


def test_mean_trend_is_the_slope_through_origin():
    p = [-30, -20, -10, 10, 20, 30]
    assert mean_trend(p, [0.5 * v for v in p]) == pytest.approx(0.5, rel=1e-14)
    # Σ p Δ / Σ p² with Δ = p²/100 (even response): 0 trend
    assert mean_trend(p, [v * v / 100 for v in p]) == pytest.approx(0.0, abs=1e-14)
    assert mean_trend(p, [math.nan, -20, -10, 10, 20, 30]) == pytest.approx(1.0, rel=1e-14)


def test_analyse_ranks_by_absolute_trend():
    cfg = StudyConfig(engine="numpy")
    cases = sensitivity_cases(cfg, include_f0=False)
    slope = {"l0": -0.1, "lk": 0.8, "kb": 0.3, "cb": -0.5}    # % per % for every index
    base = {"eta_phi": 1.0, "eta_sigma": 50.0, "eta_U": 20.0}
    inds = [dict(base) if c["param"] is None else
            {k: v * (1 + slope[c["param"]] * c["level"]) for k, v in base.items()} for c in cases]
    out = analyse(cases, inds)
    assert out["trend"]["lk"]["eta_U"] == pytest.approx(0.8, rel=1e-12)
    assert out["ranking"]["eta_phi"] == ["lk", "cb", "kb", "l0"]
    assert out["change_pct"]["cb"]["eta_sigma"][0] == pytest.approx(15.0, rel=1e-12)


def test_lk_rule_keeps_static_strip_state():
    # SPEC §5: with lk ±30 % the static strip heights (hence contact and spring-box
    # forces) are unchanged; only the uplift moment T0 and the frame attitude adapt.
    cfg = StudyConfig(engine="numpy")
    specs = [spec(cfg, {"lk": X0["lk"] * f}) for f in (0.7, 1.0, 1.3)]
    m = build_model(specs, elements_per_span=2)
    ys = m.q_static[:, -2:]
    np.testing.assert_allclose(ys - ys[1], 0.0, atol=1e-9)      # 1 nm ≪ 82 300 N/m · 1 nm = 1e-4 N
    assert not np.allclose(m.design.T0, m.design.T0[1])
