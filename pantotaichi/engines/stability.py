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

from ..params import KMH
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
    key = ("limit", lo, hi, tol) + _key(model, instance)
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


STABILITY_TOL = 1e-6
"""ρ ≤ 1 + tol counts as stable (the tolerance of :func:`max_stable_dt` too)."""


class UnstableTimeStep(ValueError):
    """A time step above the scheme's stability limit; ``suggested_dt`` [s] is the largest
    stable step that divides 1 ms (the default output interval)."""

    def __init__(self, message: str, dt: float, limit: float, suggested_dt: float):
        super().__init__(message)
        self.dt, self.limit, self.suggested_dt = dt, limit, suggested_dt


def unstable_instances(model, dt: float, instances=None) -> list:
    """Instances (of ``instances``, default all) whose linearised IMEX step at dt [s] has
    spectral radius ρ > 1 + tol. One ρ evaluation per instance at the requested dt (~0.05 s)
    instead of the bisection for the limit (~2 s): the limit is computed for the message only."""
    idx = range(model.n_instances) if instances is None else instances
    return [i for i in idx if _radius_cached(model, dt, i) > 1 + STABILITY_TOL]


def stability_limit(model, instances=None) -> float:
    """Largest stable dt [s] over ``instances`` of ``model`` (all when None)."""
    idx = range(model.n_instances) if instances is None else instances
    return min(float(max_stable_dt(model, i)) for i in idx)


def extreme_instances(model) -> list:
    """Instances at the ends of what the stability bound depends on most: the spring-box
    stiffness kb and damping cb, the support factor α_s and the speed (and instance 0)."""
    picks = {0}
    arrays = [model.speed, model.support_factor]
    if model.variant == "multibody":
        arrays += [model.design["kb"], model.design["cb"]]
    for a in arrays:
        picks |= {int(np.argmax(a)), int(np.argmin(a))}
    return sorted(picks)


def check_time_step(model, dt: float, instances=None) -> None:
    """Raise :class:`UnstableTimeStep` when dt [s] exceeds the stability limit of any of
    ``instances`` (default: :func:`extreme_instances`); called by ``engines.simulate``."""
    picks = extreme_instances(model) if instances is None else list(instances)
    bad = unstable_instances(model, dt, picks)
    if bad:
        limit = stability_limit(model, bad)
        spec = model.specs[bad[0]]
        detail = f"kb = {spec.kb:g} N/m, " if model.variant == "multibody" else ""
        raise UnstableTimeStep(f"dt = {dt:g} s is above the stability limit {limit:.3g} s of the scheme "
                               f"(e.g. {detail}speed = {spec.speed / KMH:g} km/h)", dt, limit, nice_dt(limit))


def nice_dt(limit: float) -> float:
    """Largest dt ≤ limit of the form 1 ms / k with k = 1, 2, 4, 5 × 10^j (divides 1 ms and
    prints as a short decimal: 5e-4, 2.5e-4, 2e-4, 1e-4, ...)."""
    for j in range(0, 7):
        for k in (1, 2, 4, 5):
            dt = 1e-3 / (k * 10**j)
            if dt <= limit * (1 + 1e-12):
                return dt
    return 1e-3 / 10**7


def _key(model, instance: int) -> tuple:
    """What the linearisation depends on (the instance's design, speed, support factor)."""
    return (model.params, model.variant, model.line.n_dof, float(model.speed[instance]),
            tuple(float(v[instance]) for v in model.design.values()), float(model.support_factor[instance]))


def _radius_cached(model, dt: float, instance: int) -> float:
    key = ("rho", dt) + _key(model, instance)
    if key not in _CACHE:
        _CACHE[key] = spectral_radius(model, dt, instance)
    return _CACHE[key]
