"""Coordinate search on analytic objectives (SPEC §5 protocol, paper §4.2)."""
import numpy as np
import pytest

from pantotaichi.studies.search import STEPS, candidates, coordinate_search


def quadratic(target, weights=None):
    target = np.asarray(target, float)
    w = np.ones_like(target) if weights is None else np.asarray(weights, float)
    calls = []

    def batch(rs):
        calls.append(len(rs))
        return [float(np.sum(w * (np.asarray(r) - target) ** 2)) for r in rs]
    return batch, calls


def test_reaches_known_grid_optimum():
    # reachable on the step lattice within 2 passes per step (worked by hand in docs/studies.md)
    target = (-0.30, -0.30, 0.0, 0.05)
    batch, calls = quadratic(target)
    res = coordinate_search(batch)
    assert res.r == pytest.approx(target, abs=1e-12)
    assert res.J == pytest.approx(0.0, abs=1e-20)
    assert calls[0] == 1 and all(c <= 8 for c in calls[1:])   # one batch per pass


def test_respects_bounds_and_clips_onto_them():
    batch, _ = quadratic((2.0, -2.0, 0.7, -0.9))
    res = coordinate_search(batch)
    for p in res.history:
        assert all(abs(v) <= 0.30 + 1e-15 for c in p.candidates for v in c)
    # two passes per step: 15 % moves r1, r2 once each, 10 % and 5 % again (→ ±0.30, clipped),
    # then 2.5 % spends its two passes on r4 (gain 0.9² − 0.875² beats r3's 0.7² − 0.675²)
    assert res.r == pytest.approx((0.30, -0.30, 0.0, -0.05), abs=1e-12)


def test_step_sequence_and_pass_limit():
    batch, _ = quadratic((0.3, -0.3, 0.3, -0.3))
    res = coordinate_search(batch)
    steps = [p.step for p in res.history]
    assert steps == sorted(steps, reverse=True) and set(steps) <= set(STEPS)
    for s in set(steps):
        assert steps.count(s) <= 2
    # at 15 % only two moves are allowed: the far corner is not reached at that step
    moved = [p for p in res.history if p.step == 0.15 and p.accepted]
    assert len(moved) == 2


def test_acceptance_threshold():
    # a decrease of 0.5e-4 is not accepted, 2e-4 is (ε_J = 1e-4)
    for gain, accepted in ((0.5e-4, False), (2e-4, True)):
        def batch(rs, gain=gain):
            return [1.0 - gain * (r[0] > 0.1) for r in rs]
        res = coordinate_search(batch, n_dim=2)
        assert res.history[0].accepted is accepted
        assert (res.r[0] > 0) is accepted


def test_nan_is_infeasible_and_duplicates_skipped():
    def batch(rs):
        return [float("nan") if r[0] < 0 else float(np.sum(np.square(r))) + 1 for r in rs]
    res = coordinate_search(batch, n_dim=2)
    assert res.r == (0.0, 0.0) and len(res.history) == len(STEPS)
    c = candidates((0.30, 0.0), 0.15)
    assert (0.30, 0.0) not in c and len(c) == 3


def test_history_records_every_candidate():
    batch, calls = quadratic((0.1, 0.0, 0.0, 0.0))
    res = coordinate_search(batch)
    assert sum(len(p.candidates) for p in res.history) + 1 == res.n_evaluations == sum(calls)
