"""Stability limit of the IMEX scheme, from the spectrum of its one-step map (docs/scheme.md).

The implicit part (trapezoidal rule on the linear beam) is A-stable, so the limit comes
from the explicit part: the pantograph, the spring boxes and the contacts advanced with
Heun's method. Rather than estimating it from a formula, we linearise the *actual* step
map y_{n+1} = Φ_h(y_n) of :func:`~pantotaichi.engines.numpy_engine.imex_step` about the
static equilibrium (contacts closed, running, friction on) by central differences — one
perturbed copy of the instance per state component, all advanced together as one numpy
ensemble — and find the largest h with spectral radius ρ(∂Φ_h/∂y) ≤ 1 + tol by bisection.

Radii and limits are remembered in a bounded least-recently-used cache (:data:`CACHE_SIZE`)
keyed by :func:`instance_key` — the parameter hash and a digest of everything the
instance's step map depends on — so a result never depends on what was checked before.
Behind it a bounded folder on disk (:class:`_DiskStore`, :data:`DISK_CACHE_SIZE` files) keeps
them for later processes, keyed the same way plus a digest of the code the step map runs:
a warm ``reproduce`` skips ~14 s of CPU of eigenvalues (docs/benchmarks.md). The check only
decides whether a run starts; no number of a result comes from either cache.
"""
from __future__ import annotations

import functools
import hashlib
from pathlib import Path

import numpy as np

from ..diskcache import CACHE_DIR_ENV, BoundedCache, DiskStore, cache_folder  # noqa: F401 (CACHE_DIR_ENV, cache_folder: this module's API)
from ..model.state import State
from ..params import KMH
from ..params.files import params_hash
from .numpy_engine import BeamSolver, imex_step


DISK_CACHE_SIZE = 4096
"""Files the stability store keeps (~40 bytes each); the oldest go first beyond it."""


@functools.lru_cache(maxsize=1)
def _code_digest() -> str:
    """Digest of the code the linearised step map runs (the model layer, the numpy engine's
    step, this module) and of numpy's version (its LAPACK gives the eigenvalues): an edit
    is a new store, so a stored radius is always the one this code computes."""
    package = Path(__file__).resolve().parent.parent
    files = sorted((package / "model").glob("*.py")) + [package / "engines" / "numpy_engine.py", Path(__file__)]
    h = hashlib.sha256(np.__version__.encode())
    for f in files:
        h.update(f"{f.parent.name}/{f.name}".encode() + b"\0" + f.read_bytes())
    return h.hexdigest()[:16]


class _DiskStore(DiskStore):
    """Floats by key (``float.hex``, exact) in ``cache_folder()/stability-<code digest>/``
    (:class:`~pantotaichi.diskcache.DiskStore`: bounded, atomic, safe to share)."""

    def __init__(self, maxsize: int):
        super().__init__(lambda: f"stability-{_code_digest()}", maxsize)

    def get(self, key) -> float | None:
        data = self.get_bytes(key)
        try:
            return None if data is None else float.fromhex(data.decode().strip())
        except (UnicodeDecodeError, ValueError):
            return None

    def put(self, key, value: float) -> None:
        self.put_bytes(key, (float(value).hex() + "\n").encode())


CACHE_SIZE = 1024
"""Results remembered per process (a sweep's chunks re-check the same extreme instances; a few
floats each, ~2 s of bisection or ~0.05–1.2 s of eigenvalues apiece, by line length)."""
_CACHE = BoundedCache(CACHE_SIZE, _DiskStore(DISK_CACHE_SIZE))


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
    y1 = imex_step(ens, solver, State.from_rows(ys, n_p), one.timeline.t_run, dt)[0].rows()
    return ((y1[:n] - y1[n:]) / (2 * scale[:, None])).T


def spectral_radius(model, dt: float, instance: int = 0) -> float:
    """ρ of the linearised one-step map."""
    return float(np.max(np.abs(np.linalg.eigvals(amplification_matrix(model, dt, instance)))))


def max_stable_dt(model, instance: int = 0, lo: float = 1e-5, hi: float = 2e-2, tol: float = 1e-6) -> float:
    """Largest time step [s] with ρ ≤ 1 + tol for ``instance`` (bisection in log dt, ~3 % precision)."""
    return _CACHE.get(("limit", lo, hi, tol, instance_key(model, instance)),
                      lambda: _bisect_limit(model, instance, lo, hi, tol))


def _bisect_limit(model, instance: int, lo: float, hi: float, tol: float) -> float:
    if spectral_radius(model, hi, instance) <= 1 + tol:
        return hi
    for _ in range(40):
        mid = np.sqrt(lo * hi)
        if spectral_radius(model, mid, instance) <= 1 + tol:
            lo = mid
        else:
            hi = mid
        if hi / lo < 1.03:
            break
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
    """Instances at the ends of what the stability bound depends on most: the pantograph's
    ``stability_fields`` (multibody: the spring-box stiffness kb and damping cb), the support
    factor α_s and the speed (and instance 0)."""
    picks = {0}
    arrays = [model.speed, model.support_factor]
    arrays += [getattr(model.design, name) for name in model.pantograph.stability_fields]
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
        detail = model.pantograph.describe(model.design, bad[0])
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


def instance_key(model, instance: int) -> tuple:
    """What the linearisation of ``instance`` depends on, as a hashable key: the parameter
    hash (``params.files.params_hash``), the variant, the timeline, the line (spans, elements
    per span; the node positions of unequal spans) and a digest of the instance's own arrays
    (speed, contact offsets, design values, support factor and heights, friction and
    irregularity samples, q_c0 and the static state). Two instances with the same key have the same step map."""
    h = hashlib.sha256()
    arrays = [model.speed, model.offsets, model.support_factor, model.support_heights, model.mu,
              model.roughness, model.qc0, model.q_static, model.qc_static]
    for a in arrays:
        h.update(np.ascontiguousarray(a[instance], dtype=np.float64).tobytes())
    h.update(np.array(model.design.values_at(instance), dtype=np.float64).tobytes())
    if not model.line.uniform:      # unequal spans: the node positions shape the step map
        h.update(np.ascontiguousarray(model.line.node_x, dtype=np.float64).tobytes())
    return (params_hash(model.params), model.variant, repr(model.timeline), float(model.s0),
            float(model.mu_spacing), model.line.n_dof, model.meta.get("n_spans"), model.meta.get("elements_per_span"),
            h.hexdigest())


def _radius_cached(model, dt: float, instance: int) -> float:
    return _CACHE.get(("rho", dt, instance_key(model, instance)), lambda: spectral_radius(model, dt, instance))
