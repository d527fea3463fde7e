"""The frame's orientation (``pantograph.knee_direction``, issue 18 item 4) and the sign of the
friction moment (SPEC §2.1).

The running direction is +x and friction acts backwards (−x) at the strips' contact points,
above the panhead pivot E. With the knee leading (+1, the default) the knee C is ahead of E;
with −1 the frame is its mirror image in x. The panhead, its strips and the friction's
direction are not mirrored, so the two orientations differ only in how the frame carries the
friction moment: the balance linkage's reaction M_r on the upper arm (SPEC §2.1: Q_φ3 = +M_r)
does work on the frame's one degree of freedom with the lever dφ3/dy4, whose sign the mirror
reverses.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from pantotaichi.config import EngineConfig
from pantotaichi.engines import simulate
from pantotaichi.model import InstanceSpec, Timeline, build_model, multibody as mbm
from pantotaichi.params import KMH, load

LINKS = (mbm.LOWER_ARM, mbm.LOWER_ROD, mbm.UPPER_ARM)


def _params(knee_direction: float, **line):
    return load().with_overrides({"pantograph": {"knee_direction": knee_direction}, "line": line},
                                 "tests/test_orientation.py").params


def _mirror(q: np.ndarray, angle_offset: float) -> np.ndarray:
    """The whole pantograph mirrored in x (frame *and* panhead): x → −x, link angles
    φ → offset − φ (π for positions, 0 for rates and accelerations), φ4 → −φ4, and the
    strips swap places (the rear strip at −l0 becomes the front one)."""
    out = q.copy()
    for body in range(mbm.N_BODIES):
        x, _, ang = mbm.body_coords(body)
        out[:, x] = -q[:, x]
        out[:, ang] = (angle_offset if body in LINKS else 0.0) - q[:, ang]
    out[:, [mbm.YS1, mbm.YS2]] = q[:, [mbm.YS2, mbm.YS1]]
    return out


def test_knee_direction_is_checked():
    # a discrete parameter: ±1 only (docs/parameters.md "Valid ranges")
    with pytest.raises(ValueError, match="knee_direction = 0.5 must be one of 1, -1"):
        _params(0.5)


def test_trailing_frame_is_the_mirror_image_of_the_leading_one():
    # Geometry: the frame at the same pivot height, every x mirrored; the solved uplift moment
    # T0 (SPEC §6 (b)) changes sign (a clockwise moment raises the mirrored arm) and keeps
    # its size up to the static pitch's share (M_r dφ3/dy4 flips with the frame; the wire's
    # heights under the two strips differ, so φ4 ≠ 0 at rest), 1e-3 here.
    lead = build_model([InstanceSpec()], _params(1.0))
    trail = build_model([InstanceSpec()], _params(-1.0))
    ql, qt = lead.q_static[0], trail.q_static[0]
    knee_l, knee_t = 2 * ql[mbm.X1], 2 * qt[mbm.X1]     # C = 2 × the lower arm's centre (A at 0)
    print(f"measured: knee x {knee_l:+.4f} / {knee_t:+.4f} m, pivot E x {ql[mbm.X4]:+.4f} / {qt[mbm.X4]:+.4f} m, "
          f"T0 {lead.design.T0[0]:.3f} / {trail.design.T0[0]:.3f} N m")
    assert knee_l > 0 > ql[mbm.X4] and knee_t < 0 < qt[mbm.X4]     # the knee leads / trails E
    assert qt[mbm.Y4] == pytest.approx(ql[mbm.Y4], abs=1e-6)
    assert qt[mbm.X4] == pytest.approx(-ql[mbm.X4], abs=1e-6)
    assert trail.design.T0[0] == pytest.approx(-lead.design.T0[0], rel=1e-3)


def test_accelerations_are_mirror_equivariant():
    # Exact statement of "a geometric mirror, not a sign hack": mirroring the whole pantograph
    # (frame and panhead, _mirror) maps the leading frame's equations onto the trailing
    # frame's, with the friction reversed (the mirror of a backward force is a forward one):
    #   q̈_trail(M q, M v; F, f swapped; −T0) = M q̈_lead(q, v; F, −f; T0).
    # Random states around the static one (not on the constraint manifold: Baumgarte terms
    # included), random forces. Tolerance: round-off of the 10×10 solve, 1e-9 of max|q̈|.
    lead_p, trail_p = _params(1.0), _params(-1.0)
    lead_b, trail_b = mbm.build_multibody(lead_p.pantograph), mbm.build_multibody(trail_p.pantograph)
    model = build_model([InstanceSpec()], lead_p)
    rng = np.random.default_rng(18)
    n = 8
    q = model.q_static[[0] * n] + rng.normal(0.0, 1e-3, (n, mbm.N_COORDS))
    v = rng.normal(0.0, 0.2, (n, mbm.N_COORDS))
    force = rng.uniform(20.0, 90.0, (n, 2))
    fric = rng.uniform(0.3, 0.8, (n, 2)) * force
    d = model.design
    design = replace(d, **{k: np.repeat(getattr(d, k), n) for k in ("l0", "lk", "kb", "cb", "F0s", "T0",
                                                                     "T0_touch", "phi1_ref")})
    mirrored_design = replace(design, T0=-design.T0, phi1_ref=np.pi - design.phi1_ref)
    swap = [1, 0]
    want = _mirror(mbm.accelerations(lead_b, design, q, v, force, -fric, design.T0)[0], 0.0)
    got = mbm.accelerations(trail_b, mirrored_design, _mirror(q, np.pi), _mirror(v, 0.0), force[:, swap],
                            fric[:, swap], mirrored_design.T0)[0]
    err = np.max(np.abs(got - want)) / np.max(np.abs(want))
    print(f"measured: mirror equivariance, max|Δq̈| / max|q̈| = {err:.1e}")
    assert err < 1e-9


@pytest.mark.parametrize("knee_direction", [1.0, -1.0])
def test_friction_moment_sign_from_the_quasi_static_moment_balance(knee_direction):
    # The sign check that fails when the friction moment's sign is reversed (issue 18 item 4;
    # SPEC §2.1's Pearson(φ4, F1 − F2) < 0 holds under either sign, since whichever strip the
    # pitch loads is the one it pushes down).
    # Quasi-static run: 10 km/h (0.8 m in the window, the frame's and strips' modes are
    # > 1 Hz), no wire irregularity, μ = 0.34 against μ = 0 in the same ensemble (paired).
    # Moment balance of the panhead about E (SPEC §2.1, M_N + M_f − M_r = 0, small φ4):
    #   Δφ4 = M_f / (kr + 2 l0² k_s),  M_f = Σ μ F_i (y_si − y4) > 0,
    # k_s = kb K_j/(kb + K_j) (spring box in series with the contact): friction backwards,
    # above the pivot, pitches the front up, whatever the frame's orientation.
    # Virtual work on the frame's one degree of freedom at constant T0 (the drive has no
    # stiffness): the balance linkage's reaction +M_r on the upper arm shifts the spring-box
    # and hence the contact force by
    #   ΔF_Σ = kr Δφ4 · dφ3/dy4,
    # the lever dφ3/dy4 of the frame's kinematics (−0.427 rad/m leading, +0.427 trailing):
    # friction lowers the mean force with the knee leading and raises it with the knee trailing.
    # Tolerance 10 %: the estimate leaves out the line's compliance in series with k_s (the
    # rail deflects under each strip) and the change of the strips' lever arms with the pitch;
    # measured agreement 0.3 % (Δφ4) and 3 % (ΔF_Σ). A reversed M_f flips both signs.
    params = _params(knee_direction, wire_irregularity_rms=0.0)
    specs = [InstanceSpec(speed=10 * KMH), InstanceSpec(speed=10 * KMH)]
    model = build_model(specs, params, timeline=Timeline(t_end=3.6, window_start=3.3))
    mu = model.mu.copy()
    mu[1] = 0.0
    res = simulate(replace(model, mu=mu), "numpy", EngineConfig(dt=2e-4))
    w = res[0].t >= 3.3
    d_pitch = res[0].pitch[w].mean() - res[1].pitch[w].mean()
    d_force = res[0].strip_force[w].sum(axis=1).mean() - res[1].strip_force[w].sum(axis=1).mean()

    p, kj = params.pantograph, params.contact.stiffness
    q = model.q_static[0]
    total = res[0].strip_force[w].sum(axis=1).mean()
    lever = q[[mbm.YS1, mbm.YS2]] - q[mbm.Y4]
    moment = params.friction.baseline_mu * total / 2 * lever.sum()
    k_s = p.spring_box_stiffness * kj / (p.spring_box_stiffness + kj)
    want_pitch = moment / (p.pitch_stiffness + 2 * p.half_spacing**2 * k_s)
    h = 1e-6
    phi1 = q[mbm.PHI1]
    dq = mbm.frame_configuration(model.body, [phi1 + h])[0] - mbm.frame_configuration(model.body, [phi1 - h])[0]
    dphi3_dy4 = dq[mbm.PHI3] / dq[mbm.Y4]
    want_force = p.pitch_stiffness * want_pitch * dphi3_dy4
    print(f"measured: knee {knee_direction:+g}: Δφ4 {d_pitch:.5f} rad (estimate {want_pitch:.5f}), "
          f"ΔF_Σ {d_force:+.3f} N (estimate {want_force:+.3f}, dφ3/dy4 {dphi3_dy4:+.4f} rad/m)")
    assert np.sign(dphi3_dy4) == -knee_direction
    assert d_pitch > 0 and d_pitch == pytest.approx(want_pitch, rel=0.10)
    assert np.sign(d_force) == -knee_direction and d_force == pytest.approx(want_force, rel=0.10)
