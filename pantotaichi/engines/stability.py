"""Stability limit of the IMEX scheme, from the spectrum of its one-step map (docs/scheme.md).

The implicit part (trapezoidal rule on the linear beam) is A-stable, so the limit comes
from the explicit part: the pantograph, the spring boxes and the contacts advanced with
Heun's method. Rather than estimating it from a formula, we linearise the *actual* step
map y_{n+1} = Φ_h(y_n) of :func:`~pantotaichi.engines.numpy_engine.imex_step` about the
static equilibrium (contacts closed, running, friction on) by central differences — one
perturbed copy of the instance per state component, all advanced together as one numpy
ensemble — and find the largest h with spectral radius ρ(∂Φ_h/∂y) ≤ 1 + tol by bisection.
"""
from __future__ import annotations

import numpy as np

from .numpy_engine import BeamSolver, imex_step

_CACHE: dict = {}


def amplification_matrix(model, dt: float, instance: int = 0, eps: float = 1e-7) -> np.ndarray:
    """∂Φ_h/∂y of one IMEX step at the static equilibrium of ``instance`` (running, t = t_r)."""
    one = model.subset([instance])
    n_p, n_d = one.n_coords, one.line.n_dof
    n = 2 * (n_p + n_d)
    y0 = np.concatenate([one.q_static[0], np.zeros(n_p), one.qc_static[0], np.zeros(n_d)])
    scale = eps * np.maximum(1.0, np.abs(y0))
    ys = np.concatenate([y0 + np.diag(scale), y0 - np.diag(scale)])
    ens = one.subset(np.zeros(2 * n, dtype=int))
    solver = BeamSolver(ens, dt)
    qp, vp = ys[:, :n_p], ys[:, n_p:2 * n_p]
    qc, vc = ys[:, 2 * n_p:2 * n_p + n_d], ys[:, 2 * n_p + n_d:]
    out = imex_step(ens, solver, qp, vp, qc, vc, one.timeline.t_run, dt)[:4]
    y1 = np.concatenate(out, axis=1)
    return ((y1[:n] - y1[n:]) / (2 * scale[:, None])).T


def spectral_radius(model, dt: float, instance: int = 0) -> float:
    """ρ of the linearised one-step map."""
    return float(np.max(np.abs(np.linalg.eigvals(amplification_matrix(model, dt, instance)))))


def max_stable_dt(model, instance: int = 0, lo: float = 1e-5, hi: float = 2e-2, tol: float = 1e-6) -> float:
    """Largest time step [s] with ρ ≤ 1 + tol for ``instance`` (bisection in log dt, ~3 % precision)."""
    key = (id(model.params), model.variant, model.line.n_dof, instance, float(model.speed[instance]),
           tuple(float(v[instance]) for v in model.design.values()), float(model.support_factor[instance]))
    if key in _CACHE:
        return _CACHE[key]
    if spectral_radius(model, hi, instance) <= 1 + tol:
        _CACHE[key] = hi
        return hi
    for _ in range(40):
        mid = np.sqrt(lo * hi)
        if spectral_radius(model, mid, instance) <= 1 + tol:
            lo = mid
        else:
            hi = mid
        if hi / lo < 1.03:
            break
    _CACHE[key] = lo
    return lo
