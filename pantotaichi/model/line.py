"""ROCL model build: mesh, supports, lumped masses, Rayleigh damping, q_c0 (SPEC §2.2, §3).

Everything here is built once per ensemble as numpy arrays; the reference path and the
engines consume them (STYLE: one model definition, two engines).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import cho_solve_banded, cholesky_banded

from . import beam
from ..params import G, LineParams


@dataclass(frozen=True)
class LineMesh:
    """Shared, non-time-varying definition of the beam (one per ensemble)."""

    params: LineParams
    n_elements: int
    element_length: float          # L_e [m]
    n_dof: int                     # 2 (n_elements + 1)
    mass_band: np.ndarray          # M_c, lower band (4, n_dof) [kg, kg m, kg m^2]
    beam_stiffness_band: np.ndarray  # bending part of K_c, lower band (4, n_dof)
    support_dof: np.ndarray        # dof index (y) of each support, (n_supports,)
    support_x: np.ndarray          # support positions x_i [m], (n_supports,)
    gravity_load: np.ndarray       # consistent weight vector [N, N m], (n_dof,)

    @property
    def length(self) -> float:
        """Line length [m]."""
        return self.n_elements * self.element_length

    @property
    def node_x(self) -> np.ndarray:
        """Node positions along the line [m], (n_nodes,)."""
        return np.arange(self.n_dof // 2) * self.element_length

    @property
    def n_supports(self) -> int:
        return len(self.support_x)

    def stiffness_band(self, support_factor: float = 1.0) -> np.ndarray:
        """K_c = K_bending + α_s·k_s,0 at the support dofs (lower band)."""
        k = self.beam_stiffness_band.copy()
        k[0, self.support_dof] += support_factor * self.params.support_stiffness
        return k

    def damping_band(self, support_factor: float = 1.0) -> np.ndarray:
        """Rayleigh damping C_c = α_R M_c + β_R K_c (SPEC §2.2)."""
        p = self.params
        return p.rayleigh_alpha * self.mass_band + p.rayleigh_beta * self.stiffness_band(support_factor)

    def static_profile(self, support_factor: float, support_heights: np.ndarray) -> np.ndarray:
        """Gravity equilibrium q_c0 with support reference heights Δh_i [m] (SPEC §2.2, §3).

        Solves K_c q_c0 = F_g + Σ_i k_s,i Δh_i e_i. Displacements are measured from the
        nominal support reference level (``LineParams.wire_height`` above pivot A).
        """
        k = self.stiffness_band(support_factor)
        rhs = self.gravity_load.copy()
        rhs[self.support_dof] += support_factor * self.params.support_stiffness * np.asarray(support_heights)
        return cho_solve_banded((cholesky_banded(k, lower=True), True), rhs)

    def compliance_at(self, support_factor: float, x: np.ndarray) -> np.ndarray:
        """Static compliance G_ij = N_i K_c^-1 N_j^T between points ``x`` [m/N]."""
        k = cholesky_banded(self.stiffness_band(support_factor), lower=True)
        nv = self.point_vectors(x)
        sol = cho_solve_banded((k, True), nv.T)
        return nv @ sol

    def point_vectors(self, x) -> np.ndarray:
        """Rows N(ξ) scattered into full dof vectors for points ``x``: (len(x), n_dof)."""
        x = np.atleast_1d(np.asarray(x, dtype=float))
        e, xi = beam.locate(x, self.element_length, self.n_elements)
        n = beam.shape_functions(xi, self.element_length)
        out = np.zeros((len(x), self.n_dof))
        for r in range(len(x)):
            out[r, 2 * e[r]: 2 * e[r] + 4] = n[r]
        return out


def n_spans_for(params: LineParams, max_travel: float, max_half_spacing: float) -> int:
    """Spans needed so every contact stays ≥ ``trail_spans`` from the line's end."""
    covered = params.lead_spans * params.span + max_travel + max_half_spacing
    return int(np.ceil(covered / params.span)) + params.trail_spans


def build_line(params: LineParams, n_spans: int, elements_per_span: int = 4) -> LineMesh:
    """Assemble M_c, K_c (bending) and the weight vector of the ROCL (SPEC §2.2).

    Supports sit at every span end (including both line ends) with lumped masses
    ``support_mass``; rail joints are point masses every ``joint_spacing`` added as
    m·NᵀN (exact for a point mass anywhere in an element).
    """
    if n_spans < 1 or elements_per_span < 1:
        raise ValueError("n_spans and elements_per_span must be ≥ 1")
    n_el = n_spans * elements_per_span
    le = params.span / elements_per_span
    n_dof = 2 * (n_el + 1)
    mb = np.zeros((4, n_dof))
    kb = np.zeros((4, n_dof))
    fg = np.zeros(n_dof)
    ke = beam.element_stiffness(params.bending_stiffness, le)
    me = beam.element_mass(params.mass_per_length, le)
    fe = beam.element_uniform_load(-params.mass_per_length * G, le)
    for e in range(n_el):
        beam.add_element_band(mb, e, me)
        beam.add_element_band(kb, e, ke)
        fg[2 * e: 2 * e + 4] += fe
    support_x = np.arange(n_spans + 1) * params.span
    support_dof = 2 * np.arange(0, n_el + 1, elements_per_span)
    mb[0, support_dof] += params.support_mass
    fg[support_dof] -= params.support_mass * G
    joints = np.arange(params.joint_offset, n_el * le, params.joint_spacing)
    for xj in joints:
        e, xi = beam.locate(xj, le, n_el)
        nv = beam.shape_functions(xi, le)
        beam.add_element_band(mb, int(e), params.joint_mass * np.outer(nv, nv))
        fg[2 * e: 2 * e + 4] -= params.joint_mass * G * nv
    return LineMesh(params, n_el, le, n_dof, mb, kb, support_dof, support_x, fg)
