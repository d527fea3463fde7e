"""Step size by accuracy (``--dt auto``): a pilot at h and h/2, Richardson's estimate, the
largest dt whose estimated index error stays under the tolerance (docs/scheme.md).

The IMEX scheme is of order 2 (docs/scheme.md, ``tests/test_taichi_engine.py::
test_convergence_order``), so an index computed with step h carries an error
e(h) ≈ C h². Two pilot runs at h and h/2 give I(h) − I(h/2) ≈ C h² (1 − 1/4), hence
e(h) ≈ 4/3 |I(h) − I(h/2)| and C ≈ e(h)/h². The chosen step is the largest dt of the form
1 ms / k (k = 1, 2, 4, 5 × 10^j: it divides the output interval) with C dt² ≤ tolerance
that the scheme's stability check accepts (``stability.unstable_instances``). The pilot runs the ensemble's extreme instances
(``stability.extreme_instances``) over a shortened protocol (``pilot_time`` of running
after the start, statistics over its second half), so it costs a few instance-runs
whatever the ensemble's size.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..indices import INDEX_KEYS
from .stability import extreme_instances, nice_dt, unstable_instances

MIN_FORCE_SCALE = 0.01
"""The minimum force can be ~0 N (contact loss): its error is taken relative to
max(|min|, 1 % of the mean force) so a vanishing minimum does not divide by zero."""


@dataclass(frozen=True)
class StepChoice:
    """The chosen time step and the evidence for it."""

    dt: float                  # chosen step [s]
    pilot_dt: float            # h of the pilot [s]
    estimated_error: float     # estimated largest relative index error at ``dt``
    pilot_error: float         # estimated largest relative index error at h
    tolerance: float
    worst_index: str           # the index with the largest estimated error

    def as_dict(self) -> dict:
        return dict(self.__dict__)


def relative_errors(a: dict, b: dict) -> dict:
    """|a − b| / scale per index (scale: |b|, or the floor for the minimum force)."""
    out = {}
    for k in INDEX_KEYS:
        scale = abs(b[k]) if k != "min" else max(abs(b[k]), MIN_FORCE_SCALE * abs(b["mean"]))
        out[k] = abs(a[k] - b[k]) / scale if scale > 0 else 0.0
    return out


def pilot_model(model, pilot_time: float):
    """The extreme instances of ``model`` on a protocol cut to ``pilot_time`` of running
    (statistics over its second half); the line stays the model's own."""
    tl = model.timeline
    t_end = min(tl.t_end, tl.t_run + pilot_time)
    pilot = model.subset(extreme_instances(model))
    return replace(pilot, timeline=replace(tl, t_end=t_end, window_start=max(tl.t_run, 0.5 * (tl.t_run + t_end))))


def resolve(config, engine: str, models) -> tuple:
    """(settings, choice): ``config`` with ``dt = "auto"`` replaced by the step chosen on
    ``models`` (the smallest of :func:`choose_time_step` over them: every model of an ensemble
    runs with the one step), and the :class:`StepChoice` behind it; ``config`` unchanged and
    None when its dt is a number or the engine is the reference path (no fixed step).

    The one place where ``"auto"`` becomes a number: ``engines.simulate`` calls it with its
    model, the ensemble runner once with a whole ensemble (:func:`pantotaichi.ensemble.prepare`).
    """
    if not config.auto_dt or engine == "reference":
        return config, None
    choices = [choose_time_step(m, engine, config, config.tolerance) for m in models]
    if not choices:
        raise ValueError("dt = 'auto' needs at least one instance to choose the step on")
    best = min(choices, key=lambda c: c.dt)
    return replace(config, dt=best.dt), best


def choose_time_step(model, engine: str = "taichi", config=None, tolerance: float | None = None,
                     pilot_dt: float | None = None, pilot_time: float = 0.5) -> StepChoice:
    """The largest stable dt [s] whose estimated relative error of every SPEC §4 index is
    ≤ ``tolerance`` (default: ``config.tolerance``; module docstring). ``pilot_dt`` (default:
    the largest stable step of the 1 ms / k family, at most 0.5 ms) is the pilot's h."""
    from . import simulate
    from ..config import EngineConfig
    config = config or EngineConfig()
    tolerance = config.tolerance if tolerance is None else tolerance
    if not 0 < tolerance < 1:
        raise ValueError(f"tolerance must be in (0, 1), got {tolerance:g}")
    picks = extreme_instances(model)
    h = _stable(model, picks, pilot_dt or 5e-4)
    pilot = pilot_model(model, pilot_time)
    runs = [simulate(pilot, engine, replace(config, dt=d, snapshot_every=0, keep_histories=False))
            for d in (h, h / 2)]
    worst, name = 0.0, INDEX_KEYS[0]
    for r1, r2 in zip(*runs):
        if r1.status != "ok" or r2.status != "ok":
            raise ValueError(f"the dt pilot diverged at dt = {h:g} s; give --dt explicitly")
        for k, e in relative_errors(r1.indices, r2.indices).items():
            if 4.0 / 3.0 * e > worst:
                worst, name = 4.0 / 3.0 * e, k
    c = worst / h**2
    dt_tol = np.inf if c == 0 else np.sqrt(tolerance / c)
    dt = _stable(model, picks, nice_dt(min(dt_tol, 1e-3)))
    return StepChoice(dt, h, c * dt**2, worst, tolerance, name)


def _stable(model, picks, dt: float) -> float:
    """``dt``, or the next smaller step of the 1 ms / k family that the scheme's stability
    check accepts for the ``picks`` (one spectral radius per try, no bisection)."""
    while unstable_instances(model, dt, picks):
        dt = nice_dt(dt * (1 - 1e-9))
        if dt < 1e-7:
            raise ValueError("no stable time step found above 0.1 µs")
    return dt
