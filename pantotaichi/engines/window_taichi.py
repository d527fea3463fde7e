"""Segments of a sliding-window run on the Taichi engine (``engines/window.py``): the
``advance`` kernel on each window's model, with the engine's own allocation, lane slots and
launch struct (``taichi_engine.py``, ``taichi_kernels/arrays.py``). The line is a runtime value
of the kernels, so every window reuses the one compiled kernel; each segment allocates its
window's arrays (and banded factors) anew."""
from __future__ import annotations

import math

import numpy as np

from ..model.window import Segment
from .common import CHANNELS
from .taichi_engine import _kernels, _layout, _slots, _stride
from .taichi_kernels.arrays import ArraySources, Launch, allocate
from .taichi_kernels.layout import OutputRow


class TaichiRunner:
    """Runs the segments of one windowed run (``config``, the step ``plan``) in Taichi; the
    lane width is chosen once, on the first window (``taichi_engine._layout``)."""

    def __init__(self, config, plan):
        self.config, self.plan = config, plan
        self.lanes = None
        self.meta = {"precision": config.precision}

    def _kernels(self, model):
        work = model.n_instances * self.plan.n_steps
        backend, consts, lanes = _layout(model, self.config, work if self.lanes is None else math.inf)
        self.lanes = lanes if self.lanes is None else self.lanes
        self.meta.update(backend=backend.arch, layout="lanes" if self.lanes > 1 else "scalar", lanes=self.lanes)
        return backend, _kernels(consts, self.lanes, backend)

    def run(self, model, state, seg: Segment, alive, failed):
        """``seg.n_steps`` steps from global step ``seg.step0`` on ``model`` (the window) from
        ``state``: the segment's samples (N, n, …), the end state, alive and failed_step (N,)."""
        import taichi as ti
        plan = self.plan
        backend, kern = self._kernels(model)
        slots = _slots(model, self.lanes)
        per_launch = max(plan.rec_every, (max(self.config.steps_per_launch, 1) // plan.rec_every) * plan.rec_every)
        sources = ArraySources(model, tuple(state), slots, plan.dt, per_launch // plan.rec_every, 1)
        arrays = allocate("advance", sources, kern.real)
        arrays["alive"].from_numpy(alive[slots.slots].astype(np.int32))
        arrays["failed_step"].from_numpy(failed[slots.slots].astype(np.int32))
        pack = kern.advance_arrays(**arrays)
        base = Launch(n_steps=0, step0=0, t_start=plan.t_start, dt=plan.dt, stride=_stride(backend, slots.n_groups),
                      record=True, rec_every=plan.rec_every)
        struct = kern.launch(**base.values())
        row = OutputRow(model.n_contacts)
        rec = {k: [] for k in CHANNELS}
        done, end = seg.step0, seg.step0 + seg.n_steps
        while done < end:
            steps = min(per_launch, end - done)
            struct.n_steps, struct.step0, struct.sample0 = steps, done, done // plan.rec_every + 1
            kern.advance(pack, struct)
            ti.sync()
            n_rows = (done + steps) // plan.rec_every - done // plan.rec_every
            row.append_rows(pack["out"].to_numpy()[slots.first, :n_rows], rec)
            done += steps
        new = tuple(slots.from_lanes(pack[name].to_numpy()) for name in ("qp", "vp", "qc", "vc"))
        first = slots.first
        alive = pack["alive"].to_numpy()[first] == 1
        failed = pack["failed_step"].to_numpy()[first].astype(np.int64)
        return {k: np.stack(v, axis=1) for k, v in rec.items()}, new, alive, failed
