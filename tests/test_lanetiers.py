"""The ``auto`` layout's rule (engines/lanetiers.py): pure functions of the run's size, the
thread count and which tiers are compiled; the numbers come from the measured rates and
compile times the module cites (docs/scheme.md, "Layout and backends")."""
import math

import pytest

from pantotaichi.engines import lanetiers as lt

ALL = {"scalar", "cold", "fast"}
SWEEP_STEPS = 5e4                     # a 5 s run at dt 0.1 ms


def test_tiers_are_the_measured_ones():
    """Scalar W = 1, cold W = 4 with the CFG pass off, fast W = 8 fully optimised; the cold
    tier's rate is 0.70 of the fast one's, its compile ≈ 20 s against ≈ 230 s."""
    scalar, cold, fast = lt.tiers(8)
    assert (scalar.lanes, cold.lanes, fast.lanes) == (1, 4, 8)
    assert scalar.cfg_optimization and not cold.cfg_optimization and fast.cfg_optimization
    assert fast.step_cpu_s / cold.step_cpu_s == pytest.approx(0.70)
    assert cold.compile_cpu_s <= 20.0 < fast.compile_cpu_s
    assert [t.name for t in lt.tiers(4)] == ["scalar", "fast"]      # lanes = 4: no narrower cold tier


def test_compiled_fast_lanes_from_five_instances_on_two_threads():
    """Warm cache, scalar and fast compiled: one lane group of 8 on one core beats three
    rounds of scalar instances on two from N = 5 (measured crossover N ≈ 5, docs/scheme.md)."""
    warm = {"scalar", "fast"}
    picks = {n: lt.choose((n,), SWEEP_STEPS, 2, warm).name for n in range(1, 17)}
    assert all(picks[n] == "scalar" for n in range(1, 5))
    assert all(picks[n] == "fast" for n in range(5, 17))
    # one thread: no idle core to lose, lanes from N = 3 (8 × 1.7 µs < 3 × 5.8 µs)
    assert lt.choose((2,), SWEEP_STEPS, 1, warm).name == "scalar"
    assert lt.choose((3,), SWEEP_STEPS, 1, warm).name == "fast"


def test_fresh_cache_takes_the_cold_tier_when_the_run_repays_it():
    """Nothing compiled: a short run stays scalar (its 10 s compile is the cheapest), a
    256-instance sweep of 5 s runs takes the cold tier (20 s compile + 15.5 s of steps against
    10 s + 37 s scalar), and only a very long run pays the fast tier's 230 s cold."""
    assert lt.choose((1,), SWEEP_STEPS, 2, set()).name == "scalar"
    assert lt.choose((16,), 6250, 2, set()).name == "scalar"
    assert lt.choose((256,), SWEEP_STEPS, 2, set()).name == "cold"
    scalar, cold, _ = lt.tiers(8)
    assert lt.run_seconds(scalar, (256,), SWEEP_STEPS, 2, False) == pytest.approx(10 + 5e4 * 128 * 5.8e-6)
    assert lt.run_seconds(cold, (256,), SWEEP_STEPS, 2, False) == pytest.approx(20 + 5e4 * 32 * 4 * 1.7e-6 / 0.7)
    assert lt.choose((4096,), 1e6, 2, set()).name == "fast"
    # the scalar kernel compiled, the cold tier not: it must repay its whole 20 s
    assert lt.choose((256,), SWEEP_STEPS / 2, 2, {"scalar"}).name == "scalar"      # 18.6 s against 27.8 s
    assert lt.choose((256,), SWEEP_STEPS, 2, {"scalar"}).name == "cold"            # 37.1 s against 35.5 s
    # once compiled, the cold tier serves short runs too, until the fast one is compiled
    assert lt.choose((64,), 100, 2, {"scalar", "cold"}).name == "cold"
    assert lt.choose((64,), 100, 2, ALL).name == "fast"


def test_padding_by_support_group_counts():
    """Two support groups of 9 are four groups of 8 lanes (two half-empty): the model counts
    the padded groups, so the scalar layout wins where one group of 18 would not."""
    assert lt.n_groups((9, 9), 8) == 4 and lt.n_groups((18,), 8) == 3
    assert lt.n_groups((1,) * 6, 8) == 6
    assert lt.choose((1,) * 6, SWEEP_STEPS, 2, ALL).name == "scalar"     # six supports, one instance each
    assert lt.choose((6,), SWEEP_STEPS, 2, ALL).name == "cold"           # 2 × W = 4 on two cores


def test_gpu_and_unknown_length():
    """GPUs and lanes = 1 always scalar; a run of unknown length (steps = inf) takes the
    fastest kernel per step whatever is compiled."""
    assert lt.choose((10**5,), SWEEP_STEPS, 1, ALL, on_cpu=False).name == "scalar"
    assert lt.choose((256,), SWEEP_STEPS, 2, ALL, lanes=1).name == "scalar"
    assert lt.choose((256,), math.inf, 2, set()).name == "fast"
    assert lt.choose((1,), math.inf, 2, set()).name == "scalar"


def test_background_compile_only_where_the_fast_kernel_would_pay():
    """The fast tier is compiled in the background when the run did not take it only for want
    of a compile and the compiled fast kernel would have saved ≥ 1 s on it."""
    cold = lt.COLD
    assert lt.wants_background((256,), SWEEP_STEPS, 2, {"scalar"}, cold)
    assert not lt.wants_background((256,), SWEEP_STEPS, 2, ALL, cold)            # compiled already
    assert not lt.wants_background((256,), SWEEP_STEPS, 2, set(), lt.fast_tier())  # ran it
    assert not lt.wants_background((1,), SWEEP_STEPS, 2, set(), lt.SCALAR)       # would not win
    assert not lt.wants_background((16,), 100, 2, set(), lt.SCALAR)              # a test's 0.1 s run
    assert not lt.wants_background((256,), math.inf, 2, set(), cold)
    assert lt.wants_background((16,), SWEEP_STEPS, 2, set(), lt.SCALAR)


def _session(runs, compiled=()):
    """The tiers a process picks for ``runs`` ((groups, steps) each), carrying the credit of
    :func:`lanetiers.regrets` and compiling what it picks, as ``taichi_engine.layout_tier`` does."""
    compiled, credit, picks = set(compiled), {}, []
    for groups, steps in runs:
        tier = lt.choose(groups, steps, 2, compiled, credit=credit)
        for name, lost in lt.regrets(groups, steps, 2, tier).items():
            credit[name] = credit.get(name, 0.0) + lost
        compiled.add(tier.name)
        picks.append(tier.name)
    return picks, credit


def test_chunked_sweep_pays_the_cold_compile_once_its_chunks_lost_as_much():
    """A 1024-instance sweep in four chunks of 256 (2 s at 0.1 ms: 2·10⁴ steps): no chunk
    alone repays the cold tier (24.8 s scalar against 26.2 s modelled), but after two scalar
    chunks have lost 2 × 8.6 s the third compiles it (ski rental: pay once the rent paid
    equals the price)."""
    picks, credit = _session([((256,), 2e4)] * 4)
    assert picks == ["scalar", "scalar", "cold", "cold"]
    assert credit["cold"] == pytest.approx(2 * (2e4 * 128 * 5.8e-6 - 2e4 * 32 * 4 * 1.7e-6 / 0.7))
    assert credit["fast"] < lt.fast_tier().compile_cpu_s


def test_many_short_runs_never_add_up_to_a_compile():
    """A test suite's runs (16 instances, 10⁴ steps: 0.46 s scalar) lose < 1 s each for want
    of the lanes: they add no credit, so a thousand of them stay scalar."""
    picks, credit = _session([((16,), 1e4)] * 1000)
    assert set(picks) == {"scalar"} and credit == {}


def test_step_cost_scales_with_the_beam():
    """Half of a step is the beam's at the rated 130 dofs (the roofline): a 562-dof line
    costs 2.16 steps of the rated line, a 66-dof one 0.75."""
    assert lt.step_scale(130) == pytest.approx(1.0)
    assert lt.step_scale(562) == pytest.approx(0.5 + 0.5 * 562 / 130)
    assert lt.step_scale(66) == pytest.approx(0.75, abs=0.01)
