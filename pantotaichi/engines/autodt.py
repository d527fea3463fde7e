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

from .stability import extreme_instances, nice_dt, unstable_instances

INDICES = ("eta_phi", "eta_sigma", "eta_U", "max", "min", "mean", "std")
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
    for k in INDICES:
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


def choose_time_step(model, engine: str = "taichi", config=None, tolerance: float = 1e-3,
                     pilot_dt: float | None = None, pilot_time: float = 0.5) -> StepChoice:
    """The largest stable dt [s] whose estimated relative error of every SPEC §4 index is
    ≤ ``tolerance`` (module docstring). ``pilot_dt`` (default: the largest stable step of the
    1 ms / k family, at most 0.5 ms) is the pilot's h."""
    from . import simulate
    from ..config import EngineConfig
    if not 0 < tolerance < 1:
        raise ValueError(f"tolerance must be in (0, 1), got {tolerance:g}")
    config = config or EngineConfig()
    picks = extreme_instances(model)
    h = _stable(model, picks, pilot_dt or 5e-4)
    pilot = pilot_model(model, pilot_time)
    runs = [simulate(pilot, engine, replace(config, dt=d, snapshot_every=0, keep_histories=False))
            for d in (h, h / 2)]
    worst, name = 0.0, INDICES[0]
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
