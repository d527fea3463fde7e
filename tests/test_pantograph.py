"""Verification of the multibody pantograph: equilibrium, friction-moment sign, constraints
(SPEC §2.1, §2.4, §6)."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from pantotaichi.model import beam, dynamics, multibody as mbm
from pantotaichi.config import EngineConfig, ReferenceConfig
from pantotaichi.engines import simulate
from pantotaichi.model import InstanceSpec, Timeline, build_model
from pantotaichi.model.state import State
from pantotaichi.params import G, PantographParams
from pantotaichi.verification import (constraint_violation, initial_state, reference_states,
                                      split_states)

# Newton in multibody_pantograph.py stops at max|residual| < 1e-9 (N, N m; Φ scaled by 1e4).
# Dividing by the smallest diagonal entry of M_p (J4 = 0.15 kg m²) bounds the
# accelerations left at the solution: 1e-9/0.15 ≈ 7e-9; Baumgarte adds β²|Φ| ≈ 4e-11.
NEWTON_TOL = 1e-9
ACC_TOL = 1e-7


def _at_rest(model, q, qc, t):
    state = State.at_rest(q, qc)
    c = dynamics.contacts(model, state, t)
    acc = dynamics.pantograph_accelerations(model, state, c, t)
    # beam: K_c (q_c − q_c0) must carry the contact load N^T F (SPEC §2.2)
    f = float(model.support_factor[0])
    load = dynamics.beam_contact_load(model, c)
    beam_res = beam.band_matvec(model.line.stiffness_band(f), qc - model.qc0) - load
    return acc, c.F, beam_res


@pytest.mark.parametrize("variant", ["multibody", "lumped"])
def test_static_equilibrium_at_rest(variant):
    # Reference: at rest and before t_r (no sliding, no friction) the static state must
    # satisfy M q̈ = Q − Φ_qᵀλ = 0 and K_c (q_c − q_c0) = Σ NᵀF, with ΣF = static_uplift
    # (110 N, SPEC §6). Tolerances: Newton's stopping test (above); the lumped
    # equilibrium is a closed-form linear solve (round-off, 1e-9 N).
    model = build_model([InstanceSpec()], variant=variant)
    acc, force, beam_res = _at_rest(model, model.q_static, model.qc_static, t=1.0)
    print(f"measured: {variant} at rest, max|q̈| = {np.max(np.abs(acc)):.1e}, "
          f"|ΣF − 110| = {abs(force.sum() - 110):.1e} N, beam residual {np.max(np.abs(beam_res)):.1e} N")
    assert np.max(np.abs(acc)) < ACC_TOL
    assert np.max(np.abs(beam_res)) < 1e-9 * 110.0
    assert np.all(force > 0)
    if variant == "multibody":
        assert force.sum() == pytest.approx(110.0, abs=10 * NEWTON_TOL)
    else:
        # the lumped chain's springs give the 110 N uplift at the mean working height over the
        # line (issue 12); at the start point its force follows the chain's series stiffness
        # 1/Σ(1/k_i): F = 110 N − (y1 − y1_design)/Σ(1/k_i), y1_design = h_mean + 110 N / K_j
        from pantotaichi.model.equilibrium import mean_working_height
        p = model.params
        stretch = model.speed * (model.timeline.t_end - model.timeline.t_run)
        h = mean_working_height(model.line, model.support_factor, model.qc0, np.array([110.0]), model.s0, stretch)
        flex = sum(1.0 / k for k in p.lumped.stiffnesses)
        expected = 110.0 - (model.q_static[0, 0] - (h[0] + 110.0 / p.contact.stiffness)) / flex
        assert force.sum() == pytest.approx(expected, abs=1e-9 * 110.0)


def test_touch_equilibrium_and_raise_ramp():
    # Raise protocol (SPEC §2.4, docs/model.md): the run starts from the equilibrium at
    # the touch force (20 N) under T0_touch; the uplift ramps by a smoothstep to T0 over
    # raise_time, after which the static state is again at rest.
    tl = Timeline(start="raise", raise_time=1.0)
    model = build_model([InstanceSpec()], timeline=tl)
    acc, force, _ = _at_rest(model, model.q_start, model.qc_start, t=0.0)
    assert np.max(np.abs(acc)) < ACC_TOL
    assert force.sum() == pytest.approx(tl.touch_force, abs=10 * NEWTON_TOL)
    acc, force, _ = _at_rest(model, model.q_static, model.qc_static, t=1.5)
    assert np.max(np.abs(acc)) < ACC_TOL and force.sum() == pytest.approx(110.0, abs=1e-8)
    assert [tl.uplift_ramp(t) for t in (0.0, 0.5, 1.0, 2.0)] == pytest.approx([0.0, 0.5, 1.0, 1.0])
    assert model.uplift(0.0)[0] == pytest.approx(model.design.T0_touch[0])
    assert model.design.T0_touch[0] < model.design.T0[0]   # less uplift, less moment


def test_lk_rule_keeps_the_static_spring_box_force():
    # SPEC §5: when lk changes, the static state is re-established so the spring-box
    # force keeps its static value. Strip equilibrium F_Ni = F_i + m_s g with ΣF = 110 N
    # gives Σ F_Ni = 110 + 2 m_s g for any lk (Newton tolerance).
    p = PantographParams()
    for lk in (0.7 * p.spring_box_length, 1.3 * p.spring_box_length):
        model = build_model([InstanceSpec(lk=lk)])
        q = model.q_static
        _, _, fn = mbm.spring_boxes(model.body, model.design, q, np.zeros_like(q))
        assert fn.sum() == pytest.approx(110.0 + 2 * p.strip_mass * G, abs=1e-7)


# ------------------------------------------------------------------ friction moment

def test_friction_moment_enters_q_phi4_with_the_spec_sign():
    # SPEC §2.1: M_f = f1 (y_s1 − y4) + f2 (y_s2 − y4) is added to Q_φ4 and nowhere else;
    # the strips sit above the pivot, so friction f > 0 (backwards) gives M_f > 0, which
    # lifts the front strip. Exact arithmetic: round-off.
    model = build_model([InstanceSpec()])
    q = model.q_static
    v = np.zeros_like(q)
    force = np.array([[50.0, 60.0]])
    f = np.array([[0.3 * 50.0, 0.5 * 60.0]])
    args = (model.body, model.design, q, v, force)
    q0 = mbm.generalised_force(*args, np.zeros_like(f), model.design.T0)
    q1 = mbm.generalised_force(*args, f, model.design.T0)
    lever = q[0, mbm.YS1:mbm.YS2 + 1] - q[0, mbm.Y4]
    assert np.all(lever > 0)
    dq = q1 - q0
    assert dq[0, mbm.PHI4] == pytest.approx(np.sum(f[0] * lever), rel=1e-12)
    assert dq[0, mbm.PHI4] > 0
    dq[0, mbm.PHI4] = 0.0
    assert np.all(dq == 0.0)


def test_spring_box_moment_sign():
    # SPEC §2.1: M_N = l0 cos φ4 (F_N1 − F_N2): a stiffer push on the rear box (F_N1 >
    # F_N2, both downward on the frame) turns the panhead front-up (φ4 > 0 is
    # counter-clockwise with x forward). Rear strip pushed down 1 mm: ΔF_N1 = −kb·1e-3.
    model = build_model([InstanceSpec()])
    q = model.q_static.copy()
    v = np.zeros_like(q)
    zero = np.zeros((1, 2))
    base = mbm.generalised_force(model.body, model.design, q, v, zero, zero, model.design.T0)
    q[0, mbm.YS1] -= 1e-3                                   # compress the rear box more
    pushed = mbm.generalised_force(model.body, model.design, q, v, zero, zero, model.design.T0)
    kb, l0 = model.design.kb[0], model.design.l0[0]
    expected = l0 * np.cos(q[0, mbm.PHI4]) * kb * 1e-3
    assert pushed[0, mbm.PHI4] - base[0, mbm.PHI4] == pytest.approx(expected, rel=1e-9)


def test_friction_loads_the_front_strip_and_pitches_front_up():
    # SPEC §2.1 "Check of the signs": with μ > 0 the running panhead pitches φ4 > 0 and
    # the front strip carries more (F2 > F1). Same model twice (numpy engine, dt 2e-4 s,
    # 0.3 s of running at 120 km/h), the second with μ = 0: the friction effect is the
    # difference of the window means. Quasi-static size: M_f ≈ μ ΣF (lk + b_s) ≈ 6.7 N m
    # against the pitch stiffness kr + 2 l0² (kb ∥ K_j) ≈ 650 N m/rad → Δφ4 ≈ 0.010 rad,
    # Δ(F2 − F1) ≈ 2 l0 Δφ4 (kb ∥ K_j) ≈ 10 N. The window means must match these within
    # ±25 %: the estimate leaves out the wire's differential compliance over 2 l0 = 0.3 m
    # (small against kb ∥ K_j, the line being stiff over that base) and the dynamic
    # fluctuation of the 0.2 s window mean (≈ η_σ/√(n_cycles) of a few N against ~10 N).
    model = build_model([InstanceSpec(), InstanceSpec()], timeline=Timeline(t_end=3.3, window_start=3.1))
    mu = model.mu.copy()
    mu[1] = 0.0
    model = replace(model, mu=mu)
    res = simulate(model, "numpy", EngineConfig(dt=2e-4))
    w = res[0].t >= 3.1
    pitch = [r.pitch[w].mean() for r in res]
    diff = [(r.strip_force[w, 1] - r.strip_force[w, 0]).mean() for r in res]
    assert res[0].pitch[w].mean() > 0 and diff[0] > 0         # the SPEC's sign check, baseline μ
    p = model.params.pantograph
    kj = model.params.contact.stiffness
    k_series = p.spring_box_stiffness * kj / (p.spring_box_stiffness + kj)
    total = res[0].strip_force[w].sum(axis=1).mean()
    moment = model.params.friction.baseline_mu * total * (p.spring_box_length + p.strip_thickness)
    d_pitch = moment / (p.pitch_stiffness + 2 * p.half_spacing**2 * k_series)
    d_diff = 2 * p.half_spacing * d_pitch * k_series
    print(f"measured: mean φ4 {pitch[0]:.4f} rad (μ = 0: {pitch[1]:.4f}), estimate Δφ4 {d_pitch:.4f}; "
          f"mean F2 − F1 {diff[0]:.2f} N (μ = 0: {diff[1]:.2f}), estimate {d_diff:.2f} N")
    assert pitch[0] - pitch[1] == pytest.approx(d_pitch, rel=0.25)
    assert diff[0] - diff[1] == pytest.approx(d_diff, rel=0.25)


# ------------------------------------------------------------------ constraints

def test_baumgarte_restores_a_violated_joint_as_critically_damped():
    # With multipliers from Φ_q q̈ = γ0 − 2αΦ̇ − β²Φ the joint error obeys exactly
    # Φ̈ + 2αΦ̇ + β²Φ = 0; α = β = 20 1/s (critical) and Φ̇(0) = 0 give
    # Φ(t) = Φ(0) (1 + βt) e^{−βt}. Start 0.1 mm off the manifold (x3 shifted) at rest,
    # before t_r. Tolerance: the solver's atol 1e-9 m + rtol 1e-7·|Φ| per step, a few
    # hundred steps ⇒ 1e-3 of Φ(0) = 1e-7 m is a safe bound.
    model = build_model([InstanceSpec()])
    y0 = initial_state(model)
    y0[6] += 1e-4
    t = np.linspace(0.0, 0.15, 16)
    _, ys = reference_states(model, (0.0, 0.15), y0=y0, t_eval=t)
    qp = split_states(model, ys).q_p
    phi, _, _ = mbm.constraint_terms(model.body, qp, np.zeros_like(qp))
    beta = model.params.pantograph.baumgarte_beta
    expected = phi[:1] * ((1 + beta * t) * np.exp(-beta * t))[:, None]
    print(f"measured: Baumgarte decay, max|Φ − Φ0(1+βt)e^(−βt)| = {np.max(np.abs(phi - expected)):.1e} m")
    assert np.max(np.abs(phi - expected)) < 1e-3 * 1e-4
    assert np.max(np.abs(phi[-1])) < 0.25 * 1e-4      # decayed: (1 + 3) e^{−3} = 0.199


def test_constraint_drift_while_running():
    # Reference-path run of 0.2 s at 120 km/h (baseline). Bound: the solver's absolute
    # position tolerance atol = 1e-9 m. Φ is a difference of joint positions that is 0 on
    # the exact solution, and with the exact γ = γ0 − 2αΦ̇ − β²Φ it obeys a stable linear
    # ODE driven only by the integration error, which Baumgarte relaxes within 1/α =
    # 0.05 s; so the joints must close to the solver's resolution. A wrong or missing γ0
    # (the quadratic-velocity term) drives max|Φ| to ≈ 2e-7 m here (mutation checked for
    # docs/verification.md), far above the bound.
    model = build_model([InstanceSpec()], timeline=Timeline(t_end=3.2, window_start=3.1))
    t = np.linspace(3.0, 3.2, 201)
    cfg = ReferenceConfig()
    _, ys = reference_states(model, (3.0, 3.2), t_eval=t, config=cfg)
    qp, vp = split_states(model, ys)[:2]
    drift = constraint_violation(model, qp)
    _, jac, _ = mbm.constraint_terms(model.body, qp, vp)
    phidot = np.max(np.abs(np.einsum("nij,nj->ni", jac, vp[:, :12])))
    print(f"measured: constraint drift over 0.2 s running, max|Φ| = {np.max(drift):.1e} m, "
          f"max|Φ_q q̇| = {phidot:.1e} m/s")
    assert np.max(drift) < cfg.atol
    # velocities on the manifold too, to the velocity tolerance atol (same argument)
    assert phidot < cfg.atol
