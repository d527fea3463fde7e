"""Checks of a :class:`~pantotaichi.sweep.SweepPlan` that must pass before anything runs.

Contacts on the line, dt against the output interval and the scheme's stability limit,
the engine's availability (issue 6, item 3), and the per-chunk line padding that keeps
an instance's result independent of its chunk. Every failure is a one-line
``ValueError``.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from .line import n_spans_for
from .model import InstanceSpec
from .params import Parameters
from .sweep import KMH, SWEEP_PARAMETERS, SweepPlan, spec_kwargs


def _extreme(plan: SweepPlan, name: str, default: float) -> float:
    """Largest value [SI] of ``name`` over the sweep (the default when not swept)."""
    values = plan.axes.get(name)
    if not values:
        return default
    return max(spec_kwargs(name, v)[name] for v in values)


def sweep_line_spans(plan: SweepPlan) -> int:
    """Spans of line the whole sweep needs (its fastest instance and largest l0)."""
    tl = plan.settings.timeline()
    l0 = 0.0 if plan.settings.variant == "lumped" else _extreme(plan, "l0", plan.params.pantograph.half_spacing)
    travel = _extreme(plan, "speed", InstanceSpec().speed) * (tl.t_end - tl.t_run)
    return n_spans_for(plan.params.line, travel, l0)


def chunk_parameters(plan: SweepPlan, specs) -> Parameters:
    """Parameters for one chunk whose line has as many spans as the whole sweep's.

    ``build_model`` sizes the line for the chunk's own fastest instance; padding
    ``trail_spans`` (line beyond the last contact) makes every chunk build the same mesh,
    so an instance's result does not depend on which chunk it ran in.
    """
    lp = plan.params.line
    tl = plan.settings.timeline()
    resolved = [s.resolved(plan.params) for s in specs]
    l0 = 0.0 if plan.settings.variant == "lumped" else max(s.l0 for s in resolved)
    travel = max(s.speed for s in resolved) * (tl.t_end - tl.t_run)
    pad = sweep_line_spans(plan) - n_spans_for(lp, travel, l0)
    if pad <= 0:
        return plan.params
    return replace(plan.params, line=replace(lp, trail_spans=lp.trail_spans + pad))


def check_line_coverage(plan: SweepPlan) -> None:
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


def check_time_step(plan: SweepPlan) -> None:
    """dt divides the 1 ms output interval, and is within the scheme's stability limit."""
    from .engines.common import step_plan
    s = plan.settings
    if s.engine != "reference":
        step_plan(s.timeline(), s.dt)
        check_stability(probe_model(plan), s.dt)


STABILITY_TOL = 1e-6  # ρ ≤ 1 + tol counts as stable, as in engines.stability.max_stable_dt


def unstable_instances(model, dt: float) -> list:
    """Instances of ``model`` whose linearised IMEX step at dt [s] has spectral radius
    ρ > 1 + tol (``pantotaichi.engines.stability``, docs/scheme.md).

    One ρ evaluation per instance at the requested dt (~0.1 s) instead of the bisection
    for the limit (~5 s): the limit is only computed for the error message.
    """
    from .engines.stability import spectral_radius
    return [i for i in range(model.n_instances) if spectral_radius(model, dt, i) > 1 + STABILITY_TOL]


def stability_limit(model, instances=None) -> float:
    """Largest stable dt [s] over ``instances`` of ``model`` (all when None)."""
    from .engines.stability import max_stable_dt
    idx = range(model.n_instances) if instances is None else instances
    return min(float(max_stable_dt(model, i)) for i in idx)


def check_stability(model, dt: float) -> None:
    """One-line ``ValueError`` when dt [s] exceeds the stability limit of any instance."""
    bad = unstable_instances(model, dt)
    if bad:
        limit = stability_limit(model, bad)
        spec = model.specs[bad[0]]
        raise ValueError(f"dt = {dt:g} s is above the stability limit {limit:.3g} s of the scheme "
                         f"(e.g. kb = {spec.kb:g} N/m, speed = {spec.speed / KMH:g} km/h); "
                         f"use --dt {_nice_dt(limit):g} or smaller")


def extreme_instances(model) -> list:
    """Instances at the ends of the parameters the stability bound depends on most: the
    spring-box stiffness kb, damping cb, support factor α_s and speed (per chunk check)."""
    picks = {0}
    arrays = [model.speed, model.support_factor]
    if model.variant == "multibody":
        arrays += [model.design["kb"], model.design["cb"]]
    for a in arrays:
        picks |= {int(np.argmax(a)), int(np.argmin(a))}
    return sorted(picks)


def _nice_dt(limit: float) -> float:
    """Largest dt ≤ limit of the form 1 ms / k with k = 1, 2, 4, 5 × 10^j (divides 1 ms and
    prints as a short decimal: 5e-4, 2.5e-4, 2e-4, 1e-4, ...)."""
    for j in range(0, 7):
        for k in (1, 2, 4, 5):
            dt = 1e-3 / (k * 10**j)
            if dt <= limit * (1 + 1e-12):
                return dt
    return 1e-3 / 10**7


def probe_model(plan: SweepPlan):
    """A small model of the sweep's corner instances (each axis at its min and max, the
    others at their first value): what the stability bound depends on, at the cost of
    2 × n_axes instances instead of the whole sweep."""
    from .model import build_model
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


def check_plan(plan: SweepPlan) -> None:
    """All checks that must pass before the first instance is simulated."""
    check_engine_available(plan.settings.engine)
    check_line_coverage(plan)
    check_time_step(plan)
