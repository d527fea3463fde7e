"""ROCL model build: mesh, supports, lumped masses, Rayleigh damping, q_c0 (SPEC §2.2, §3).

Everything here is built once per ensemble as numpy arrays; the reference path and the
engines consume them (STYLE: one model definition, two engines).
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from . import banded, beam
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
    support_stiffness: np.ndarray | None = None
    """k_s,0 of each support [N/m], (n_supports,) (a survey's ``stiffness_n_per_m``); None: every
    support has ``params.support_stiffness``."""
    clamp_mass: np.ndarray | None = None
    """Lumped mass of each support [kg], (n_supports,) (a survey's ``clamp_mass_kg``); None:
    ``params.support_mass`` at every support (already in ``mass_band``, as these are)."""
    origin: float = 0.0
    """Position along the surveyed line of node 0 [m]: mesh coordinate x ↔ line position
    origin + x (0 for the built-in line)."""
    joint_x: np.ndarray | None = None
    """Rail-joint positions [m, mesh coordinates] whose point masses are in ``mass_band``
    (what a sliding window of spans, ``model/window.py``, carries over to its sub-line)."""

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

    @property
    def support_stiffnesses(self) -> np.ndarray:
        """k_s,0 of each support [N/m], (n_supports,)."""
        if self.support_stiffness is None:
            return np.full(self.n_supports, self.params.support_stiffness)
        return self.support_stiffness

    def _support_k(self):
        """k_s,0 at the supports: the scalar of the built-in line, or the survey's array."""
        return self.params.support_stiffness if self.support_stiffness is None else self.support_stiffness

    def stiffness_band(self, support_factor: float = 1.0) -> np.ndarray:
        """K_c = K_bending + α_s·k_s,0 at the support dofs (lower band)."""
        k = self.beam_stiffness_band.copy()
        k[0, self.support_dof] += support_factor * self._support_k()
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
        rhs[self.support_dof] += support_factor * self._support_k() * np.asarray(support_heights)
        return banded.solve(banded.cholesky(k), rhs)

    def compliance_at(self, support_factor: float, x: np.ndarray) -> np.ndarray:
        """Static compliance G_ij = N_i K_c^-1 N_j^T between points ``x`` [m/N]."""
        k = banded.cholesky(self.stiffness_band(support_factor))
        nv = self.point_vectors(x)
        sol = banded.solve(k, nv.T)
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
    return build_line_from_layout(params, SupportLayout(x, np.full(len(x) - 1, elements_per_span)),
                                  uniform_if_equal=False)


@dataclass(frozen=True)
class SupportLayout:
    """The supports of a line and what each carries (a survey's stretch, ``model/survey.py``).

    Positions in mesh coordinates [m] (the first at 0); ``elements`` per span; per-support
    stiffness [N/m], clamp mass [kg] (None: the parameters' values); rail-joint positions [m]
    (None: the ``joint_spacing`` rule in line positions, ``origin + x``); ``origin`` [m]: the
    line position of the first support."""

    support_x: np.ndarray
    elements: np.ndarray
    stiffness: np.ndarray | None = None
    clamp_mass: np.ndarray | None = None
    joints: np.ndarray | None = None
    origin: float = 0.0


def span_element_counts(spans, elements_per_span: int, nominal_span: float) -> np.ndarray:
    """Elements of each span: at least ``elements_per_span``, more in a span longer than
    ``nominal_span`` so that no element is longer than nominal_span / elements_per_span
    (n_i = max(n, ⌈L_i n / L_nom⌉), with a 1e-9 relative allowance against round-off)."""
    spans = np.asarray(spans, float)
    n = np.ceil(spans * elements_per_span / nominal_span * (1.0 - 1e-9)).astype(int)
    return np.maximum(n, elements_per_span)


def build_line_from_layout(params: LineParams, layout: SupportLayout, *, uniform_if_equal: bool = True) -> LineMesh:
    """The ROCL on ``layout`` (SPEC §2.2): each span divided into its number of equal elements,
    so element lengths follow the spans. ``uniform_if_equal``: when every span has the same
    length and element count the mesh is the uniform one (nodes at multiples of one element
    length, as :func:`build_line`), so a survey of equal spans gives the built-in line's bits."""
    x = np.asarray(layout.support_x, float)
    counts = np.asarray(layout.elements, int)
    spans = np.diff(x)
    if x[0] != 0.0 or np.any(spans <= 0) or len(counts) != len(spans) or np.any(counts < 1):
        raise ValueError("support layout: increasing positions from 0 m and ≥ 1 element per span")
    support_dof = 2 * np.concatenate([[0], np.cumsum(counts)])
    n_el = int(support_dof[-1] // 2)
    if uniform_if_equal and np.all(spans == spans[0]) and np.all(counts == counts[0]):
        nodes = _Nodes(n_el, spans[0] / counts[0], None, support_dof, x)
    else:
        pos = np.concatenate([x[i] + spans[i] * (np.arange(c) / c) for i, c in enumerate(counts)] + [x[-1:]])
        nodes = _Nodes(n_el, float(np.max(np.diff(pos))), pos, support_dof, x)
    return _assemble(params, replace(nodes, stiffness=layout.stiffness, clamp_mass=layout.clamp_mass,
                                     joints=layout.joints, origin=float(layout.origin)))


@dataclass(frozen=True)
class _Nodes:
    """The layout a line is assembled on: ``n_el`` elements, the uniform element length or
    the longest, the node positions (None: uniform), support dofs and positions [m]."""

    n_el: int
    element_length: float
    positions: np.ndarray | None
    support_dof: np.ndarray
    support_x: np.ndarray
    stiffness: np.ndarray | None = None     # per support [N/m]; None: params.support_stiffness
    clamp_mass: np.ndarray | None = None    # per support [kg]; None: params.support_mass
    joints: np.ndarray | None = None        # rail joints [m, mesh coordinates]; None: the rule
    origin: float = 0.0                     # line position of node 0 [m]


def _assemble(params: LineParams, nodes: _Nodes) -> LineMesh:
    """Assemble M_c, K_c (bending) and the weight vector of the ROCL (SPEC §2.2) on ``nodes``,
    each element's matrices for its own length.

    Supports carry lumped masses ``support_mass`` (or the layout's clamp masses); rail joints
    are point masses (every ``joint_spacing`` from ``joint_offset`` in line positions, or at
    the layout's positions) added as m·NᵀN (exact for a point mass anywhere in an element).
    """
    n_el = nodes.n_el
    n_dof = 2 * (n_el + 1)
    mb, kb, fg = np.zeros((4, n_dof)), np.zeros((4, n_dof)), np.zeros(n_dof)
    mesh = LineMesh(params, n_el, nodes.element_length, n_dof, mb, kb, nodes.support_dof, nodes.support_x, fg,
                    nodes.positions, nodes.stiffness, nodes.clamp_mass, nodes.origin)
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
    clamp = params.support_mass if nodes.clamp_mass is None else nodes.clamp_mass
    mb[0, nodes.support_dof] += clamp
    fg[nodes.support_dof] -= clamp * G
    joints = _joints(params, nodes, mesh)
    for xj in joints:
        e, xi, le = mesh.locate(xj)
        nv = beam.shape_functions(xi, le)
        beam.add_element_band(mb, int(e), params.joint_mass * np.outer(nv, nv))
        fg[2 * e: 2 * e + 4] -= params.joint_mass * G * nv
    return replace(mesh, joint_x=np.asarray(joints, float))


def _joints(params: LineParams, nodes: _Nodes, mesh: LineMesh) -> np.ndarray:
    """Rail-joint positions [m, mesh coordinates]: the layout's, or joint_offset + k·joint_spacing
    (k ≥ 0, line positions) on [0, length) — from joint_offset on the built-in line."""
    if nodes.joints is not None:
        return np.asarray(nodes.joints, float)
    end = nodes.n_el * nodes.element_length if mesh.uniform else mesh.length
    if nodes.origin == 0.0:
        return np.arange(params.joint_offset, end, params.joint_spacing)
    k0 = max(0, int(np.ceil((nodes.origin - params.joint_offset) / params.joint_spacing)))
    first = params.joint_offset + k0 * params.joint_spacing
    return np.arange(first, nodes.origin + end, params.joint_spacing) - nodes.origin
