"""Verification helpers: reference responses and invariants the tests check (issue 2, item 6).

Public functions, so that anyone changing the beam, the contact or an engine can re-run
the same checks:

- :func:`moving_load_response` — the line alone under prescribed point forces moving at
  constant speed, integrated by a stiff ``solve_ivp`` with the model's own matrices
  (SPEC §2.2–2.3). Compare it with a closed form (e.g. Frýba's moving-force solution,
  ``tests/test_beam.py``) or with an engine's beam.
- :func:`reference_states` — the full state history of one instance from the reference
  RHS (``pantotaichi.engines.reference``), optionally with the work of the non-potential
  balance-linkage reaction integrated alongside.
- :func:`mechanical_energy` and :func:`balance_linkage_power` — the energy of the coupled
  conservative system (damping and friction off) and the power of the +M_r term on φ3.
- :func:`constraint_violation` — max |Φ| of the five revolute joints per state.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.integrate import solve_ivp

from .model import beam, dynamics, multibody
from .model.state import State
from .config import ReferenceConfig


class MovingLoadResponse(NamedTuple):
    """Beam response to moving point forces (shapes in brackets)."""

    t: np.ndarray           # (n_t,) times [s]
    deflection: np.ndarray  # (n_t, n_nodes) nodal vertical displacement y [m]
    node_x: np.ndarray      # (n_nodes,) node positions [m]
    q: np.ndarray           # (n_t, n_dof) all beam dofs [m, rad]
    v: np.ndarray           # (n_t, n_dof) dof velocities [m/s, rad/s]


def moving_load_response(mesh, support_factor, forces, speed, x0, t_end, *, t_eval=None,
                         rtol: float = 1e-9, atol: float = 1e-12, max_step: float = np.inf,
                         method: str = "BDF") -> MovingLoadResponse:
    """Line alone under point forces F_i moving at constant speed (SPEC §2.2, §2.3).

    Integrates M_c q̈ + C_c q̇ + K_c q = Σ_i N(ξ_i(t))ᵀ F_i from rest (q = q̇ = 0, i.e.
    displacements measured from q_c0), with x_i(t) = x0_i + v t; a force off the line
    [0, L] is dropped. ``forces`` [N] are positive upward, as the contact force on the
    wire. M_c, K_c(α_s), C_c(α_s) are the model's own (``mesh.mass_band``,
    ``mesh.stiffness_band``, ``mesh.damping_band``). The system is linear, so the
    Jacobian is the constant [[0, I], [−M⁻¹K, −M⁻¹C]] and a stiff method at tight
    tolerances gives the truth to ~rtol. Without damping every FE mode that a node
    crossing excites (up to ~1e5 rad/s) must be resolved in time, which is slow: with the
    model's Rayleigh β_R ≈ 1e-4 s they are overdamped and the solver steps over them.

    Returns a :class:`MovingLoadResponse` at ``t_eval`` (default: 501 points on [0, t_end]).
    """
    forces = np.atleast_1d(np.asarray(forces, dtype=float))
    x0 = np.atleast_1d(np.asarray(x0, dtype=float))
    if forces.shape != x0.shape:
        raise ValueError("forces and x0 need the same length (one start position per force)")
    n = mesh.n_dof
    mass = beam.band_to_dense(mesh.mass_band)
    minv = np.linalg.inv(mass)
    mk = minv @ beam.band_to_dense(mesh.stiffness_band(support_factor))
    mc = minv @ beam.band_to_dense(mesh.damping_band(support_factor))
    jac = np.block([[np.zeros((n, n)), np.eye(n)], [-mk, -mc]])

    def load(t):
        x = x0 + speed * t
        on = (x >= 0.0) & (x <= mesh.length)
        if not np.any(on):
            return np.zeros(n)
        return mesh.point_vectors(x[on]).T @ forces[on]

    def rhs(t, y):
        return np.concatenate([y[n:], minv @ load(t) - mk @ y[:n] - mc @ y[n:]])

    if t_eval is None:
        t_eval = np.linspace(0.0, t_end, 501)
    sol = solve_ivp(rhs, (0.0, t_end), np.zeros(2 * n), method=method, t_eval=t_eval, jac=jac,
                    rtol=rtol, atol=atol, max_step=max_step)
    if not sol.success:
        raise RuntimeError(f"moving_load_response: solve_ivp failed: {sol.message}")
    q, v = sol.y[:n].T, sol.y[n:].T
    node_x = mesh.node_x
    return MovingLoadResponse(sol.t, q[:, 0::2], node_x, q, v)


def initial_state(model) -> np.ndarray:
    """State y = [q_p, q̇_p, q_c, q̇_c] of instance 0 at the start of the run, at rest."""
    return np.concatenate([model.q_start[0], np.zeros(model.n_coords), model.qc_start[0],
                           np.zeros(model.line.n_dof)])


def split_states(model, ys: np.ndarray) -> State:
    """The :class:`State` (q_p, q̇_p, q_c, q̇_c) of states ys (n_t, n_state), each array with a
    leading time axis."""
    return State.from_rows(ys, model.n_coords)


def balance_linkage_power(model, qp: np.ndarray, vp: np.ndarray) -> np.ndarray:
    """Power of the balance-linkage reaction +M_r on φ3 [W], (n,) (SPEC §2.1).

    M_r = kr (φ4 − φ40) + cφ φ̇4 acts as −M_r on φ4 (that part is the gradient of
    ½ kr (φ4 − φ40)² plus damping) and as +M_r on φ3, which is no potential's gradient in
    these absolute angles; its power M_r φ̇3 is what the energy balance must account for.
    """
    p = model.params.pantograph
    m_r = p.pitch_stiffness * (qp[:, multibody.PHI4] - p.pitch_reference) + p.pitch_damping * vp[:, multibody.PHI4]
    return m_r * vp[:, multibody.PHI3]


def reference_states(model, t_span, *, y0=None, t_eval=None, config: ReferenceConfig | None = None,
                     with_work: bool = False):
    """Integrate instance 0 of ``model`` with the reference RHS and Jacobian; full states.

    Same equations and Jacobian as :func:`pantotaichi.engines.reference.simulate_reference`
    (it uses ``_System``), but over any ``t_span`` and from any state ``y0`` (default: the
    model's start state at rest). With ``with_work`` an extra state W(t) = ∫ M_r φ̇3 dt
    (:func:`balance_linkage_power`) is integrated alongside at the same tolerances.

    Returns (t (n_t,), ys (n_t, n_state)) and, with ``with_work``, W (n_t,) [J].
    """
    from .engines.reference import _System

    if with_work and not isinstance(model.body, multibody.MultibodyDef):
        raise ValueError("with_work needs the multibody variant")
    config = config or ReferenceConfig()
    sysm = _System(model.subset([0]))
    y0 = initial_state(model) if y0 is None else np.asarray(y0, dtype=float)
    a = model.n_coords
    fun, jac = sysm.rhs, sysm.jac
    if with_work:
        def fun(t, y):
            power = balance_linkage_power(model, y[None, :a], y[None, a:2 * a])[0]
            return np.append(sysm.rhs(t, y[:-1]), power)

        def jac(t, y):
            # W feeds back into nothing, so a zero row only slows the Newton iteration of
            # W's own component, which converges in one step (its row is the identity).
            out = np.zeros((len(y), len(y)))
            out[:-1, :-1] = sysm.jac(t, y[:-1])
            return out

        y0 = np.append(y0, 0.0)
    sol = solve_ivp(fun, t_span, y0, method=config.method, t_eval=t_eval, jac=jac, rtol=config.rtol,
                    atol=config.atol, max_step=config.max_step, first_step=config.first_step)
    if not sol.success:
        raise RuntimeError(f"reference_states: solve_ivp failed: {sol.message}")
    ys = sol.y.T
    if with_work:
        return sol.t, ys[:, :-1], ys[:, -1]
    return sol.t, ys


def constraint_violation(model, qp: np.ndarray) -> np.ndarray:
    """max_k |Φ_k| over the ten joint equations for each row of ``qp`` (n, 14) [m]."""
    phi, _, _ = multibody.constraint_terms(model.body, qp, np.zeros_like(qp))
    return np.max(np.abs(phi), axis=1)


def mechanical_energy(model, state: State, t: float) -> dict:
    """Energy terms [J] of the conservative coupled system at rest position s (SPEC §2).

    Valid when every damping and friction term is zero (cb, cφ, c_T, c_j, Rayleigh, and
    t < t_r so that s_i is fixed and f_i = 0) and T0 is constant (``start="static"`` or
    after the raise). Rows of the ``state`` arrays are states (n, ·). Terms:

    - kinetic ½ q̇_pᵀ M_p q̇_p (M_p diagonal) + ½ q̇_cᵀ M_c q̇_c;
    - gravity of the bodies and strips Σ m g y (the beam's weight is inside q_c0);
    - spring boxes Σ_i F0s Δ_i + ½ kb Δ_i² (F_Ni = ∂/∂Δ_i);
    - balance linkage ½ kr (φ4 − φ40)² (the −M_r part on φ4);
    - contact ½ K_j max(δ_i, 0)², δ_i = y_si − (h_w + y_ci + r(s_i));
    - beam ½ (q_c − q_c0)ᵀ K_c (q_c − q_c0) (bending, supports, gravity through q_c0);
    - uplift −T0 φ1 and drive spring ½ k_T (φ1 − φ1_ref)².

    ``total`` is their sum. The +M_r reaction on φ3 is not included: its work is
    :func:`balance_linkage_power` integrated in time.
    """
    if not isinstance(model.body, multibody.MultibodyDef):
        raise ValueError("mechanical_energy is written for the multibody variant")
    qp, vp, qc, vc = state
    mb, p = model.body, model.params.pantograph
    line = model.line
    f = float(model.support_factor[0])
    n = qp.shape[0]
    sub = model.subset(np.zeros(n, dtype=int))
    design = sub.design
    kin = 0.5 * np.sum(mb.mass * vp**2, axis=1) + 0.5 * np.sum(vc * beam.band_matvec(line.mass_band, vc), axis=1)
    grav = -qp @ mb.weight
    comp, _, _ = multibody.spring_boxes(mb, design, qp, np.zeros_like(qp))
    boxes = np.sum(design.F0s[:, None] * comp + 0.5 * design.kb[:, None] * comp**2, axis=1)
    pitch = 0.5 * p.pitch_stiffness * (qp[:, multibody.PHI4] - p.pitch_reference) ** 2
    c = dynamics.contacts(sub, state, t)
    contact = 0.5 * model.params.contact.stiffness * np.sum(np.maximum(c.delta, 0.0) ** 2, axis=1)
    dq = qc - model.qc0[:1]
    beam_e = 0.5 * np.sum(dq * beam.band_matvec(line.stiffness_band(f), dq), axis=1)
    phi1 = qp[:, multibody.PHI1]
    uplift = -model.uplift(t)[0] * phi1
    drive = 0.5 * p.drive_stiffness * (phi1 - design.phi1_ref) ** 2
    terms = {"kinetic": kin, "gravity": grav, "spring_boxes": boxes, "balance_linkage": pitch,
             "contact": contact, "beam": beam_e, "uplift": uplift, "drive": drive}
    terms["total"] = sum(terms.values())
    return terms
