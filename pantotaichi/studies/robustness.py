"""Robustness and transferability of the optimised design (SPEC §5, paper §4.3; Tables 6–8).

- :func:`run_seeds`: friction seeds 2026, 2117, 2208, 2299, 2390 with the support heights
  fixed (height seed of the study), baseline and optimised design, plus the +10 %
  one-at-a-time perturbation of l0, lk, kb, cb about the baseline under each seed — one
  launch of 6 instances per seed (Table 6, Figs 17–18).
- :func:`weights_table`: J of the fixed optimised design under W1, W2, W3 (Table 7). The
  weights only enter the evaluation, so no simulation is needed (as in the paper).
- :func:`run_cross_condition`: the same design, not re-tuned, in the ordinary (baseline
  scenario) case at 120 km/h and the adverse case at 100 km/h (Table 8, Fig 20).

Mean ± sd over seeds use the sample standard deviation (ddof = 1).
"""
from __future__ import annotations

import math

import numpy as np

from ..params import KMH
from ..indices import PRIMARY_KEYS
from .objective import WEIGHT_SETS, Penalty, Weights, evaluate, improvement_pct
from .runner import DESIGN_VARS, StudyConfig, baseline_design, design_from_r, indices_of, run_specs, spec
from .schedule import Job, Plan, run_plan
from .sensitivity import change_pct

SEEDS = (2026, 2117, 2208, 2299, 2390)
RANKING_STEP = 0.10


def _mean_sd(values) -> tuple:
    v = np.asarray(values, float)
    return float(np.mean(v)), float(np.std(v, ddof=1)) if len(v) > 1 else 0.0


def seed_ranking(base: dict, perturbed: dict) -> dict:
    """Per index, the parameters by decreasing |Δ%| at +10 % (Fig 18), with the changes."""
    out = {}
    for idx in PRIMARY_KEYS:
        ch = {p: change_pct(perturbed[p][idx], base[idx]) for p in DESIGN_VARS}
        order = sorted(DESIGN_VARS, key=lambda p: -abs(ch[p]) if math.isfinite(ch[p]) else math.inf)
        out[idx] = {"order": order, "change_pct": ch}
    return out


def seeds_plan(cfg: StudyConfig, r_opt, seeds=SEEDS) -> Plan:
    """:func:`run_seeds` as a :class:`~.schedule.Plan`."""
    x0 = baseline_design(cfg.params)
    opt = design_from_r(r_opt, cfg.params)
    specs = []
    for s in seeds:
        specs.append(spec(cfg, friction_seed=s))
        specs.append(spec(cfg, opt, friction_seed=s))
        specs += [spec(cfg, {p: x0[p] * (1 + RANKING_STEP)}, friction_seed=s) for p in DESIGN_VARS]
    return Plan({"all": Job(cfg, specs)}, lambda results: _seeds_table(cfg, seeds, indices_of(results["all"])))


def run_seeds(cfg: StudyConfig, r_opt, seeds=SEEDS, progress=None) -> dict:
    """Table 6 and the per-seed +10 % ranking, one launch for all seeds."""
    return run_plan(seeds_plan(cfg, r_opt, seeds), progress, run_specs)


def _seeds_table(cfg: StudyConfig, seeds, ind: list) -> dict:
    per_seed, stride = [], 2 + len(DESIGN_VARS)
    for i, s in enumerate(seeds):
        b, o = ind[i * stride], ind[i * stride + 1]
        pert = dict(zip(DESIGN_VARS, ind[i * stride + 2:(i + 1) * stride]))
        per_seed.append({"seed": s, "baseline": {k: b[k] for k in PRIMARY_KEYS},
                         "optimised": {k: o[k] for k in PRIMARY_KEYS},
                         "improvement_pct": {k: improvement_pct(b[k], o[k]) for k in PRIMARY_KEYS},
                         "ranking": seed_ranking(b, pert)})
    return {"seeds": list(seeds), "per_seed": per_seed, "summary": _seed_summary(per_seed),
            "first_ranked_counts": _first_counts(per_seed), "config": cfg.describe()}


def _seed_summary(per_seed: list) -> dict:
    out = {}
    for k in PRIMARY_KEYS:
        imp = [p["improvement_pct"][k] for p in per_seed]
        out[k] = {"baseline_mean_sd": _mean_sd([p["baseline"][k] for p in per_seed]),
                  "optimised_mean_sd": _mean_sd([p["optimised"][k] for p in per_seed]),
                  "improvement_mean": float(np.mean(imp)),
                  "improvement_range": (float(np.min(imp)), float(np.max(imp))),
                  "improved_in_all": bool(all(v > 0 for v in imp))}
    return out


def _first_counts(per_seed: list) -> dict:
    """How many seeds rank each parameter first, and how often the full order repeats."""
    out = {}
    for k in PRIMARY_KEYS:
        firsts = [p["ranking"][k]["order"][0] for p in per_seed]
        orders = [tuple(p["ranking"][k]["order"]) for p in per_seed]
        common = max(set(orders), key=orders.count)
        out[k] = {"first": {p: firsts.count(p) for p in DESIGN_VARS},
                  "modal_order": list(common), "modal_order_count": orders.count(common)}
    return out


def weights_table(before: dict, after: dict, penalty: Penalty = Penalty()) -> dict:
    """J of the optimised design under each weight set; J0 = 1 by construction (Table 7)."""
    out = {}
    for name, w in WEIGHT_SETS.items():
        j0 = evaluate(before, before, Weights(w), penalty)["J"]
        j = evaluate(after, before, Weights(w), penalty)["J"]
        out[name] = {"w": list(w), "J0": j0, "J_opt": j, "reduction_pct": improvement_pct(j0, j)}
    return out


CONDITIONS = {"ordinary_120": ("baseline", 120.0), "adverse_100": ("adverse", 100.0)}


def run_cross_condition(cfg: StudyConfig, r_opt, conditions=CONDITIONS, progress=None) -> dict:
    """Table 8: before, after and change [%] (negative = reduction) in each condition."""
    opt = design_from_r(r_opt, cfg.params)
    specs = []
    for scen, kmh in conditions.values():
        specs.append(spec(cfg, scenario=scen, speed=kmh * KMH))
        specs.append(spec(cfg, opt, scenario=scen, speed=kmh * KMH))
    ind = indices_of(run_specs(cfg, specs, progress))
    out = {}
    for i, name in enumerate(conditions):
        b, o = ind[2 * i], ind[2 * i + 1]
        out[name] = {k: {"before": b[k], "after": o[k], "change_pct": change_pct(o[k], b[k])}
                     for k in PRIMARY_KEYS}
    return out
