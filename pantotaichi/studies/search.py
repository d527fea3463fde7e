"""Constrained coordinate search over change ratios r (SPEC §5, paper §4.2 eq 32).

Protocol, as the paper states it:
- r_j ∈ [−0.30, 0.30] for every coordinate (x_j = x_j0 (1 + r_j));
- relative steps [0.15, 0.10, 0.05, 0.025], at most two passes per step;
- a pass builds the candidate set C_m = {clip(x_m ± s e_j)} (duplicates of x_m, i.e.
  trials clipped back onto the current point, and repeated candidates are skipped) and
  evaluates it as *one batch* (one ensemble launch);
- x_{m+1} = argmin_{C_m} J, accepted only if J(x_{m+1}) < J(x_m) − ε_J, ε_J = 1e-4;
  otherwise the search goes on with the next smaller step;
- it ends after the last step.

The search knows nothing about pantographs: ``evaluate_batch(list of r vectors) -> list
of J`` is the only link to the simulation, so it is tested on analytic objectives.
Ties between equally good candidates go to the first in the order (+e_1, −e_1, +e_2, …).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

STEPS = (0.15, 0.10, 0.05, 0.025)
BOUND = 0.30
"""The paper's bound on every design change ratio r (±30 %), beyond which the spring-box
model is outside its validated range; the one home of that bound."""
MAX_PASSES = 2
THRESHOLD = 1e-4
DECIMALS = 12   # r is rounded so that 0.15 + 0.15 and 0.30 are the same point


def validate_change_ratio(r: float, limit: float = BOUND) -> float:
    """Check a design change ratio r (a fraction: 0.1 = +10 %) lies within ±``limit``."""
    try:
        r = float(r)
    except (TypeError, ValueError):
        raise ValueError(f"change ratio r must be a number, got {r!r}") from None
    if not math.isfinite(r) or abs(r) > limit + 1e-12:
        raise ValueError(f"change ratio r = {r:g} is outside ±{limit * 100:g} % (±{limit:g})")
    return r


@dataclass
class SearchPass:
    """One pass: its step, the point it started from, every candidate and its J."""

    step: float
    start: tuple
    J_start: float
    candidates: list
    J: list
    accepted: bool
    best: int

    def as_dict(self) -> dict:
        return {"step": self.step, "start": list(self.start), "J_start": self.J_start,
                "candidates": [list(c) for c in self.candidates], "J": list(self.J),
                "accepted": self.accepted, "best": self.best}


@dataclass
class SearchResult:
    """Final point, its J, the starting J and the full history of passes."""

    r: tuple
    J: float
    J0: float
    history: list = field(default_factory=list)
    n_evaluations: int = 0

    def as_dict(self) -> dict:
        return {"r": list(self.r), "J": self.J, "J0": self.J0, "n_evaluations": self.n_evaluations,
                "history": [p.as_dict() for p in self.history]}


def _point(x) -> tuple:
    return tuple(float(v) + 0.0 for v in np.round(np.asarray(x, float), DECIMALS))


def candidates(x, step: float, bound: float = BOUND) -> list:
    """± trials along each coordinate, clipped to [−bound, bound], without duplicates."""
    x = np.asarray(x, float)
    here = _point(x)
    out = []
    for j in range(len(x)):
        for sign in (1.0, -1.0):
            c = x.copy()
            c[j] = np.clip(c[j] + sign * step, -bound, bound)
            c = _point(c)
            if c != here and c not in out:
                out.append(c)
    return out


def _checked(values, n: int) -> list:
    values = [float(v) for v in values]
    if len(values) != n:
        raise ValueError(f"evaluate_batch returned {len(values)} values for {n} candidates")
    return [v if not math.isnan(v) else math.inf for v in values]


def coordinate_search(evaluate_batch, n_dim: int = 4, x0=None, steps=STEPS, bound: float = BOUND,
                      max_passes: int = MAX_PASSES, threshold: float = THRESHOLD, moves=None) -> SearchResult:
    """Run the coordinate search from ``x0`` (default r = 0); NaN J counts as +inf.

    ``moves(x, step, bound)``: the trial points of a pass (default :func:`candidates`, the
    paper's ± step along each coordinate).
    """
    moves = moves or candidates
    x = _point(np.zeros(n_dim) if x0 is None else x0)
    if any(abs(v) > bound for v in x):
        raise ValueError(f"x0 {x} outside the bounds ±{bound}")
    j_cur = _checked(evaluate_batch([x]), 1)[0]
    res = SearchResult(x, j_cur, j_cur, [], 1)
    for step in steps:
        for _ in range(max_passes):
            cands = moves(x, step, bound)
            if not cands:
                break
            js = _checked(evaluate_batch(cands), len(cands))
            res.n_evaluations += len(cands)
            best = int(np.argmin(js))
            accepted = js[best] < j_cur - threshold
            res.history.append(SearchPass(step, x, j_cur, cands, js, accepted, best))
            if not accepted:
                break
            x, j_cur = cands[best], js[best]
    res.r, res.J = x, j_cur
    return res
