"""Pieces shared by the ensemble engines: step plan, result assembly, live chunks (their shared
divergence criterion is :mod:`.divergence`)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..result import Result, diverged_result

CHANNELS = ("strip_force", "pitch", "strip_height", "contact_position", "friction")


@dataclass(frozen=True)
class StepPlan:
    """Fixed-step schedule: n_steps of dt from t_start; a sample every ``rec_every`` steps."""

    t_start: float
    dt: float
    n_steps: int
    rec_every: int
    n_samples: int

    def time(self, step: int) -> float:
        return self.t_start + step * self.dt


def check_step(timeline, dt: float) -> int:
    """Steps per output sample; one-line ``ValueError`` unless dt [s] divides the output interval."""
    if not dt > 0:
        raise ValueError(f"dt must be > 0, got {dt}")
    interval = 1.0 / timeline.sample_rate
    ratio = interval / dt
    rec_every = int(round(ratio))
    if rec_every < 1 or abs(ratio - rec_every) > 1e-9 * ratio:
        raise ValueError(f"dt = {dt:g} s must divide the output interval {interval:g} s")
    return rec_every


def step_plan(timeline, dt: float) -> StepPlan:
    """Check that dt divides the output interval and the run length; build the plan."""
    rec_every = check_step(timeline, dt)
    n_samples = timeline.n_samples
    return StepPlan(timeline.t_start, dt, (n_samples - 1) * rec_every, rec_every, n_samples)


def build_results(model, plan: StepPlan, rec: dict, snaps: np.ndarray, snap_every: int,
                  status: np.ndarray, reasons: list, meta: dict, *, extended: bool = False,
                  keep_histories: bool = True) -> list:
    """Result objects from recorded arrays: rec[ch] (N, n_t, ...), snaps (N, n_snap, n_nodes).

    With ``keep_histories=False`` only the indices are kept (histories become empty), so a
    sweep's memory is bounded by one chunk.
    """
    t = model.timeline.sample_times()
    node_x = model.line.node_x
    snap_t = t[::snap_every] if snap_every > 0 else np.empty(0)
    out = []
    for i in range(model.n_instances):
        m = dict(meta, spec=model.specs[i].as_dict(), variant=model.variant, instance=i)
        if status[i]:
            out.append(diverged_result(m, reasons[i], model.n_contacts, len(node_x)))
            continue
        r = Result(t, rec["strip_force"][i], rec["pitch"][i], rec["strip_height"][i],
                   rec["contact_position"][i], rec["friction"][i], snap_t,
                   snaps[i] if snaps is not None else np.empty((0, len(node_x))), node_x, meta=m)
        r.compute_indices(model.timeline.window_start, model.timeline.sample_rate, extended)
        if not keep_histories:
            r = _indices_only(r)
        out.append(r)
    return out


def _indices_only(r: Result) -> Result:
    e = np.empty((0,))
    k = r.strip_force.shape[1]
    return Result(e, np.empty((0, k)), e, np.empty((0, k)), np.empty((0, k)), np.empty((0, k)), e,
                  np.empty((0, r.deflection.shape[1] if r.deflection.ndim == 2 else 0)), r.node_x,
                  r.indices, r.meta, r.status)


class ChunkEmitter:
    """Hands newly recorded samples to ``on_chunk`` as the engine advances (live streaming).

    Each call receives a dict: ``t`` (n,) sample times [s]; every channel of
    :data:`CHANNELS` as (N, n, ...); ``deflection_t`` (m,) and ``deflection`` (N, m, n_nodes)
    for the beam snapshots taken in the chunk; ``diverged`` (N,) bool flags so far.
    ``rec`` holds lists of per-sample arrays (N, ...); ``snaps`` a list of (N, n_nodes).
    """

    def __init__(self, model, on_chunk):
        self.on_chunk = on_chunk
        self.t = model.timeline.sample_times()
        self.sent = 0
        self.sent_snaps = 0

    def emit(self, rec: dict, snaps, diverged, snap_times=None):
        if self.on_chunk is None:
            return
        n = len(rec[CHANNELS[0]])
        chunk = {"t": self.t[self.sent:n]}
        for key in CHANNELS:
            chunk[key] = np.stack(rec[key][self.sent:n], axis=1)
        if snaps is not None and len(snaps) > self.sent_snaps:
            m = len(snaps)
            chunk["deflection"] = np.stack(snaps[self.sent_snaps:m], axis=1)
            chunk["deflection_t"] = snap_times[self.sent_snaps:m] if snap_times is not None else None
            self.sent_snaps = m
        chunk["diverged"] = np.array(diverged, copy=True)
        self.sent = n
        self.on_chunk(chunk)


def chunk_from_results(results: list) -> dict:
    """One chunk holding whole results (engines without live chunks, e.g. the reference)."""
    ok = [r for r in results if r.status == "ok"]
    ref = ok[0] if ok else results[0]
    chunk = {"t": ref.t, "deflection_t": ref.deflection_t,
             "diverged": np.array([r.status != "ok" for r in results])}
    for key in CHANNELS:
        chunk[key] = np.stack([getattr(r, key) if r.status == "ok" else np.full_like(getattr(ref, key), np.nan)
                               for r in results])
    chunk["deflection"] = np.stack([r.deflection if r.status == "ok" else np.full_like(ref.deflection, np.nan)
                                    for r in results])
    return chunk
