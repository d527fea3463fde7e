"""The lanes layout of the Taichi kernels (issue 11 item 2): W instances per thread in
lockstep give the scalar layout's results bitwise, whatever the lane, the neighbours or the
ensemble; a diverging lane is isolated; padding; the auto rule.

Taichi compiles with fast math off (``taichi_engine.FAST_MATH``): every lane then runs the
scalar operations in the scalar order, so every comparison here is bitwise. The machinery is
tested at W = 2 (a cold compile of ~20 s; W = 8 takes ~2–2.5 min): the same code at every W,
only the number of lanes differs. One test runs the production width W = 8 once.
"""
import os
import time

import numpy as np
import pytest

from pantotaichi.config import EngineConfig
from pantotaichi.engines import simulate
from pantotaichi.engines import lanetiers, taichi_engine as te
from pantotaichi.engines.taichi_kernels.layout import LaneSlots
from pantotaichi.model import InstanceSpec, Timeline, build_model

V120 = 120 / 3.6
SHORT = Timeline(t_end=3.5, window_start=3.1)
W = 2
CHANNELS = ("strip_force", "pitch", "strip_height", "contact_position", "friction", "deflection")


def _lanes(w=W, **kw):
    return EngineConfig(dt=2e-4, layout="lanes", lanes=w, **kw)


def _scalar(**kw):
    return EngineConfig(dt=2e-4, layout="scalar", **kw)


def _same(a, b) -> bool:
    return a.status == b.status and all(np.array_equal(getattr(a, k), getattr(b, k)) for k in CHANNELS)


def _mixed(n, variant="multibody"):
    """Mixed speeds and designs; baseline and adverse alternate: two support-factor groups."""
    specs = [InstanceSpec(speed=V120 * (0.8 + 0.05 * (i % 5)), scenario=("adverse", "baseline")[i % 2],
                          kb=3000.0 + 150 * i, friction_seed=2026 + i) for i in range(n)]
    return build_model(specs, variant=variant, elements_per_span=2, timeline=SHORT)


def test_slots_sort_and_pad_by_support_group():
    """Each support group padded to a multiple of W with its last instance; every instance
    returns the results of its first slot; lane arrays round-trip."""
    slots = LaneSlots(np.array([1, 0, 1, 1, 0]), 2)
    assert slots.slots.tolist() == [1, 4, 0, 2, 3, 3]
    assert slots.group.tolist() == [0, 1, 1]
    assert slots.first.tolist() == [2, 0, 3, 4, 1]
    a = np.arange(15.0).reshape(5, 3)
    lanes = slots.to_lanes(a)
    assert lanes.shape == (3, 3, 2) and lanes[1, :, 0].tolist() == a[0].tolist()
    assert np.array_equal(slots.from_lanes(lanes), a)
    one = LaneSlots(np.array([0, 0, 0]), 1)
    assert one.slots.tolist() == [0, 1, 2] and one.group.tolist() == [0, 0, 0]


@pytest.mark.parametrize("variant", ["multibody", "lumped"])
def test_lanes_equal_scalar_bitwise(variant):
    """N = 2W + 1 in two support groups (both padded): every output of every instance equal."""
    model = _mixed(2 * W + 1, variant)
    scalar, lanes = simulate(model, "taichi", _scalar()), simulate(model, "taichi", _lanes())
    assert lanes[0].meta["layout"] == "lanes" and lanes[0].meta["n_slots"] == 6
    assert scalar[0].meta["layout"] == "scalar"
    for a, b in zip(scalar, lanes):
        assert a.status == "ok" and _same(a, b)


def test_instance_independent_of_lane_neighbours_and_ensemble():
    """Instance 2 in its ensemble (lane 1 of its group, beside instance 0), moved to lane 0
    beside instance 4 by another order, alone (lane 0, padded with a copy of itself), and in
    another ensemble: bitwise equal."""
    model, k = _mixed(5), 2
    ens = simulate(model, "taichi", _lanes())
    order = [2, 4, 0, 1, 3]                        # adverse group: 2, 4 | 0, 0
    group = np.unique(model.support_factor, return_inverse=True)[1]
    assert LaneSlots(group, W).first[k] % W == 1 and LaneSlots(group, W, order).first[k] % W == 0
    moved = te.simulate_taichi(model, _lanes(), order=order)[k]
    alone = simulate(model.subset([k]), "taichi", _lanes())[0]
    other = simulate(model.subset([3, k, 1]), "taichi", _lanes())[1]
    for r in (moved, alone, other):
        assert _same(ens[k], r)


def test_diverging_lane_is_isolated():
    """An instance made to diverge (cb = 1e4 N s/m at dt = 1 ms: outside Heun's stability
    interval, see test_taichi_engine) shares a lane group with a live one: it is flagged at
    the step the scalar layout flags it; its neighbours equal a run without it, bitwise."""
    specs = [InstanceSpec(speed=V120), InstanceSpec(speed=V120, cb=1e4), InstanceSpec(speed=V120 * 0.9),
             InstanceSpec(speed=V120, scenario="adverse")]
    model = build_model(specs, elements_per_span=2, timeline=SHORT)
    cfg = dict(dt=1e-3, check_stability=False)
    lanes = simulate(model, "taichi", EngineConfig(layout="lanes", lanes=W, **cfg))
    scalar = simulate(model, "taichi", EngineConfig(layout="scalar", **cfg))
    assert [r.status for r in lanes] == ["ok", "diverged", "ok", "ok"]
    assert lanes[1].meta["divergence"] == scalar[1].meta["divergence"]
    clean = simulate(model.subset([0, 2, 3]), "taichi", EngineConfig(layout="lanes", lanes=W, **cfg))
    for a, b in zip((lanes[0], lanes[2], lanes[3]), clean):
        assert _same(a, b)


def test_production_width_equals_scalar_bitwise():
    """W = 8 (the default: LLVM packs the lanes into AVX registers) on N = W + 3 in two
    support groups: bitwise the scalar layout's results."""
    model = _mixed(8 + 3)
    scalar, lanes = simulate(model, "taichi", _scalar()), simulate(model, "taichi", _lanes(8))
    assert lanes[0].meta["lanes"] == 8
    for a, b in zip(scalar, lanes):
        assert _same(a, b)


def test_auto_rule_and_override(monkeypatch):
    """auto (every tier compiled): the lanes on the CPU from N = 5 on two threads (one lane
    group beats three rounds of scalar instances), scalar below that and on GPUs; a cold
    compile is paid only by a run long enough (tests/test_lanetiers.py has the rule itself);
    the environment overrides auto only; bad settings are refused."""
    assert te.auto_lanes(8, 16, "x64", 2) == 8 and te.auto_lanes(8, 2, "x64", 2) == 1
    assert te.auto_lanes(8, 10**5, "cuda", 1) == 1
    # nothing compiled: the sweep-sized run takes the cold tier, a short one stays scalar
    assert te.auto_lanes(8, 256, "x64", 2, work=256 * 5e4, compiled=set()) == 4
    assert te.auto_lanes(8, 16, "x64", 2, work=1e5, compiled=set()) == 1
    assert te.auto_lanes(8, 16, "x64", 2, work=1.0, compiled={"fast"}) == 8
    monkeypatch.setenv(te.LAYOUT_ENV, "auto")
    cpu = te.init_backend("cpu", "f64")
    n_full = 8 * te.cpu_threads()
    assert cpu.threads == te.cpu_threads() and cpu.arch == "x64" and cpu.block_dim == 1
    assert te.layout_lanes(EngineConfig(), n_full, cpu) == 8
    assert te.layout_lanes(EngineConfig(), 1, cpu) == 1
    assert te.layout_lanes(EngineConfig(layout="scalar"), n_full, cpu) == 1
    assert te.layout_lanes(EngineConfig(layout="lanes", lanes=4), 1, cpu) == 4
    monkeypatch.setenv(te.LAYOUT_ENV, "scalar")
    assert te.layout_lanes(EngineConfig(), n_full, cpu) == 1
    monkeypatch.setenv(te.LAYOUT_ENV, "cold")
    assert te.layout_tier(EngineConfig(), 1, cpu) == lanetiers.COLD
    assert te.layout_lanes(EngineConfig(layout="lanes"), 1, cpu) == 8
    monkeypatch.setenv(te.LAYOUT_ENV, "simd")
    with pytest.raises(ValueError, match="PANTOTAICHI_LAYOUT"):
        te.layout_lanes(EngineConfig(), 1, cpu)
    for bad in (dict(layout="vector"), dict(lanes=0), dict(lanes=2.5), dict(lanes=17)):
        with pytest.raises(ValueError):
            EngineConfig(**bad).validate()


def test_auto_remembers_compiled_lane_kernels(monkeypatch, tmp_path):
    """auto uses the lanes on a short run once the lane kernel of its constants is compiled
    (this process, or a marker in the offline cache's folder), and not before."""
    from pantotaichi.engines import lanecache
    import taichi as ti
    monkeypatch.setenv(te.LAYOUT_ENV, "auto")
    cpu = te.init_backend("cpu", "f64")
    cfg = ti.lang.impl.current_cfg()
    monkeypatch.setattr(cfg, "offline_cache_file_path", str(tmp_path), raising=False)
    if ti.lang.impl.current_cfg().offline_cache_file_path != str(tmp_path):
        pytest.skip("this Taichi does not let the offline cache path be set at run time")
    consts = {"test-constants": 1.0, "pid": os.getpid()}
    n_full, work = 8 * te.cpu_threads(), 1e5
    assert te.layout_lanes(EngineConfig(), n_full, cpu, work, consts) == 1
    key = lanecache.kernel_key(consts, 8, cpu)
    lanecache.mark_compiled(key)
    assert te.layout_lanes(EngineConfig(), n_full, cpu, work, consts) == 8
    assert (tmp_path / "pantotaichi-lanes" / key).exists()
    lanecache._COMPILED.discard(key)                 # this process, marker newer than its Taichi: not trusted
    assert not lanecache.is_compiled(key)
    monkeypatch.setattr(lanecache, "_INIT_TIME", [time.time() + 1.0])   # a later process: the marker alone
    assert lanecache.is_compiled(key)
    (tmp_path / "pantotaichi-lanes" / key).unlink()  # the cache cleared: forgotten
    assert not lanecache.is_compiled(key)
    assert lanecache.kernel_key(consts, 8, cpu) != lanecache.kernel_key(consts, 2, cpu)
    assert lanecache.kernel_key(consts, 4, cpu) != lanecache.kernel_key(consts, 4, cpu, cfg_optimization=False)
