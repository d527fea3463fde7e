"""One-factor-at-a-time sensitivity of η_φ, η_σ, η_U to l0, lk, kb, cb (SPEC §5, paper §4.1).

The cases: the baseline design plus each of l0, lk, kb, cb at ±10, ±20, ±30 % with the
others at baseline (25 instances), and optionally the separate preload check F0 ±10..30 %
(6 more), all in *one* ensemble launch at the study's operating point (adverse, 120 km/h).

The lk rule (SPEC §5) needs nothing here: ``build_model`` re-solves every instance's
static equilibrium with the uplift moment T0 chosen so that the static contact force
stays at ``static_uplift``, so an instance with another lk (or F0) starts with the same
static spring-box and contact forces, only at another frame attitude.

Definitions (docs/studies.md):
- change Δ_k = 100 (η(p_k) − η(p0))/η(p0) [%] at perturbation p_k [%];
- mean trend = least-squares slope through the origin of Δ against p over the six
  perturbed levels, s = Σ p_k Δ_k / Σ p_k² [% per %] (an elasticity; its sign is the
  direction "produced by positive perturbations", paper Fig 8); diverged levels are left out;
- ranking per index: parameters ordered by |s|, largest first.
"""
from __future__ import annotations

import math

import numpy as np

from ..indices import PRIMARY_KEYS
from .runner import DESIGN_VARS, StudyConfig, baseline_design, indices_of, run_specs, spec

LEVELS = (-0.30, -0.20, -0.10, 0.10, 0.20, 0.30)


def sensitivity_cases(cfg: StudyConfig, params=DESIGN_VARS, levels=LEVELS, include_f0: bool = True) -> list:
    """Cases ``{"param", "level", "value", "spec"}``; first the baseline (param None)."""
    x0 = baseline_design(cfg.params)
    cases = [{"param": None, "level": 0.0, "value": None, "spec": spec(cfg)}]
    names = list(params) + (["F0"] if include_f0 else [])
    for name in names:
        for lev in levels:
            value = x0[name] * (1.0 + lev)
            cases.append({"param": name, "level": lev, "value": value, "spec": spec(cfg, {name: value})})
    return cases


def change_pct(value: float, base: float) -> float:
    """100 (value − base)/base [%] (NaN when either is not finite)."""
    if not (math.isfinite(value) and math.isfinite(base)) or base == 0:
        return math.nan
    return 100.0 * (value - base) / base


def mean_trend(levels_pct, changes_pct) -> float:
    """Least-squares slope through the origin of changes vs levels [% per %], NaN-safe."""
    p = np.asarray(levels_pct, float)
    d = np.asarray(changes_pct, float)
    ok = np.isfinite(d) & (p != 0)
    if not np.any(ok):
        return math.nan
    return float(np.sum(p[ok] * d[ok]) / np.sum(p[ok] ** 2))


def rank(trends: dict, params) -> dict:
    """For each index, the parameters by decreasing |trend| (NaN last)."""
    def key(name, idx):
        v = trends[name][idx]
        return -abs(v) if math.isfinite(v) else math.inf
    return {idx: sorted(params, key=lambda n: key(n, idx)) for idx in PRIMARY_KEYS}


def analyse(cases: list, indices: list, params=DESIGN_VARS, levels=LEVELS) -> dict:
    """Changes, trends, ranking and F0 check from the cases and their indices."""
    base = indices[0]
    by = {(c["param"], round(c["level"], 9)): ind for c, ind in zip(cases, indices)}
    lev_pct = [100.0 * lev for lev in levels]
    curves, trends = {}, {}
    for name in list(params) + (["F0"] if any(c["param"] == "F0" for c in cases) else []):
        curves[name] = {idx: [change_pct(by[(name, round(lev, 9))][idx], base[idx]) for lev in levels]
                        for idx in PRIMARY_KEYS}
        trends[name] = {idx: mean_trend(lev_pct, curves[name][idx]) for idx in PRIMARY_KEYS}
    out = {"levels_pct": lev_pct, "params": list(params), "baseline": base,
           "change_pct": {n: curves[n] for n in params}, "trend": {n: trends[n] for n in params},
           "ranking": rank(trends, params),
           "diverged": [{"param": c["param"], "level": c["level"]} for c, ind in zip(cases, indices)
                        if not math.isfinite(ind.get("eta_sigma", math.nan))]}
    if "F0" in curves:
        out["f0_check"] = {"change_pct": curves["F0"],
                           "max_abs_pct": {idx: float(np.nanmax(np.abs(curves["F0"][idx]))) for idx in PRIMARY_KEYS}}
    out["cases"] = [{"param": c["param"], "level": c["level"], "value": c["value"], "indices": ind}
                    for c, ind in zip(cases, indices)]
    return out


def run_sensitivity(cfg: StudyConfig, params=DESIGN_VARS, levels=LEVELS, include_f0: bool = True,
                    progress=None) -> dict:
    """Build the cases, run them as one ensemble, analyse (see module doc)."""
    cases = sensitivity_cases(cfg, params, levels, include_f0)
    results = run_specs(cfg, [c["spec"] for c in cases], progress)
    out = analyse(cases, indices_of(results), params, levels)
    out["config"] = cfg.describe()
    out["n_instances"] = len(cases)
    return out
