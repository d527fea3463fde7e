"""The ensemble engines on a sliding window of spans (``EngineConfig.window``; issue 19 item 4,
docs/scheme.md "Sliding window"; the geometry is ``model/window.py``).

The instances are run in groups of one speed (instances at different speeds leave a common
window at different rates: each group gets its own windows, and the groups' histories are put
back in the ensemble's order). A group's run is cut into the segments of
:func:`~pantotaichi.model.window.plan_segments`; each segment is one engine run on the window's
model from the state the last one left, with the global step numbers (so every step is at the
time it has on the whole line), and its samples join the run's histories (contact positions
moved back to the whole line's mesh coordinates). The cost per step is that of the window's
dofs, whatever the line's length.

Live chunks: an ensemble of one speed hands ``on_chunk`` each segment's samples as it is done
(the contacts' channels; ``chunk["t"]`` the samples' times), like the engines on the whole line;
an ensemble of several speeds runs its groups one after another, so it hands over the whole
run once at the end (like the reference path). Beam snapshots have the whole line's nodes,
NaN at those the window of their time does not hold (nodes ahead not yet integrated, behind
dropped). The reference path always runs the whole line.
"""
from __future__ import annotations

import time

import numpy as np

from ..model import dynamics
from ..model.state import State
from ..model.window import WindowSize, carve, dof_range, move_state, plan_segments
from .common import CHANNELS, build_results, chunk_from_results
from .divergence import reason


def window_size(config) -> WindowSize:
    """The :class:`WindowSize` of ``config`` (``window_behind``, ``window_ahead``, ``window_shift``)."""
    return WindowSize(config.window_behind, config.window_ahead, config.window_shift)


def simulate_windowed(model, engine: str, config, *, extended: bool = False, progress=None, on_chunk=None,
                      plan=None) -> list:
    """Every instance of ``model`` on a sliding window (module doc) with ``engine`` (taichi |
    numpy), the step ``plan``; one :class:`~pantotaichi.result.Result` each, like
    ``engines.simulate``. The stability check (``config.check_stability``) runs on each speed
    group's first window."""
    size = window_size(config)
    speeds, group = np.unique(model.speed, return_inverse=True)
    runner = _STEPPERS[engine](config, plan)
    n, start, cpu0 = model.n_instances, time.perf_counter(), time.process_time()
    rec = {}
    diverged, failed = np.zeros(n, bool), np.zeros(n, np.int64)
    n_segments, dofs, snaps = 0, [], None
    snap_every = max(int(config.snapshot_every), 0)
    live = _LiveChunks(model, on_chunk, snap_every) if on_chunk is not None and len(speeds) == 1 else None
    for gi in range(len(speeds)):
        idx = np.flatnonzero(group == gi)
        tick = None if progress is None else (lambda done, g=gi: progress(g * plan.n_steps + done,
                                                                           len(speeds) * plan.n_steps))
        out = _run_group(model.subset(idx), runner, plan, size, config, tick, live)
        for key, value in out["rec"].items():
            rec.setdefault(key, np.empty((n,) + value.shape[1:], value.dtype))[idx] = value
        if out["snaps"] is not None:
            if snaps is None:
                snaps = np.empty((n,) + out["snaps"].shape[1:])
            snaps[idx] = out["snaps"]
        diverged[idx], failed[idx] = out["diverged"], out["failed_step"]
        n_segments += out["n_segments"]
        dofs += out["dofs"]
    reasons = [reason(plan.time(k + 1), plan.dt) if d else "" for d, k in zip(diverged, failed)]
    meta = dict(runner.meta, engine=engine, dt=plan.dt, n_instances=n, scheme="imex-heun-trapezoidal", order=2,
                wall_s=time.perf_counter() - start, cpu_s=time.process_time() - cpu0,
                window={"behind": size.behind, "ahead": size.ahead, "shift": size.shift, "segments": n_segments,
                        "max_dofs": int(max(dofs)), "line_dofs": int(model.line.n_dof)})
    results = build_results(model, plan, rec, snaps, snap_every if snaps is not None else 0, diverged, reasons,
                            meta, extended=extended, keep_histories=config.keep_histories)
    if on_chunk is not None and live is None and config.keep_histories:
        on_chunk(chunk_from_results(results))
    return results


class _LiveChunks:
    """``on_chunk`` fed block by block: each call gets the samples (N, n, …) of the channels
    that follow the last ones sent, and the instances' divergence flags so far."""

    def __init__(self, model, on_chunk, snap_every: int = 0):
        self.t, self.sent, self.on_chunk = model.timeline.sample_times(), 0, on_chunk
        self.snap_t, self.sent_snaps = (self.t[::snap_every] if snap_every else None), 0

    def __call__(self, rows: dict, alive, snaps=None) -> None:
        n = rows[CHANNELS[0]].shape[1]
        chunk = {"t": self.t[self.sent:self.sent + n], **{k: rows[k] for k in CHANNELS},
                 "diverged": ~np.asarray(alive, bool)}
        if snaps is not None and snaps.shape[1]:
            m = snaps.shape[1]
            chunk.update(deflection=snaps, deflection_t=self.snap_t[self.sent_snaps:self.sent_snaps + m])
            self.sent_snaps += m
        self.sent += n
        self.on_chunk(chunk)


def _run_group(model, runner, plan, size: WindowSize, config, progress=None, live=None) -> dict:
    """One speed group (``model``: its instances) through its segments: the histories (N, n_t,
    …), the beam snapshots on the whole line's nodes (N, n_snap, n_nodes; NaN at the nodes
    outside the window of their time; None without ``config.snapshot_every``), ``diverged``
    and ``failed_step`` (N,), the segment count and the dofs of each window;
    ``progress(steps done)`` and ``live(rows, alive, snaps)`` (:class:`_LiveChunks`: the
    segment's samples and snapshots, sample 0 with the first segment's) after each segment."""
    segments = plan_segments(model, plan, size)
    first = _first_sample(model)
    rec = {k: [v] for k, v in first.items()}
    snaps = [model.qc_start[:, None, 0::2].copy()] if config.snapshot_every > 0 else None
    n = model.n_instances
    alive, failed = np.ones(n, bool), np.zeros(n, np.int64)
    window = (0, model.line.n_supports - 1)
    state = (model.q_start, np.zeros_like(model.q_start), model.qc_start, np.zeros_like(model.qc_start))
    dofs = []
    for k, seg in enumerate(segments):
        state = move_state(model, state, window, seg.window)
        window = seg.window
        sub, xa = carve(model, *window)
        if k == 0 and config.check_stability:
            from .stability import check_time_step
            check_time_step(sub, plan.dt)
        dofs.append(sub.line.n_dof)
        rows, state, alive, failed, snap_rows = runner.run(sub, state, seg, alive, failed)
        rows["contact_position"] = rows["contact_position"] + xa
        for key in CHANNELS:
            rec[key].append(rows[key])
        if snaps is not None:
            snaps.append(_on_line_nodes(model, window, snap_rows))
        if live is not None:
            live({key: np.concatenate(rec[key][:2], axis=1) if k == 0 else rows[key] for key in CHANNELS}, alive,
                 None if snaps is None else np.concatenate(snaps[:2], axis=1) if k == 0 else snaps[-1])
        if progress is not None:
            progress(seg.step0 + seg.n_steps)
    return {"rec": {k: np.concatenate(v, axis=1) for k, v in rec.items()}, "diverged": ~alive,
            "snaps": None if snaps is None else np.concatenate(snaps, axis=1),
            "failed_step": failed, "n_segments": len(segments), "dofs": dofs}


def _on_line_nodes(model, window: tuple, rows: np.ndarray) -> np.ndarray:
    """Snapshots on a window's nodes (N, m, n_w) put on the whole line's nodes (N, m, n_nodes),
    NaN outside the window (nodes not integrated then)."""
    d0, _ = dof_range(model.line, *window)
    out = np.full(rows.shape[:2] + (model.line.n_dof // 2,), np.nan)
    out[:, :, d0 // 2:d0 // 2 + rows.shape[2]] = rows
    return out


def _first_sample(model) -> dict:
    """Sample 0 (N, 1, …) from the start state, as every engine records it."""
    o = dynamics.outputs(model, State.at_rest(model.q_start, model.qc_start), model.timeline.t_start)
    return {k: np.asarray(o[k])[:, None] for k in CHANNELS}


class _NumpyRunner:
    """Segments on the numpy engine (``numpy_engine.imex_step`` on the window's model)."""

    meta = {"backend": "numpy", "precision": "f64", "compile_s": 0.0}

    def __init__(self, config, plan):
        self.config, self.plan = config, plan

    def run(self, model, state, seg, alive, failed):
        """``seg.n_steps`` steps from global step ``seg.step0``: the samples of the segment
        (N, n, …), the end state, alive and failed_step (N,), the beam snapshots on the window's
        nodes (N, m, n_nodes; None without ``config.snapshot_every``)."""
        from .divergence import diverged
        from .numpy_engine import BeamSolver, imex_step
        plan, cfg = self.plan, self.config
        solver = BeamSolver(model, plan.dt)
        st = State(*(np.array(a, copy=True) for a in state))
        alive, failed = alive.copy(), failed.copy()
        rec = {k: [] for k in CHANNELS}
        snap_every, snaps = max(int(cfg.snapshot_every), 0), []
        for step in range(seg.step0, seg.step0 + seg.n_steps):
            t = plan.time(step)
            new, c2 = imex_step(model, solver, st, t, plan.dt)
            bad = alive & diverged(new.q_p, new.v_p, new.q_c, c2.F, cfg.divergence_force)
            failed[bad] = step
            alive &= ~bad
            keep = ~alive            # a stopped instance keeps its last finite state
            st = State(*(np.where(keep[:, None], old, nw) for old, nw in zip(st, new)))
            if (step + 1) % plan.rec_every == 0:
                o = dynamics.outputs(model, st, t + plan.dt)
                for k in CHANNELS:
                    rec[k].append(np.asarray(o[k]))
                if snap_every and ((step + 1) // plan.rec_every) % snap_every == 0:
                    snaps.append(st.q_c[:, 0::2].copy())
        snap_rows = (np.stack(snaps, axis=1) if snaps else np.empty((model.n_instances, 0, model.line.n_dof // 2))) \
            if snap_every else None
        return {k: np.stack(v, axis=1) for k, v in rec.items()}, tuple(st), alive, failed, snap_rows


_STEPPERS = {"numpy": _NumpyRunner}


def _taichi_runner(config, plan):
    from .window_taichi import TaichiRunner
    return TaichiRunner(config, plan)


_STEPPERS["taichi"] = _taichi_runner
