"""Composite objective J with the soft-constraint penalty (SPEC §5, paper §4.2 eqs 30–31).

    J(x) = w1 η_φ(x)/η_φ(x0) + w2 η_σ(x)/η_σ(x0) + w3 η_U(x)/η_U(x0) + P(x)

    P(x) = ρ_m   · max(0, |F̄(x) − F̄0| / F̄0 − τ_m)²             mean deviation beyond ±10 %
         + ρ_max · max(0, (Fmax(x) − Fmax0) / Fmax0 − τ_max)²      max increase beyond +10 %
         + ρ_min · max(0, (Fmin0 − Fmin(x)) / S_min)²              any min decrease

with ρ = (5, 3, 2) and τ_m = τ_max = 0.10 (paper §4.2: "activated beyond 10 %"); the
minimum-force term has no activation threshold in the paper, so none here.

Zero baseline minimum (the adverse case, Table 2: Fmin0 = 0 N). The relative decrease
(Fmin0 − Fmin)/Fmin0 is 0/0 there. Choice: the scale is S_min = Fmin0 when Fmin0 > 0 and
the baseline mean F̄0 otherwise. Contact forces are unilateral (F_i ≥ 0, SPEC §2.1), so a
candidate can never have a minimum below 0 N and the term is then exactly zero: with
contact loss already in the baseline, "do not lower the minimum" cannot be violated, and
dividing by F̄0 keeps the term finite and continuous if a model variant ever produced a
negative minimum. The contact-loss exposure that the term can no longer see is reported
separately (poor-contact risk at 0 N, Fig 13), not hidden in J. docs/studies.md.

A diverged instance (status "diverged", NaN indices) is infeasible: J = +inf.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..indices import PRIMARY_KEYS

WEIGHT_SETS = {"W1": (0.40, 0.35, 0.25), "W2": (0.50, 0.30, 0.20), "W3": (0.30, 0.35, 0.35)}


@dataclass(frozen=True)
class Penalty:
    """Penalty coefficients ρ and activation thresholds τ (paper §4.2)."""

    rho_mean: float = 5.0
    rho_max: float = 3.0
    rho_min: float = 2.0
    mean_tolerance: float = 0.10   # τ_m: |ΔF̄|/F̄0 allowed without penalty [-]
    max_tolerance: float = 0.10    # τ_max: ΔFmax/Fmax0 allowed without penalty [-]


@dataclass(frozen=True)
class Weights:
    """Weights (w1, w2, w3) of η_φ, η_σ, η_U; default W1 of the paper."""

    w: tuple = WEIGHT_SETS["W1"]

    @classmethod
    def named(cls, name: str) -> "Weights":
        if name not in WEIGHT_SETS:
            raise ValueError(f"unknown weight set {name!r}; choose from {sorted(WEIGHT_SETS)}")
        return cls(WEIGHT_SETS[name])


def _finite(ind: dict, keys) -> bool:
    return all(isinstance(ind.get(k), (int, float)) and math.isfinite(ind[k]) for k in keys)


def min_force_scale(base: dict) -> float:
    """S_min [N]: Fmin0 if it is positive, otherwise the baseline mean F̄0 (module doc)."""
    return base["min"] if base["min"] > 0 else base["mean"]


def penalty_terms(ind: dict, base: dict, pen: Penalty = Penalty()) -> dict:
    """The three penalty terms (dimensionless) of candidate indices ``ind`` vs ``base``.

    ``ind``/``base`` carry ``mean``, ``max``, ``min`` of the total contact force [N].
    """
    mean_dev = abs(ind["mean"] - base["mean"]) / base["mean"]
    max_inc = (ind["max"] - base["max"]) / base["max"]
    min_dec = (base["min"] - ind["min"]) / min_force_scale(base)
    return {"mean": pen.rho_mean * max(0.0, mean_dev - pen.mean_tolerance) ** 2,
            "max": pen.rho_max * max(0.0, max_inc - pen.max_tolerance) ** 2,
            "min": pen.rho_min * max(0.0, min_dec) ** 2}


def evaluate(ind: dict, base: dict, weights: Weights = Weights(), pen: Penalty = Penalty()) -> dict:
    """J and its parts for one candidate: ``J``, ``ratios`` (η/η0), ``terms``, ``P``.

    NaN or infinite indices (a diverged run) give J = +inf and ``feasible`` False;
    ``feasible`` is otherwise P == 0 (no soft constraint active).
    """
    keys = PRIMARY_KEYS + ("mean", "max", "min")
    if not _finite(ind, keys):
        return {"J": math.inf, "ratios": None, "terms": None, "P": math.inf, "feasible": False}
    ratios = {k: ind[k] / base[k] for k in PRIMARY_KEYS}
    terms = penalty_terms(ind, base, pen)
    p = sum(terms.values())
    j = sum(w * ratios[k] for w, k in zip(weights.w, PRIMARY_KEYS)) + p
    return {"J": j, "ratios": ratios, "terms": terms, "P": p, "feasible": p == 0.0}


def objective(ind: dict, base: dict, weights: Weights = Weights(), pen: Penalty = Penalty()) -> float:
    """J of one candidate (+inf when diverged)."""
    return evaluate(ind, base, weights, pen)["J"]


def improvement_pct(before: float, after: float) -> float:
    """Reduction of an index in % of its value before: 100 (before − after)/before."""
    return 100.0 * (before - after) / before
