"""The kernel-array bundle is declared once (``taichi_kernels/arrays.py``) and the compile key
is a function of (constants, lane width, arch) only (``taichi_engine``), in a bounded cache.

No kernel is compiled here but in :func:`test_one_kernel_serves_every_line_of_a_kind` (two scalar kernels:
building the kernel objects and the argpacks costs no LLVM work).
"""
from dataclasses import replace

import numpy as np
import pytest

from pantotaichi.config import EngineConfig
from pantotaichi.engines import simulate, taichi_engine as te
from pantotaichi.engines.taichi_kernels import arrays
from pantotaichi.model import InstanceSpec, Timeline, build_model
from pantotaichi.params import Parameters


@pytest.fixture(scope="module")
def model():
    specs = [InstanceSpec(speed=30.0), InstanceSpec(speed=25.0, support_factor=0.9), InstanceSpec(speed=20.0)]
    return build_model(specs, elements_per_span=2, timeline=Timeline(t_end=3.4, window_start=3.2))


def test_bundle_is_the_declaration(model):
    """Each kernel's argpack has exactly the declared arrays, in declaration order; the
    allocation fills every one of them, lanes for the LANES kind, i32 for INT."""
    cpu = te.init_backend("cpu", "f64")
    consts = te._constants(model, EngineConfig())
    kern = te._kernels(consts, 2, cpu)
    slots = te._slots(model, 2)
    state = (model.q_start, np.zeros_like(model.q_start), model.qc_start, np.zeros_like(model.qc_start))
    names = [a.name for a in arrays.KERNEL_ARRAYS]
    assert len(names) == len(set(names))
    for kernel, pack_type in (("advance", kern.advance_arrays), ("evaluate", kern.evaluate_arrays)):
        declared = [a.name for a in arrays.arrays_of(kernel)]
        assert list(pack_type.members) == declared
        nd = arrays.allocate(kernel, arrays.ArraySources(model, state, slots, 1e-4, 3, 2), kern.real)
        assert list(nd) == declared
        pack = pack_type(**nd)
        for a in arrays.arrays_of(kernel):
            assert pack[a.name] is nd[a.name]
            assert len(nd[a.name].shape) == a.ndim
    adv = arrays.allocate("advance", arrays.ArraySources(model, state, slots, 1e-4, 3, 2), kern.real)
    assert adv["qp"].shape == (slots.n_groups, model.n_coords) and adv["qp"].n == 2     # lanes of W = 2
    assert adv["out"].shape == (len(slots.slots), 3, kern.n_channels)
    assert adv["snap"].shape[1] == 2
    assert np.array_equal(adv["alive"].to_numpy(), np.ones(len(slots.slots)))
    assert adv["group"].to_numpy().dtype == np.int32


def test_allocation_refuses_a_wrong_shape(model, monkeypatch):
    """A fill whose shape does not match the declared ndim is refused, not reshaped."""
    cpu = te.init_backend("cpu", "f64")
    kern = te._kernels(te._constants(model, EngineConfig()), 1, cpu)
    bad = [a if a.name != "run" else arrays.KernelArray("run", arrays.REAL, 1, a.kernels, lambda s: np.zeros((2, 2)),
                                                         a.doc) for a in arrays.KERNEL_ARRAYS]
    monkeypatch.setattr(arrays, "KERNEL_ARRAYS", tuple(bad))
    state = (model.q_start, np.zeros_like(model.q_start), model.qc_start, np.zeros_like(model.qc_start))
    with pytest.raises(ValueError, match="'run'"):
        arrays.allocate("advance", arrays.ArraySources(model, state, te._slots(model, 1), 1e-4), kern.real)


def test_launch_is_named():
    """The launch argpack has the fields of ``arrays.Launch``; flags go in as 0 | 1; the
    record-nothing launch says so (no step count stands in for it)."""
    cpu = te.init_backend("cpu", "f64")
    kern = te._kernels({"precision": "f64", "n_coords": 3, "n_contacts": 1, "contact_damped": False,
                        "variant": "lumped", "divergence_force": 1e5}, 1, cpu)
    quiet = arrays.Launch(n_steps=10, step0=0, t_start=0.0, dt=1e-4, stride=1)
    assert quiet.values()["record"] == 0 and quiet.values()["snapshot"] == 0
    assert list(kern.launch.members) == list(quiet.values())
    loud = arrays.Launch(n_steps=10, step0=0, t_start=0.0, dt=1e-4, stride=1, record=True, rec_every=5)
    assert loud.values()["record"] == 1 and loud.values()["rec_every"] == 5
    with pytest.raises(TypeError):
        arrays.Launch(10, 0, 0.0, 1e-4, 1)      # keyword-only: no positional launch


def test_compile_key_is_constants_lanes_arch(model):
    """Another Backend record on the same arch gets the same kernels (the key has no call-order
    state); another lane width or constant set gets others; the cache is bounded."""
    cpu = te.init_backend("cpu", "f64")
    consts = te._constants(model, EngineConfig())
    same_arch = te.Backend("auto", "f64", cpu.arch, cpu.threads + 1)
    assert te._kernels(consts, 1, cpu) is te._kernels(consts, 1, same_arch)
    assert te._kernels(consts, 1, cpu) is not te._kernels(consts, 2, cpu)
    assert te._kernels(consts, 1, cpu) is not te._kernels({**consts, "contact_damped": True}, 1, cpu)
    assert te._compiled.cache_info().maxsize == te.KERNEL_CACHE_SIZE
    assert cpu.block_dim == 1 and te.block_dim_of("cuda") == 64
    assert te._stride(cpu, 1) == te.CPU_SPREAD and te._stride(te.Backend("gpu", "f64", "cuda", 1), 1) == 1


def test_one_kernel_serves_every_line_of_a_kind(unequal_spans):
    """Lines of another span, length, number of elements per span, supports and joints, wire
    height and Rayleigh factors, another contact stiffness and sample spacing (issue 16, item 2)
    have one compile key per kind of mesh: one for the uniform lines, one for the lines of
    unequal spans (a uniform-mesh kernel has no element search: issue 15's cold-compile
    criterion, docs/benchmarks.md "Issue 15 … (wave 4)"). Running them one after the other
    compiles once per kind: the kernel-set cache misses twice and Taichi instantiates each
    ``advance`` kernel once (a Taichi-side recompilation would add an instance)."""
    p = Parameters()
    other = replace(p, line=replace(p.line, span=6.5, wire_height=1.5, rayleigh_alpha=0.02, rayleigh_beta=2e-4,
                                    joint_spacing=7.0),
                    contact=replace(p.contact, stiffness=9e4), friction=replace(p.friction, sample_spacing=0.2))
    specs = [InstanceSpec(speed=30.0), InstanceSpec(speed=20.0)]
    timeline = Timeline(t_end=3.3, window_start=3.1)
    uniform = [build_model(specs, elements_per_span=2, timeline=timeline),
               build_model(specs, other, elements_per_span=3, timeline=Timeline(t_end=3.6, window_start=3.1))]
    unequal = [unequal_spans(specs, timeline=timeline, elements_per_span=3),
               unequal_spans(specs, timeline=timeline, elements_per_span=2, seed=11)]
    models = uniform + unequal
    assert len({m.line.n_dof for m in models}) == 4 and len({m.line.n_supports for m in models}) > 1
    cfg = EngineConfig(dt=2e-4, layout="scalar")
    key = lambda m: te._frozen(sorted(te._constants(m, cfg).items()))       # noqa: E731
    assert len({key(m) for m in uniform}) == 1 and len({key(m) for m in unequal}) == 1
    assert key(uniform[0]) != key(unequal[0])
    cpu = te.init_backend("cpu", "f64")
    te._compiled.cache_clear()
    for m in models:
        res = simulate(m, "taichi", cfg)
        assert all(r.status == "ok" for r in res)
        print(f"measured: n_dof {m.line.n_dof}, compile_s {res[0].meta['compile_s']:.3f}")
    assert te._compiled.cache_info().misses == 2 and te._compiled.cache_info().hits >= 2
    for m in (uniform[0], unequal[0]):
        kern = te._kernels(te._constants(m, cfg), 1, cpu)
        assert len(kern.advance._primal.compiled_kernels) == 1


def test_a_windowed_run_has_one_kernel_for_all_its_windows():
    """A sliding window cut at supports off the sample grid is a mesh of unequal elements
    (``model/window.carve``) even on a uniform line, so a windowed run takes the general
    kernel for every window: one compile key for the whole line's and the windows' models."""
    from pantotaichi.model.window import carve
    p = Parameters()
    off_grid = replace(p, line=replace(p.line, span=8.1))
    m = build_model([InstanceSpec()], off_grid, elements_per_span=1, timeline=Timeline(t_end=3.4, window_start=3.2))
    on, off = carve(m, 0, 4)[0], carve(m, 1, 5)[0]
    assert m.line.uniform and not off.line.uniform
    whole, windowed = EngineConfig(dt=2e-4), EngineConfig(dt=2e-4, window=True)
    assert te._constants(m, whole)["uniform_mesh"] and not te._constants(off, whole)["uniform_mesh"]
    keys = {te._frozen(sorted(te._constants(x, windowed).items())) for x in (m, on, off)}
    assert len(keys) == 1
