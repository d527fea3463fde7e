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
    from .taichi_kernels import make_kernels
    key = repr(sorted(consts.items()))
    if key not in _STATE["kernels"]:
        _STATE["kernels"][key] = make_kernels(consts)
    return _STATE["kernels"][key]


def design_matrix(model) -> np.ndarray:
    """Per-instance kernel inputs (N, 9); column meaning in taichi_kernels.D_*."""
    d, n = model.design, model.n_instances
    out = np.zeros((n, 9))
    out[:, 0] = model.speed
    if model.variant == "multibody":
        cols = ["l0", "lk", "kb", "cb", "F0s", "T0", "T0_touch", "phi1_ref"]
    else:   # lumped: natural lengths in the l0/lk/kb slots, uplift forces in the T0 slots
        cols = ["e1", "e2", "e3", None, None, "F_up", "F_touch", None]
    for j, k in enumerate(cols, start=1):
        if k is not None:
            out[:, j] = d[k]
    return out


def run_vector(model) -> np.ndarray:
    """Runtime protocol inputs: [s0, t_run, raise_time, raise?, element length]."""
    tl = model.timeline
    return np.array([model.s0, tl.t_run, tl.raise_time, 1.0 if tl.start == "raise" else 0.0,
                     model.line.element_length])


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
    real = kern["real"]
    n, nnode = model.n_instances, model.line.n_dof // 2
    snap_every = max(int(config.snapshot_every), 0)
    per_launch = _launch_steps(config, plan, snap_every)
    n_rec = per_launch // plan.rec_every
    n_snap = n_rec // snap_every if snap_every else 1
    kband, sfac, mband, mfac, group = _beam_arrays(model, plan.dt)
    arrays = {name: _ndarray(ti, a, real) for name, a in [
        ("qp", model.q_start), ("vp", np.zeros_like(model.q_start)), ("qc", model.qc_start),
        ("vc", np.zeros_like(model.qc_start)), ("qc0", model.qc0), ("w", np.zeros_like(model.qc0)),
        ("x", np.zeros_like(model.qc0)), ("des", design_matrix(model)), ("mu", model.mu),
        ("rough", model.roughness), ("group", group), ("sfac", sfac), ("kband", kband),
        ("mband", mband), ("mfac", mfac), ("dead", np.zeros(n, np.int32)),
        ("out", np.zeros((n, n_rec, kern["n_channels"]))), ("snap", np.zeros((n, n_snap, nnode))),
        ("run", run_vector(model))]}
    order = ["qp", "vp", "qc", "vc", "qc0", "w", "x", "des", "mu", "rough", "group", "sfac", "kband",
             "mband", "mfac", "dead", "out", "snap", "run"]
    args = [arrays[k] for k in order]
    stride = 1 if consts["block_dim"] > 1 else max(1, -(-2048 // n))   # see taichi_kernels.advance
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
        _split_channels(out, model.n_contacts, rec)
        if snaps is not None:
            m = (done // plan.rec_every) // snap_every + 1 - len(snaps)
            snaps.extend(np.transpose(arrays["snap"].to_numpy()[:, :m], (1, 0, 2)))
        dead = arrays["dead"].to_numpy()
        emitter.emit(rec, snaps, dead > 0, snap_times)
        if progress is not None:
            progress(done, plan.n_steps)
    wall = time.perf_counter() - start
    dead = arrays["dead"].to_numpy()
    reasons = [f"diverged at t = {plan.t_start + (d - 1) * plan.dt:.6f} s (dt = {plan.dt:g} s)" if d else ""
               for d in dead]
    recs = {k: np.stack(v, axis=1) for k, v in rec.items()}
    snap_arr = np.stack(snaps, axis=1) if snaps is not None else None
    meta = {"engine": "taichi", "backend": arch, "dt": plan.dt, "precision": config.precision,
            "wall_s": wall, "compile_s": compile_s, "n_instances": n,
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


def _split_channels(out, k, rec):
    """Kernel output columns [F_0..F_k-1, φ4, y_s.., s.., μ..] → per-sample channel arrays."""
    for r in range(out.shape[1]):
        row = out[:, r]
        rec["strip_force"].append(row[:, :k])
        rec["pitch"].append(row[:, k])
        rec["strip_height"].append(row[:, k + 1:2 * k + 1])
        rec["contact_position"].append(row[:, 2 * k + 1:3 * k + 1])
        rec["friction"].append(row[:, 3 * k + 1:4 * k + 1])
