"""What flows through a step on the numpy side: the :class:`State` of an ensemble and the
:class:`Contacts` evaluated at it (SPEC §2; newton's ``State``, STYLE "Name what flows").

Both carry a leading instance axis N: the numpy engine passes the whole ensemble, the
reference path one instance (N = 1). Nothing here computes physics; ``model/dynamics.py``
fills them.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np


class State(NamedTuple):
    """The coupled state y = [q_p, q̇_p, q_c, q̇_c] of N instances (SPEC §2).

    A named tuple: ``q_p, v_p, q_c, v_c = state`` unpacks it in this order, the order the
    Taichi kernels' state arrays take too (``taichi_engine.advance_states``).
    """

    q_p: np.ndarray
    """Pantograph coordinates [m, rad], shape (N, n_p) (names in the pantograph's module)."""
    v_p: np.ndarray
    """Pantograph velocities [m/s, rad/s], shape (N, n_p)."""
    q_c: np.ndarray
    """Beam (ROCL) degrees of freedom, displacement and slope per node [m, rad], shape (N, n_dof)."""
    v_c: np.ndarray
    """Beam dof velocities [m/s, rad/s], shape (N, n_dof)."""

    @classmethod
    def at_rest(cls, q_p: np.ndarray, q_c: np.ndarray) -> "State":
        """Coordinates ``q_p`` (N, n_p) and ``q_c`` (N, n_dof), every velocity zero (copies)."""
        return cls(np.array(q_p, dtype=float), np.zeros_like(q_p, dtype=float),
                   np.array(q_c, dtype=float), np.zeros_like(q_c, dtype=float))

    @classmethod
    def from_rows(cls, ys: np.ndarray, n_p: int) -> "State":
        """Split rows y = [q_p, q̇_p, q_c, q̇_c] (N, 2 n_p + 2 n_dof) into a state (views)."""
        n_dof = (ys.shape[1] - 2 * n_p) // 2
        a, b = n_p, n_dof
        return cls(ys[:, :a], ys[:, a:2 * a], ys[:, 2 * a:2 * a + b], ys[:, 2 * a + b:2 * a + 2 * b])

    def rows(self) -> np.ndarray:
        """The inverse of :meth:`from_rows`: (N, 2 n_p + 2 n_dof)."""
        return np.concatenate(self, axis=1)


@dataclass(frozen=True)
class Contacts:
    """The k moving contacts of N instances at one time and state (SPEC §2.1, §2.3).

    Frozen: a caller that needs other forces (the reference path's Jacobian) builds a new
    record with ``dataclasses.replace``.
    """

    s: np.ndarray
    """Contact positions along the line [m], shape (N, k)."""
    yc: np.ndarray
    """Wire displacement under each contact, N(ξ) q_e [m], shape (N, k)."""
    ycd: np.ndarray
    """Wire velocity under each contact, with the convective term while running [m/s], shape (N, k)."""
    e: np.ndarray
    """Element index of each contact (int), shape (N, k)."""
    nv: np.ndarray
    """Hermite shape functions N(ξ) of each contact's element [-, m], shape (N, k, 4)."""
    delta: np.ndarray
    """Penetration δ = y_s − (h_w + y_c + r(s)) [m], shape (N, k)."""
    F: np.ndarray
    """Contact force, positive upward on the wire [N], shape (N, k)."""
    mu: np.ndarray
    """Friction coefficient μ(s) [-], shape (N, k)."""
    fric: np.ndarray
    """Friction force μF while sliding (t ≥ t_r), else 0 [N], shape (N, k)."""
