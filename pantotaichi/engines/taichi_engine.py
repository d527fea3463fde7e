"""Taichi ensemble engine: the IMEX scheme of docs/scheme.md, a lane group of W instances
per thread (W = 1: one instance per thread, the scalar layout).

Consumes the same :class:`~pantotaichi.model.Model` arrays as the other engines and
returns the same :class:`~pantotaichi.result.Result` objects. Backends: CPU by default;
``gpu``/``cuda``/``vulkan``/``auto`` try the device and fall back to the CPU, and the
backend actually used is reported in ``Result.meta["backend"]``. The layout
(``EngineConfig.layout``: auto | scalar | lanes) changes the speed, never a result: with
fast math off every lane runs the scalar operations in the scalar order (bitwise equal).
"""
from __future__ import annotations

import contextlib
import dataclasses
import functools
import math
import os
import sys
import time
from typing import NamedTuple

import numpy as np

from ..model import dynamics
from ..model.state import State
from ..config import BACKEND_ARCHS, LAYOUTS, PRECISIONS, EngineConfig
from .common import CHANNELS, ChunkEmitter, build_results, step_plan
from . import lanecache, lanetiers
from .lanetiers import Tier
from .divergence import reason
from .taichi_kernels.arrays import ArraySources, Launch, allocate, support_groups
from .taichi_kernels.layout import LaneSlots, OutputRow

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")
os.environ.setdefault("ENABLE_TAICHI_HEADER_PRINT", "False")

FAST_MATH = False
"""Taichi's ``fast_math`` (LLVM may reassociate and contract) is off: then a lane group runs
each lane's operations exactly as the scalar layout does, so results are bitwise the same
in either layout, in any lane and any ensemble (docs/scheme.md). Measured cost: 1–2 % for
the scalar layout, ≈ 5 % for 8 lanes."""
LAYOUT_ENV = "PANTOTAICHI_LAYOUT"
"""Environment variable that overrides ``EngineConfig.layout == "auto"`` (scalar | lanes | auto,
or ``cold``: the cold tier, W = 4 with the CFG optimisation off, :mod:`.lanetiers`)."""
ENV_LAYOUTS = (*LAYOUTS, "cold")
CPU_ARCHS = ("x64", "arm64")
KERNEL_CACHE_SIZE = 8
"""Compiled kernel sets kept per process (:func:`_compiled`), the least recently used dropped
first: a run needs one, a study or calibration a few (variants × lane widths)."""


@dataclasses.dataclass(frozen=True)
class Backend:
    """The Taichi runtime that kernels compile for, from :func:`init_backend`: the requested
    ``name`` (a key of :data:`~pantotaichi.config.BACKEND_ARCHS`), ``precision`` (f64 | f32), the ``arch`` in use (x64,
    arm64, cuda, vulkan, metal) and the CPU ``threads`` of its parallel loops."""

    name: str
    precision: str
    arch: str
    threads: int

    @property
    def on_cpu(self) -> bool:
        return self.arch in CPU_ARCHS

    @property
    def block_dim(self) -> int:
        return block_dim_of(self.arch)


def block_dim_of(arch: str) -> int:
    """Threads per block of the ``advance`` loop on ``arch``: 1 lane group per task on a CPU
    (every core busy), 64 on a GPU."""
    return 1 if arch in CPU_ARCHS else 64


_RUNTIME: Backend | None = None
"""The :class:`Backend` Taichi is initialised with in this process (None before the first
:func:`init_backend`). Taichi holds one runtime per process; this mirrors it, so that
``init_backend`` re-initialises only for another (backend, precision). It enters no compile
key and no result."""


def init_backend(backend: str = "cpu", precision: str = "f64") -> Backend:
    """Initialise Taichi once per (backend, precision) (``ti.init`` resets the runtime, so a
    change of either drops every compiled kernel: :func:`_compiled` is cleared); returns the
    :class:`Backend` in use."""
    global _RUNTIME
    import taichi as ti
    if precision not in PRECISIONS:
        raise ValueError(f"precision must be 'f64' or 'f32', got {precision!r}")
    if backend not in BACKEND_ARCHS:
        raise ValueError(f"unknown backend {backend!r}; choose from {sorted(BACKEND_ARCHS)}")
    if _RUNTIME is not None and (_RUNTIME.name, _RUNTIME.precision) == (backend, precision):
        return _RUNTIME
    fp = ti.f64 if precision == "f64" else ti.f32
    with contextlib.redirect_stdout(sys.stderr):      # ti.init prints "Starting on arch=..."
        ti.init(arch=[getattr(ti, a) for a in BACKEND_ARCHS[backend]], default_fp=fp, enable_fallback=True,
                offline_cache=True, log_level=ti.WARN, fast_math=FAST_MATH)
    _compiled.cache_clear()
    lanecache.note_init()
    _RUNTIME = None
    cfg = ti.lang.impl.current_cfg()
    arch = cfg.arch.name
    if precision == "f64" and arch == "metal":
        raise ValueError("the metal backend has no f64: use --precision f32")
    _RUNTIME = Backend(backend, precision, arch, int(cfg.cpu_max_num_threads))
    return _RUNTIME


def _constants(model, config) -> dict:
    """Compile-time constants of the kernels (shared by the ensemble): what shapes the code
    (precision, pantograph variant and its coordinate and contact counts, whether the contact
    law is damped, the pantograph's joint geometry, whether the mesh is uniform) and the
    divergence bound. The line (its mesh, wire height, Rayleigh factors, sample spacing) and
    the contact stiffness and damping are runtime values (``layout.Run``,
    ``arrays.KERNEL_ARRAYS``), so every line of a sweep, a calibration or a Dask worker shares
    one compiled kernel — one for its uniform lines and one for its unequal ones
    (``uniform_mesh``: a uniform-mesh kernel has no element search, ``contact.make_locate``).
    A sliding-window run (``config.window``) takes the general kernel whatever its line: a
    window cut at a support off the sample grid is a mesh of unequal elements
    (``model/window.carve``), so its windows may be of both kinds."""
    c = {"precision": config.precision, "n_coords": model.n_coords, "n_contacts": model.n_contacts,
         "contact_damped": bool(model.params.contact.damping > 0), "variant": model.variant,
         "divergence_force": float(config.divergence_force),
         "uniform_mesh": bool(model.line.uniform and not config.window)}
    c.update(model.pantograph.kernel_constants(model.body))   # e.g. the multibody joint geometry
    return c


def _frozen(value):
    """A hashable copy of a constant (lists → tuples, recursively)."""
    return tuple(_frozen(v) for v in value) if isinstance(value, (list, tuple)) else value


@functools.lru_cache(maxsize=KERNEL_CACHE_SIZE)
def _compiled(consts: tuple, lanes: int, arch: str, cfg_optimization: bool = True):
    """The kernel set of the constants ``consts`` (sorted (name, value) pairs), lane width,
    arch and CFG option of its tier: the compile key is these and nothing else (the block
    size follows from the arch; another option is another set of Taichi kernels, so each
    compiles with its own). Cleared by :func:`init_backend` when Taichi re-initialises."""
    from .taichi_kernels.kernels import make_kernels
    return make_kernels(dict(consts), lanes, block_dim_of(arch))


def _kernels(consts: dict, lanes: int, backend: Backend, cfg_optimization: bool = True):
    """The (cached) kernels of ``consts`` and ``lanes`` for ``backend`` (``cfg_optimization``:
    the option their first launch compiles with, :func:`compile_options`)."""
    return _compiled(_frozen(sorted(consts.items())), int(lanes), backend.arch, bool(cfg_optimization))


@contextlib.contextmanager
def compile_options(tier: Tier):
    """Taichi's compile config set for ``tier`` while a kernel launches (the first launch
    compiles it), restored after. ``ti.init`` options are process-wide, but Taichi reads the
    config when it compiles a kernel and keeps the kernel's cache key from its first launch
    (measured, 1.7.4: a kernel compiled with the CFG optimisation off is not recompiled by
    later launches with it on, and the offline cache holds both variants under their own
    keys), so a cold-tier kernel and a fully optimised one live in one process."""
    import taichi as ti
    cfg = ti.lang.impl.current_cfg()
    saved = cfg.cfg_optimization
    cfg.cfg_optimization = tier.cfg_optimization
    try:
        yield
    finally:
        cfg.cfg_optimization = saved


def cpu_threads() -> int:
    """Threads Taichi's CPU backend runs a parallel loop on (after :func:`init_backend`)."""
    import taichi as ti
    return int(ti.lang.impl.current_cfg().cpu_max_num_threads)


def _tier_key(consts: dict, tier: Tier, backend: Backend) -> str:
    return lanecache.kernel_key(consts, tier.lanes, backend, tier.cfg_optimization)


CREDIT_SIZE = 64
"""Kernel constant sets whose lost seconds (:func:`.lanetiers.regrets`) a process keeps, the
oldest dropped first: the ``auto`` rule's memory of the runs it made without a faster tier."""
_CREDIT: dict = {}
"""(frozen constants, lane width, backend arch) → {tier name: seconds lost for want of it}.
It changes which kernel runs, never a result (every tier is bitwise the same)."""


def _credit(consts: dict, config: EngineConfig, backend: Backend) -> dict:
    """This process's credit towards each tier's cold compile for ``consts`` (a live dict)."""
    key = (_frozen(sorted(consts.items())), int(config.lanes), backend.arch)
    if key not in _CREDIT and len(_CREDIT) >= CREDIT_SIZE:
        _CREDIT.pop(next(iter(_CREDIT)))
    return _CREDIT.setdefault(key, {})


def auto_lanes(lanes: int, n_instances: int, arch: str, threads: int, work: float = math.inf,
               compiled=frozenset({"scalar", "cold", "fast"})) -> int:
    """The ``auto`` layout's lane width for ``n_instances`` in one support group and ``work``
    instance-steps (inf: a run of unknown length): :func:`.lanetiers.choose` on a CPU backend
    (``compiled``: names of the tiers compiled here), 1 on GPUs. docs/scheme.md, "Layout and
    backends", has the rule and the measured rates it uses."""
    steps = work / max(n_instances, 1)
    return lanetiers.choose((n_instances,), steps, threads, compiled, lanes=lanes, on_cpu=arch in CPU_ARCHS).lanes


def layout_tier(config: EngineConfig, n_instances: int, backend: Backend, work: float = math.inf,
                consts: dict | None = None, groups: tuple | None = None) -> Tier:
    """The kernel tier of a run on ``backend`` (:mod:`.lanetiers`): ``config.layout`` (``auto``
    may be overridden by the environment variable ``PANTOTAICHI_LAYOUT`` = scalar | lanes |
    cold | auto, e.g. on a machine with a cold compile cache), ``config.lanes`` for
    ``lanes``. ``work`` (instance-steps), ``consts`` (the kernel's compile-time constants,
    for the compile memory :mod:`.lanecache`) and ``groups`` (instances per support group)
    let ``auto`` weigh the cold compiles; without ``consts`` it answers as if every tier were
    compiled."""
    layout = config.layout
    if layout == "auto":
        layout = os.environ.get(LAYOUT_ENV, "auto").strip().lower() or "auto"
        if layout not in ENV_LAYOUTS:
            raise ValueError(f"{LAYOUT_ENV}={layout!r}: choose from {', '.join(ENV_LAYOUTS)}")
    if layout == "scalar":
        return lanetiers.SCALAR
    if layout == "lanes":
        return lanetiers.fast_tier(config.lanes)
    if layout == "cold":
        return lanetiers.COLD
    groups = groups or (n_instances,)
    steps = work / max(n_instances, 1)
    threads = backend.threads if backend.on_cpu else 1
    if consts is None:
        return lanetiers.choose(groups, steps, threads, lambda t: True, lanes=int(config.lanes), on_cpu=backend.on_cpu)
    credit = _credit(consts, config, backend)
    compiled = lambda t: lanecache.is_compiled(_tier_key(consts, t, backend))   # noqa: E731
    tier = lanetiers.choose(groups, steps, threads, compiled, lanes=int(config.lanes), on_cpu=backend.on_cpu,
                            credit=credit)
    for name, lost in lanetiers.regrets(groups, steps, threads, tier, lanes=int(config.lanes)).items():
        credit[name] = credit.get(name, 0.0) + lost
    return tier


def layout_lanes(config: EngineConfig, n_instances: int, backend: Backend, work: float = math.inf,
                 consts: dict | None = None) -> int:
    """Lane width W of :func:`layout_tier` (1: the scalar layout)."""
    return layout_tier(config, n_instances, backend, work, consts).lanes


def _background(model, config: EngineConfig, backend: Backend, consts: dict, tier: Tier, groups: tuple,
                steps: float) -> None:
    """Start the fast tier's compile in a background process (:mod:`.precompile`) when ``auto``
    ran ``tier`` only because the fast kernel is not compiled yet and it would pay here."""
    from . import precompile
    if config.layout != "auto" or not backend.on_cpu or not precompile.enabled():
        return
    if os.environ.get(LAYOUT_ENV, "auto").strip().lower() not in ("", "auto"):
        return
    fast_key = _tier_key(consts, lanetiers.fast_tier(config.lanes), backend)
    compiled = lambda t: lanecache.is_compiled(_tier_key(consts, t, backend))   # noqa: E731
    folder = lanecache.folder()
    if folder is None or not lanetiers.wants_background(groups, steps, backend.threads, compiled, tier,
                                                        lanes=int(config.lanes)):
        return
    precompile.start_fast_compile(model, config, backend, fast_key, folder)


def _slots(model, lanes: int, order=None) -> LaneSlots:
    """The instances' lane slots, grouped by support factor (:func:`~.arrays.support_groups`)."""
    return LaneSlots(support_groups(model)[1], lanes, order)


CPU_SPREAD = 2048
"""Iterations of the ``advance`` loop a small ensemble is spread over on a CPU (see
``kernels.advance``): Taichi's CPU backend hands out the outer range in blocks of several
hundred iterations, so fewer lane groups than this would run on one core."""


def _stride(backend: Backend, n_groups: int) -> int:
    """Iterations per lane group of the ``advance`` loop: spreads a small ensemble over the
    CPU's cores (:data:`CPU_SPREAD`); 1 on a GPU."""
    return max(1, -(-CPU_SPREAD // n_groups)) if backend.on_cpu else 1


class Advanced(NamedTuple):
    """What :func:`advance_states` returns, per instance."""

    state: tuple
    """(q_p, q̇_p, q_c, q̇_c) after the steps ((N, n_p), (N, n_dof))."""
    diverged: np.ndarray
    """(N,) bool: the instance failed the divergence test (and stopped there)."""
    failed_step: np.ndarray
    """(N,) int: index (from 0, the first step) of the step whose result failed the test;
    meaningful where ``diverged``."""


def _layout(model, config: EngineConfig, work: float = math.inf):
    """Backend, compile-time constants and kernel tier of a run of ``model`` (``work``: its
    instance-steps, for the ``auto`` layout's weighing of the cold compiles; inf: not
    weighed); may start the fast tier's background compile (:func:`_background`)."""
    backend = init_backend(config.backend, config.precision)
    consts = _constants(model, config)
    if not math.isfinite(work):
        return backend, consts, layout_tier(config, model.n_instances, backend)
    groups = tuple(int(c) for c in np.bincount(support_groups(model)[1]))
    work = work * lanetiers.step_scale(model.line.n_dof)       # steps at the rated line's cost
    tier = layout_tier(config, model.n_instances, backend, work, consts, groups)
    _background(model, config, backend, consts, tier, groups, work / max(model.n_instances, 1))
    return backend, consts, tier


def advance_states(model, state, t: float, n_steps: int, config: EngineConfig | None = None, *,
                   order=None) -> Advanced:
    """Run the ``advance`` kernel ``n_steps`` steps of ``config.dt`` from ``state`` =
    (q_p, q̇_p, q_c, q̇_c) (N, ·) at time t [s], recording nothing, in the layout of ``config``
    (``order``: see :class:`LaneSlots`): the Taichi twin of repeated
    :func:`~pantotaichi.engines.numpy_engine.imex_step`, for the step-parity tests."""
    import taichi as ti
    config = config or EngineConfig()
    backend, consts, tier = _layout(model, config, work=model.n_instances * n_steps)
    lanes = tier.lanes
    kern, slots = _kernels(consts, lanes, backend, tier.cfg_optimization), _slots(model, lanes, order)
    pack = kern.advance_arrays(**allocate("advance", ArraySources(model, tuple(state), slots, config.dt), kern.real))
    launch = Launch(n_steps=n_steps, step0=0, t_start=t, dt=config.dt, stride=_stride(backend, slots.n_groups))
    with compile_options(tier):
        kern.advance(pack, kern.launch(**launch.values()))
    ti.sync()
    new = tuple(slots.from_lanes(pack[name].to_numpy()) for name in ("qp", "vp", "qc", "vc"))
    alive, failed = (pack[name].to_numpy()[slots.first] for name in ("alive", "failed_step"))
    return Advanced(new, alive == 0, failed)


def evaluate_states(model, t: float, state, config: EngineConfig | None = None) -> tuple:
    """q̈_p (N, n_p), contact forces F (N, k) and beam loads Q_c (N, n_dof) of the ``evaluate``
    kernel at ``state`` = (q_p, q̇_p, q_c, q̇_c) and time t [s] (the right-hand-side parity test)."""
    config = config or EngineConfig()
    backend, consts, tier = _layout(model, config, work=0.0)
    lanes = tier.lanes
    kern, slots = _kernels(consts, lanes, backend, tier.cfg_optimization), _slots(model, lanes)
    pack = kern.evaluate_arrays(**allocate("evaluate", ArraySources(model, tuple(state), slots, config.dt), kern.real))
    with compile_options(tier):
        kern.evaluate(t, pack)
    return tuple(slots.from_lanes(pack[name].to_numpy()) for name in ("acc", "force", "load"))


def simulate_taichi(model, config: EngineConfig | None = None, *, extended: bool = False,
                    progress=None, on_chunk=None, order=None, plan=None) -> list:
    """Advance all instances in Taichi kernels; returns a list of :class:`Result`
    (``order``: instances into chosen lanes, :class:`LaneSlots`; tests only)."""
    import taichi as ti
    config = config or EngineConfig()
    plan = plan or step_plan(model.timeline, config.dt)   # engines.simulate builds it once
    backend, consts, tier = _layout(model, config, work=model.n_instances * plan.n_steps)
    lanes = tier.lanes
    t0 = time.perf_counter()
    kern, slots = _kernels(consts, lanes, backend, tier.cfg_optimization), _slots(model, lanes, order)
    snap_every = max(int(config.snapshot_every), 0)
    per_launch = _launch_steps(config, plan, snap_every)
    n_rec = per_launch // plan.rec_every
    state = (model.q_start, np.zeros_like(model.q_start), model.qc_start, np.zeros_like(model.qc_start))
    sources = ArraySources(model, state, slots, plan.dt, n_rec, n_rec // snap_every if snap_every else 1)
    base = Launch(n_steps=0, step0=0, t_start=plan.t_start, dt=plan.dt, stride=_stride(backend, slots.n_groups),
                  record=True, rec_every=plan.rec_every, snapshot=snap_every > 0, snap_every=max(snap_every, 1))
    run = _Launches(model, plan, kern, kern.advance_arrays(**allocate("advance", sources, kern.real)), slots, base,
                    per_launch)
    with compile_options(tier):
        run.launch(0, 0)                  # compiles (or loads from Taichi's offline cache)
    ti.sync()
    compile_s = time.perf_counter() - t0
    lanecache.mark_compiled(_tier_key(consts, tier, backend))
    out = run.all(progress, on_chunk)
    diverged = out["diverged"]
    reasons = [reason(plan.time(k + 1), plan.dt) if d else "" for d, k in zip(diverged, out["failed_step"])]
    meta = {"engine": "taichi", "backend": backend.arch, "dt": plan.dt, "precision": config.precision,
            "wall_s": out["wall_s"], "cpu_s": out["cpu_s"], "compile_s": compile_s, "n_instances": model.n_instances,
            "layout": "lanes" if lanes > 1 else "scalar", "lanes": lanes, "tier": tier.name,
            "n_slots": len(slots.slots),
            "scheme": "imex-heun-trapezoidal", "order": 2}
    return build_results(model, plan, out["rec"], out["snaps"], snap_every, diverged, reasons, meta,
                         extended=extended, keep_histories=config.keep_histories)


@dataclasses.dataclass
class _Launches:
    """The ``advance`` launches of one run: the kernels ``kern`` and their arrays ``pack`` (an
    argpack), the lane ``slots``, the ``base`` launch (everything but the steps and the first
    sample and snapshot of each launch) and the steps ``per_launch``.

    The launch argpack is built once from ``base``; before each launch only its per-launch
    fields are set: building it costs ≈ 0.7 ms of Python (Taichi 1.7.4, measured), setting a
    field ≈ 17 µs (a ``ti.types.struct``: 0.14 ms and 1.3 µs, but its fields reach the
    kernel's loop through global temporaries: ``arrays.launch_type``)."""

    model: object
    plan: object
    kern: object
    pack: object
    slots: LaneSlots
    base: Launch
    per_launch: int

    def __post_init__(self):
        self.struct = self.kern.launch(**self.base.values())

    def launch(self, steps: int, done: int) -> None:
        """``steps`` steps from step ``done`` (a multiple of the sample interval): the fields
        ``n_steps``, ``step0``, ``sample0`` and ``snap0`` of :class:`Launch`."""
        b, struct = self.base, self.struct
        struct.n_steps, struct.step0 = steps, done
        struct.sample0 = done // b.rec_every + 1
        struct.snap0 = (done // b.rec_every) // b.snap_every + 1 if b.snapshot else 0
        self.kern.advance(self.pack, struct)

    def all(self, progress, on_chunk) -> dict:
        """Every launch of the run: samples and snapshots decoded per instance after each,
        handed to the live callback; the histories, ``diverged`` and ``failed_step`` (N,),
        wall and process CPU time [s]."""
        import taichi as ti
        model, plan, first = self.model, self.plan, self.slots.first
        snap_every = self.base.snap_every if self.base.snapshot else 0
        rec, snaps = _initial_samples(model, snap_every)
        emitter = ChunkEmitter(model, on_chunk)
        snap_times = emitter.t[::max(snap_every, 1)]
        start, cpu0 = time.perf_counter(), time.process_time()
        done = 0
        while done < plan.n_steps:
            steps = min(self.per_launch, plan.n_steps - done)
            self.launch(steps, done)
            ti.sync()
            done += steps
            OutputRow(model.n_contacts).append_rows(self.pack["out"].to_numpy()[first, : steps // plan.rec_every], rec)
            if snaps is not None:
                m = (done // plan.rec_every) // snap_every + 1 - len(snaps)
                snaps.extend(np.transpose(self.pack["snap"].to_numpy()[first, :m], (1, 0, 2)))
            emitter.emit(rec, snaps, self.pack["alive"].to_numpy()[first] == 0, snap_times)
            if progress is not None:
                progress(done, plan.n_steps)
        wall, cpu = time.perf_counter() - start, time.process_time() - cpu0
        return {"rec": {k: np.stack(v, axis=1) for k, v in rec.items()},
                "snaps": np.stack(snaps, axis=1) if snaps is not None else None,
                "diverged": self.pack["alive"].to_numpy()[first] == 0,
                "failed_step": self.pack["failed_step"].to_numpy()[first], "wall_s": wall, "cpu_s": cpu}


def _launch_steps(config, plan, snap_every) -> int:
    """Steps per launch: a multiple of the sample (and snapshot) interval."""
    unit = plan.rec_every * max(snap_every, 1)
    return max(unit, (max(config.steps_per_launch, 1) // unit) * unit)


def _initial_samples(model, snap_every):
    """Sample 0 from the start state (same function as the other engines)."""
    qc = model.qc_start
    o = dynamics.outputs(model, State.at_rest(model.q_start, qc), model.timeline.t_start)
    rec = {k: [o[k]] for k in CHANNELS}
    snaps = [qc[:, 0::2].copy()] if snap_every > 0 else None
    return rec, snaps
