"""What a run will cost, before it runs: the guard against a run of days typed by mistake.

The estimate is instance-steps × the measured CPU time of one instance-step on this
project's machine (2-core x86-64, f64, 4 beam elements per span = 130 beam dofs;
docs/benchmarks.md):

- **taichi**: 5.8 µs per instance-step in the scalar layout and 1.7 µs in the lanes layout
  (docs/benchmarks.md "Against the targets": 17.3 instance-seconds per CPU second at 10⁴
  steps per second, and the lanes' ≈ 1.7 µs); the lanes rate is used where the ``auto``
  layout runs lanes (an ensemble that fills every thread with a group of 8) or ``lanes`` is
  asked for. A GPU backend is estimated at the CPU's rate (an upper bound there).
- **numpy**: 0.90 ms per step plus 25 µs per instance-step (docs/benchmarks.md, "Default
  step": 0.108 instance-seconds per second at N = 1, 4.03 at N = 1024, dt 0.1 ms).
- **reference**: 22 CPU seconds per simulated instance-second, whatever dt (the full 2 s
  run: 0.0448 instance-seconds per second, docs/benchmarks.md "Latest measurements").

The ensemble engines' rates scale with the beam dofs (the banded solves are linear in them):
dofs / 130, with 2 (spans × elements per span + 1) dofs for the line a run needs (``spans``:
``EnsembleSetup.spans_for`` of its instances; the measured 16 spans of the default protocol when
not given), and for a sliding window (``EngineConfig.window``) at most its spans. :func:`check_cost` refuses an estimate above
:data:`GUARD_CPU_S` (one CPU-hour) unless the user says ``--yes``; ``dt = "auto"`` is
estimated at the largest step it can choose (1 ms) before it is resolved, and again at the
chosen step after it.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass

GUARD_CPU_S = 3600.0
"""Estimated CPU seconds above which a command asks for ``--yes``: one CPU-hour."""
TAICHI_SCALAR_S = 5.8e-6
"""CPU seconds per instance-step, Taichi scalar layout (module docstring)."""
TAICHI_LANES_S = 1.7e-6
"""CPU seconds per instance-step, Taichi lanes layout (W = 8)."""
NUMPY_STEP_S = 9.0e-4
"""CPU seconds per step of the numpy engine, whatever the ensemble's size."""
NUMPY_INSTANCE_STEP_S = 2.5e-5
"""CPU seconds per instance-step of the numpy engine on top of :data:`NUMPY_STEP_S`."""
REFERENCE_S_PER_S = 22.0
"""CPU seconds per simulated instance-second of the reference path (BDF)."""
AUTO_DT_MAX = 1e-3
"""The largest step ``dt = "auto"`` chooses [s] (``engines.autodt``): a lower bound of the cost."""
_LANES = 8
REFERENCE_SPANS = 16
"""Spans of line behind the measured rates: 130 beam dofs at 4 elements per span (the default
protocol's line)."""
WINDOW_CONTACT_SPANS = 2
"""Spans the contacts occupy inside a sliding window, besides its spans behind and ahead."""


@dataclass(frozen=True)
class CostEstimate:
    """Estimated CPU time [s] of ``n_instances`` instances of ``steps`` steps each."""

    cpu_s: float
    n_instances: int
    steps: float          # per instance (the reference path: simulated seconds)
    rate: str             # the rate used, in words

    def describe(self) -> str:
        return (f"{_duration(self.cpu_s)} of CPU ({self.n_instances:g} instance{'' if self.n_instances == 1 else 's'} "
                f"× {self.rate})")


def dof_scale(setup, spans: int | None = None) -> float:
    """The beam dofs a step of ``setup`` integrates over the 130 behind the measured rates:
    ``spans`` of line (:data:`REFERENCE_SPANS` when None), cut to the sliding window's spans
    when it is on, at ``setup.elements_per_span``."""
    config = setup.config
    spans = REFERENCE_SPANS if spans is None else int(spans)
    if config.window:
        spans = min(spans, config.window_behind + config.window_ahead + WINDOW_CONTACT_SPANS)
    return (spans * setup.elements_per_span + 1) / (REFERENCE_SPANS * 4 + 1)


def estimate(setup, n_instances: int, *, spans: int | None = None) -> CostEstimate:
    """The cost of ``n_instances`` instances of an :class:`~pantotaichi.ensemble.EnsembleSetup`
    on ``spans`` of line (``setup.spans_for(specs)``; None: the default protocol's 16)."""
    tl, config = setup.timeline, setup.config
    seconds = tl.t_end - tl.t_start
    mesh = dof_scale(setup, spans)
    n = int(n_instances)
    if setup.engine == "reference":
        return CostEstimate(n * seconds * REFERENCE_S_PER_S, n, seconds,
                            f"{seconds:g} s simulated × {REFERENCE_S_PER_S:g} CPU s per simulated s, reference path")
    dt = AUTO_DT_MAX if config.auto_dt else config.dt
    steps = seconds / dt
    dt_text = f"dt {'auto ≤ ' if config.auto_dt else ''}{dt:g} s"
    if setup.engine == "numpy":
        cpu = steps * (NUMPY_STEP_S + n * NUMPY_INSTANCE_STEP_S) * mesh
        return CostEstimate(cpu, n, steps, f"{steps:.3g} steps of {dt_text} at 0.9 ms + 25 µs per instance, numpy")
    lanes = config.layout == "lanes" or (config.layout == "auto" and n >= _LANES * (os.cpu_count() or 1))
    rate = (TAICHI_LANES_S if lanes else TAICHI_SCALAR_S) * mesh
    return CostEstimate(n * steps * rate, n, steps, f"{steps:.3g} steps of {dt_text} × {rate * 1e6:.2g} µs, "
                                                    f"taichi {'lanes' if lanes else 'scalar'} layout")


def check_cost(setup, n_instances: int, yes: bool = False, *, note: str = "",
               limit_s: float = GUARD_CPU_S, spans: int | None = None) -> CostEstimate:
    """The estimate (on ``spans`` of line, :func:`estimate`); a one-line ``ValueError`` naming
    it when it is above ``limit_s`` (and the user did not say ``yes``). ``note`` goes in front
    of the message (what chose the step)."""
    return check_total([estimate(setup, n_instances, spans=spans)], yes, note=note, limit_s=limit_s)


def check_total(estimates, yes: bool = False, *, note: str = "", limit_s: float = GUARD_CPU_S) -> CostEstimate:
    """:func:`check_cost` for several ensembles (e.g. the cases of a calibration) together: the
    largest estimate describes them, the sum is judged."""
    estimates = list(estimates)
    total = sum(e.cpu_s for e in estimates)
    worst = max(estimates, key=lambda e: e.cpu_s)
    if not yes and not total <= limit_s:
        more = f" and {len(estimates) - 1} more ensembles, {_duration(total)} in all" if len(estimates) > 1 else ""
        raise ValueError(f"{note}estimated cost {worst.describe()}{more} is above the guard of "
                         f"{limit_s / 3600:g} CPU-hour; check --dt, --tolerance, --t-end and the number of "
                         f"instances, or pass --yes to run it")
    return worst


def _duration(cpu_s: float) -> str:
    if not math.isfinite(cpu_s):
        return "an unbounded time"
    if cpu_s >= 365 * 86400:
        return f"{cpu_s / (365 * 86400):.3g} years"
    if cpu_s >= 86400:
        return f"{cpu_s / 86400:.3g} days"
    if cpu_s >= 3600:
        return f"{cpu_s / 3600:.3g} hours"
    if cpu_s >= 60:
        return f"{cpu_s / 60:.3g} min"
    return f"{cpu_s:.3g} s"
