"""Taichi engine: parity with the numpy RHS, agreement with the reference path, convergence
order, independence of instances, isolation of a diverging instance, start modes (issue 3)."""
import numpy as np
import pytest

from pantotaichi.model import dynamics
from pantotaichi.config import EngineConfig, ReferenceConfig
from pantotaichi.engines import simulate
from pantotaichi.engines.stability import UnstableTimeStep
from pantotaichi.engines.taichi_engine import evaluate_states, init_backend
from pantotaichi.engines.taichi_kernels.layout import OutputRow, design_matrix
from pantotaichi.model import InstanceSpec, Timeline, build_model
from pantotaichi.model.pantographs import PANTOGRAPHS
from pantotaichi.model.state import State

V120 = 120 / 3.6
SHORT = Timeline(t_end=3.5, window_start=3.1)


@pytest.fixture(scope="module")
def pair():
    """Baseline and adverse at 120 km/h on a coarse mesh (2 elements per span)."""
    return build_model([InstanceSpec(speed=V120), InstanceSpec(speed=V120, scenario="adverse")],
                       elements_per_span=2, timeline=SHORT)


@pytest.mark.parametrize("variant", ["multibody", "lumped"])
def test_parity_with_numpy_rhs(variant):
    """Engine force/acceleration evaluation = reference RHS at random states (round-off level)."""
    model = build_model([InstanceSpec(speed=V120, scenario=s) for s in ("baseline", "adverse")] * 3,
                        variant=variant, timeline=SHORT)
    rng = np.random.default_rng(1)
    qp = model.q_static + 1e-3 * rng.standard_normal(model.q_static.shape)
    vp = 0.05 * rng.standard_normal(qp.shape)
    qc = model.qc_static + 1e-3 * rng.standard_normal(model.qc_static.shape)
    vc = 0.05 * rng.standard_normal(qc.shape)
    t = model.timeline.t_run + 0.123       # running: moving contacts and friction on
    state = State(qp, vp, qc, vc)
    c = dynamics.contacts(model, state, t)
    acc = dynamics.pantograph_accelerations(model, state, c, t)
    load = dynamics.beam_contact_load(model, c)
    acc_t, f_t, load_t = evaluate_states(model, t, state, EngineConfig(layout="scalar"))
    assert np.all(c.F > 0)          # every contact closed: the contact law is exercised
    # round-off: a few ulps of the largest terms (forces ~1e2 N, accelerations ~1e3 m/s²)
    np.testing.assert_allclose(f_t, c.F, rtol=1e-11, atol=1e-9)
    np.testing.assert_allclose(load_t, load, rtol=1e-11, atol=1e-9)
    np.testing.assert_allclose(acc_t, acc, rtol=1e-9, atol=1e-7 * np.max(np.abs(acc)))


def test_parity_with_numpy_rhs_on_unequal_spans(unequal_spans):
    """The same parity on a line of unequal spans, at contact positions spread over elements
    of every length (the element search and each element's own length, SPEC §2.3), the
    convective term on (damped contact law, c_j > 0 makes ẏ_c enter the force)."""
    from dataclasses import replace
    specs = [InstanceSpec(speed=V120 * f, scenario=s) for f in (1.0, 0.7, 0.4) for s in ("baseline", "adverse")]
    model = unequal_spans(specs, timeline=SHORT, elements_per_span=4)
    model = replace(model, params=replace(model.params, contact=replace(model.params.contact, damping=50.0)))
    rng = np.random.default_rng(2)
    lengths = set()
    for t in model.timeline.t_run + np.array([0.123, 0.31, 0.45]):
        qp = model.q_static + 1e-3 * rng.standard_normal(model.q_static.shape)
        vp = 0.05 * rng.standard_normal(qp.shape)
        qc = model.qc_static + 1e-3 * rng.standard_normal(model.qc_static.shape)
        vc = 0.05 * rng.standard_normal(qc.shape)
        # the strips pressed 2 mm into the wire where they stand now (the static state is s0's)
        delta = dynamics.contacts(model, State(qp, vp, qc, vc), t).delta
        qp[:, model.pantograph.contact_index] += np.maximum(-delta, 0.0) + 2e-3
        state = State(qp, vp, qc, vc)
        c = dynamics.contacts(model, state, t)
        assert np.all(c.F > 0)
        lengths |= set(model.line.element_lengths[c.e].ravel().tolist())
        acc_t, f_t, load_t = evaluate_states(model, t, state, EngineConfig(layout="scalar"))
        np.testing.assert_allclose(f_t, c.F, rtol=1e-11, atol=1e-9)
        np.testing.assert_allclose(load_t, dynamics.beam_contact_load(model, c), rtol=1e-11, atol=1e-9)
        acc = dynamics.pantograph_accelerations(model, state, c, t)
        np.testing.assert_allclose(acc_t, acc, rtol=1e-9, atol=1e-7 * np.max(np.abs(acc)))
    assert len(np.unique(np.round(list(lengths), 9))) >= 3     # contacts on spans of three lengths


def test_agreement_with_reference_on_unequal_spans(unequal_spans):
    """0.4 s of running at 120 km/h on unequal spans: the Taichi engine against the scipy
    reference path as on the uniform line (indices within 1 %, min within 1 N)."""
    model = unequal_spans([InstanceSpec(speed=V120), InstanceSpec(speed=V120, scenario="adverse")], timeline=SHORT)
    ref = simulate(model, "reference", ReferenceConfig())
    eng = simulate(model, "taichi", EngineConfig(dt=1e-4, layout="scalar"))
    for r, e in zip(ref, eng):
        assert r.status == e.status == "ok"
        for k in ("eta_phi", "eta_sigma", "eta_U", "mean", "max"):
            assert e.indices[k] == pytest.approx(r.indices[k], rel=0.01), k
        assert abs(e.indices["min"] - r.indices["min"]) < 1.0


def test_kernel_layouts():
    """Design columns are the speed, then the model's design fields in order, and the design
    matrix holds each field's values in its column; an output row holds every channel's
    columns exactly once."""
    for variant, panto in PANTOGRAPHS.items():
        cols = panto.design_type.columns()
        assert [getattr(cols, name) for name in cols.names] == list(range(cols.width))
        m = build_model([InstanceSpec(speed=V120)], variant=variant, elements_per_span=1, timeline=SHORT)
        assert cols.names[1:] == m.design.field_names()
        des = design_matrix(m)
        assert des.shape == (1, cols.width) and des[0, cols.speed] == m.speed[0]
        for name in cols.names[1:]:
            assert des[0, getattr(cols, name)] == getattr(m.design, name)[0], name
    for k in (1, 2):
        row = OutputRow(k)
        used = [np.arange(row.width)[row.columns(ch)].tolist() for ch in ("strip_force", "pitch", "strip_height",
                                                                          "contact_position", "friction")]
        assert sorted(np.hstack(used).tolist()) == list(range(row.width))


def test_agreement_with_reference(pair):
    """0.4 s of running at 120 km/h: indices within 1 %, min within 1 N (baseline, adverse)."""
    ref = simulate(pair, "reference", ReferenceConfig())
    eng = simulate(pair, "taichi", EngineConfig(dt=1e-4))
    for r, e in zip(ref, eng):
        assert r.status == e.status == "ok"
        for k in ("eta_phi", "eta_sigma", "eta_U", "mean", "max"):
            assert e.indices[k] == pytest.approx(r.indices[k], rel=0.01), k
        assert abs(e.indices["min"] - r.indices["min"]) < 1.0


def test_convergence_order(pair):
    """Error against a fine-dt run falls as dt^2 (declared order 2): fitted log-log slope."""
    one = pair.subset([0])
    fine = simulate(one, "taichi", EngineConfig(dt=1e-3 / 64))[0]
    dts = np.array([5e-4, 2.5e-4, 1.25e-4])
    errs = []
    for dt in dts:
        r = simulate(one, "taichi", EngineConfig(dt=dt))[0]
        errs.append(np.max(np.abs(r.strip_force - fine.strip_force)))
    slope = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    assert 1.7 < slope < 2.5, (errs, slope)


def test_instance_independence(pair):
    """Instance k of an ensemble equals that instance run alone, bitwise on the CPU."""
    specs = [InstanceSpec(speed=V120 * f, scenario=s, kb=kb) for f, s, kb in
             [(1.0, "adverse", 3000.0), (0.8, "baseline", 3500.0), (0.9, "adverse", 4200.0)]]
    model = build_model(specs, elements_per_span=2, timeline=SHORT)
    ens = simulate(model, "taichi", EngineConfig(dt=2e-4))
    alone = simulate(model.subset([2]), "taichi", EngineConfig(dt=2e-4))[0]
    assert np.array_equal(ens[2].strip_force, alone.strip_force)
    assert np.array_equal(ens[2].pitch, alone.pitch)
    assert np.array_equal(ens[2].deflection, alone.deflection)


def test_diverging_instance_is_isolated(pair):
    """An instance made to diverge (spring-box damping cb = 1e4 N s/m, its largest valid value:
    c/m_s ≈ 5300 1/s on a 1.9 kg strip puts h λ ≈ −5 outside Heun's real stability interval
    [−2, 0] at dt = 1 ms) is flagged and stopped; the others give the same results as without it."""
    specs = [InstanceSpec(speed=V120), InstanceSpec(speed=V120, cb=1e4), InstanceSpec(speed=V120, scenario="adverse")]
    model = build_model(specs, elements_per_span=2, timeline=SHORT)
    with pytest.raises(UnstableTimeStep, match="above the stability limit"):   # simulate refuses it ...
        simulate(model, "taichi", EngineConfig(dt=1e-3))
    # ... unless told not to check: then the run-time divergence flag isolates the instance
    res = simulate(model, "taichi", EngineConfig(dt=1e-3, check_stability=False))
    assert [r.status for r in res] == ["ok", "diverged", "ok"]
    assert "diverged at t" in res[1].meta["divergence"]
    assert np.isnan(res[1].indices["eta_sigma"])
    clean = simulate(model.subset([0, 2]), "taichi", EngineConfig(dt=1e-3))
    for a, b in zip((res[0], res[2]), clean):
        assert np.array_equal(a.strip_force, b.strip_force)


def test_static_start_matches_raise():
    """Static-equilibrium start vs simulating the 0–3 s raise: indices within 0.5 %."""
    specs = [InstanceSpec(speed=V120), InstanceSpec(speed=V120, scenario="adverse")]
    out = {}
    for start in ("static", "raise"):
        m = build_model(specs, elements_per_span=2, timeline=Timeline(t_end=3.6, window_start=3.2, start=start))
        out[start] = simulate(m, "taichi", EngineConfig(dt=1e-4))
    for a, b in zip(out["static"], out["raise"]):
        for k in ("eta_phi", "eta_sigma", "eta_U", "mean", "max", "min", "std"):
            assert a.indices[k] == pytest.approx(b.indices[k], rel=0.005), k


def test_f32_runs_close_to_f64(pair):
    """f32 precision runs; its indices stay within 2 % of f64 (measured cost in docs/scheme.md)."""
    one = pair.subset([1])
    a = simulate(one, "taichi", EngineConfig(dt=1e-4, precision="f32"))[0]
    init_backend("cpu", "f64")
    b = simulate(one, "taichi", EngineConfig(dt=1e-4))[0]
    for k in ("eta_phi", "eta_sigma", "eta_U", "mean"):
        assert a.indices[k] == pytest.approx(b.indices[k], rel=0.02), k


def test_gpu_backend_falls_back_and_reports(pair):
    """`backend="gpu"` runs on a device when one is usable, else falls back to the CPU;
    either way the backend in use is reported and the result matches the CPU's."""
    one = pair.subset([0])
    gpu = simulate(one, "taichi", EngineConfig(dt=2e-4, backend="gpu"))[0]
    cpu = simulate(one, "taichi", EngineConfig(dt=2e-4, backend="cpu"))[0]
    assert gpu.status == "ok" and gpu.meta["backend"] in ("x64", "arm64", "cuda", "vulkan")
    assert cpu.meta["backend"] in ("x64", "arm64")
    assert gpu.indices["eta_sigma"] == pytest.approx(cpu.indices["eta_sigma"], rel=1e-9)
