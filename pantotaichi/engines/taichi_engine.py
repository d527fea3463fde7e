"""Taichi ensemble engine: the IMEX scheme of docs/scheme.md, one instance per thread.

Consumes the same :class:`~pantotaichi.model.Model` arrays as the other engines and
returns the same :class:`~pantotaichi.result.Result` objects. Backends: CPU by default;
``gpu``/``cuda``/``vulkan``/``auto`` try the device and fall back to the CPU, and the
backend actually used is reported in ``Result.meta["backend"]``.
"""
from __future__ import annotations

import contextlib
import os
import sys
import time

import numpy as np
from scipy.linalg import cholesky_banded

from ..model import dynamics
from ..config import EngineConfig
from .common import CHANNELS, ChunkEmitter, build_results, step_plan
from .divergence import reason
from .taichi_kernels.layout import OutputRow, design_matrix, run_vector

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")
os.environ.setdefault("ENABLE_TAICHI_HEADER_PRINT", "False")

_STATE = {"key": None, "arch": None, "kernels": {}}


def init_backend(backend: str = "cpu", precision: str = "f64") -> str:
    """Initialise Taichi once per (backend, precision); returns the arch name in use."""
    import taichi as ti
    if precision not in ("f64", "f32"):
        raise ValueError(f"precision must be 'f64' or 'f32', got {precision!r}")
    archs = {"cpu": [ti.cpu], "gpu": [ti.cuda, ti.vulkan, ti.cpu], "cuda": [ti.cuda, ti.cpu],
             "vulkan": [ti.vulkan, ti.cpu], "auto": [ti.cuda, ti.vulkan, ti.cpu]}
    if backend not in archs:
        raise ValueError(f"unknown backend {backend!r}; choose from {sorted(archs)}")
    key = (backend, precision)
    if _STATE["key"] == key:
        return _STATE["arch"]
    fp = ti.f64 if precision == "f64" else ti.f32
    with contextlib.redirect_stdout(sys.stderr):      # ti.init prints "Starting on arch=..."
        ti.init(arch=archs[backend], default_fp=fp, enable_fallback=True, offline_cache=True,
                log_level=ti.WARN)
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
    b = model.body
    if model.variant == "multibody":
        pp = b.params
        c.update(mass=[float(x) for x in b.mass], weight=[float(x) for x in b.weight],
                 joint_a=[int(x) for x in b.joint_a], joint_ua=b.joint_ua.tolist(),
                 joint_b=[int(x) for x in b.joint_b], joint_ub=b.joint_ub.tolist(),
                 bs=pp.strip_thickness, kr=pp.pitch_stiffness, cphi=pp.pitch_damping, phi40=pp.pitch_reference,
                 kt=pp.drive_stiffness, ct=pp.drive_damping, baum_alpha=pp.baumgarte_alpha,
                 baum_beta=pp.baumgarte_beta)
    else:
        c.update(lmass=b.mass.tolist(), lstiff=b.stiffness.tolist(), ldamp=b.damping.tolist())
    return c


def _kernels(consts: dict):
    from .taichi_kernels.kernels import make_kernels
    key = repr(sorted(consts.items()))
    if key not in _STATE["kernels"]:
        _STATE["kernels"][key] = make_kernels(consts)
    return _STATE["kernels"][key]


def _beam_arrays(model, dt):
    """Banded K and the Cholesky factor of S = M + h/2 C + h²/4 K per support-factor group."""
    line = model.line
    factors, group = np.unique(model.support_factor, return_inverse=True)
    kband = np.stack([line.stiffness_band(f) for f in factors])
    sfac = np.stack([cholesky_banded(line.mass_band + dt / 2 * line.damping_band(f)
                                     + dt**2 / 4 * line.stiffness_band(f), lower=True) for f in factors])
    mfac = cholesky_banded(line.mass_band, lower=True)[None]
    sfac[:, 0], mfac[:, 0] = 1.0 / sfac[:, 0], 1.0 / mfac[:, 0]   # kernels multiply by 1/L_jj
    return kband, sfac, line.mass_band[None], mfac, group.astype(np.int32)


def _ndarray(ti, arr, real):
    a = ti.ndarray(dtype=real if arr.dtype.kind == "f" else ti.i32, shape=arr.shape)
    a.from_numpy(arr.astype(np.float64 if real == ti.f64 else np.float32) if arr.dtype.kind == "f"
                 else arr.astype(np.int32))
    return a


ADVANCE_ARRAYS = ("qp", "vp", "qc", "vc", "qc0", "w", "x", "des", "mu", "rough", "group", "sfac", "kband",
                  "mband", "mfac", "dead", "out", "snap", "run")
"""The ndarray arguments of the ``advance`` kernel, in order (taichi_kernels/kernels.py)."""


def _advance_arrays(ti, model, dt, real, state, n_rec, n_snap) -> list:
    """The ``advance`` kernel's ndarrays (in :data:`ADVANCE_ARRAYS` order) for the start
    ``state`` = (q_p, q̇_p, q_c, q̇_c), room for ``n_rec`` output rows and ``n_snap`` snapshots."""
    n, nnode = model.n_instances, model.line.n_dof // 2
    kband, sfac, mband, mfac, group = _beam_arrays(model, dt)
    arrays = dict(zip(("qp", "vp", "qc", "vc"), state))
    arrays.update(qc0=model.qc0, w=np.zeros_like(model.qc0), x=np.zeros_like(model.qc0), des=design_matrix(model),
                  mu=model.mu, rough=model.roughness, group=group, sfac=sfac, kband=kband, mband=mband, mfac=mfac,
                  dead=np.zeros(n, np.int32), out=np.zeros((n, n_rec, OutputRow(model.n_contacts).width)),
                  snap=np.zeros((n, n_snap, nnode)), run=run_vector(model))
    return [_ndarray(ti, arrays[name], real) for name in ADVANCE_ARRAYS]


def _stride(consts: dict, n: int) -> int:
    """Iterations per instance of the ``advance`` loop (see its comment): spreads a small
    ensemble over the CPU's cores; 1 on a GPU."""
    return 1 if consts["block_dim"] > 1 else max(1, -(-2048 // n))


def advance_states(model, state, t: float, n_steps: int, config: EngineConfig | None = None):
    """Run the ``advance`` kernel ``n_steps`` steps of ``config.dt`` from ``state`` =
    (q_p, q̇_p, q_c, q̇_c) (N, ·) at time t [s], recording nothing.

    Returns the new state and ``dead`` (N,) (1 + index of the step an instance failed the
    divergence test at, 0 if it did not): the Taichi twin of repeated
    :func:`~pantotaichi.engines.numpy_engine.imex_step`, for the step-parity tests.
    """
    import taichi as ti
    config = config or EngineConfig()
    init_backend(config.backend, config.precision)
    consts = _constants(model, config)
    kern = _kernels(consts)
    args = _advance_arrays(ti, model, config.dt, kern["real"], state, 1, 1)
    kern["advance"](n_steps, 0, t, config.dt, n_steps + 1, 0, 0, 0, _stride(consts, model.n_instances), *args)
    ti.sync()
    return tuple(args[i].to_numpy() for i in range(4)), args[ADVANCE_ARRAYS.index("dead")].to_numpy()


def simulate_taichi(model, config: EngineConfig | None = None, *, extended: bool = False,
                    progress=None, on_chunk=None) -> list:
    """Advance all instances in Taichi kernels; returns a list of :class:`Result`."""
    import taichi as ti
    config = config or EngineConfig()
    plan = step_plan(model.timeline, config.dt)
    arch = init_backend(config.backend, config.precision)
    consts = _constants(model, config)
    t0 = time.perf_counter()
    kern = _kernels(consts)
    snap_every = max(int(config.snapshot_every), 0)
    per_launch = _launch_steps(config, plan, snap_every)
    n_rec = per_launch // plan.rec_every
    n_snap = n_rec // snap_every if snap_every else 1
    state = (model.q_start, np.zeros_like(model.q_start), model.qc_start, np.zeros_like(model.qc_start))
    args = _advance_arrays(ti, model, plan.dt, kern["real"], state, n_rec, n_snap)
    arrays = dict(zip(ADVANCE_ARRAYS, args))
    stride = _stride(consts, model.n_instances)
    kern["advance"](0, 0, plan.t_start, plan.dt, plan.rec_every, snap_every, 0, 0, stride, *args)   # compile
    ti.sync()
    compile_s = time.perf_counter() - t0
    rec, snaps = _initial_samples(model, snap_every)
    emitter = ChunkEmitter(model, on_chunk)
    snap_times = emitter.t[::max(snap_every, 1)]
    start = time.perf_counter()
    done = 0
    while done < plan.n_steps:
        steps = min(per_launch, plan.n_steps - done)
        sample0 = done // plan.rec_every + 1
        snap0 = (done // plan.rec_every) // snap_every + 1 if snap_every else 0
        kern["advance"](steps, done, plan.t_start, plan.dt, plan.rec_every, snap_every, sample0, snap0, stride,
                        *args)
        ti.sync()
        done += steps
        out = arrays["out"].to_numpy()[:, : steps // plan.rec_every]
        OutputRow(model.n_contacts).append_rows(out, rec)
        if snaps is not None:
            m = (done // plan.rec_every) // snap_every + 1 - len(snaps)
            snaps.extend(np.transpose(arrays["snap"].to_numpy()[:, :m], (1, 0, 2)))
        dead = arrays["dead"].to_numpy()
        emitter.emit(rec, snaps, dead > 0, snap_times)
        if progress is not None:
            progress(done, plan.n_steps)
    wall = time.perf_counter() - start
    dead = arrays["dead"].to_numpy()
    reasons = [reason(plan.time(d - 1), plan.dt) if d else "" for d in dead]
    recs = {k: np.stack(v, axis=1) for k, v in rec.items()}
    snap_arr = np.stack(snaps, axis=1) if snaps is not None else None
    meta = {"engine": "taichi", "backend": arch, "dt": plan.dt, "precision": config.precision,
            "wall_s": wall, "compile_s": compile_s, "n_instances": model.n_instances,
            "scheme": "imex-heun-trapezoidal", "order": 2}
    return build_results(model, plan, recs, snap_arr, snap_every, dead > 0, reasons, meta, extended,
                         config.keep_histories)


def _launch_steps(config, plan, snap_every) -> int:
    """Steps per launch: a multiple of the sample (and snapshot) interval."""
    unit = plan.rec_every * max(snap_every, 1)
    return max(unit, (max(config.steps_per_launch, 1) // unit) * unit)


def _initial_samples(model, snap_every):
    """Sample 0 from the start state (same function as the other engines)."""
    q, qc = model.q_start, model.qc_start
    o = dynamics.outputs(model, q, np.zeros_like(q), qc, np.zeros_like(qc), model.timeline.t_start)
    rec = {k: [o[k]] for k in CHANNELS}
    snaps = [qc[:, 0::2].copy()] if snap_every > 0 else None
    return rec, snaps
