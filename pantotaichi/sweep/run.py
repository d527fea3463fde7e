"""Chunked execution of a :class:`~pantotaichi.sweep.plan.SweepPlan`.

A sweep of any size runs as consecutive chunks of ``settings.chunk_size`` instances through
the one ensemble runner (:mod:`pantotaichi.ensemble`: every chunk on the line of the whole
sweep), rows handed to the sinks, then the chunk's model and results are dropped. Peak
memory is therefore set by the chunk, not by the sweep (measured in docs/cli.md,
``benchmarks/sweep_memory.py``). Ctrl-C (KeyboardInterrupt) stops at once; the chunks
finished before it are kept and reported as interrupted.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

from ..engines.common import step_plan
from ..ensemble import EnsembleSetup, built_chunks, iter_ensemble
from .checks import sweep_line_spans
from .sinks import result_row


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


def steps_per_instance(plan) -> int:
    """Time steps each instance takes (the unit of progress); 1 for the reference path."""
    if plan.settings.engine == "reference":
        return 1
    return step_plan(plan.settings.timeline(), plan.settings.dt).n_steps


def ensemble_setup(plan, archived: bool = False) -> EnsembleSetup:
    """The ensemble runner's setup of a sweep (``archived``: keep histories for the archive)."""
    s = plan.settings
    config = s.engine_config(archived) if s.engine != "reference" else None
    return EnsembleSetup(plan.params, s.variant, s.elements_per_span, s.timeline(), s.engine, config,
                         s.chunk_size)


def run_sweep(plan, sink, progress=None, preview_rows: int = 50, archive=None) -> SweepOutcome:
    """Run every chunk of ``plan``, streaming rows to ``sink.write(rows)``.

    ``archive``: an :class:`~pantotaichi.io.mcap_io.ArchiveWriter`; histories stream into it
    as the engine produces them, and each instance is marked done after its chunk.
    ``progress(done, total)`` is called per block of engine steps with counts of
    instance-steps (so the bar and its ETA move evenly across chunks). A
    KeyboardInterrupt ends the sweep after the last finished chunk: the outcome says
    ``interrupted`` and the caller decides what to keep.
    """
    out = SweepOutcome(plan.n_instances)
    n_steps = steps_per_instance(plan)
    total = plan.n_instances * n_steps
    setup = ensemble_setup(plan, archive is not None)
    tick = None
    if progress is not None:
        def tick(keys, done, _total):
            progress(keys[0] * n_steps + len(keys) * done, total)
    live = (lambda keys, model: archive.chunk_sink(model, list(keys))) if archive is not None else None
    t0 = time.perf_counter()
    try:
        models = built_chunks(setup, plan.iter_specs(), sweep_line_spans(plan))
        for keys, model, results in iter_ensemble(setup, models, progress=tick, live=live):
            if archive is not None:
                for key, r in zip(keys, results):
                    r.meta.update(instance=key, key=key)
                    archive.mark_done(key, r)
            rows = [result_row(key, model.specs[j], r) for j, (key, r) in enumerate(zip(keys, results))]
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
