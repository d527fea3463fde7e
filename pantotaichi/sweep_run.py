"""Chunked execution of a :class:`~pantotaichi.sweep.SweepPlan` (issue 6, item 4).

A sweep of any size runs as consecutive chunks of ``settings.chunk_size`` instances:
``build_model`` + ``simulate`` per chunk, rows handed to the sinks, then the chunk's model
and results are dropped. Peak memory is therefore set by the chunk, not by the sweep
(measured in docs/cli.md, ``benchmarks/sweep_memory.py``). Ctrl-C (KeyboardInterrupt)
stops at once; the chunks finished before it are kept and reported as interrupted.
"""
from __future__ import annotations

import itertools
import time
from dataclasses import dataclass, field

from . import engines
from .model import build_model
from .sweep import SweepPlan
from .sweep_checks import check_stability, chunk_parameters, extreme_instances
from .sweep_io import result_row


@dataclass
class SweepOutcome:
    """What a sweep did: counts, the first rows (for a table), timing, interruption."""

    n_total: int
    n_done: int = 0
    n_diverged: int = 0
    n_chunks: int = 0
    interrupted: bool = False
    wall_s: float = 0.0           # [s]
    preview: list = field(default_factory=list)   # first ``preview_rows`` rows

    def summary(self) -> dict:
        return {"n_total": self.n_total, "n_done": self.n_done, "n_diverged": self.n_diverged,
                "n_chunks": self.n_chunks, "interrupted": self.interrupted, "wall_s": self.wall_s}


def chunks(plan: SweepPlan):
    """(first instance index, [InstanceSpec, ...]) per chunk, in sweep order."""
    size = plan.settings.chunk_size
    specs = plan.iter_specs()
    start = 0
    while True:
        block = list(itertools.islice(specs, size))
        if not block:
            return
        yield start, block
        start += len(block)


def steps_per_instance(plan: SweepPlan) -> int:
    """Time steps each instance takes (the unit of progress); 1 for the reference path."""
    if plan.settings.engine == "reference":
        return 1
    from .engines.common import step_plan
    return step_plan(plan.settings.timeline(), plan.settings.dt).n_steps


def run_chunk(plan: SweepPlan, first: int, specs: list, progress=None, archive=None) -> list:
    """Simulate one chunk; returns its rows. ``progress(done_steps)`` per block of steps.

    ``archive``: an :class:`~pantotaichi.io.mcap_io.ArchiveWriter`; histories stream into it
    as the engine produces them, and each instance is marked done after the chunk.
    """
    s = plan.settings
    model = build_model(specs, chunk_parameters(plan, specs), s.variant, s.elements_per_span, s.timeline())
    keys = list(range(first, first + len(specs)))
    on_chunk = archive.chunk_sink(model, keys) if archive is not None else None
    if s.engine == "reference":
        results = engines.simulate(model, engine="reference", on_chunk=on_chunk)
    else:
        # The probe checked each axis's ends; combinations of them (e.g. max kb at max
        # speed) can only show up in a chunk, so its own extreme instances are rechecked.
        check_stability(model.subset(extreme_instances(model)), s.dt)
        results = engines.simulate(model, engine=s.engine, config=s.engine_config(archive is not None),
                                   progress=(lambda done, total: progress(done)) if progress else None,
                                   on_chunk=on_chunk)
    if archive is not None:
        for key, r in zip(keys, results):
            r.meta.update(instance=key, key=key)
            archive.mark_done(key, r)
    return [result_row(key, model.specs[j], r) for j, (key, r) in enumerate(zip(keys, results))]


def run_sweep(plan: SweepPlan, sink, progress=None, preview_rows: int = 50, archive=None) -> SweepOutcome:
    """Run every chunk of ``plan``, streaming rows to ``sink.write(rows)``.

    ``archive`` (optional MCAP writer, see :func:`run_chunk`) receives the histories.
    ``progress(done, total)`` is called per block of engine steps with counts of
    instance-steps (so the bar and its ETA move evenly across chunks). A
    KeyboardInterrupt ends the sweep after the last finished chunk: the outcome says
    ``interrupted`` and the caller decides what to keep.
    """
    out = SweepOutcome(plan.n_instances)
    n_steps = steps_per_instance(plan)
    total = plan.n_instances * n_steps
    t0 = time.perf_counter()
    try:
        for first, specs in chunks(plan):
            base = first * n_steps
            tick = (lambda done, b=base, k=len(specs): progress(b + k * done, total)) if progress else None
            rows = run_chunk(plan, first, specs, tick, archive)
            sink.write(rows)
            out.n_done += len(rows)
            out.n_diverged += sum(r["status"] != "ok" for r in rows)
            out.n_chunks += 1
            room = preview_rows - len(out.preview)
            if room > 0:
                out.preview.extend(rows[:room])
            if progress:
                progress(out.n_done * n_steps, total)
    except KeyboardInterrupt:
        out.interrupted = True
    out.wall_s = time.perf_counter() - t0
    return out
