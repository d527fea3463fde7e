"""Checks of a :class:`~pantotaichi.sweep.plan.SweepPlan` that must pass before anything runs.

dt against the scheme's stability limit (the scheme's own check,
:func:`pantotaichi.engines.stability.check_time_step`, applied to the sweep's corner
instances), the engine's availability. Every failure is a one-line ``ValueError``.
"""
from __future__ import annotations

from ..engines.stability import check_time_step as check_time_step_of_model
from ..model import InstanceSpec, build_model
from ..model.build import line_spans
from .grammar import axis_kind, spec_kwargs


def _extreme(plan, name: str, default: float) -> float:
    """Largest value [SI] of per-instance axis ``name`` over the sweep (default when not swept)."""
    values = plan.axes.get(name)
    if not values:
        return default
    return max(spec_kwargs(name, v)[name] for v in values)


def sweep_line_spans(plan, params=None) -> int:
    """Spans of line a block of the sweep needs (its fastest instance and largest l0): every
    chunk of the block is built on this line (:mod:`pantotaichi.ensemble`). Both contacts stay
    on it by construction: the line is sized to cover the run, and the valid ranges keep
    the rear strip on the line at the start (lead_spans ≥ 1, span ≥ 2 m > l0 ≤ 0.6 m)."""
    s = plan.settings
    params = params or plan.params
    return line_spans(params, s.timeline(), s.variant, _extreme(plan, "speed", InstanceSpec().speed),
                      _extreme(plan, "l0", params.pantograph.half_spacing))


def corner_blocks(plan) -> list:
    """The blocks with each shared axis at its min and max, the others at their first value."""
    first = {n: plan.axes[n][0] for n in plan.shared_axes}
    wanted = [first] + [dict(first, **{n: v}) for n in plan.shared_axes
                        for v in (min(plan.axes[n]), max(plan.axes[n]))]
    keys = {tuple(sorted(w.items())) for w in wanted}
    return [b for b in plan.blocks() if tuple(sorted(b.shared.items())) in keys]


def check_time_step(plan) -> None:
    """dt is within the scheme's stability limit at the sweep's corners (the engine checks
    each chunk's extremes again when it runs; that dt divides the output interval was checked
    when the plan's step plan was built, ``plan.prepare_plan``)."""
    s = plan.settings
    if s.engine != "reference":
        for block in corner_blocks(plan):
            probe = probe_model(plan, block.params)
            check_time_step_of_model(probe, s.dt, instances=range(probe.n_instances))


def probe_model(plan, params=None):
    """A small model of the sweep's corner instances (each per-instance axis at its min and
    max, the others at their first value): what the stability bound depends on, at the cost
    of 2 × n_axes instances instead of the whole sweep."""
    names = plan.instance_axes
    first = {n: plan.axes[n][0] for n in names}
    picks = [dict(first)]
    for name in names:
        values = plan.axes[name]
        ends = values if axis_kind(name)[0] == "str" else [min(values), max(values)]
        picks.extend(dict(first, **{name: v}) for v in ends)
    unique = {tuple(sorted(p.items())): p for p in picks}.values()
    specs = []
    for p in unique:
        kw = {}
        for n, v in p.items():
            kw.update(spec_kwargs(n, v))
        specs.append(InstanceSpec(**kw))
    s = plan.settings
    return build_model(specs, params or plan.params, s.variant, s.elements_per_span, s.timeline())


def check_engine_available(engine: str) -> None:
    """The chosen engine's module is importable (the taichi engine is optional)."""
    if engine == "taichi":
        import importlib.util
        if importlib.util.find_spec("pantotaichi.engines.taichi_engine") is None:
            raise ValueError("the taichi engine is not available in this build; use --engine numpy")
        if importlib.util.find_spec("taichi") is None:
            raise ValueError("taichi is not installed; use --engine numpy")


def check_plan(plan) -> None:
    """All checks that must pass before the first instance is simulated (after the engine's
    availability and the plan's preparation, ``plan.make_plan``): the line of every corner
    block (a stretch of a surveyed line must lie on the survey, at both ends of a
    ``start_position_m`` axis) and dt."""
    for block in corner_blocks(plan):
        sweep_line_spans(plan, block.params)
    check_time_step(plan)
