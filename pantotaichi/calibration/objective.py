"""The calibration objective: how far a candidate's statistics are from the measured ones.

For target k (a statistic of a case) with measured value y_k, weight w_k and model values
m_ks over the seeds s = 1..S (the random-field realisations of the case):

- seed mean m̄_k = (1/S) Σ_s m_ks, relative error e_k = (m̄_k − y_k) / |y_k| — or, for a
  tolerant or one-sided target, its deviation beyond the tolerance over its scale
  (:meth:`~.targets.Target.error`);
- ``rms`` (default): J = sqrt(Σ_k w_k e_k² / Σ_k w_k) over the targets of every case — the
  weighted RMS of the relative errors of the seed-averaged statistics;
- ``mean-max`` (the criterion of the project's first calibration, docs/parameters.md):
  per case, the mean over its seeds of max_k (w_k / max_j w_j) |m_ks − y_k| / |y_k|, then
  the mean over the cases — one realisation's worst statistic, averaged over realisations;
- ``worst``: J = max_k (w_k / max_j w_j) |e_k| — the worst relative error of the
  seed-averaged statistics (the plain max_k |e_k| when the weights are equal), reported
  with every objective.

A candidate with a diverged or failed instance scores J = +inf. :func:`seed_jackknife`
estimates how much of J is the luck of the seeds (leave-one-seed-out standard error).
"""
from __future__ import annotations

import math

import numpy as np

OBJECTIVES = ("rms", "mean-max", "worst")


def relative_errors(case, stats: np.ndarray) -> tuple:
    """(e_k of the seed means (n_targets,), per-seed errors (n_targets, n_seeds)): each
    target's :meth:`~.targets.Target.error` (plain relative errors unless tolerant/one-sided)."""
    stats = np.asarray(stats, float)
    e = np.array([t.error(stats[k].mean()) for k, t in enumerate(case.targets)], float)
    per_seed = np.array([t.error(stats[k]) for k, t in enumerate(case.targets)], float).reshape(stats.shape)
    return e, per_seed


def score(cases, stats: list) -> dict:
    """J_rms, J_mean_max and J_worst of one candidate; ``stats[c]``: (n_targets, n_seeds) of case c."""
    if any(not np.all(np.isfinite(s)) for s in stats):
        return {"rms": math.inf, "mean-max": math.inf, "worst": math.inf}
    w_max = max(t.weight for c in cases for t in c.targets)
    num = den = 0.0
    worst, per_case = 0.0, []
    for case, s in zip(cases, stats):
        e, per_seed = relative_errors(case, s)
        w = np.array([t.weight for t in case.targets])
        num += float(np.sum(w * e**2))
        den += float(np.sum(w))
        if np.any(w > 0):
            worst = max(worst, float(np.max(w / w_max * np.abs(e))))
            scaled = (w / np.max(w))[:, None] * np.abs(per_seed)
            per_case.append(float(np.mean(np.max(scaled, axis=0))))
    return {"rms": math.sqrt(num / den), "mean-max": float(np.mean(per_case)), "worst": worst}


def seed_jackknife(cases, stats: list, objective: str) -> float:
    """Jackknife standard error of J over the seeds: J recomputed with seed i left out of
    every case, SE = sqrt((n−1)/n Σ_i (J_(i) − mean)²). NaN unless every case has the same n ≥ 2 seeds."""
    n = {s.shape[1] for s in stats}
    if len(n) != 1 or min(n) < 2:
        return math.nan
    n = n.pop()
    js = np.array([score(cases, [np.delete(s, i, axis=1) for s in stats])[objective] for i in range(n)])
    if not np.all(np.isfinite(js)):
        return math.nan
    return float(math.sqrt((n - 1) / n * np.sum((js - js.mean()) ** 2)))


def residual_rows(cases, stats: list) -> list:
    """One row per target: measured, model mean over seeds, seed spread, relative error,
    per-seed values, and how many seeds alone meet the target (error 0: within its tolerance
    or on the allowed side; for a plain target only an exact hit)."""
    rows = []
    for case, s in zip(cases, stats):
        e, per_seed = relative_errors(case, s)
        for k, t in enumerate(case.targets):
            vals = s[k]
            spread = float(np.std(vals, ddof=1)) if len(vals) > 1 else 0.0
            rows.append({"case": case.name, "statistic": t.key, "unit": t.unit, "measured": t.measured,
                         "weight": t.weight, "tolerance": t.tolerance, "scale": t.scale_value, "side": t.side,
                         "model_mean": float(np.mean(vals)), "seed_spread": spread,
                         "seed_min": float(np.min(vals)), "seed_max": float(np.max(vals)),
                         "rel_error": float(e[k]), "seeds_met": int(np.sum(per_seed[k] == 0.0)),
                         "per_seed": [float(v) for v in vals]})
    return rows
