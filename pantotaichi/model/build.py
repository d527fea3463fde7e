"""The ensemble model: every constant array of N instances, built once (STYLE, SPEC §2–3).

``build_model(specs)`` turns a list of :class:`InstanceSpec` (speed, design, scenario,
seeds) into a :class:`Model` of numpy arrays that the reference path and both ensemble
engines consume unchanged. Nothing here changes during a run.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from . import equilibrium, line as line_mod, scenario
from ..params import Parameters, check_params
from .pantograph import DesignRecord, Pantograph, PantographBody
from .pantographs import pantograph
from .spec import Timeline


@dataclass(frozen=True)
class Model:
    """Constant arrays of an ensemble of N instances (shapes in brackets)."""

    params: Parameters
    variant: str                 # the pantograph's name (``pantographs.PANTOGRAPHS``)
    timeline: Timeline
    specs: tuple                 # resolved InstanceSpec, (N,)
    line: line_mod.LineMesh      # shared mesh and matrices
    body: PantographBody         # the pantograph's constant data (MultibodyDef | LumpedDef)
    s0: float                    # initial contact reference position [m]
    speed: np.ndarray            # (N,) [m/s]
    offsets: np.ndarray          # (N, k) contact offsets from the reference [m]
    design: DesignRecord         # per-instance design values (N,): the pantograph's design_type
    mu: np.ndarray               # (N, n_mu) friction samples
    mu_spacing: float            # [m] spacing of the mu and roughness samples
    roughness: np.ndarray        # (N, n_mu) contact-wire irregularity r(s) [m]
    support_factor: np.ndarray   # (N,)
    support_heights: np.ndarray  # (N, n_supports) [m]
    qc0: np.ndarray              # (N, n_dof) gravity equilibrium q_c0
    q_start: np.ndarray          # (N, n_p) pantograph coordinates at the start of the run
    qc_start: np.ndarray         # (N, n_dof) beam coordinates at the start of the run
    q_static: np.ndarray         # (N, n_p) static equilibrium at full uplift (t_r)
    qc_static: np.ndarray        # (N, n_dof)
    meta: dict = field(default_factory=dict)

    @property
    def n_instances(self) -> int:
        return len(self.specs)

    @property
    def n_contacts(self) -> int:
        return self.offsets.shape[1]

    @property
    def n_coords(self) -> int:
        return self.q_start.shape[1]

    @property
    def pantograph(self) -> Pantograph:
        """The pantograph object of ``variant`` (coordinates, accelerations, kernel pieces)."""
        return pantograph(self.variant)

    def uplift(self, t: float) -> np.ndarray:
        """Uplift moment T0(t) [N m] (multibody) or force F_up(t) [N] (lumped), (N,)."""
        return self.pantograph.uplift(self.design, self.timeline.uplift_ramp(t))

    def subset(self, idx) -> "Model":
        """The model of the instances ``idx`` (same mesh)."""
        idx = np.atleast_1d(np.asarray(idx))
        return replace(self, specs=tuple(self.specs[i] for i in idx), speed=self.speed[idx],
                       offsets=self.offsets[idx], design=self.design.subset(idx), mu=self.mu[idx],
                       roughness=self.roughness[idx],
                       support_factor=self.support_factor[idx], support_heights=self.support_heights[idx],
                       qc0=self.qc0[idx], q_start=self.q_start[idx], qc_start=self.qc_start[idx],
                       q_static=self.q_static[idx], qc_static=self.qc_static[idx])


def line_spans(params: Parameters, timeline: Timeline, variant: str, max_speed: float, max_l0: float) -> int:
    """Spans of line an ensemble needs (SPEC §2.2 layout): ``lead_spans`` before the start
    position s0, the travel of the fastest instance (at least ``min_line_speed``) over the
    run, the contacts' largest distance from the reference point at strip half-spacing
    ``max_l0`` (``Pantograph.contact_reach``: l0, or 0 for the lumped variant's one contact),
    and ``trail_spans`` beyond the last contact."""
    travel = max(max_speed, params.line.min_line_speed) * (timeline.t_end - timeline.t_run)
    return line_mod.n_spans_for(params.line, travel, pantograph(variant).contact_reach(max_l0))


def build_model(specs, params: Parameters | None = None, variant: str = "multibody",
                elements_per_span: int = 4, timeline: Timeline | None = None,
                n_spans: int | None = None, *, mesh: line_mod.LineMesh | None = None) -> Model:
    """Build the :class:`Model` of an ensemble (SPEC §2–3). ``specs``: InstanceSpec list.

    ``n_spans``: a longer line than these specs need (an ensemble run in chunks passes the
    whole ensemble's, so an instance's result never depends on its chunk). ``mesh``: a line
    built beforehand (e.g. unequal spans, ``line.build_line_from_supports``) instead of the
    uniform one of ``n_spans``; it must be as long as the run needs.
    """
    params = params or Parameters()
    check_params(params)
    timeline = timeline or Timeline()
    timeline.validate()
    panto = pantograph(variant)
    if elements_per_span < 1:
        raise ValueError("elements_per_span must be ≥ 1")
    specs = tuple(s.resolved(params) for s in specs)
    if not specs:
        raise ValueError("an ensemble needs at least one instance")
    speed = np.array([s.speed for s in specs])
    l0 = np.array([s.l0 for s in specs])
    needed = line_spans(params, timeline, variant, float(np.max(speed)), float(np.max(l0)))
    n_spans = needed if n_spans is None else max(int(n_spans), needed)
    if mesh is None:
        mesh = line_mod.build_line(params.line, n_spans, elements_per_span)
    elif mesh.length < needed * params.line.span:
        raise ValueError(f"the line is {mesh.length:g} m long; this run needs {needed * params.line.span:g} m")
    n_spans = mesh.n_supports - 1
    s0 = params.line.lead_spans * params.line.span
    if np.any(l0 >= s0):
        raise ValueError("l0 too large: the rear strip would start off the line")
    factor = np.array([s.support_factor for s in specs])
    heights = np.array([scenario.support_heights(s.scenario, mesh.support_x, params.support, s.height_seed,
                                                 params.line.height_irregularity)
                        for s in specs])
    mu = np.array([scenario.friction_samples(s.scenario, mesh.length, params.friction, s.friction_seed)
                   for s in specs])
    rough = np.array([scenario.wire_profile(mesh.length, params.friction.sample_spacing, params.line, s.height_seed)
                      for s in specs])
    qc0 = _static_profiles(mesh, factor, heights)
    body = panto.build_body(params)
    offsets = panto.contact_offsets(specs)
    r0 = scenario.mu_at(rough, params.friction.sample_spacing, s0 + offsets)
    st = equilibrium.solve(panto, body, params=params, specs=specs, timeline=timeline, mesh=mesh, s0=s0,
                           offsets=offsets, support_factor=factor, qc0=qc0, roughness0=r0)
    raising = timeline.start == "raise"
    return Model(params=params, variant=variant, timeline=timeline, specs=specs, line=mesh, body=body, s0=s0,
                 speed=speed, offsets=offsets, design=st.design, mu=mu, mu_spacing=params.friction.sample_spacing,
                 roughness=rough, support_factor=factor, support_heights=heights, qc0=qc0,
                 q_start=st.q_touch if raising else st.q, qc_start=st.qc_touch if raising else st.qc,
                 q_static=st.q, qc_static=st.qc, meta={"elements_per_span": elements_per_span, "n_spans": n_spans})


def _static_profiles(mesh, factor, heights):
    """q_c0 per instance, computed once per distinct (α_s, Δh) line."""
    out = np.empty((len(factor), mesh.n_dof))
    cache = {}
    for i, (f, h) in enumerate(zip(factor, heights)):
        key = (float(f), h.tobytes())
        if key not in cache:
            cache[key] = mesh.static_profile(f, h)
        out[i] = cache[key]
    return out
