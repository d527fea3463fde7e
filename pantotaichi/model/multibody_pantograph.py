"""The multibody dual-strip pantograph behind the :class:`~.pantograph.Pantograph`
interface (SPEC §2.1): its coordinates and design record, its static start, its body
constants in the kernels' run vector and its kernel pieces (``model/multibody_kernel.py``).

The physics is ``model/multibody.py`` (numpy). The static start: the uplift moment T0 is
not given by the paper; it is solved so that the static total contact force equals
``static_uplift`` at the working position (SPEC §6: 110–120 N). The same solve
re-establishes the reference static equilibrium when l0, lk, kb or F0 change (SPEC §5 "lk
rule": the initial spring-box force keeps its static value). Newton on z = [q_p (14),
λ (10), T0] with the residual
  Q_p(q, 0) − Φ_qᵀλ = 0,  Φ(q) = 0,  F1 + F2 = F_target,
the beam entering through its static compliance at the two contacts (exact: the line is
linear), y_c = y_c0 + G F.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from . import multibody as mbm
from ..params import G as GRAVITY
from .pantograph import Pantograph, PantographStatics

_MAX_NEWTON = 30

# unknowns z = [q_p, λ, T0] of the multibody solve; residual row j is the equation of unknown j
# (row q_j: equilibrium of coordinate j; rows λ: the joint constraints; row T0: the force target)
Z_Q = slice(0, mbm.N_COORDS)
Z_LAM = slice(mbm.N_COORDS, mbm.N_COORDS + mbm.N_CONSTRAINTS)
Z_T0 = mbm.N_COORDS + mbm.N_CONSTRAINTS
N_Z = Z_T0 + 1
BODY = mbm.BODY_COORDS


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
    delta = (fn - design.F0s[:, None]) / design.kb[:, None]
    y4 = np.mean(ys + delta, axis=1) - design.lk - p.strip_thickness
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


class BodySlots:
    """Slots of the multibody body constants in the run vector, from ``base`` on (SPEC §2.1):
    ``inv_mass + j`` 1/M_jj [1/kg or 1/(kg m²)] and ``weight + j`` the gravity load Q_g,j
    [N or N m] for each of the n_p coordinates, then the strip thickness b_s [m],
    balance-linkage kr [N m/rad], pitch damping c_φ [N m s/rad], reference pitch φ40 [rad],
    drive stiffness [N m/rad] and damping [N m s/rad]."""

    def __init__(self, base: int, n_p: int):
        self.inv_mass, self.weight = base, base + n_p
        (self.bs, self.kr, self.cphi, self.phi40, self.drive_k,
         self.drive_c) = range(base + 2 * n_p, base + 2 * n_p + 6)
        self.width = base + 2 * n_p + 6


class Multibody(Pantograph):
    """The multibody pantograph (SPEC §2.1): 14 coordinates, two strips, pitch φ4."""

    name = "multibody"
    coordinates = ("x1", "y1", "phi1", "x2", "y2", "phi2", "x3", "y3", "phi3", "x4", "y4", "phi4", "ys1", "ys2")
    contact_coords = mbm.CONTACT_COORDS
    pitch_coord = mbm.PHI4
    design_type = mbm.MultibodyDesign
    uplift_fields = ("T0", "T0_touch")
    stability_fields = ("kb", "cb")
    acc_flops = 1460
    """sin/cos (2), spring boxes (2 × 13), balance linkage (4), generalised forces (30), 10
    joint sides (8 body sides × 33, 2 ground sides × 4: 272), Φ_q q̇ and the right-hand side on
    Φ_q's 32 non-zeros (220), A = Φ_q M⁻¹ Φ_qᵀ on its static sparsity (240), 10 × 10 Cholesky
    with its two triangular solves (585), accelerations (80): counted from the kernel piece."""

    def build_body(self, params):
        return mbm.build_multibody(params.pantograph)

    def contact_offsets(self, specs) -> np.ndarray:
        """∓l0 of the rear and front strip [m], (N, 2)."""
        l0 = np.array([s.l0 for s in specs])
        return np.stack([-l0, l0], axis=1)

    def contact_reach(self, l0: float) -> float:
        return l0

    def equilibrium(self, body, problem) -> PantographStatics:
        """Newton solves at full uplift and (raise start) at the touch force; T0, T0_touch and
        φ1_ref (the drive spring is relaxed at t_r) into the design record."""
        specs, kj = problem.specs, problem.params.contact.stiffness
        yc0, comp, uplift = problem.wire0, problem.compliance, problem.uplift()
        nan = np.full(len(specs), np.nan)
        design = mbm.MultibodyDesign(l0=np.array([s.l0 for s in specs]), lk=np.array([s.lk for s in specs]),
                                     kb=np.array([s.kb for s in specs]), cb=np.array([s.cb for s in specs]),
                                     F0s=np.array([s.F0 for s in specs]), T0=nan, T0_touch=nan, phi1_ref=nan)
        q, t0, force = multibody_equilibrium(body, design, kj, yc0, comp, uplift)
        design = replace(design, phi1_ref=q[:, mbm.PHI1].copy())
        if problem.timeline.start == "raise":
            q_t, t0_t, force_t = multibody_equilibrium(body, design, kj, yc0, comp, problem.touch())
        else:
            q_t, t0_t, force_t = q, t0, force
        return PantographStatics(q, force, q_t, force_t, replace(design, T0=t0, T0_touch=t0_t))

    def accelerations(self, body, design, q, v, force, friction, uplift) -> np.ndarray:
        return mbm.accelerations(body, design, q, v, force, friction, uplift)[0]

    def body_slots(self, base: int) -> BodySlots:
        return BodySlots(base, mbm.N_COORDS)

    def body_constants(self, body) -> np.ndarray:
        pp = body.params
        # 1/m in double precision, as the kernel's constants were (bitwise the same products)
        return np.array([1.0 / float(m) for m in body.mass] + [float(w) for w in body.weight]
                        + [pp.strip_thickness, pp.pitch_stiffness, pp.pitch_damping, pp.pitch_reference,
                           pp.drive_stiffness, pp.drive_damping])

    def kernel_constants(self, body) -> dict:
        # the joint geometry and Baumgarte's gains shape the kernel (sparsity of Φ_q); the
        # masses, loads, kr, c_φ, drive and strip thickness are runtime values in the run
        # vector (body_slots), so another pantograph of this geometry needs no compile
        pp = body.params
        return dict(joint_a=[int(x) for x in body.joint_a], joint_ua=body.joint_ua.tolist(),
                    joint_b=[int(x) for x in body.joint_b], joint_ub=body.joint_ub.tolist(),
                    baum_alpha=pp.baumgarte_alpha, baum_beta=pp.baumgarte_beta)

    def make_acc_piece(self, c: dict, kt, uplift):
        from .multibody_kernel import make_multibody
        return make_multibody(c, kt, uplift)

    def make_offset_piece(self, kt):
        from .multibody_kernel import make_strip_offset
        return make_strip_offset(kt)

    def describe(self, design, i: int) -> str:
        return f"kb = {design.kb[i]:g} N/m, "


MULTIBODY = Multibody()
