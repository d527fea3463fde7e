"""The numpy and Taichi engines are one scheme: whole IMEX steps from the same state agree
to round-off, and both apply the same divergence criterion at the same step (issue 9).

The stability limit of the Taichi engine is certified from the numpy step map
(``engines/stability.py`` linearises ``numpy_engine.imex_step``), which holds only if the
``advance`` kernel takes the same step.
"""
import numpy as np
import pytest

from pantotaichi.config import EngineConfig
from pantotaichi.engines import divergence, simulate
from pantotaichi.engines.numpy_engine import BeamSolver, imex_step
from pantotaichi.engines.taichi_engine import advance_states
from pantotaichi.model import InstanceSpec, Timeline, build_model, dynamics
from pantotaichi.model import lumped, multibody as mbm
from pantotaichi.model.state import State

V120 = 120 / 3.6
DT = 1e-4
# Round-off only: the engines order the operations differently (numpy: LU solve of the
# multiplier system, LAPACK banded solves with divisions; kernel: unrolled Cholesky,
# multiplications by 1/L_jj), which leaves ≤ 3e-14 of each array's largest entry after
# 1–100 steps (measured). Any difference in the scheme itself is O(h²|q̈|) per step in q_p
# (e.g. 5e-6 m for a wrong predictor weight) — ≥ 1e6 times this tolerance.
RTOL = 1e-12


def _model(variant, start="static", n=4):
    specs = [InstanceSpec(speed=V120 * (1.0 - 0.1 * i), scenario=("baseline", "adverse")[i % 2]) for i in range(n)]
    return build_model(specs, variant=variant, elements_per_span=2,
                       timeline=Timeline(t_end=3.5, window_start=3.1, start=start))


def _perturbed_state(model, seed=1):
    """The static equilibrium plus small random displacements and velocities (contacts closed)."""
    rng = np.random.default_rng(seed)
    qp = model.q_static + 1e-4 * rng.standard_normal(model.q_static.shape)
    vp = 0.01 * rng.standard_normal(qp.shape)
    qc = model.qc_static + 1e-4 * rng.standard_normal(model.qc_static.shape)
    vc = 0.01 * rng.standard_normal(qc.shape)
    return State(qp, vp, qc, vc)


def _numpy_steps(model, state, t, n_steps, dt=DT, force_limit=1e5):
    """n_steps of numpy_engine.imex_step; also the first step each instance fails the
    divergence test at (−1: never), as the numpy engine checks it."""
    solver = BeamSolver(model, dt)
    failed = np.full(model.n_instances, -1)
    for k in range(n_steps):
        state, c2 = imex_step(model, solver, state, t + k * dt, dt)
        bad = divergence.diverged(*state[:3], c2.F, force_limit)
        failed[(failed < 0) & bad] = k
    return state, failed


@pytest.mark.parametrize("variant,start,t", [("multibody", "static", 3.123), ("lumped", "static", 3.123),
                                             ("multibody", "raise", 0.4), ("lumped", "raise", 0.4)])
@pytest.mark.parametrize("n_steps", [1, 10])
def test_taichi_step_equals_numpy_step(variant, start, t, n_steps):
    """From the same perturbed state, n IMEX steps of the Taichi ``advance`` kernel equal n
    steps of ``numpy_engine.imex_step`` in q_p, q̇_p, q_c, q̇_c (running with friction, or in
    the uplift ramp of the raise phase)."""
    model = _model(variant, start)
    state = _perturbed_state(model)
    c = dynamics.contacts(model, state, t)
    assert np.all(c.F > 0)          # every contact closed: the contact law is exercised
    ref, _ = _numpy_steps(model, state, t, n_steps)
    new, diverged, _failed_step = advance_states(model, state, t, n_steps, EngineConfig(dt=DT))
    assert not diverged.any()
    for name, a, b in zip(("q_p", "v_p", "q_c", "v_c"), new, ref):
        np.testing.assert_allclose(a, b, rtol=RTOL, atol=RTOL * np.max(np.abs(b)), err_msg=name)
    assert not np.array_equal(new[0], state[0])     # it did step


@pytest.mark.parametrize("variant,start,t", [("multibody", "static", 3.123), ("lumped", "raise", 0.4)])
def test_lanes_step_equals_scalar_step(variant, start, t):
    """The lanes layout (W = 2, five instances: one group padded) takes the scalar layout's
    steps bitwise, so the numpy parity above holds for it too."""
    model = _model(variant, start, n=5)
    state = _perturbed_state(model)
    scalar = advance_states(model, state, t, 10, EngineConfig(dt=DT, layout="scalar")).state
    lanes, diverged, _failed_step = advance_states(model, state, t, 10, EngineConfig(dt=DT, layout="lanes", lanes=2))
    assert not diverged.any()
    for name, a, b in zip(("q_p", "v_p", "q_c", "v_c"), lanes, scalar):
        assert np.array_equal(a, b), name


@pytest.mark.parametrize("variant,start,t", [("multibody", "static", 3.123), ("lumped", "raise", 0.4)])
def test_taichi_step_equals_numpy_step_on_unequal_spans(unequal_spans, variant, start, t):
    """On a line of unequal spans (elements of 1.6–2.6 m, each contact located in its own
    element and interpolated with that element's length): 10 Taichi steps equal 10 numpy
    steps to round-off, and the lanes layout (W = 2, five instances) takes the scalar
    layout's steps bitwise."""
    specs = [InstanceSpec(speed=V120 * (1.0 - 0.1 * i), scenario=("baseline", "adverse")[i % 2]) for i in range(5)]
    model = unequal_spans(specs, variant, Timeline(t_end=3.5, window_start=3.1, start=start), elements_per_span=4)
    assert not model.line.uniform and np.ptp(model.line.element_lengths) > 0.5
    qp, vp, qc, vc = _perturbed_state(model)
    # the strips pressed 2 mm into the wire where they stand at t (the static state is s0's)
    delta = dynamics.contacts(model, State(qp, vp, qc, vc), t).delta
    qp[:, model.pantograph.contact_index] += np.maximum(-delta, 0.0) + 2e-3
    state = State(qp, vp, qc, vc)
    c = dynamics.contacts(model, state, t)
    assert np.all(c.F > 0)
    assert len(np.unique(c.e)) > 1 or t < model.timeline.t_run     # running: contacts on several elements
    ref, _ = _numpy_steps(model, state, t, 10)
    new, diverged, _failed_step = advance_states(model, state, t, 10, EngineConfig(dt=DT, layout="scalar"))
    assert not diverged.any()
    for name, a, b in zip(("q_p", "v_p", "q_c", "v_c"), new, ref):
        np.testing.assert_allclose(a, b, rtol=RTOL, atol=RTOL * np.max(np.abs(b)), err_msg=name)
    lanes = advance_states(model, state, t, 10, EngineConfig(dt=DT, layout="lanes", lanes=2)).state
    for name, a, b in zip(("q_p", "v_p", "q_c", "v_c"), lanes, new):
        assert np.array_equal(a, b), name


def test_divergence_bounds():
    """The criterion's bounds, each on its own, and NaN; a physical state passes."""
    model = _model("multibody", n=1)
    qp, vp, qc = model.q_static, np.zeros_like(model.q_static), model.qc_static
    force = np.full((1, 2), 60.0)
    assert not divergence.diverged(qp, vp, qc, force, 1e5)[0]
    cases = [(qp + np.eye(14)[mbm.X1] * 101, vp, qc, force), (qp, vp + np.eye(14)[mbm.PHI4] * 1001, qc, force),
             (qp, vp, qc + np.eye(qc.shape[1])[4] * 1.01, force), (qp, vp, qc, force + 1e5),
             (qp * np.nan, vp, qc, force)]
    for args in cases:
        assert divergence.diverged(*args, 1e5)[0]
    # slopes are not bounded by the displacement bound
    assert not divergence.diverged(qp, vp, qc + np.eye(qc.shape[1])[5] * 1.01, force, 1e5)[0]


def _beyond(model, bound):
    """The perturbed state with instance 1 put beyond one bound of the criterion."""
    qp, vp, qc, vc = (a.copy() for a in _perturbed_state(model))
    head = mbm.X1 if model.variant == "multibody" else lumped.LOWER_FRAME
    if bound == "coordinate":
        qp[1, head] += 1.5 * divergence.MAX_PANTOGRAPH_COORDINATE
    elif bound == "velocity":
        vp[1, head] += 1.5 * divergence.MAX_PANTOGRAPH_VELOCITY
    elif bound == "wire":
        qc[1, 2] += 1.5 * divergence.MAX_WIRE_DISPLACEMENT    # node 1, far from the contacts
    else:                                                     # contact force: 0.1 m into the wire
        qp[1, model.pantograph.contact_coords[0]] += 0.1
    return State(qp, vp, qc, vc)


@pytest.mark.parametrize("variant", ["multibody", "lumped"])
@pytest.mark.parametrize("bound", ["coordinate", "velocity", "wire", "force"])
@pytest.mark.parametrize("layout", ["scalar", "lanes"])
def test_divergence_flagged_at_the_same_step(variant, bound, layout):
    """An instance put beyond each bound fails the test at the first step in both engines;
    the others pass (force bound 1000 N: static ~60 N per strip, 0.1 m into the wire ~8 kN);
    in the lanes layout (W = 2) the failing instance shares its lane group with a live one."""
    model = _model(variant)
    state, t = _beyond(model, bound), 3.123
    _, failed = _numpy_steps(model, state, t, 3, force_limit=1e3)
    _, diverged, failed_step = advance_states(model, state, t, 3, EngineConfig(dt=DT, divergence_force=1e3,
                                                                              layout=layout, lanes=2))
    assert list(failed) == [-1, 0, -1, -1]
    assert list(diverged) == [False, True, False, False]
    assert failed_step[1] == 0                # the first step's result failed the test


def test_unstable_dt_diverges_at_the_same_step():
    """An instance run at an unstable dt (spring-box damping cb = 1e4 N s/m: c/m_s ≈ 5300 1/s
    puts h λ ≈ −5 outside Heun's real interval [−2, 0] at dt = 1 ms; the dt check off): both
    engines flag it at the same time, and only it."""
    specs = [InstanceSpec(speed=V120), InstanceSpec(speed=V120, cb=1e4), InstanceSpec(speed=V120, scenario="adverse")]
    model = build_model(specs, elements_per_span=2, timeline=Timeline(t_end=3.2, window_start=3.1))
    cfg = EngineConfig(dt=1e-3, check_stability=False)
    res = {engine: simulate(model, engine, cfg) for engine in ("numpy", "taichi")}
    for engine, rs in res.items():
        assert [r.status for r in rs] == ["ok", "diverged", "ok"], engine
    assert res["numpy"][1].meta["divergence"] == res["taichi"][1].meta["divergence"]
