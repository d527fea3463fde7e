"""Composite objective and penalty at its thresholds (SPEC §5, paper §4.2 eqs 30–31)."""
import math

import pytest

from pantotaichi.studies.objective import Penalty, Weights, evaluate, objective, penalty_terms

BASE = {"eta_phi": 1.0, "eta_sigma": 50.0, "eta_U": 20.0, "mean": 110.0, "max": 260.0, "min": 30.0}


def cand(**kw):
    return dict(BASE, **kw)


def test_baseline_has_j_equal_to_sum_of_weights():
    # every ratio is 1 and no penalty is active: J = w1 + w2 + w3 = 1
    assert objective(BASE, BASE) == pytest.approx(1.0, abs=1e-15)


def test_weighted_ratios():
    c = cand(eta_phi=0.5, eta_sigma=40.0, eta_U=10.0)
    assert objective(c, BASE) == pytest.approx(0.40 * 0.5 + 0.35 * 0.8 + 0.25 * 0.5, rel=1e-14)
    assert objective(c, BASE, Weights.named("W2")) == pytest.approx(0.5 * 0.5 + 0.3 * 0.8 + 0.2 * 0.5, rel=1e-14)


@pytest.mark.parametrize("mean", [110.0 * 0.9 + 1e-9, 110.0 * 1.1 - 1e-9, 110.0 * 1.05])
def test_mean_penalty_inactive_within_ten_percent(mean):
    assert penalty_terms(cand(mean=mean), BASE)["mean"] == 0.0


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_mean_penalty_beyond_ten_percent_both_sides(sign):
    # |ΔF̄|/F̄0 = 0.2 → 5 (0.2 − 0.1)² = 0.05
    t = penalty_terms(cand(mean=110.0 * (1 + sign * 0.2)), BASE)
    assert t["mean"] == pytest.approx(5 * 0.1**2, rel=1e-9)


def test_max_penalty_only_for_increase_beyond_ten_percent():
    assert penalty_terms(cand(max=260.0 * 1.1 - 1e-9), BASE)["max"] == 0.0
    assert penalty_terms(cand(max=100.0), BASE)["max"] == 0.0          # a decrease is welcome
    assert penalty_terms(cand(max=260.0 * 1.3), BASE)["max"] == pytest.approx(3 * 0.2**2, rel=1e-9)


def test_min_penalty_has_no_threshold():
    assert penalty_terms(cand(min=31.0), BASE)["min"] == 0.0           # an increase is welcome
    assert penalty_terms(cand(min=27.0), BASE)["min"] == pytest.approx(2 * 0.1**2, rel=1e-9)
    assert penalty_terms(cand(min=0.0), BASE)["min"] == pytest.approx(2.0, rel=1e-12)


def test_zero_baseline_minimum_is_finite_and_inactive():
    base = dict(BASE, min=0.0)
    for fmin in (0.0, 5.0):
        t = penalty_terms(cand(min=fmin), base)
        assert t["min"] == 0.0 and all(math.isfinite(v) for v in t.values())
    # a (non-physical) negative minimum is scaled by the baseline mean, not divided by 0
    assert penalty_terms(cand(min=-11.0), base)["min"] == pytest.approx(2 * 0.1**2, rel=1e-9)


def test_diverged_candidate_is_infeasible():
    e = evaluate(cand(eta_phi=float("nan")), BASE)
    assert e["J"] == math.inf and not e["feasible"]


def test_penalty_adds_to_j():
    c = cand(mean=110.0 * 1.3)
    assert objective(c, BASE) == pytest.approx(1.0 + 5 * 0.2**2, rel=1e-12)
    assert objective(c, BASE, pen=Penalty(rho_mean=0.0)) == pytest.approx(1.0, rel=1e-12)
