"""Static equilibrium of the coupled pantograph–ROCL system at rest (SPEC §2, §2.4).

The uplift moment T0 is not given by the paper: it is solved so that the static total
contact force equals ``static_uplift`` at the working position (SPEC §6: 110–120 N). The
same solve re-establishes the reference static equilibrium when l0, lk, kb or F0 change
(SPEC §5 "lk rule": the initial spring-box force keeps its static value).

Multibody: Newton on z = [q_p (14), λ (10), T0] with the residual
  Q_p(q, 0) − Φ_qᵀλ = 0,  Φ(q) = 0,  F1 + F2 = F_target,
the beam entering through its static compliance at the two contacts (exact: the line
is linear), y_c = y_c0 + G F.
"""
from __future__ import annotations

import numpy as np
from scipy.linalg import cho_solve_banded, cholesky_banded

from . import lumped, multibody as mbm
from ..params import G as GRAVITY

_MAX_NEWTON = 30

# unknowns z = [q_p, λ, T0] of the multibody solve; residual row j is the equation of unknown j
# (row q_j: equilibrium of coordinate j; rows λ: the joint constraints; row T0: the force target)
Z_Q = slice(0, mbm.N_COORDS)
Z_LAM = slice(mbm.N_COORDS, mbm.N_COORDS + mbm.N_CONSTRAINTS)
Z_T0 = mbm.N_COORDS + mbm.N_CONSTRAINTS
N_Z = Z_T0 + 1
BODY = mbm.BODY_COORDS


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
                chol[f] = cholesky_banded(mesh.stiffness_band(f), lower=True)
            pv = mesh.point_vectors(points[i])
            sol = cho_solve_banded((chol[f], True), pv.T)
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
                chol[f] = cholesky_banded(mesh.stiffness_band(f), lower=True)
            pv = mesh.point_vectors(start + WORKING_SPACING * np.arange(n_pts))
            sol = cho_solve_banded((chol[f], True), pv.T)
            cache[key] = (pv, np.einsum("ij,ji->i", pv, sol))
        pv, g = cache[key]
        out[i] = np.mean(mesh.params.wire_height + pv @ qc0[i] + g * force[i])
    return out


def _multibody_residual(mb, design, kj, yc0, comp, z, target):
    q, lam, t0 = z[:, Z_Q], z[:, Z_LAM], z[:, Z_T0]
    pen = q[:, mbm.STRIPS] - yc0
    a = np.eye(2) + kj * comp
    force = np.linalg.solve(a, kj * pen[..., None])[..., 0]
    zero = np.zeros_like(q)
    Q = mbm.generalised_force(mb, design, q, zero, force, np.zeros_like(force), t0)
    phi, jac, _ = mbm.constraint_terms(mb, q, zero)
    r = np.empty_like(z)
    r[:, BODY] = Q[:, BODY] - np.einsum("nij,ni->nj", jac, lam)
    r[:, mbm.STRIPS] = Q[:, mbm.STRIPS]
    r[:, Z_LAM] = 1e4 * phi
    r[:, Z_T0] = force.sum(axis=1) - target
    return r, force


def _multibody_guess(mb, design, kj, yc0, comp, target):
    p = mb.params
    n = len(target)
    f = np.repeat(target[:, None] / 2, 2, axis=1)
    ys = yc0 + np.einsum("nij,nj->ni", comp, f) + f / kj
    fn = f + p.strip_mass * GRAVITY
    delta = (fn - design["F0s"][:, None]) / design["kb"][:, None]
    y4 = np.mean(ys + delta, axis=1) - design["lk"] - p.strip_thickness
    q = np.zeros((n, mbm.N_COORDS))
    q[:, BODY] = mbm.frame_configuration(mb, mbm.phi1_for_pivot_height(mb, y4))
    q[:, mbm.STRIPS] = ys
    Q = mbm.generalised_force(mb, design, q, np.zeros_like(q), f, np.zeros_like(f), np.zeros(n))
    _, jac, _ = mbm.constraint_terms(mb, q, np.zeros_like(q))
    # least squares for the tail (λ, T0) of z in Φ_qᵀλ − T0 e_φ1 = Q on the bodies' coordinates
    a = np.concatenate([np.transpose(jac, (0, 2, 1)), np.zeros((n, mbm.N_BODY_COORDS, 1))], axis=2)
    a[:, mbm.PHI1, mbm.N_CONSTRAINTS] = -1.0     # the column of T0, after the multipliers
    sol = np.einsum("nij,nj->ni", np.linalg.pinv(a), Q[:, BODY])
    z = np.concatenate([q, sol], axis=1)
    return z


def multibody_equilibrium(mb, design, kj, yc0, comp, target):
    """Newton solve (vectorised over instances); returns q (N,14), T0 (N,), F (N,2)."""
    z = _multibody_guess(mb, design, kj, yc0, comp, target)
    for _ in range(_MAX_NEWTON):
        r, force = _multibody_residual(mb, design, kj, yc0, comp, z, target)
        if np.max(np.abs(r)) < 1e-9:
            break
        h = 1e-7 * (1.0 + np.abs(z))
        jac = np.empty((z.shape[0], N_Z, N_Z))
        for j in range(N_Z):
            zp = z.copy()
            zp[:, j] += h[:, j]
            jac[:, :, j] = (_multibody_residual(mb, design, kj, yc0, comp, zp, target)[0] - r) / h[:, j:j + 1]
        dz = np.linalg.solve(jac, r[..., None])[..., 0]
        z = z - dz
        if np.max(np.abs(dz) / (1.0 + np.abs(z))) < 1e-13:    # converged to round-off
            r, force = _multibody_residual(mb, design, kj, yc0, comp, z, target)
            break
    else:
        raise ValueError(f"static equilibrium did not converge (residual {np.max(np.abs(r)):.2e}): "
                         "check the design parameters")
    if np.any(force <= 0):
        raise ValueError("static equilibrium has a strip out of contact: check l0, lk, kb, F0")
    return z[:, Z_Q], z[:, Z_T0], force


def solve(variant, body, mesh, params, specs, s0, offsets, factor, qc0, timeline, roughness0):
    """Equilibria at full uplift and at touch; the per-instance design arrays.

    ``roughness0`` (N,k): wire irregularity r at the initial contact points [m].
    """
    kj = params.contact.stiffness
    yc0, comp, sols = _line_response(mesh, factor, s0 + offsets, qc0)
    yc0 = yc0 + roughness0
    uplift = np.array([s.static_uplift for s in specs])
    touch = np.full_like(uplift, timeline.touch_force)
    if variant == "multibody":
        design = {"l0": np.array([s.l0 for s in specs]), "lk": np.array([s.lk for s in specs]),
                  "kb": np.array([s.kb for s in specs]), "cb": np.array([s.cb for s in specs]),
                  "F0s": np.array([s.F0 for s in specs]), "phi1_ref": np.full(len(specs), np.nan)}
        q, t0, force = multibody_equilibrium(body, design, kj, yc0, comp, uplift)
        design["phi1_ref"] = q[:, mbm.PHI1].copy()   # the drive spring is relaxed at t_r
        if timeline.start == "raise":
            q_t, t0_t, force_t = multibody_equilibrium(body, design, kj, yc0, comp, touch)
        else:
            q_t, t0_t, force_t = q, t0, force
        design.update(T0=t0, T0_touch=t0_t)
    else:
        wire0, g = yc0[:, 0], comp[:, 0, 0]
        stretch = np.array([sp.speed for sp in specs]) * (timeline.t_end - timeline.t_run)
        height = mean_working_height(mesh, factor, qc0, uplift, s0, stretch)
        q, nat, f = lumped.equilibrium(body, wire0, g, kj, uplift, uplift, height)
        q_t, _, f_t = lumped.equilibrium(body, wire0, g, kj, touch, uplift, height)
        force, force_t = f[:, None], f_t[:, None]
        design = dict(nat, F_up=uplift, F_touch=touch)
    qc = qc0 + np.einsum("nik,nk->ni", sols, force)
    qc_t = qc0 + np.einsum("nik,nk->ni", sols, force_t)
    return {"q": q, "qc": qc, "q_touch": q_t, "qc_touch": qc_t, "design": design}
