"""The compiled forms of the ``advance`` kernel that the ``auto`` layout chooses among, and the
rule that chooses (docs/scheme.md, "Layout and backends": the cold tier).

Three tiers, each a lane width W and a Taichi compile option, with its measured cost:

* ``scalar``: W = 1, Taichi's full optimisation: ≈ 10 s of CPU to compile cold, 5.8 µs of
  CPU per instance-step (dt 0.1 ms, multibody, docs/benchmarks.md "Against the targets");
* ``cold``: W = 4 with Taichi's CFG optimisation off for that kernel only: ≈ 20 s cold
  (18.3 s of CPU on the idle machine, 19.8–26 s loaded; docs/scheme.md "Cold compile of the
  lane kernel", docs/benchmarks.md), 0.70× the W = 8 rate per CPU second;
* ``fast``: W = ``EngineConfig.lanes`` (8) with full optimisation: 184–308 s cold, 1.7 µs
  per instance-step; the warm fast kernel (≥ 100 instance-s/s at N = 256 on two cores).

Every tier gives bitwise the same results (fast math off, docs/scheme.md), so the choice is
a matter of time only: :func:`choose` takes the tier whose modelled wall time for the run —
the cold compile if it is not compiled yet, plus the lane groups' steps spread over the
threads — is least. Pure functions of plain numbers, so the rule is tested on its own
(tests/test_lanetiers.py); :func:`~pantotaichi.engines.taichi_engine.layout_tier` feeds it
what the run and the compile memory (:mod:`.lanecache`) know.
"""
from __future__ import annotations

import dataclasses
import math


@dataclasses.dataclass(frozen=True)
class Tier:
    """One compiled form of the ``advance`` kernel."""

    name: str
    """``scalar`` | ``cold`` | ``fast``."""
    lanes: int
    """Lane width W (instances per thread in lockstep)."""
    cfg_optimization: bool
    """Taichi's CFG optimisation (a ``ti.init`` option, set for this kernel's compile only:
    ``taichi_engine.compile_options``)."""
    step_cpu_s: float
    """CPU seconds per instance-step of a full lane group (a group of W costs W times this
    per step, padding lanes included) [s], dt 0.1 ms, f64, multibody, measured on the
    project's 2-core Xeon (docs/benchmarks.md; the 2026-12-17 EPYC runs the W = 8 kernel at a
    similar rate per CPU second)."""
    compile_cpu_s: float
    """CPU seconds of a cold compile of this tier (empty offline cache) [s]."""


SCALAR_STEP_CPU_S = 5.8e-6
"""Scalar kernel: CPU seconds per instance-step (docs/benchmarks.md, "Against the targets")."""
FAST_STEP_CPU_S = 1.7e-6
"""W = 8 kernel: CPU seconds per instance-step of a full group (same table)."""
COLD_RATE_VS_FAST = 0.70
"""W = 4 with the CFG optimisation off, per CPU second, relative to the W = 8 kernel
(docs/scheme.md, "Cold compile of the lane kernel": 0.70)."""
COLD_LANES = 4
RATED_DOFS = 130
"""Beam dofs of the model the step costs above were measured on (``bench._model``)."""
BEAM_SHARE = 0.5
"""Share of a step that is the beam's (banded, linear in the dofs) at :data:`RATED_DOFS`:
1.04 of 2.07 µs (docs/benchmarks.md, the roofline); the rest (contacts, pantograph) does not
depend on the line."""


def step_scale(n_dof: int) -> float:
    """A step's cost on a line of ``n_dof`` beam dofs relative to the rated one (every tier
    alike: it moves only the balance of steps against compiles)."""
    return (1.0 - BEAM_SHARE) + BEAM_SHARE * n_dof / RATED_DOFS

SCALAR = Tier("scalar", 1, True, SCALAR_STEP_CPU_S, 10.0)
COLD = Tier("cold", COLD_LANES, False, FAST_STEP_CPU_S / COLD_RATE_VS_FAST, 20.0)


def fast_tier(lanes: int = 8) -> Tier:
    """The warm fast kernel at ``lanes`` (``EngineConfig.lanes``); 230 s: the middle of the
    184–308 s of CPU measured cold for W = 8 (docs/scheme.md)."""
    return Tier("fast", int(lanes), True, FAST_STEP_CPU_S, 230.0)


def tiers(lanes: int = 8) -> tuple:
    """The tiers ``auto`` weighs, fastest warm last: scalar, cold (when narrower than
    ``lanes``), fast."""
    cold = (COLD,) if COLD.lanes < lanes else ()
    return (SCALAR, *cold, fast_tier(lanes))


def n_groups(groups: tuple, lanes: int) -> int:
    """Lane groups of width ``lanes`` for support groups of ``groups`` instances each (every
    support group padded to a multiple of W, ``layout.LaneSlots``)."""
    return sum(-(-int(g) // lanes) for g in groups)


def run_seconds(tier: Tier, groups: tuple, steps: float, threads: int, compiled: bool, credit: float = 0.0) -> float:
    """Modelled wall time [s] of ``steps`` steps of the ensemble (``groups``: instances per
    support group) in ``tier`` on ``threads`` free cores: its cold compile unless
    ``compiled`` (less ``credit`` [s], :func:`regrets`), then rounds of ``threads`` lane
    groups, each group-step costing W × ``step_cpu_s``."""
    rounds = -(-n_groups(groups, tier.lanes) // max(int(threads), 1))
    compile_s = 0.0 if compiled else max(tier.compile_cpu_s - credit, 0.0)
    return compile_s + steps * rounds * tier.lanes * tier.step_cpu_s


def choose(groups: tuple, steps: float, threads: int, compiled, *, lanes: int = 8, on_cpu: bool = True,
           credit: dict | None = None) -> Tier:
    """The tier ``auto`` runs: the one of least :func:`run_seconds` (a tie goes to the simpler
    tier), ``compiled`` the names of the tiers already compiled here (a set, or a callable
    of a tier), ``credit`` the seconds this process already lost for want of each tier
    (name → s, :func:`regrets`), counted against its cold compile; scalar on GPUs and for
    ``lanes`` = 1. ``steps`` = inf: a run of unknown length (every compile repaid)."""
    if not on_cpu or lanes <= 1:
        return SCALAR
    is_compiled = compiled if callable(compiled) else (lambda t: t.name in compiled)
    credit = credit or {}
    best, best_s = None, math.inf
    for tier in tiers(lanes):
        if math.isinf(steps):
            cost = run_seconds(tier, groups, 1.0, threads, True)
        else:
            cost = run_seconds(tier, groups, steps, threads, bool(is_compiled(tier)), credit.get(tier.name, 0.0))
        if cost < best_s:
            best, best_s = tier, cost
    return best


def regrets(groups: tuple, steps: float, threads: int, chosen: Tier, *, lanes: int = 8) -> dict:
    """Seconds each other tier, had it been compiled, would have saved on this run against
    ``chosen`` (name → s; only savings of at least :data:`BACKGROUND_MIN_SAVING_S`, so the
    0.1 s runs of a test suite never add up to a cold compile). Summed over a process's runs of one kernel's constants
    they are the ``credit`` of :func:`choose`: a cold compile is paid once the runs without
    it have lost as much as it costs (the ski-rental rule: at most twice the best cost in
    hindsight), so a sweep in chunks or a study of many launches, each too short to repay a
    compile on its own, still gets the faster kernel."""
    if math.isinf(steps) or lanes <= 1:
        return {}
    ran = run_seconds(chosen, groups, steps, threads, True)
    out = {}
    for tier in tiers(lanes):
        gain = ran - run_seconds(tier, groups, steps, threads, True)
        if tier.name != chosen.name and gain >= BACKGROUND_MIN_SAVING_S:
            out[tier.name] = gain
    return out


BACKGROUND_MIN_SAVING_S = 1.0
"""A background compile of the fast tier starts only for a run that the fast kernel, had it
been compiled, would have made at least this much shorter [s]: not for a test's 0.1 s run."""


def wants_background(groups: tuple, steps: float, threads: int, compiled, chosen: Tier, *,
                     lanes: int = 8) -> bool:
    """Whether a run in ``chosen`` should start the fast tier's compile in the background:
    the fast kernel is not compiled, and compiled it would beat ``chosen`` on this run by
    :data:`BACKGROUND_MIN_SAVING_S` (so a later run like it gets it)."""
    fast = fast_tier(lanes)
    is_compiled = compiled if callable(compiled) else (lambda t: t.name in compiled)
    if chosen.name == "fast" or is_compiled(fast) or lanes <= 1 or math.isinf(steps):
        return False
    gain = (run_seconds(chosen, groups, steps, threads, True)
            - run_seconds(fast, groups, steps, threads, True))
    return gain >= BACKGROUND_MIN_SAVING_S
