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
import math
import os
import sys
import time

import numpy as np
from scipy.linalg import cholesky_banded

from ..model import dynamics
from ..model.state import State
from ..config import BACKEND_ARCHS, LAYOUTS, PRECISIONS, EngineConfig
from .common import CHANNELS, ChunkEmitter, build_results, step_plan
from . import lanecache
from .divergence import reason
from .taichi_kernels.layout import LaneSlots, OutputRow, design_matrix, run_vector

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")
os.environ.setdefault("ENABLE_TAICHI_HEADER_PRINT", "False")

_STATE = {"key": None, "arch": None, "kernels": {}}

FAST_MATH = False
"""Taichi's ``fast_math`` (LLVM may reassociate and contract) is off: then a lane group runs
each lane's operations exactly as the scalar layout does, so results are bitwise the same
in either layout, in any lane and any ensemble (docs/scheme.md). Measured cost: 1–2 % for
the scalar layout, ≈ 5 % for 8 lanes."""
LAYOUT_ENV = "PANTOTAICHI_LAYOUT"
"""Environment variable that overrides ``EngineConfig.layout == "auto"`` (scalar | lanes | auto)."""


def init_backend(backend: str = "cpu", precision: str = "f64") -> str:
    """Initialise Taichi once per (backend, precision); returns the arch name in use."""
    import taichi as ti
    if precision not in PRECISIONS:
        raise ValueError(f"precision must be 'f64' or 'f32', got {precision!r}")
    if backend not in BACKEND_ARCHS:
        raise ValueError(f"unknown backend {backend!r}; choose from {sorted(BACKEND_ARCHS)}")
    archs = [getattr(ti, a) for a in BACKEND_ARCHS[backend]]   # tried in turn (enable_fallback)
    key = (backend, precision)
    if _STATE["key"] == key:
        return _STATE["arch"]
    fp = ti.f64 if precision == "f64" else ti.f32
    with contextlib.redirect_stdout(sys.stderr):      # ti.init prints "Starting on arch=..."
        ti.init(arch=archs, default_fp=fp, enable_fallback=True, offline_cache=True,
                log_level=ti.WARN, fast_math=FAST_MATH)
    arch = ti.lang.impl.current_cfg().arch.name
    if precision == "f64" and arch == "metal":
        raise ValueError("the metal backend has no f64: use --precision f32")
    _STATE.update(key=key, arch=arch, kernels={})
    return arch


def _constants(model, config) -> dict:
    """Compile-time constants of the kernels (shared by the ensemble)."""
    line, p = model.line, model.params
    c = {"precision": config.precision, "n_coords": model.n_coords,
         "n_contacts": model.n_contacts, "wire_height": float(line.params.wire_height),
         "kj": float(p.contact.stiffness), "cj": float(p.contact.damping),
         "mu_spacing": float(model.mu_spacing),
         "rayleigh_alpha": float(line.params.rayleigh_alpha), "rayleigh_beta": float(line.params.rayleigh_beta),
         "variant": model.variant, "divergence_force": float(config.divergence_force),
         "block_dim": 1 if _STATE["arch"] in (None, "x64", "arm64") else 64}
    c.update(model.pantograph.kernel_constants(model.body))   # e.g. the multibody joint geometry
    return c


def _kernels(consts: dict, lanes: int = 1):
    from .taichi_kernels.kernels import make_kernels
    key = (repr(sorted(consts.items())), int(lanes))
    if key not in _STATE["kernels"]:
        _STATE["kernels"][key] = make_kernels(consts, lanes)
    return _STATE["kernels"][key]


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
    on_cpu = arch in ("x64", "arm64")
    repaid = compiled or work >= COLD_WORK_PER_THREAD * threads
    return lanes if on_cpu and n_instances >= lanes * threads and repaid else 1


def layout_lanes(config: EngineConfig, n_instances: int, arch: str, work: float = math.inf,
                 consts: dict | None = None) -> int:
    """Lane width W of a run (1: the scalar layout): ``config.layout`` (``auto`` may be
    overridden by the environment variable ``PANTOTAICHI_LAYOUT`` = scalar | lanes | auto,
    e.g. on a machine with a cold compile cache), ``config.lanes`` for ``lanes``. ``work``
    (instance-steps) and ``consts`` (the kernel's compile-time constants) let ``auto`` weigh a
    cold compile; without them it answers as if the lane kernel were compiled."""
    layout = config.layout
    if layout == "auto":
        layout = os.environ.get(LAYOUT_ENV, "auto").strip().lower() or "auto"
        if layout not in LAYOUTS:
            raise ValueError(f"{LAYOUT_ENV}={layout!r}: choose from {', '.join(LAYOUTS)}")
    if layout == "scalar":
        return 1
    if layout == "lanes":
        return int(config.lanes)
    compiled = consts is None or lanecache.is_compiled(lanecache.kernel_key(consts, int(config.lanes)))
    return auto_lanes(int(config.lanes), n_instances, arch, cpu_threads() if arch in ("x64", "arm64") else 1,
                      work, compiled)


def _support_groups(model):
    """The distinct support factors and each instance's group index into them (the one
    numbering of the beam factors and of the lane slots)."""
    return np.unique(model.support_factor, return_inverse=True)


def _beam_arrays(model, dt):
    """Banded K and the Cholesky factor of S = M + h/2 C + h²/4 K per support-factor group."""
    line = model.line
    factors, _group = _support_groups(model)
    kband = np.stack([line.stiffness_band(f) for f in factors])
    sfac = np.stack([cholesky_banded(line.mass_band + dt / 2 * line.damping_band(f)
                                     + dt**2 / 4 * line.stiffness_band(f), lower=True) for f in factors])
    mfac = cholesky_banded(line.mass_band, lower=True)[None]
    sfac[:, 0], mfac[:, 0] = 1.0 / sfac[:, 0], 1.0 / mfac[:, 0]   # kernels multiply by 1/L_jj
    return kband, sfac, line.mass_band[None], mfac


def _ndarray(ti, arr, real):
    a = ti.ndarray(dtype=real if arr.dtype.kind == "f" else ti.i32, shape=arr.shape)
    a.from_numpy(arr.astype(np.float64 if real == ti.f64 else np.float32) if arr.dtype.kind == "f"
                 else arr.astype(np.int32))
    return a


def _lane_ndarray(ti, arr, real):
    """An ndarray of lane vectors from a (n_groups, m, W) array (``LaneSlots.to_lanes``)."""
    a = ti.Vector.ndarray(arr.shape[2], real, shape=arr.shape[:2])
    a.from_numpy(arr.astype(np.float64 if real == ti.f64 else np.float32))
    return a


ADVANCE_ARRAYS = ("qp", "vp", "qc", "vc", "qc0", "w", "x", "des", "mu", "rough", "group", "sfac", "kband",
                  "mband", "mfac", "dead", "out", "snap", "run")
"""The ndarray arguments of the ``advance`` kernel, in order (taichi_kernels/kernels.py)."""


def _advance_arrays(ti, model, dt, real, state, n_rec, n_snap, slots: LaneSlots) -> list:
    """The ``advance`` kernel's ndarrays (in :data:`ADVANCE_ARRAYS` order) for the start
    ``state`` = (q_p, q̇_p, q_c, q̇_c) (per instance), room for ``n_rec`` output rows and
    ``n_snap`` snapshots per slot, instances in the lanes of ``slots``."""
    n_slots, nnode = len(slots.slots), model.line.n_dof // 2
    kband, sfac, mband, mfac = _beam_arrays(model, dt)
    arrays = dict(zip(("qp", "vp", "qc", "vc"), state))
    arrays.update(qc0=model.qc0, w=np.zeros_like(model.qc0), x=np.zeros_like(model.qc0), des=design_matrix(model))
    arrays = {name: _lane_ndarray(ti, slots.to_lanes(a), real) for name, a in arrays.items()}
    plain = dict(mu=np.asarray(model.mu)[slots.slots], rough=np.asarray(model.roughness)[slots.slots],
                 group=slots.group, sfac=sfac, kband=kband, mband=mband, mfac=mfac,
                 dead=np.zeros(n_slots, np.int32), out=np.zeros((n_slots, n_rec, OutputRow(model.n_contacts).width)),
                 snap=np.zeros((n_slots, n_snap, nnode)), run=run_vector(model))
    arrays.update({name: _ndarray(ti, a, real) for name, a in plain.items()})
    return [arrays[name] for name in ADVANCE_ARRAYS]


def _slots(model, lanes: int, order=None) -> LaneSlots:
    """The instances' lane slots, grouped by support factor (:func:`_support_groups`)."""
    return LaneSlots(_support_groups(model)[1], lanes, order)


def _stride(consts: dict, n_groups: int) -> int:
    """Iterations per lane group of the ``advance`` loop (see its comment): spreads a small
    ensemble over the CPU's cores; 1 on a GPU."""
    return 1 if consts["block_dim"] > 1 else max(1, -(-2048 // n_groups))


def advance_states(model, state, t: float, n_steps: int, config: EngineConfig | None = None, *,
                   order=None):
    """Run the ``advance`` kernel ``n_steps`` steps of ``config.dt`` from ``state`` =
    (q_p, q̇_p, q_c, q̇_c) (N, ·) at time t [s], recording nothing, in the layout of ``config``
    (``order``: see :class:`LaneSlots`).

    Returns the new state and ``dead`` (N,) (1 + index of the step an instance failed the
    divergence test at, 0 if it did not): the Taichi twin of repeated
    :func:`~pantotaichi.engines.numpy_engine.imex_step`, for the step-parity tests.
    """
    import taichi as ti
    config = config or EngineConfig()
    arch = init_backend(config.backend, config.precision)
    consts = _constants(model, config)
    lanes = layout_lanes(config, model.n_instances, arch)
    kern, slots = _kernels(consts, lanes), _slots(model, lanes, order)
    args = _advance_arrays(ti, model, config.dt, kern["real"], state, 1, 1, slots)
    kern["advance"](n_steps, 0, t, config.dt, n_steps + 1, 0, 0, 0, _stride(consts, slots.n_groups), *args)
    ti.sync()
    new = tuple(slots.from_lanes(args[i].to_numpy()) for i in range(4))
    return new, args[ADVANCE_ARRAYS.index("dead")].to_numpy()[slots.first]


def evaluate_states(model, t: float, state, config: EngineConfig | None = None) -> tuple:
    """q̈_p (N, n_p), contact forces F (N, k) and beam loads Q_c (N, n_dof) of the ``evaluate``
    kernel at ``state`` = (q_p, q̇_p, q_c, q̇_c) and time t [s] (the right-hand-side parity test)."""
    import taichi as ti
    config = config or EngineConfig()
    arch = init_backend(config.backend, config.precision)
    lanes = layout_lanes(config, model.n_instances, arch)
    kern, slots = _kernels(_constants(model, config), lanes), _slots(model, lanes)
    n = model.n_instances
    lane_in = [*state, design_matrix(model)]
    outs = [np.zeros((n, model.n_coords)), np.zeros((n, model.n_contacts)), np.zeros((n, model.line.n_dof))]
    lane_args = [_lane_ndarray(ti, slots.to_lanes(a), kern["real"]) for a in lane_in + outs]
    tabs = [_ndarray(ti, np.asarray(a)[slots.slots], kern["real"]) for a in (model.mu, model.roughness)]
    kern["evaluate"](t, *lane_args[:5], *tabs, *lane_args[5:], _ndarray(ti, run_vector(model), kern["real"]))
    return tuple(slots.from_lanes(a.to_numpy()) for a in lane_args[5:])


def simulate_taichi(model, config: EngineConfig | None = None, *, extended: bool = False,
                    progress=None, on_chunk=None, order=None, plan=None) -> list:
    """Advance all instances in Taichi kernels; returns a list of :class:`Result`
    (``order``: instances into chosen lanes, :class:`LaneSlots`; tests only)."""
    import taichi as ti
    config = config or EngineConfig()
    plan = plan or step_plan(model.timeline, config.dt)   # engines.simulate builds it once
    arch = init_backend(config.backend, config.precision)
    consts = _constants(model, config)
    lanes = layout_lanes(config, model.n_instances, arch, model.n_instances * plan.n_steps, consts)
    t0 = time.perf_counter()
    kern, slots = _kernels(consts, lanes), _slots(model, lanes, order)
    snap_every = max(int(config.snapshot_every), 0)
    per_launch = _launch_steps(config, plan, snap_every)
    n_rec = per_launch // plan.rec_every
    n_snap = n_rec // snap_every if snap_every else 1
    state = (model.q_start, np.zeros_like(model.q_start), model.qc_start, np.zeros_like(model.qc_start))
    args = _advance_arrays(ti, model, plan.dt, kern["real"], state, n_rec, n_snap, slots)
    stride = _stride(consts, slots.n_groups)
    kern["advance"](0, 0, plan.t_start, plan.dt, plan.rec_every, snap_every, 0, 0, stride, *args)   # compile
    ti.sync()
    compile_s = time.perf_counter() - t0
    if lanes > 1:
        lanecache.mark_compiled(lanecache.kernel_key(consts, lanes))
    run = _run_launches(model, plan, kern, args, slots, stride, per_launch, snap_every, progress, on_chunk)
    dead = run["dead"]
    reasons = [reason(plan.time(d - 1), plan.dt) if d else "" for d in dead]
    meta = {"engine": "taichi", "backend": arch, "dt": plan.dt, "precision": config.precision,
            "wall_s": run["wall_s"], "cpu_s": run["cpu_s"], "compile_s": compile_s, "n_instances": model.n_instances,
            "layout": "lanes" if lanes > 1 else "scalar", "lanes": lanes, "n_slots": len(slots.slots),
            "scheme": "imex-heun-trapezoidal", "order": 2}
    return build_results(model, plan, run["rec"], run["snaps"], snap_every, dead > 0, reasons, meta,
                         extended=extended, keep_histories=config.keep_histories)


def _run_launches(model, plan, kern, args, slots, stride, per_launch, snap_every, progress, on_chunk) -> dict:
    """The launches of a run: samples and snapshots decoded per instance after each, handed
    to the live callback; the histories, ``dead`` (N,), wall and process CPU time [s]."""
    import taichi as ti
    arrays = dict(zip(ADVANCE_ARRAYS, args))
    rec, snaps = _initial_samples(model, snap_every)
    emitter = ChunkEmitter(model, on_chunk)
    snap_times = emitter.t[::max(snap_every, 1)]
    start, cpu0 = time.perf_counter(), time.process_time()
    done = 0
    while done < plan.n_steps:
        steps = min(per_launch, plan.n_steps - done)
        sample0 = done // plan.rec_every + 1
        snap0 = (done // plan.rec_every) // snap_every + 1 if snap_every else 0
        kern["advance"](steps, done, plan.t_start, plan.dt, plan.rec_every, snap_every, sample0, snap0, stride,
                        *args)
        ti.sync()
        done += steps
        out = arrays["out"].to_numpy()[slots.first, : steps // plan.rec_every]
        OutputRow(model.n_contacts).append_rows(out, rec)
        if snaps is not None:
            m = (done // plan.rec_every) // snap_every + 1 - len(snaps)
            snaps.extend(np.transpose(arrays["snap"].to_numpy()[slots.first, :m], (1, 0, 2)))
        dead = arrays["dead"].to_numpy()[slots.first]
        emitter.emit(rec, snaps, dead > 0, snap_times)
        if progress is not None:
            progress(done, plan.n_steps)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu0
    recs = {k: np.stack(v, axis=1) for k, v in rec.items()}
    snap_arr = np.stack(snaps, axis=1) if snaps is not None else None
    return {"rec": recs, "snaps": snap_arr, "dead": arrays["dead"].to_numpy()[slots.first], "wall_s": wall,
            "cpu_s": cpu}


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
