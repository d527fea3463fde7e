"""Multibody dual-strip pantograph (SPEC §2.1), numpy, vectorised over instances.

Coordinates q_p = [x1 y1 φ1 x2 y2 φ2 x3 y3 φ3 x4 y4 φ4 ys1 ys2] (14): absolute centre-of-
mass positions [m] and angles [rad] of the lower arm (1), lower rod (2), upper arm (3) and
panhead frame (4), then the heights of the rear (1) and front (2) strip contact points [m].
Heights are measured from the ground pivot A of the lower arm.

This file is the numpy twin of the Taichi kernel functions in
``pantotaichi/model/multibody_kernel.py``; ``tests/test_taichi_engine.py::test_parity_with_numpy_rhs``
checks that both give the same accelerations at random states. The coordinate, body and
joint names below are the one home of the layout of q_p and λ (the kernels use them too);
``model/multibody_pantograph.py`` puts the pantograph behind the common interface.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..params import G, PantographParams
from .pantograph import DesignRecord

# coordinates of q_p: body b has (x, y, φ) at 3b, 3b + 1, 3b + 2, then the two strip heights
X1, Y1, PHI1, X2, Y2, PHI2, X3, Y3, PHI3, X4, Y4, PHI4, YS1, YS2 = range(14)
N_COORDS = 14
LOWER_ARM, LOWER_ROD, UPPER_ARM, PANHEAD = range(4)   # bodies 1–4
N_BODIES = 4
GROUND = -1                      # "body" of a joint side fixed to the ground
N_BODY_COORDS = 3 * N_BODIES     # the rigid bodies' coordinates come first ...
BODY_COORDS = slice(0, N_BODY_COORDS)
STRIPS = slice(YS1, YS2 + 1)     # rear and front strip heights
CONTACT_COORDS = (YS1, YS2)      # coordinate of the contact point of contact i (rear, front)

# multipliers λ: x and y components of the five revolute joints A–E
N_JOINTS = 5
N_CONSTRAINTS = 2 * N_JOINTS


def body_coords(body: int) -> tuple:
    """Indices (x, y, φ) of ``body``'s centre-of-mass position and angle in q_p."""
    return 3 * body, 3 * body + 1, 3 * body + 2


def joint_rows(joint: int) -> tuple:
    """Rows (x, y) of ``joint``'s constraint Φ_k in Φ, Φ_q, γ and λ."""
    return 2 * joint, 2 * joint + 1


@dataclass(frozen=True)
class MultibodyDef:
    """Constant data of the multibody pantograph shared by all instances."""

    params: PantographParams
    mass: np.ndarray        # diagonal of M_p, (14,) [kg, kg m^2]
    weight: np.ndarray      # gravity part of Q_p, (14,) [N]
    joint_a: np.ndarray     # body index (0..3) of side a of each joint, (5,)
    joint_ua: np.ndarray    # local position of the joint on body a, (5, 2) [m]
    joint_b: np.ndarray     # body index of side b, −1 for ground, (5,)
    joint_ub: np.ndarray    # local position on body b, or ground point, (5, 2) [m]


@dataclass(frozen=True)
class MultibodyDesign(DesignRecord):
    """Per-instance design values of the multibody pantograph, each shape (N,); the field
    order is the order of its kernel design columns (after the speed)."""

    l0: np.ndarray
    """Strip half-spacing l0 [m]."""
    lk: np.ndarray
    """Nominal spring-box length lk [m]."""
    kb: np.ndarray
    """Spring-box stiffness kb [N/m]."""
    cb: np.ndarray
    """Spring-box damping cb [N s/m]."""
    F0s: np.ndarray
    """Spring-box preload F0s [N]."""
    T0: np.ndarray
    """Uplift moment at full uplift [N m] (solved for the static contact force, SPEC §6)."""
    T0_touch: np.ndarray
    """Uplift moment when the raise starts (touch force) [N m]."""
    phi1_ref: np.ndarray
    """Relaxed angle of the drive spring [rad] (φ1 of the working equilibrium; NaN while it is solved)."""


def build_multibody(p: PantographParams) -> MultibodyDef:
    """Bodies, inertias and the five revolute joints (SPEC §2.1)."""
    a, b, d, c = p.lower_arm_length, p.upper_arm_length, p.upper_arm_extension, p.rod_length
    m = [p.lower_arm_mass, p.lower_rod_mass, p.upper_arm_mass, p.panhead_frame_mass]
    inertia = [m[0] * a**2 / 12, m[1] * c**2 / 12, m[2] * (b + d) ** 2 / 12, p.panhead_inertia]
    mass = np.zeros(N_COORDS)
    weight = np.zeros(N_COORDS)
    for j in range(N_BODIES):
        x, y, phi = body_coords(j)
        mass[x] = mass[y] = m[j]
        mass[phi] = inertia[j]
        weight[y] = -m[j] * G
    mass[YS1] = mass[YS2] = p.strip_mass
    weight[YS1] = weight[YS2] = -p.strip_mass * G
    # joints: A (ground–lower arm), B (ground–rod), C (lower arm–upper arm),
    # D (rod–upper arm), E (upper arm–panhead at the panhead reference point)
    joint_a = np.array([LOWER_ARM, LOWER_ROD, LOWER_ARM, LOWER_ROD, UPPER_ARM])
    joint_ua = np.array([[-a / 2, 0], [-c / 2, 0], [a / 2, 0], [c / 2, 0], [b / 2, 0]])
    joint_b = np.array([GROUND, GROUND, UPPER_ARM, UPPER_ARM, PANHEAD])
    # the links' joint points lie on their axes (local x), so the mirrored frame differs only
    # in the ground pivot B (x → −x) and in its angles (φ → π − φ, frame_configuration)
    joint_ub = np.array([[0.0, 0.0], [p.knee_direction * p.rod_pivot_x, p.rod_pivot_y],
                         [-b / 2, 0], [-b / 2 - d, 0], [0.0, 0.0]])
    return MultibodyDef(p, mass, weight, joint_a, joint_ua, joint_b, joint_ub)


def _rot(phi, u):
    """R(φ)u and dR/dφ·u for φ (N,), u (2,) → two (N, 2) arrays."""
    c, s = np.cos(phi), np.sin(phi)
    ru = np.stack([c * u[0] - s * u[1], s * u[0] + c * u[1]], axis=-1)
    dru = np.stack([-s * u[0] - c * u[1], c * u[0] - s * u[1]], axis=-1)
    return ru, dru


def constraint_terms(mb: MultibodyDef, q: np.ndarray, v: np.ndarray):
    """Φ (N,10), Φ_q (N,10,12) and γ0 = −(Φ_q q̇)_q q̇ (N,10) of the revolute joints.

    Φ_k = r_a + R(φ_a)u_a − (r_b + R(φ_b)u_b) for joint k (ground: the fixed point).
    """
    n = q.shape[0]
    phi = np.zeros((n, N_CONSTRAINTS))
    jac = np.zeros((n, N_CONSTRAINTS, N_BODY_COORDS))
    gam = np.zeros((n, N_CONSTRAINTS))
    for k in range(N_JOINTS):
        row_x, row_y = joint_rows(k)
        rows = slice(row_x, row_y + 1)
        for side, body, u in ((1.0, mb.joint_a[k], mb.joint_ua[k]), (-1.0, mb.joint_b[k], mb.joint_ub[k])):
            if body == GROUND:
                phi[:, rows] += side * u
                continue
            x, y, ang = body_coords(body)
            ru, dru = _rot(q[:, ang], u)
            phi[:, rows] += side * (q[:, x: y + 1] + ru)
            jac[:, rows, x: y + 1] += side * np.eye(2)
            jac[:, rows, ang] += side * dru
            gam[:, rows] += side * ru * v[:, ang, None] ** 2
    return phi, jac, gam


def spring_boxes(mb: MultibodyDef, design: MultibodyDesign, q: np.ndarray, v: np.ndarray):
    """Compression Δ_i, rate Δ̇_i and spring-box force F_Ni (N,2) (SPEC §2.1).

    y_b1,2 = y4 ∓ l0 sin φ4;  Δ_i = y_bi + lk + bs − y_si;  F_Ni = F0s + kb Δ_i + cb Δ̇_i.
    """
    l0 = design.l0[:, None]
    sgn = np.array([-1.0, 1.0])
    yb = q[:, Y4, None] + sgn * l0 * np.sin(q[:, PHI4, None])
    vb = v[:, Y4, None] + sgn * l0 * np.cos(q[:, PHI4, None]) * v[:, PHI4, None]
    comp = yb + design.lk[:, None] + mb.params.strip_thickness - q[:, YS1:YS2 + 1]
    rate = vb - v[:, YS1:YS2 + 1]
    force = design.F0s[:, None] + design.kb[:, None] * comp + design.cb[:, None] * rate
    return comp, rate, force


def generalised_force(mb: MultibodyDef, design: MultibodyDesign, q, v, contact_force, friction_force, uplift_moment):
    """Q_p (N,14) with gravity, T0, spring boxes, contact and friction moments (SPEC §2.1).

    ``contact_force`` F_i and ``friction_force`` f_i = μ_i F_i are (N,2), positive as in
    the SPEC (F upward on the wire, f backwards on the strip); ``uplift_moment`` T0 (N,).
    """
    p = mb.params
    _, _, fn = spring_boxes(mb, design, q, v)
    m_r = p.pitch_stiffness * (q[:, PHI4] - p.pitch_reference) + p.pitch_damping * v[:, PHI4]
    m_n = design.l0 * np.cos(q[:, PHI4]) * (fn[:, 0] - fn[:, 1])
    m_f = friction_force[:, 0] * (q[:, YS1] - q[:, Y4]) + friction_force[:, 1] * (q[:, YS2] - q[:, Y4])
    Q = np.broadcast_to(mb.weight, q.shape).copy()
    # drive characteristic about its relaxed angle (NaN: relaxed at the current angle,
    # used while solving the working equilibrium that defines φ1_ref)
    ref = np.where(np.isnan(design.phi1_ref), q[:, PHI1], design.phi1_ref)
    Q[:, PHI1] += uplift_moment - p.drive_stiffness * (q[:, PHI1] - ref) - p.drive_damping * v[:, PHI1]
    Q[:, PHI3] += m_r
    Q[:, Y4] -= fn[:, 0] + fn[:, 1]
    Q[:, PHI4] += m_n + m_f - m_r
    Q[:, YS1] += fn[:, 0] - contact_force[:, 0]
    Q[:, YS2] += fn[:, 1] - contact_force[:, 1]
    return Q


def accelerations(mb: MultibodyDef, design: MultibodyDesign, q, v, contact_force, friction_force, uplift_moment):
    """q̈_p (N,14) and λ (N,10) from the reduced multiplier system (SPEC §2.1).

    (Φ_q M⁻¹ Φ_qᵀ) λ = Φ_q M⁻¹ Q − γ,  γ = γ0 − 2αΦ̇ − β²Φ,  q̈ = M⁻¹ (Q − Φ_qᵀ λ).
    """
    p = mb.params
    Q = generalised_force(mb, design, q, v, contact_force, friction_force, uplift_moment)
    phi, jac, gam0 = constraint_terms(mb, q, v)
    minv = 1.0 / mb.mass[:N_BODY_COORDS]
    phidot = np.einsum("nij,nj->ni", jac, v[:, :N_BODY_COORDS])
    gam = gam0 - 2 * p.baumgarte_alpha * phidot - p.baumgarte_beta**2 * phi
    jm = jac * minv
    a_mat = np.einsum("nij,nkj->nik", jm, jac)
    rhs = np.einsum("nij,nj->ni", jm, Q[:, :N_BODY_COORDS]) - gam
    lam = np.linalg.solve(a_mat, rhs[..., None])[..., 0]
    acc = Q / mb.mass
    acc[:, :N_BODY_COORDS] -= np.einsum("nij,ni->nj", jm, lam)
    return acc, lam


# ---------------------------------------------------------------- kinematics

def knee_leads(p: PantographParams) -> bool:
    """True when the knee C leads the panhead pivot E in the running direction (+x;
    ``knee_direction`` = +1), False for the frame mirrored in x (−1)."""
    return p.knee_direction > 0


def frame_configuration(mb: MultibodyDef, phi1: np.ndarray) -> np.ndarray:
    """Body coordinates (N,12) of the closed four-bar at lower-arm angle φ1, φ4 = 0.

    A trailing knee (``knee_direction`` = −1) is the mirror image in x of the leading frame:
    the frame at φ1 is the leading frame at π − φ1 with every x → −x and every link angle
    φ → π − φ (the panhead, its strips and the running direction are not mirrored)."""
    if knee_leads(mb.params):
        return _leading_configuration(mb.params, phi1)
    phi1 = np.atleast_1d(np.asarray(phi1, dtype=float))
    return _mirrored(_leading_configuration(mb.params, np.pi - phi1))


def _mirrored(q: np.ndarray) -> np.ndarray:
    """Body coordinates (N,12) mirrored in x about pivot A: x → −x; link angles φ → π − φ
    (a link's axis is its local x, on which its joints lie); the panhead's φ4 = 0 stays."""
    out = q.copy()
    for body in range(N_BODIES):
        x, _, ang = body_coords(body)
        out[:, x] = -q[:, x]
        if body != PANHEAD:
            out[:, ang] = np.pi - q[:, ang]
    return out


def _leading_configuration(p: PantographParams, phi1) -> np.ndarray:
    """:func:`frame_configuration` of the knee-leading frame (knee C ahead of E in +x)."""
    a, b, d, c = p.lower_arm_length, p.upper_arm_length, p.upper_arm_extension, p.rod_length
    phi1 = np.atleast_1d(np.asarray(phi1, dtype=float))
    pc = a * np.stack([np.cos(phi1), np.sin(phi1)], -1)
    pb = np.array([p.rod_pivot_x, p.rod_pivot_y])
    # D is at distance d from C and c from B: circle–circle intersection
    dcb = pb - pc
    dist = np.linalg.norm(dcb, axis=-1)
    along = (d**2 - c**2 + dist**2) / (2 * dist)
    h = np.sqrt(np.maximum(d**2 - along**2, 0.0))
    e = dcb / dist[:, None]
    perp = np.stack([-e[:, 1], e[:, 0]], -1)
    pd = pc + along[:, None] * e + h[:, None] * perp   # branch with the upper arm running back
    u3 = (pc - pd) / d
    phi3 = np.arctan2(u3[:, 1], u3[:, 0])
    pe = pc + b * u3
    phi2 = np.arctan2(pd[:, 1] - pb[1], pd[:, 0] - pb[0])
    q = np.zeros((len(phi1), N_BODY_COORDS))
    q[:, X1:Y1 + 1] = pc / 2
    q[:, PHI1] = phi1
    q[:, X2:Y2 + 1] = (pb + pd) / 2
    q[:, PHI2] = phi2
    q[:, X3:Y3 + 1] = (pc + pe) / 2
    q[:, PHI3] = phi3
    q[:, X4:Y4 + 1] = pe
    return q


def phi1_for_pivot_height(mb: MultibodyDef, height: np.ndarray) -> np.ndarray:
    """Lower-arm angle φ1 that puts the panhead pivot E at ``height`` [m] (bisection on the
    leading frame; a trailing knee's angle is π minus it, :func:`frame_configuration`)."""
    height = np.atleast_1d(np.asarray(height, dtype=float))
    p = mb.params
    lo = np.full_like(height, np.radians(22.0))
    hi = np.full_like(height, np.radians(60.0))
    ylo = _leading_configuration(p, lo)[:, Y4]
    yhi = _leading_configuration(p, hi)[:, Y4]
    if np.any((height < ylo) | (height > yhi)):
        raise ValueError(f"panhead height outside the frame's working range "
                         f"{ylo.min():.3f}–{yhi.max():.3f} m")
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        below = _leading_configuration(p, mid)[:, Y4] < height
        lo = np.where(below, mid, lo)
        hi = np.where(below, hi, mid)
    phi1 = 0.5 * (lo + hi)
    return phi1 if knee_leads(p) else np.pi - phi1


def equivalent_head_mass(mb: MultibodyDef, phi1: float) -> dict:
    """Equivalent vertical masses at the panhead pivot (kinetic-energy equivalence) [kg].

    Velocities of the 1-dof frame follow from finite differences of the closed-loop
    configuration; m_eq = Σ (m v² + J ω²) / v_E,y².
    """
    h = 1e-6
    qa, qb = frame_configuration(mb, [phi1 - h]), frame_configuration(mb, [phi1 + h])
    dq = ((qb - qa) / (2 * h))[0]
    m = mb.mass[:N_BODY_COORDS]
    vy = dq[Y4]
    per_body = [(m[x] * (dq[x] ** 2 + dq[y] ** 2) + m[phi] * dq[phi] ** 2) / vy**2
                for x, y, phi in map(body_coords, range(N_BODIES))]
    p = mb.params
    return {"frame": sum(per_body[:3]), "panhead_frame": per_body[3],
            "head": per_body[3] + 2 * p.strip_mass, "total": sum(per_body) + 2 * p.strip_mass,
            "lever_ratio": vy}
