"""Static equilibrium of the coupled pantograph–ROCL system at rest (SPEC §2, §2.4).

The line is linear, so it enters every pantograph's static solve through its static
response at the initial contact points (y_c = y_c0 + G F, exact): :func:`solve` computes
that response once, hands it to the pantograph (``Pantograph.equilibrium``: the multibody
Newton solve in ``model/multibody_pantograph.py``, the lumped chain in ``model/lumped.py``)
and loads the beam with the contact forces it finds.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import banded
from .pantograph import StaticProblem


def _line_response(mesh, factor, points, qc0):
    """Unloaded wire heights y_c0 (N,k), compliance G (N,k,k) and K⁻¹Nᵀ (N,n_dof,k)."""
    n, k = points.shape
    yc0 = np.empty((n, k))
    comp = np.empty((n, k, k))
    sols = np.empty((n, mesh.n_dof, k))
    chol, cache = {}, {}
    for i in range(n):
        key = (float(factor[i]), points[i].tobytes())
        if key not in cache:
            f = float(factor[i])
            if f not in chol:
                chol[f] = banded.cholesky(mesh.stiffness_band(f))
            pv = mesh.point_vectors(points[i])
            sol = banded.solve(chol[f], pv.T)
            cache[key] = (pv, sol, pv @ sol)
        pv, sols[i], comp[i] = cache[key]
        yc0[i] = mesh.params.wire_height + pv @ qc0[i]
    return yc0, comp, sols


WORKING_SPACING = 0.25
"""Spacing [m] of the points at which the loaded wire height is averaged (:func:`mean_working_height`)."""


def mean_working_height(mesh, factor, qc0, force, start: float, stretch) -> np.ndarray:
    """Mean loaded wire height [m] over the stretch each contact runs over, (N,).

    y(s) = y_c0(s) + G(s, s) F (the quasi-static wire under the contact force F at s),
    averaged over s ∈ [start, start + stretch_i] with ``stretch`` (N,) [m] (at least one span:
    the loaded profile repeats with the supports and rail joints); the wire irregularity
    has zero mean and is left out."""
    out = np.empty(len(factor))
    chol, cache = {}, {}
    for i, (f, length) in enumerate(zip(np.asarray(factor, float), np.asarray(stretch, float))):
        n_pts = max(int(np.ceil(max(length, mesh.params.span) / WORKING_SPACING)), 2)
        key = (f, n_pts)
        if key not in cache:
            if f not in chol:
                chol[f] = banded.cholesky(mesh.stiffness_band(f))
            pv = mesh.point_vectors(start + WORKING_SPACING * np.arange(n_pts))
            sol = banded.solve(chol[f], pv.T)
            cache[key] = (pv, np.einsum("ij,ji->i", pv, sol))
        pv, g = cache[key]
        out[i] = np.mean(mesh.params.wire_height + pv @ qc0[i] + g * force[i])
    return out


@dataclass(frozen=True)
class StaticStart:
    """The static start of an ensemble (SPEC §2.4), N instances."""

    q: np.ndarray
    """Pantograph coordinates at full uplift (t_r), shape (N, n_p)."""
    qc: np.ndarray
    """Beam dofs there [m, rad], shape (N, n_dof)."""
    q_touch: np.ndarray
    """Pantograph coordinates at the touch force (start of the raise), shape (N, n_p)."""
    qc_touch: np.ndarray
    """Beam dofs at touch, shape (N, n_dof)."""
    design: object
    """The pantograph's per-instance design record (``Model.design``)."""


def solve(pantograph, body, *, params, specs, timeline, mesh, s0: float, offsets, support_factor, qc0,
          roughness0) -> StaticStart:
    """Equilibria at full uplift and at touch, and the per-instance design record.

    ``offsets`` (N,k): the contacts' offsets from the reference position s0 [m];
    ``roughness0`` (N,k): wire irregularity r at the initial contact points [m].
    """
    yc0, comp, sols = _line_response(mesh, support_factor, s0 + offsets, qc0)
    problem = StaticProblem(params, specs, timeline, mesh, s0, support_factor, qc0, yc0 + roughness0, comp)
    st = pantograph.equilibrium(body, problem)
    qc = qc0 + np.einsum("nik,nk->ni", sols, st.force)
    qc_t = qc0 + np.einsum("nik,nk->ni", sols, st.force_touch)
    return StaticStart(st.q, qc, st.q_touch, qc_t, st.design)
