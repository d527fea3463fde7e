"""A short run of the scipy reference path (SPEC §2.4): 0.2 s running at 120 km/h."""
from __future__ import annotations

import numpy as np
import pytest

from pantotaichi.config import ReferenceConfig
from pantotaichi.model import InstanceSpec, Timeline, build_model
from pantotaichi.engines.reference import simulate_reference


@pytest.fixture(scope="module")
def run():
    model = build_model([InstanceSpec(speed=120 / 3.6)], timeline=Timeline(t_end=3.2, window_start=3.1))
    return model, simulate_reference(model, ReferenceConfig())[0]


def test_reference_run_outputs(run):
    # Protocol (SPEC §2.4): start at rest in the static state at t_r = 3 s, outputs at
    # 1000 Hz, contact positions s_i = s0 ∓ l0 + v (t − t_r) exactly (SPEC §2.3).
    model, res = run
    assert res.status == "ok"
    assert np.allclose(res.t, 3.0 + np.arange(201) / 1000.0, rtol=0, atol=1e-12)
    s_exact = model.s0 + model.offsets[0] + model.speed[0] * (res.t - 3.0)[:, None]
    assert np.allclose(res.contact_position, s_exact, rtol=0, atol=1e-12)
    # first sample is the static equilibrium: ΣF = 110 N (Newton tolerance 1e-9 N)
    assert res.total_force[0] == pytest.approx(110.0, abs=1e-8)
    assert np.allclose(res.deflection[0], model.qc_static[0, 0::2], rtol=0, atol=1e-12)
    assert np.allclose(res.friction, model.params.friction.baseline_mu, rtol=1e-14)
    assert res.meta["rtol"] == 1e-7 and res.meta["atol"] == 1e-9 and res.meta["max_step"] == 2e-4


def test_reference_run_force_balance(run):
    # Over 0.2 s of running the mean total force stays near the static uplift: the frame
    # is soft (its T0 is constant) and the line stiff, so the mean can only move by the
    # friction moment's redistribution and the line's stiffness variation along the span,
    # a few % (paper Table 2: mean 110.69 N for 110 N static). Bound ±10 %.
    model, res = run
    ind = res.indices
    assert abs(ind["mean"] - 110.0) < 11.0
    # the indices are the window's statistics of the returned histories (SPEC §4; window
    # [3.1, 3.2] s at 1000 Hz: 101 samples), recomputed here from their definitions
    w = res.t >= 3.1 - 5e-4
    total, strips, pitch = res.total_force[w], res.strip_force[w], res.pitch[w]
    assert w.sum() == 101
    got = [ind[k] for k in ("min", "mean", "max", "eta_sigma", "eta_phi", "eta_U", "pearson_pitch_diff")]
    diff = strips[:, 0] - strips[:, 1]
    want = [total.min(), total.mean(), total.max(), np.std(total), np.degrees(np.max(np.abs(pitch))),
            100 * np.sqrt(np.mean(diff**2)) / np.mean(total), np.corrcoef(pitch, diff)[0, 1]]
    assert got == pytest.approx(want, rel=1e-12)
    assert ind["min"] > 0                # the panhead never leaves the wire at 120 km/h, baseline
    # the wire moves: the contact force varies along the line (not a frozen run)
    assert ind["std"] > 1.0


def test_reference_jacobian_matches_finite_differences():
    # The reference Jacobian (exact beam block, exact contact coupling, forward-difference
    # pantograph block with h = 1e-7 (1 + |y|)) against central differences of the RHS at a
    # running state with random velocities. Forward differences err by O(h·|f''|/|f'|) ≈
    # 1e-7–1e-6 relative; the central ones by O(h²). Tolerance 1e-5 of each block's
    # largest entry. A wrong Jacobian does not change results, but it costs Newton
    # iterations and step rejections, i.e. the wall time item 5 of issue 2 asks for.
    from pantotaichi.engines.reference import _System
    from pantotaichi.verification import initial_state

    model = build_model([InstanceSpec()], timeline=Timeline(t_end=3.2, window_start=3.1))
    system = _System(model)
    rng = np.random.default_rng(0)
    y = initial_state(model)
    a, b = model.n_coords, model.line.n_dof
    y[a:2 * a] = 0.01 * rng.standard_normal(a)
    y[2 * a + b:] = 1e-3 * rng.standard_normal(b)
    t = 3.05
    jac = system.jac(t, y)
    fd = np.empty_like(jac)
    for j in range(len(y)):
        h = 1e-6 * (1 + abs(y[j]))
        yp, ym = y.copy(), y.copy()
        yp[j] += h
        ym[j] -= h
        fd[:, j] = (system.rhs(t, yp) - system.rhs(t, ym)) / (2 * h)
    cuts = [slice(0, a), slice(a, 2 * a), slice(2 * a, 2 * a + b), slice(2 * a + b, len(y))]
    worst = 0.0
    for r in cuts:
        for c in cuts:
            scale = np.max(np.abs(fd[r, c]))
            err = np.max(np.abs(jac[r, c] - fd[r, c]))
            assert err <= 1e-5 * scale + 1e-12
            worst = max(worst, err / scale if scale else 0.0)
    print(f"measured: reference Jacobian vs central differences, worst block relative error {worst:.1e}")
