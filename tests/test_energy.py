"""Energy balance of the coupled pantograph–line system with damping and friction off
(SPEC §2.1–2.3)."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from pantotaichi.model import dynamics, multibody as mbm
from pantotaichi.config import ReferenceConfig
from pantotaichi.model import InstanceSpec, Timeline, build_model
from pantotaichi.model.state import State
from pantotaichi.params import Parameters
from pantotaichi.verification import (balance_linkage_power, initial_state, mechanical_energy,
                                      reference_states, split_states)


def conservative_model(drive_stiffness: float = 0.0):
    """Every damping and friction term off: cb, cφ, c_T, c_j, Rayleigh, μ (SPEC §2)."""
    p = Parameters()
    p = replace(p, line=replace(p.line, rayleigh_alpha=0.0, rayleigh_beta=0.0),
                pantograph=replace(p.pantograph, pitch_damping=0.0, drive_damping=0.0,
                                   drive_stiffness=drive_stiffness),
                friction=replace(p.friction, baseline_mu=0.0),
                contact=replace(p.contact, damping=0.0))
    return build_model([InstanceSpec(cb=0.0)], params=p, timeline=Timeline(start="static"))


def perturbed_start(model) -> np.ndarray:
    """Static equilibrium plus a velocity that respects the joints (Φ_q q̇ = 0).

    The frame moves along its one closed-loop mode (E rises at 2 cm/s), the panhead
    pitches at 0.2 rad/s, the strips move at +5 / −3 cm/s and the line has a smooth
    first-span-mode velocity field (y and slope rates consistent, so no element-scale
    modes are excited). Kinetic energy ≈ 0.09 J.
    """
    y = initial_state(model)
    a, nd = model.n_coords, model.line.n_dof
    phi1, h = model.q_static[0, mbm.PHI1], 1e-6
    dq = (mbm.frame_configuration(model.body, [phi1 + h])
          - mbm.frame_configuration(model.body, [phi1 - h]))[0] / (2 * h)
    v = np.zeros(a)
    v[:12] = 0.02 / dq[10] * dq
    v[mbm.PHI4], v[mbm.YS1], v[mbm.YS2] = 0.2, 0.05, -0.03
    span = model.line.params.span
    x = np.arange(nd // 2) * model.line.element_length
    vc = np.zeros(nd)
    vc[0::2] = 0.02 * np.sin(np.pi * x / span)
    vc[1::2] = 0.02 * np.pi / span * np.cos(np.pi * x / span)
    y[a:2 * a], y[2 * a + nd:] = v, vc
    return y


@pytest.mark.parametrize("drive_stiffness", [0.0, 300.0])
def test_energy_balance_without_dissipation(drive_stiffness):
    # Reference: E(t) − E(0) = W_nc(t) = ∫ M_r φ̇3 dt, E from mechanical_energy (kinetic,
    # gravity, spring boxes, ½kr(φ4−φ40)², ½K_j max(δ,0)², ½(q_c−q_c0)ᵀK_c(q_c−q_c0),
    # −T0 φ1, ½k_T(φ1−φ1_ref)²); before t_r the contacts stand still, so no convective
    # work and f = 0. Tolerance: E changes with a state error δy through ∂E/∂y, which
    # along the motion is the unbalanced forces (m·a ≈ 1.9 kg · 200 1/s · 0.05 m/s ≈ 20 N
    # on a strip; the large weights and T0 balance out near equilibrium) and the momenta
    # (≈ 0.1 N s). solve_ivp keeps the states to a few rtol·|y| ≈ 5e-7 (rtol 1e-7,
    # |y| ≈ 1.5 m), so |ΔE| ≲ 20 N · 5e-7 m = 1e-5 J: the bound, 1e-4 of the kinetic
    # energy put in. W_nc itself is ≈ 4e-4 J, so leaving it out fails.
    model = conservative_model(drive_stiffness)
    y0 = perturbed_start(model)
    t = np.linspace(0.0, 0.3, 151)
    _, ys, work = reference_states(model, (0.0, 0.3), y0=y0, t_eval=t, config=ReferenceConfig(),
                                   with_work=True)
    energy = mechanical_energy(model, split_states(model, ys), 0.0)
    balance = energy["total"] - energy["total"][0] - work
    print(f"measured: k_T = {drive_stiffness}, max|E − E0 − W_nc| = {np.max(np.abs(balance)):.1e} J, "
          f"KE0 = {energy['kinetic'][0]:.3f} J, max|W_nc| = {np.max(np.abs(work)):.1e} J")
    assert energy["kinetic"][0] > 0.05
    assert np.max(np.abs(balance)) < 1e-5
    assert np.max(np.abs(work)) > 10 * 1e-5            # the W_nc term is needed
    if drive_stiffness:
        assert np.max(energy["drive"]) > 1e-6            # the drive spring is exercised


def test_generalised_force_is_minus_the_energy_gradient():
    # SPEC §2.1 signs, cross-checked: with the velocities 0 every force in Q_p except the
    # +M_r reaction on φ3 derives from the potential of mechanical_energy, Q = −∂V/∂q_p.
    # Central differences with h = 1e-6: error O(h² V''') ≈ 1e-8 relative; tolerance 1e-5
    # of the largest force (the frame weights, ~300 N).
    model = conservative_model(drive_stiffness=300.0)
    rng = np.random.default_rng(3)
    q = model.q_static + 1e-3 * rng.standard_normal(model.q_static.shape)
    z = np.zeros_like(q)
    qc, vc = model.qc_static, np.zeros_like(model.qc_static)
    c = dynamics.contacts(model, State(q, z, qc, vc), 0.0)
    Q = mbm.generalised_force(model.body, model.design, q, z, c.F, c.fric, model.uplift(0.0))
    Q[0, mbm.PHI3] -= balance_linkage_power(model, q, np.eye(14)[[mbm.PHI3]])[0]   # drop +M_r
    h = 1e-6
    grad = np.empty(14)
    for j in range(14):
        qp_, qm_ = q.copy(), q.copy()
        qp_[0, j] += h
        qm_[0, j] -= h
        ep = mechanical_energy(model, State(qp_, z, qc, vc), 0.0)
        em = mechanical_energy(model, State(qm_, z, qc, vc), 0.0)
        grad[j] = ((ep["total"] - ep["kinetic"]) - (em["total"] - em["kinetic"]))[0] / (2 * h)
    print(f"measured: max|Q + ∇V| = {np.max(np.abs(Q[0] + grad)):.1e} (max|Q| = {np.max(np.abs(Q)):.0f})")
    assert np.allclose(Q[0], -grad, rtol=0, atol=1e-5 * np.max(np.abs(Q)))
