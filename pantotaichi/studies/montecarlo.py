"""Beyond the paper (issue 4 item 6): Monte Carlo robustness and a dense design-box scan.

(a) :func:`run_monte_carlo` — N scenario realisations, each a random pair (friction seed,
    support-height seed) drawn from one master seed, every one run with the baseline and
    the optimised design (2N instances in launches of ``batch_size``). Per index: the
    distribution of the improvement 100 (η_base − η_opt)/η_base [%], its mean with a 95 %
    normal confidence interval of the mean (± 1.96 s/√n), the 2.5–97.5 % percentile range
    of the distribution, and the probability that the optimised design is better (share
    of realisations with improvement > 0, with its binomial standard error), per index and
    for all three at once.
(b) :func:`run_scan` — n designs r in the box [−0.30, 0.30]⁴ (scrambled Sobol sequence or
    a full grid), plus the baseline and the search optimum, at the reference operating
    point; J of each relative to the baseline (:mod:`.objective`); "feasible" means a
    finite result with every soft constraint inactive (P = 0). Reports the best feasible
    design, where the search optimum ranks among the feasible designs, and the Pareto
    front of (η_φ, η_σ, η_U) among the feasible designs (minimisation, non-dominated).
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from scipy.stats import qmc

from ..indices import PRIMARY_KEYS
from .objective import Penalty, Weights, evaluate, improvement_pct
from .runner import DESIGN_VARS, StudyConfig, design_from_r, indices_of, run_specs, spec
from .search import BOUND

MAX_SEED = 2**31 - 1


def _lean(cfg: StudyConfig) -> StudyConfig:
    # Only indices are read here; an engine that honours it can drop the histories.
    return cfg.with_(engine_config=replace(cfg.engine_config, keep_histories=False, snapshot_every=0))


def draw_seeds(n: int, master_seed: int = 2026) -> np.ndarray:
    """(n, 2) distinct (friction_seed, height_seed) pairs from one master seed."""
    rng = np.random.default_rng(master_seed)
    pairs = set()
    out = []
    while len(out) < n:
        p = tuple(int(v) for v in rng.integers(0, MAX_SEED, 2))
        if p not in pairs:
            pairs.add(p)
            out.append(p)
    return np.array(out, dtype=np.int64).reshape(n, 2)


def distribution_summary(imp: np.ndarray) -> dict:
    """Mean, 95 % CI of the mean, 2.5/97.5 % percentiles, P(better) of improvements [%]."""
    imp = imp[np.isfinite(imp)]
    n = len(imp)
    if n == 0:
        return {"n": 0}
    mean, sd = float(np.mean(imp)), float(np.std(imp, ddof=1)) if n > 1 else 0.0
    half = 1.96 * sd / math.sqrt(n)
    p = float(np.mean(imp > 0))
    return {"n": n, "mean": mean, "sd": sd, "mean_ci95": (mean - half, mean + half),
            "p2_5": float(np.percentile(imp, 2.5)), "p97_5": float(np.percentile(imp, 97.5)),
            "min": float(np.min(imp)), "max": float(np.max(imp)),
            "p_better": p, "p_better_se": math.sqrt(p * (1 - p) / n)}


def run_monte_carlo(cfg: StudyConfig, r_opt, n: int = 1000, master_seed: int = 2026, progress=None) -> dict:
    """Improvement distributions over ``n`` random friction/support realisations."""
    seeds = draw_seeds(n, master_seed)
    opt = design_from_r(r_opt, cfg.params)
    specs = []
    for fs, hs in seeds:
        specs.append(spec(cfg, friction_seed=int(fs), height_seed=int(hs)))
        specs.append(spec(cfg, opt, friction_seed=int(fs), height_seed=int(hs)))
    ind = indices_of(run_specs(_lean(cfg), specs, progress))
    base, after = ind[0::2], ind[1::2]
    imp = {k: np.array([improvement_pct(b[k], a[k]) for b, a in zip(base, after)]) for k in PRIMARY_KEYS}
    all_better = np.all([imp[k] > 0 for k in PRIMARY_KEYS], axis=0)
    finite = np.all([np.isfinite(imp[k]) for k in PRIMARY_KEYS], axis=0)
    return {"n": n, "master_seed": master_seed, "r_opt": dict(zip(DESIGN_VARS, map(float, r_opt))),
            "improvement": {k: distribution_summary(imp[k]) for k in PRIMARY_KEYS},
            "p_all_better": float(np.mean(all_better[finite])) if np.any(finite) else math.nan,
            "n_diverged": int(np.sum(~finite)), "improvements_pct": {k: imp[k].tolist() for k in PRIMARY_KEYS},
            "seeds": seeds.tolist(), "config": cfg.describe()}


def sample_box(n: int, method: str = "sobol", seed: int = 2026, bound: float = BOUND) -> np.ndarray:
    """(m, 4) designs r in [−bound, bound]⁴: scrambled Sobol (m = n) or a grid (m = g⁴ ≥ n)."""
    d = len(DESIGN_VARS)
    if method == "sobol":
        m = int(math.ceil(math.log2(max(n, 1))))
        u = qmc.Sobol(d, scramble=True, seed=seed).random_base2(m)[:n]
        return -bound + 2 * bound * u
    if method == "grid":
        g = max(2, int(math.ceil(n ** (1.0 / d) - 1e-9)))
        axis = np.linspace(-bound, bound, g)
        return np.stack(np.meshgrid(*[axis] * d, indexing="ij"), axis=-1).reshape(-1, d)
    raise ValueError(f"unknown sampling method {method!r}; choose sobol or grid")


def pareto_mask(points: np.ndarray) -> np.ndarray:
    """True for the non-dominated rows of ``points`` (n, m), all objectives minimised."""
    pts = np.asarray(points, float)
    keep = np.ones(len(pts), bool)
    for i in range(len(pts)):
        if not keep[i]:
            continue
        dominated = np.all(pts <= pts[i], axis=1) & np.any(pts < pts[i], axis=1)
        if np.any(dominated):
            keep[i] = False
            continue
        # i stays; whatever i dominates can be dropped now (saves later passes).
        worse = np.all(pts >= pts[i], axis=1) & np.any(pts > pts[i], axis=1)
        keep &= ~worse
    return keep


def run_scan(cfg: StudyConfig, r_opt, n: int = 10000, method: str = "sobol", weights: Weights = Weights(),
             penalty: Penalty = Penalty(), seed: int = 2026, progress=None) -> dict:
    """Dense scan of the ±30 % box: J, feasibility, best design, Pareto front (module doc)."""
    box = sample_box(n, method, seed)
    designs = np.vstack([np.zeros((1, len(DESIGN_VARS))), np.asarray(r_opt, float)[None, :], box])
    specs = [spec(cfg, design_from_r(r, cfg.params)) for r in designs]
    ind = indices_of(run_specs(_lean(cfg), specs, progress))
    if not math.isfinite(ind[0].get("eta_sigma", math.nan)):
        raise RuntimeError("baseline design diverged in the scan")
    ev = [evaluate(i, ind[0], weights, penalty) for i in ind]
    J = np.array([e["J"] for e in ev])
    feas = np.array([e["feasible"] for e in ev])
    return _scan_summary(designs, ind, J, feas, method)


def _scan_summary(designs, ind, J, feas, method) -> dict:
    eta = np.array([[i.get(k, math.nan) for k in PRIMARY_KEYS] for i in ind])
    box_feas = feas.copy()
    box_feas[:2] = False   # rank the search optimum against the scanned designs only
    j_search = float(J[1])
    best = int(np.argmin(np.where(box_feas, J, np.inf))) if np.any(box_feas) else None
    front_idx = np.nonzero(box_feas)[0]
    front = front_idx[pareto_mask(eta[front_idx])] if len(front_idx) else front_idx
    opt_dominated_by = int(np.sum(np.all(eta[front_idx] <= eta[1], axis=1) & np.any(eta[front_idx] < eta[1], axis=1)))
    return {"method": method, "n_designs": int(len(designs) - 2), "n_feasible": int(np.sum(box_feas)),
            "n_diverged": int(np.sum(~np.isfinite(J))), "J_search": j_search,
            "search_feasible": bool(feas[1]),
            "best": None if best is None else {"r": dict(zip(DESIGN_VARS, designs[best].tolist())),
                                               "J": float(J[best]), **dict(zip(PRIMARY_KEYS, eta[best].tolist()))},
            "share_feasible_better_than_search": float(np.mean(J[box_feas] < j_search)) if np.any(box_feas) else math.nan,
            "search_is_best": bool(best is None or J[best] >= j_search - 1e-4),
            "search_dominated_by": opt_dominated_by,
            "pareto": [{"r": dict(zip(DESIGN_VARS, designs[i].tolist())), "J": float(J[i]),
                        **dict(zip(PRIMARY_KEYS, eta[i].tolist()))} for i in front],
            "r": designs[2:].tolist(), "J": J[2:].tolist(), "feasible": feas[2:].tolist(),
            "eta": eta[2:].tolist()}
