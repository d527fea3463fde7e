"""Checks of a :class:`~pantotaichi.sweep.plan.SweepPlan` that must pass before anything runs.

Contacts on the line, dt against the output interval and the scheme's stability limit
(the scheme's own check, :func:`pantotaichi.engines.stability.check_time_step`, applied
to the sweep's corner instances), the engine's availability. Every failure is a
one-line ``ValueError``.
"""
from __future__ import annotations


from ..engines.common import step_plan
from ..engines.stability import check_time_step as check_time_step_of_model
from ..model import InstanceSpec, build_model
from ..model.build import line_spans
from .grammar import SWEEP_PARAMETERS, spec_kwargs


def _extreme(plan, name: str, default: float) -> float:
    """Largest value [SI] of ``name`` over the sweep (the default when not swept)."""
    values = plan.axes.get(name)
    if not values:
        return default
    return max(spec_kwargs(name, v)[name] for v in values)


def sweep_line_spans(plan) -> int:
    """Spans of line the whole sweep needs (its fastest instance and largest l0): every
    chunk is built on this line (:mod:`pantotaichi.ensemble`)."""
    s = plan.settings
    return line_spans(plan.params, s.timeline(), s.variant, _extreme(plan, "speed", InstanceSpec().speed),
                      _extreme(plan, "l0", plan.params.pantograph.half_spacing))


def check_line_coverage(plan) -> None:
    """Every contact stays on the line for the whole run (SPEC §2.2 line layout).

    The rear strip starts at s0 − l0 with s0 = lead_spans · span; the front strip ends at
    s0 + v_max (t_end − t_r) + l0, which must stay within the line that ``build_model``
    sizes as ``n_spans_for`` spans.
    """
    lp = plan.params.line
    tl = plan.settings.timeline()
    l0 = _extreme(plan, "l0", plan.params.pantograph.half_spacing)
    if plan.settings.variant == "lumped":
        l0 = 0.0  # one equivalent contact at the reference position
    v_max = _extreme(plan, "speed", InstanceSpec().speed)
    if lp.span <= 0 or lp.lead_spans < 0 or lp.trail_spans < 0:
        raise ValueError(f"line.span must be > 0 and line.lead_spans, line.trail_spans ≥ 0 "
                         f"(got {lp.span:g}, {lp.lead_spans}, {lp.trail_spans})")
    s0 = lp.lead_spans * lp.span
    if s0 - l0 <= 0:
        raise ValueError(f"the rear contact would start off the line: s0 − l0 = {s0 - l0:g} m "
                         f"(line.lead_spans = {lp.lead_spans}, span = {lp.span:g} m, l0 = {l0:g} m)")
    travel = v_max * (tl.t_end - tl.t_run)
    length = sweep_line_spans(plan) * lp.span
    if s0 + travel + l0 > length:
        raise ValueError(f"the front contact would run off the line end: it reaches "
                         f"{s0 + travel + l0:.3f} m of a {length:g} m line")


def check_time_step(plan) -> None:
    """dt divides the output interval and is within the scheme's stability limit at the
    sweep's corners (the engine checks each chunk's extremes again when it runs)."""
    s = plan.settings
    if s.engine != "reference":
        step_plan(s.timeline(), s.dt)
        probe = probe_model(plan)
        check_time_step_of_model(probe, s.dt, instances=range(probe.n_instances))


def probe_model(plan):
    """A small model of the sweep's corner instances (each axis at its min and max, the
    others at their first value): what the stability bound depends on, at the cost of
    2 × n_axes instances instead of the whole sweep."""
    first = {n: v[0] for n, v in plan.axes.items()}
    picks = [dict(first)]
    for name, values in plan.axes.items():
        ends = values if SWEEP_PARAMETERS[name][0] == "str" else [min(values), max(values)]
        picks.extend(dict(first, **{name: v}) for v in ends)
    unique = {tuple(sorted(p.items())): p for p in picks}.values()
    specs = []
    for p in unique:
        kw = {}
        for n, v in p.items():
            kw.update(spec_kwargs(n, v))
        specs.append(InstanceSpec(**kw))
    s = plan.settings
    return build_model(specs, plan.params, s.variant, s.elements_per_span, s.timeline())


def check_engine_available(engine: str) -> None:
    """The chosen engine's module is importable (the taichi engine is optional)."""
    if engine == "taichi":
        import importlib.util
        if importlib.util.find_spec("pantotaichi.engines.taichi_engine") is None:
            raise ValueError("the taichi engine is not available in this build; use --engine numpy")
        if importlib.util.find_spec("taichi") is None:
            raise ValueError("taichi is not installed; use --engine numpy")


def check_plan(plan) -> None:
    """All checks that must pass before the first instance is simulated."""
    check_engine_available(plan.settings.engine)
    check_line_coverage(plan)
    check_time_step(plan)
