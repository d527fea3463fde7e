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
    node_positions: np.ndarray | None = None
    """Node positions [m] (n_nodes,) of a mesh whose elements differ in length (unequal spans,
    :func:`build_line_from_supports`); None: a uniform mesh, nodes at multiples of
    ``element_length`` (then ``element_length`` is every element's length; otherwise the
    longest element's)."""

    @property
    def uniform(self) -> bool:
        """Every element has the length ``element_length`` (nodes at its multiples)."""
        return self.node_positions is None

    @property
    def length(self) -> float:
        """Line length [m]."""
        return self.n_elements * self.element_length if self.uniform else float(self.node_positions[-1])

    @property
    def node_x(self) -> np.ndarray:
        """Node positions along the line [m], (n_nodes,)."""
        if self.uniform:
            return np.arange(self.n_dof // 2) * self.element_length
        return self.node_positions

    @property
    def element_lengths(self) -> np.ndarray:
        """Length L_e of each element [m], (n_elements,)."""
        if self.uniform:
            return np.full(self.n_elements, self.element_length)
        return np.diff(self.node_positions)

    def locate(self, x):
        """Element e, local coordinate ξ ∈ [0, 1] and element length L_e [m] of positions ``x``
        [m] (SPEC §2.3): on a uniform mesh e = ⌊x / L_e⌋ (clipped) and L_e the scalar
        ``element_length``; otherwise the element whose nodes bracket x and its own length
        (arrays like x)."""
        if self.uniform:
            e, xi = beam.locate(x, self.element_length, self.n_elements)
            return e, xi, self.element_length
        return beam.locate_nodes(x, self.node_positions)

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
        e, xi, le = self.locate(x)
        n = beam.shape_functions(xi, le)
        out = np.zeros((len(x), self.n_dof))
        for r in range(len(x)):
            out[r, 2 * e[r]: 2 * e[r] + 4] = n[r]
        return out


def n_spans_for(params: LineParams, max_travel: float, max_half_spacing: float) -> int:
    """Spans needed so every contact stays ≥ ``trail_spans`` from the line's end."""
    covered = params.lead_spans * params.span + max_travel + max_half_spacing
    return int(np.ceil(covered / params.span)) + params.trail_spans


def build_line(params: LineParams, n_spans: int, elements_per_span: int = 4) -> LineMesh:
    """The uniform ROCL: ``n_spans`` equal spans of ``params.span``, ``elements_per_span``
    elements each (SPEC §2.2); supports at every span end, both line ends included."""
    if n_spans < 1 or elements_per_span < 1:
        raise ValueError("n_spans and elements_per_span must be ≥ 1")
    n_el = n_spans * elements_per_span
    nodes = _Nodes(n_el, params.span / elements_per_span, None,
                   2 * np.arange(0, n_el + 1, elements_per_span), np.arange(n_spans + 1) * params.span)
    return _assemble(params, nodes)


def build_line_from_supports(params: LineParams, support_x, elements_per_span: int = 4) -> LineMesh:
    """A ROCL whose spans may differ (a surveyed line, issue 19): supports at ``support_x``
    [m] (increasing, the first at 0), each span divided into ``elements_per_span`` equal
    elements, so element lengths follow each span (SPEC §2.2). The equal spans of
    :func:`build_line` give a mesh of the same layout, assembled per element length."""
    x = np.asarray(support_x, dtype=float)
    if x.ndim != 1 or len(x) < 2 or x[0] != 0.0 or np.any(np.diff(x) <= 0):
        raise ValueError("support_x: at least two increasing positions, the first at 0 m")
    if elements_per_span < 1:
        raise ValueError("elements_per_span must be ≥ 1")
    frac = np.arange(elements_per_span) / elements_per_span
    nodes = np.concatenate([(x[:-1, None] + np.diff(x)[:, None] * frac).ravel(), x[-1:]])
    n_el = len(nodes) - 1
    support_dof = 2 * np.arange(0, n_el + 1, elements_per_span)
    return _assemble(params, _Nodes(n_el, float(np.max(np.diff(nodes))), nodes, support_dof, x))


@dataclass(frozen=True)
class _Nodes:
    """The layout a line is assembled on: ``n_el`` elements, the uniform element length or
    the longest, the node positions (None: uniform), support dofs and positions [m]."""

    n_el: int
    element_length: float
    positions: np.ndarray | None
    support_dof: np.ndarray
    support_x: np.ndarray


def _assemble(params: LineParams, nodes: _Nodes) -> LineMesh:
    """Assemble M_c, K_c (bending) and the weight vector of the ROCL (SPEC §2.2) on ``nodes``,
    each element's matrices for its own length.

    Supports carry lumped masses ``support_mass``; rail joints are point masses every
    ``joint_spacing`` added as m·NᵀN (exact for a point mass anywhere in an element).
    """
    n_el = nodes.n_el
    n_dof = 2 * (n_el + 1)
    mb, kb, fg = np.zeros((4, n_dof)), np.zeros((4, n_dof)), np.zeros(n_dof)
    mesh = LineMesh(params, n_el, nodes.element_length, n_dof, mb, kb, nodes.support_dof, nodes.support_x, fg,
                    nodes.positions)
    matrices = {}
    for e, le in enumerate(mesh.element_lengths):
        if le not in matrices:
            matrices[le] = (beam.element_mass(params.mass_per_length, le),
                            beam.element_stiffness(params.bending_stiffness, le),
                            beam.element_uniform_load(-params.mass_per_length * G, le))
        me, ke, fe = matrices[le]
        beam.add_element_band(mb, e, me)
        beam.add_element_band(kb, e, ke)
        fg[2 * e: 2 * e + 4] += fe
    mb[0, nodes.support_dof] += params.support_mass
    fg[nodes.support_dof] -= params.support_mass * G
    end = n_el * nodes.element_length if mesh.uniform else mesh.length
    for xj in np.arange(params.joint_offset, end, params.joint_spacing):
        e, xi, le = mesh.locate(xj)
        nv = beam.shape_functions(xi, le)
        beam.add_element_band(mb, int(e), params.joint_mass * np.outer(nv, nv))
        fg[2 * e: 2 * e + 4] -= params.joint_mass * G * nv
    return mesh
