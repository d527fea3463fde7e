"""Segments of a sliding-window run on the Taichi engine (``engines/window.py``): the
``advance`` kernel on each window's model, with the engine's own allocation, lane slots and
launch struct (``taichi_engine.py``, ``taichi_kernels/arrays.py``). The line is a runtime value
of the kernels, so every window reuses the one compiled kernel; each segment allocates its
window's arrays (and banded factors) anew."""
from __future__ import annotations

import math
import time

import numpy as np

from ..model.window import Segment
from .common import CHANNELS
from . import lanecache
from .taichi_engine import _Launches, _kernels, _launch_steps, _layout, _slots, _stride, _tier_key, compile_options
from .taichi_kernels.arrays import LANES, REAL, ArraySources, Launch, arrays_of
from .taichi_kernels.layout import OutputRow


class TaichiRunner:
    """Runs the segments of one windowed run (``config``, the step ``plan``) in Taichi; the
    kernel tier (lane width, compile option) is chosen once, on the first window
    (``taichi_engine._layout``)."""

    def __init__(self, config, plan):
        self.config, self.plan = config, plan
        self.tier = None
        self.meta = {"precision": config.precision}
        self.held = {}     # name → (contents, ti.ndarray, written by the kernel) of the last segment

    def _arrays(self, sources, real, given: dict) -> dict:
        """The ``advance`` arrays of a segment, as ``arrays.allocate`` fills them (``given``:
        contents by name instead of the declared fill), reusing the last segment's ndarray of
        every array whose shape is the same and writing it only where its contents may differ
        (a window moved on by whole periods of the line's layout has the same matrices; each
        ``from_numpy`` is a Taichi launch, ≈ 1 ms of Python). The output rows and snapshots
        are written by the kernel before they are read, so they are never refilled."""
        import taichi as ti
        np_real = np.float64 if real == ti.f64 else np.float32
        out = {}
        for a in arrays_of("advance"):
            data = np.asarray(given[a.name] if a.name in given else a.fill(sources))
            if a.kind == LANES:
                data = sources.slots.to_lanes(data)
            data = data.astype(np_real if a.kind in (LANES, REAL) else np.int32)
            old = self.held.get(a.name)
            if old is not None and old[0].shape == data.shape:
                nd = old[1]
                if a.name not in _KERNEL_OUTPUTS and (old[2] or not np.array_equal(old[0], data)):
                    nd.from_numpy(data)
            else:
                nd = (ti.Vector.ndarray(data.shape[2], real, shape=data.shape[:2]) if a.kind == LANES else
                      ti.ndarray(dtype=real if a.kind == REAL else ti.i32, shape=data.shape))
                nd.from_numpy(data)
            self.held[a.name] = (data, nd, a.name in _KERNEL_WRITES)
            out[a.name] = nd
        return out

    def _kernels(self, model):
        work = model.n_instances * self.plan.n_steps
        backend, consts, tier = _layout(model, self.config, work if self.tier is None else math.inf)
        self.tier = tier if self.tier is None else self.tier
        self.meta.update(backend=backend.arch, layout="lanes" if self.lanes > 1 else "scalar", lanes=self.lanes,
                         tier=self.tier.name)
        return backend, consts, _kernels(consts, self.lanes, backend, self.tier.cfg_optimization)

    @property
    def lanes(self) -> int:
        return self.tier.lanes

    def run(self, model, state, seg: Segment, alive, failed):
        """``seg.n_steps`` steps from global step ``seg.step0`` on ``model`` (the window) from
        ``state``: the segment's samples (N, n, …), the end state, alive and failed_step (N,),
        and its beam snapshots on the window's nodes (N, m, n_nodes of the window; None
        without ``config.snapshot_every``), taken at the samples whose index is a multiple of
        ``snapshot_every`` as on the whole line."""
        import taichi as ti
        plan = self.plan
        backend, consts, kern = self._kernels(model)
        slots = _slots(model, self.lanes)
        snap_every = max(int(self.config.snapshot_every), 0)
        per_launch = _launch_steps(self.config, plan, snap_every)
        n_rec = per_launch // plan.rec_every
        sources = ArraySources(model, tuple(state), slots, plan.dt, n_rec, n_rec // snap_every + 1 if snap_every else 1)
        given = {"alive": alive[slots.slots].astype(np.int32), "failed_step": failed[slots.slots].astype(np.int32)}
        pack = kern.advance_arrays(**self._arrays(sources, kern.real, given))
        base = Launch(n_steps=0, step0=0, t_start=plan.t_start, dt=plan.dt, stride=_stride(backend, slots.n_groups),
                      record=True, rec_every=plan.rec_every, snapshot=snap_every > 0, snap_every=max(snap_every, 1))
        launches = _Launches(model, plan, kern, pack, slots, base, per_launch)
        row = OutputRow(model.n_contacts)
        rec = {k: [] for k in CHANNELS}
        snaps = []
        done, end = seg.step0, seg.step0 + seg.n_steps
        while done < end:
            steps = min(per_launch, end - done)
            t0 = time.perf_counter()
            with compile_options(self.tier):     # the first launch compiles (or loads) with the tier's option
                launches.launch(steps, done)
            ti.sync()
            if "compile_s" not in self.meta:
                self.meta["compile_s"] = time.perf_counter() - t0
                lanecache.mark_compiled(_tier_key(consts, self.tier, backend))
            n_rows = (done + steps) // plan.rec_every - done // plan.rec_every
            row.append_rows(pack["out"].to_numpy()[slots.first, :n_rows], rec)
            if snap_every:
                m = ((done + steps) // plan.rec_every) // snap_every - (done // plan.rec_every) // snap_every
                snaps.append(pack["snap"].to_numpy()[slots.first, :m])
            done += steps
        new = tuple(slots.from_lanes(pack[name].to_numpy()) for name in ("qp", "vp", "qc", "vc"))
        first = slots.first
        alive_slots, failed_slots = pack["alive"].to_numpy(), pack["failed_step"].to_numpy()
        alive, failed = alive_slots[first] == 1, failed_slots[first].astype(np.int64)
        snap_rows = np.concatenate(snaps, axis=1) if snap_every else None
        return {k: np.stack(v, axis=1) for k, v in rec.items()}, new, alive, failed, snap_rows


_KERNEL_WRITES = ("qp", "vp", "qc", "vc", "w", "x", "alive", "failed_step")
"""Arrays the ``advance`` kernel writes (their held contents are stale after a segment)."""
_KERNEL_OUTPUTS = ("out", "snap")
"""Arrays the kernel writes before it reads them (never refilled)."""
