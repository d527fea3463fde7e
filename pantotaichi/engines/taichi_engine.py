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
from . import lanecache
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
"""Environment variable that overrides ``EngineConfig.layout == "auto"`` (scalar | lanes | auto)."""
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
    law is damped, the pantograph's joint geometry) and the divergence bound. The line (its
    mesh, wire height, Rayleigh factors, sample spacing) and the contact stiffness and
    damping are runtime values (``layout.Run``, ``arrays.KERNEL_ARRAYS``), so every line
    of a sweep, a calibration or a Dask worker shares one compiled kernel."""
    c = {"precision": config.precision, "n_coords": model.n_coords, "n_contacts": model.n_contacts,
         "contact_damped": bool(model.params.contact.damping > 0), "variant": model.variant,
         "divergence_force": float(config.divergence_force)}
    c.update(model.pantograph.kernel_constants(model.body))   # e.g. the multibody joint geometry
    return c


def _frozen(value):
    """A hashable copy of a constant (lists → tuples, recursively)."""
    return tuple(_frozen(v) for v in value) if isinstance(value, (list, tuple)) else value


@functools.lru_cache(maxsize=KERNEL_CACHE_SIZE)
def _compiled(consts: tuple, lanes: int, arch: str):
    """The kernel set of the constants ``consts`` (sorted (name, value) pairs), lane width and
    arch: the compile key is these three and nothing else (the block size follows from the
    arch). Cleared by :func:`init_backend` when Taichi re-initialises."""
    from .taichi_kernels.kernels import make_kernels
    return make_kernels(dict(consts), lanes, block_dim_of(arch))


def _kernels(consts: dict, lanes: int, backend: Backend):
    """The (cached) kernels of ``consts`` and ``lanes`` for ``backend``."""
    return _compiled(_frozen(sorted(consts.items())), int(lanes), backend.arch)


def cpu_threads() -> int:
    """Threads Taichi's CPU backend runs a parallel loop on (after :func:`init_backend`)."""
    import taichi as ti
    return int(ti.lang.impl.current_cfg().cpu_max_num_threads)


COLD_WORK_PER_THREAD = 3e7
"""Instance-steps per thread above which ``auto`` compiles a lane kernel cold: the lanes save
≈ 4 µs of CPU per instance-step at dt 0.1 ms (5.8 → 1.7 µs, docs/benchmarks.md), a cold W = 8
compile costs ≈ 120 s more than the scalar one, so a run of ≳ 120 s / 4 µs = 3·10⁷
instance-steps per thread repays it (≈ 6000 instance-seconds at 0.1 ms on 2 threads)."""


def auto_lanes(lanes: int, n_instances: int, arch: str, threads: int, work: float = math.inf,
               compiled: bool = True) -> int:
    """The ``auto`` layout's lane width: ``lanes`` on a CPU backend when the ensemble fills
    every thread with a full lane group (N ≥ lanes × threads) and the lane kernel is either
    ``compiled`` already (:mod:`.lanecache`) or the run's ``work`` (instance-steps) repays a
    cold compile (:data:`COLD_WORK_PER_THREAD` per thread); else 1 (one instance per thread;
    always on GPUs). docs/scheme.md, "Layout and backends", has the measured crossover."""
    on_cpu = arch in CPU_ARCHS
    repaid = compiled or work >= COLD_WORK_PER_THREAD * threads
    return lanes if on_cpu and n_instances >= lanes * threads and repaid else 1


def layout_lanes(config: EngineConfig, n_instances: int, backend: Backend, work: float = math.inf,
                 consts: dict | None = None) -> int:
    """Lane width W of a run (1: the scalar layout) on ``backend``: ``config.layout`` (``auto``
    may be overridden by the environment variable ``PANTOTAICHI_LAYOUT`` = scalar | lanes |
    auto, e.g. on a machine with a cold compile cache), ``config.lanes`` for ``lanes``.
    ``work`` (instance-steps) and ``consts`` (the kernel's compile-time constants) let ``auto``
    weigh a cold compile; without them it answers as if the lane kernel were compiled."""
    layout = config.layout
    if layout == "auto":
        layout = os.environ.get(LAYOUT_ENV, "auto").strip().lower() or "auto"
        if layout not in LAYOUTS:
            raise ValueError(f"{LAYOUT_ENV}={layout!r}: choose from {', '.join(LAYOUTS)}")
    if layout == "scalar":
        return 1
    if layout == "lanes":
        return int(config.lanes)
    lanes = int(config.lanes)
    compiled = consts is None or lanecache.is_compiled(lanecache.kernel_key(consts, lanes, backend))
    return auto_lanes(lanes, n_instances, backend.arch, backend.threads if backend.on_cpu else 1, work, compiled)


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
    """Backend, compile-time constants and lane width of a run of ``model`` (``work``: its
    instance-steps, for the ``auto`` layout's weighing of a cold compile; inf: not weighed)."""
    backend = init_backend(config.backend, config.precision)
    consts = _constants(model, config)
    lanes = layout_lanes(config, model.n_instances, backend, work, consts if math.isfinite(work) else None)
    return backend, consts, lanes


def advance_states(model, state, t: float, n_steps: int, config: EngineConfig | None = None, *,
                   order=None) -> Advanced:
    """Run the ``advance`` kernel ``n_steps`` steps of ``config.dt`` from ``state`` =
    (q_p, q̇_p, q_c, q̇_c) (N, ·) at time t [s], recording nothing, in the layout of ``config``
    (``order``: see :class:`LaneSlots`): the Taichi twin of repeated
    :func:`~pantotaichi.engines.numpy_engine.imex_step`, for the step-parity tests."""
    import taichi as ti
    config = config or EngineConfig()
    backend, consts, lanes = _layout(model, config)
    kern, slots = _kernels(consts, lanes, backend), _slots(model, lanes, order)
    pack = kern.advance_arrays(**allocate("advance", ArraySources(model, tuple(state), slots, config.dt), kern.real))
    launch = Launch(n_steps=n_steps, step0=0, t_start=t, dt=config.dt, stride=_stride(backend, slots.n_groups))
    kern.advance(pack, kern.launch(**launch.values()))
    ti.sync()
    new = tuple(slots.from_lanes(pack[name].to_numpy()) for name in ("qp", "vp", "qc", "vc"))
    alive, failed = (pack[name].to_numpy()[slots.first] for name in ("alive", "failed_step"))
    return Advanced(new, alive == 0, failed)


def evaluate_states(model, t: float, state, config: EngineConfig | None = None) -> tuple:
    """q̈_p (N, n_p), contact forces F (N, k) and beam loads Q_c (N, n_dof) of the ``evaluate``
    kernel at ``state`` = (q_p, q̇_p, q_c, q̇_c) and time t [s] (the right-hand-side parity test)."""
    config = config or EngineConfig()
    backend, consts, lanes = _layout(model, config)
    kern, slots = _kernels(consts, lanes, backend), _slots(model, lanes)
    pack = kern.evaluate_arrays(**allocate("evaluate", ArraySources(model, tuple(state), slots, config.dt), kern.real))
    kern.evaluate(t, pack)
    return tuple(slots.from_lanes(pack[name].to_numpy()) for name in ("acc", "force", "load"))


def simulate_taichi(model, config: EngineConfig | None = None, *, extended: bool = False,
                    progress=None, on_chunk=None, order=None, plan=None) -> list:
    """Advance all instances in Taichi kernels; returns a list of :class:`Result`
    (``order``: instances into chosen lanes, :class:`LaneSlots`; tests only)."""
    import taichi as ti
    config = config or EngineConfig()
    plan = plan or step_plan(model.timeline, config.dt)   # engines.simulate builds it once
    backend, consts, lanes = _layout(model, config, work=model.n_instances * plan.n_steps)
    t0 = time.perf_counter()
    kern, slots = _kernels(consts, lanes, backend), _slots(model, lanes, order)
    snap_every = max(int(config.snapshot_every), 0)
    per_launch = _launch_steps(config, plan, snap_every)
    n_rec = per_launch // plan.rec_every
    state = (model.q_start, np.zeros_like(model.q_start), model.qc_start, np.zeros_like(model.qc_start))
    sources = ArraySources(model, state, slots, plan.dt, n_rec, n_rec // snap_every if snap_every else 1)
    base = Launch(n_steps=0, step0=0, t_start=plan.t_start, dt=plan.dt, stride=_stride(backend, slots.n_groups),
                  record=True, rec_every=plan.rec_every, snapshot=snap_every > 0, snap_every=max(snap_every, 1))
    run = _Launches(model, plan, kern, kern.advance_arrays(**allocate("advance", sources, kern.real)), slots, base,
                    per_launch)
    run.launch(0, 0)                      # compiles (or loads from Taichi's offline cache)
    ti.sync()
    compile_s = time.perf_counter() - t0
    if lanes > 1:
        lanecache.mark_compiled(lanecache.kernel_key(consts, lanes, backend))
    out = run.all(progress, on_chunk)
    diverged = out["diverged"]
    reasons = [reason(plan.time(k + 1), plan.dt) if d else "" for d, k in zip(diverged, out["failed_step"])]
    meta = {"engine": "taichi", "backend": backend.arch, "dt": plan.dt, "precision": config.precision,
            "wall_s": out["wall_s"], "cpu_s": out["cpu_s"], "compile_s": compile_s, "n_instances": model.n_instances,
            "layout": "lanes" if lanes > 1 else "scalar", "lanes": lanes, "n_slots": len(slots.slots),
            "scheme": "imex-heun-trapezoidal", "order": 2}
    return build_results(model, plan, out["rec"], out["snaps"], snap_every, diverged, reasons, meta,
                         extended=extended, keep_histories=config.keep_histories)


@dataclasses.dataclass
class _Launches:
    """The ``advance`` launches of one run: the kernels ``kern`` and their arrays ``pack`` (an
    argpack), the lane ``slots``, the ``base`` launch (everything but the steps and the first
    sample and snapshot of each launch) and the steps ``per_launch``.

    The launch struct is built once from ``base``; before each launch only its per-launch
    fields are set: building a ``ti.types.struct`` costs 0.1–0.3 ms of Python (Taichi 1.7.4,
    measured), setting a field ≈ 2 µs."""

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
