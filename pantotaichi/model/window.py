"""A sliding window of spans around the pantograph (issue 19 item 4, docs/scheme.md
"Sliding window").

The ensemble engines can integrate, instead of the whole line, a *window* of whole spans
around the contacts: ``behind`` spans behind the rear contact and ``ahead`` spans beyond the
front one. The run is cut into *segments* of steps; in each the window is fixed. Between
segments the window moves on: the spans it leaves behind are dropped (their dofs forgotten),
the spans it takes on ahead join at rest in the full line's start state (q_c = the model's
``qc_start`` there, q̇_c = 0: the static state under gravity, the support heights and the
static contact load of the start), and the dofs of the spans it keeps carry their state over.

A window is a sub-line of the whole line's mesh, cut at two supports (:func:`carve`): its
own M_c and K_c are assembled from its elements, supports and rail joints (exactly the full
line's, one by one), and its rest state q_c0 is the full line's static profile over its
dofs, so at rest the cut ends carry the full line's static end forces and the window is in
the full line's equilibrium. What the window leaves out is the dynamics beyond its ends:
bending waves that leave it are reflected at the cut, so its size is an accuracy setting
like the spare length (``tests/test_window.py``: the indices converge to the full line's as
the window grows).

Everything here is numpy on the :class:`~pantotaichi.model.build.Model` of the whole line;
the engines step the window models it makes (``engines/window.py``).
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .line import SupportLayout, build_line_from_layout


@dataclass(frozen=True)
class WindowSize:
    """Spans of the window: at least ``behind`` whole spans behind the span of the rear
    contact and ``ahead`` beyond the span of the front contact, at every step; the window
    moves on once the rear contact has crossed ``shift`` supports."""

    behind: int
    ahead: int
    shift: int = 1

    def __post_init__(self):
        if self.behind < 1 or self.ahead < 1 or self.shift < 1:
            raise ValueError("a window needs ≥ 1 span behind, ≥ 1 ahead and a shift of ≥ 1 span")


@dataclass(frozen=True)
class Segment:
    """Steps [step0, step0 + n_steps) of the run on the window of supports
    ``first`` … ``last`` (indices into the whole line's supports)."""

    step0: int
    n_steps: int
    first: int
    last: int

    @property
    def window(self) -> tuple:
        return self.first, self.last


def contact_extent(model, t: float) -> tuple:
    """Positions of the rearmost and foremost contact of the instances of ``model`` at time
    t [s] [m, mesh coordinates]: s0 + V max(t − t_r, 0) + offset (SPEC §2.3)."""
    travel = model.speed * max(t - model.timeline.t_run, 0.0)
    s = model.s0 + travel[:, None] + model.offsets
    return float(np.min(s)), float(np.max(s))


def _span_of(support_x: np.ndarray, x: float) -> int:
    """Index of the span [x_i, x_i+1) that holds x (clipped to the line's spans)."""
    return int(np.clip(np.searchsorted(support_x, x, side="right") - 1, 0, len(support_x) - 2))


def _window_at(support_x, rear: float, front: float, size: WindowSize) -> tuple:
    """Supports (first, last) of the window for contacts in [rear, front] (clipped to the line)."""
    last = len(support_x) - 1
    return (max(_span_of(support_x, rear) - size.behind, 0),
            min(_span_of(support_x, front) + 1 + size.ahead, last))


def _crossing_step(model, plan, x: float, after: int) -> int:
    """The first step n > ``after`` at whose start every contact of ``model`` (one speed) has
    passed x [m]: t_n ≥ t_r + (x − rear position at t_r) / V."""
    v = float(np.max(model.speed))
    rear0 = float(np.min(model.s0 + model.offsets))
    if v <= 0.0:
        return plan.n_steps
    t_cross = model.timeline.t_run + (x - rear0) / v
    n = int(np.ceil((t_cross - plan.t_start) / plan.dt - 1e-9))
    return max(n, after + 1)


def plan_segments(model, plan, size: WindowSize) -> list:
    """The segments of a run of ``model`` (instances of one speed) with the step ``plan``:
    each ends on a sample boundary once the rear contact has crossed ``size.shift`` more
    supports; its window holds the contacts over the whole segment with ``size.behind`` spans
    behind (at its start) and ``size.ahead`` ahead (at its end). Consecutive segments on the
    same window are merged (a window as long as the line is one segment: the whole line)."""
    support_x = model.line.support_x
    rec = plan.rec_every
    out, step, target = [], 0, 0
    while step < plan.n_steps:
        rear, _front = contact_extent(model, plan.time(step))
        span = max(_span_of(support_x, rear), target)   # the support just crossed, whatever the rounding
        target = span + size.shift
        end = plan.n_steps if target >= len(support_x) else _crossing_step(model, plan, support_x[target], step)
        end = min(-(-end // rec) * rec, plan.n_steps)
        first, last = _window_at(support_x, support_x[span], contact_extent(model, plan.time(end))[1], size)
        if out and out[-1].window == (first, last):
            out[-1] = replace(out[-1], n_steps=end - out[-1].step0)
        else:
            out.append(Segment(step, end - step, first, last))
        step = end
    return out


def carve(model, first: int, last: int):
    """The :class:`~pantotaichi.model.build.Model` of the sub-line between supports ``first``
    and ``last`` of ``model``'s line, and x0 [m]: the whole line's mesh coordinate of the
    window's coordinate 0 (window coordinate x ↔ whole line x0 + x). Its mesh has the whole
    line's spans, elements, support stiffnesses, clamp masses and rail joints; its per-instance
    arrays are the whole line's over its dofs, supports and sample range; s0 moves by −x0.

    The kernels read μ(s) and r(s) at the mesh coordinate, so x0 is on their sample grid:
    x0 = j0·h, the grid point at or below the first support x_first (h the sample spacing).
    Where the support is off the grid (a survey of any spans) the window's nodes start at
    δ = x_first − x0 ∈ (0, h) instead of 0 (a mesh of unequal elements, whose search starts at
    0: ``layout.element_cells``)."""
    line = model.line
    if (first, last) == (0, line.n_supports - 1):
        return model, 0.0
    xa = float(line.support_x[first])
    h = model.mu_spacing
    j0 = int(np.floor(xa / h + 1e-9))
    x0 = j0 * h
    mesh = _sub_mesh(line, first, last, max(xa - x0, 0.0) if abs(xa - x0) > 1e-9 * max(h, xa) else 0.0)
    d0, d1 = dof_range(line, first, last)
    n = min(model.mu.shape[1] - j0, int(np.ceil(mesh.length / h)) + 2)
    cols = slice(j0, j0 + n)
    sub = replace(model, line=mesh, s0=model.s0 - x0, mu=model.mu[:, cols], roughness=model.roughness[:, cols],
                  support_heights=model.support_heights[:, first:last + 1], qc0=model.qc0[:, d0:d1],
                  qc_start=model.qc_start[:, d0:d1], qc_static=model.qc_static[:, d0:d1],
                  meta=dict(model.meta, n_spans=last - first, window=(first, last)))
    return sub, x0


def _sub_mesh(line, first: int, last: int, delta: float = 0.0):
    """The mesh of the spans between supports ``first`` and ``last`` of ``line``, assembled
    anew from the same layout (``line.build_line_from_layout``), its nodes moved by ``delta``
    [m] (mesh coordinate of the first support; > 0: a mesh of unequal elements)."""
    x = line.support_x
    xa, xb = float(x[first]), float(x[last])
    elements = np.diff(line.support_dof[first:last + 1]) // 2
    joints = line.joint_x if line.joint_x is not None else np.empty(0)
    joints = joints[(joints >= xa) & (joints <= xb)] - xa
    pick = (lambda a: None if a is None else np.asarray(a)[first:last + 1])
    layout = SupportLayout(x[first:last + 1] - xa, elements, pick(line.support_stiffness), pick(line.clamp_mass),
                           joints, line.origin + xa)
    mesh = build_line_from_layout(line.params, layout, uniform_if_equal=line.uniform)
    if delta == 0.0:
        return mesh
    return replace(mesh, node_positions=mesh.node_x + delta, support_x=mesh.support_x + delta,
                   joint_x=mesh.joint_x + delta, origin=mesh.origin - delta)


def dof_range(line, first: int, last: int) -> tuple:
    """The whole line's dofs [d0, d1) of the window between supports ``first`` and ``last``."""
    return int(line.support_dof[first]), int(line.support_dof[last]) + 2


def move_state(model, state: tuple, old: tuple, new: tuple) -> tuple:
    """The beam state (q_c, q̇_c) (N, n_dof of window ``old``) moved onto window ``new``
    (supports (first, last) of ``model``'s line): kept dofs carry their values over, dofs
    the new window takes on are at rest in the start state ``model.qc_start``; (q_p, q̇_p)
    unchanged."""
    qp, vp, qc, vc = state
    o0, o1 = dof_range(model.line, *old)
    n0, n1 = dof_range(model.line, *new)
    q_new = model.qc_start[:, n0:n1].copy()
    v_new = np.zeros_like(q_new)
    lo, hi = max(o0, n0), min(o1, n1)
    if hi > lo:
        q_new[:, lo - n0:hi - n0] = qc[:, lo - o0:hi - o0]
        v_new[:, lo - n0:hi - n0] = vc[:, lo - o0:hi - o0]
    return qp, vp, q_new, v_new
