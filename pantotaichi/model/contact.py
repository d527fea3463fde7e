"""Moving unilateral contacts between strips and the ROCL (SPEC §2.1, §2.3), numpy."""
from __future__ import annotations

import numpy as np

from . import beam


def contact_positions(s0: float, speed: np.ndarray, offsets: np.ndarray, t: float, t_run: float) -> np.ndarray:
    """s_i(t) = s0 + v (t − t_r) ± offset for t ≥ t_r, s0 ± offset before (SPEC §2.3); (N, k) [m]."""
    travel = speed * max(t - t_run, 0.0)
    return s0 + travel[:, None] + offsets


def wire_at(line, qc: np.ndarray, vc: np.ndarray, s: np.ndarray, speed: np.ndarray, moving: bool):
    """Wire displacement y_c, velocity ẏ_c (with the convective term), element and N (SPEC §2.3).

    y_ci = N(ξ_i) q_e;  ẏ_ci = N(ξ_i) q̇_e + (v/L_e) N′(ξ_i) q_e, with L_e the length of the
    element under contact i (``LineMesh.locate``: one length on a uniform mesh).
    Returns yc (N,k) [m], ycd (N,k) [m/s], e (N,k) element indices, nv (N,k,4).
    """
    e, xi, le = line.locate(s)
    nv = beam.shape_functions(xi, le)
    dofs = 2 * e[..., None] + np.arange(4)
    rows = np.arange(qc.shape[0])[:, None, None]
    qe, ve = qc[rows, dofs], vc[rows, dofs]
    yc = np.sum(nv * qe, axis=-1)
    ycd = np.sum(nv * ve, axis=-1)
    if moving:
        ycd = ycd + speed[:, None] / le * np.sum(beam.shape_derivatives(xi, le) * qe, axis=-1)
    return yc, ycd, e, nv


def penalty_force(delta: np.ndarray, delta_dot: np.ndarray, stiffness: float, damping: float) -> np.ndarray:
    """F_i = K_j max(δ_i, 0) (SPEC §2.1); with c_j > 0, max(K_j δ + c_j δ̇, 0) while δ > 0 [N]."""
    f = stiffness * delta + damping * delta_dot
    return np.where(delta > 0.0, np.maximum(f, 0.0), 0.0)


def beam_load(n_dof: int, e: np.ndarray, nv: np.ndarray, force: np.ndarray) -> np.ndarray:
    """Q_c = Σ_i N(ξ_i)ᵀ F_i, upward on the beam (SPEC §2.3); (N, n_dof) [N, N m]."""
    out = np.zeros((e.shape[0], n_dof))
    rows = np.broadcast_to(np.arange(e.shape[0])[:, None, None], nv.shape)
    np.add.at(out, (rows, 2 * e[..., None] + np.arange(4)), nv * force[..., None])
    return out
