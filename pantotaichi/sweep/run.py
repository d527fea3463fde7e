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

from ..ensemble import EnsembleSetup, Prepared, built_chunks, iter_ensemble
from ..params import params_hash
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
    interrupt: BaseException | None = None   # the KeyboardInterrupt (or subclass) that stopped it
    wall_s: float = 0.0           # [s]
    preview: list = field(default_factory=list)   # first ``preview_rows`` rows

    def summary(self) -> dict:
        return {"n_total": self.n_total, "n_done": self.n_done, "n_diverged": self.n_diverged,
                "n_chunks": self.n_chunks, "interrupted": self.interrupted, "wall_s": self.wall_s}


def steps_per_instance(plan) -> int:
    """Time steps each instance takes (the unit of progress); 1 for the reference path."""
    return plan.steps.n_steps if plan.steps is not None else 1


def ensemble_setup(plan, params, archived: bool = False) -> Prepared:
    """The prepared ensemble of one block (parameter set ``params``) of ``plan``: its settings
    and step plan are the plan's (``archived``: keep histories for the archive)."""
    s = plan.settings
    setup = EnsembleSetup(params, s.variant, s.elements_per_span, s.timeline(), s.engine, s.engine_config(archived))
    return Prepared(setup, plan.steps)


def block_extra(plan, block) -> dict:
    """What each instance of a block records beside its spec: the hash of its parameter set
    and, in a sweep over shared parameters, the block's values of them."""
    extra = {"params_hash": params_hash(block.params)}
    if block.shared:
        extra["shared"] = dict(block.shared)
    return extra


def run_block(plan, block, progress=None, archive=None):
    """Run one block (one parameter set) chunk by chunk; yields the rows of each chunk.

    ``progress(first_key, n, done_steps)`` per block of engine steps; ``archive``: see
    :func:`run_sweep` (fed by the ensemble runner, instance keys offset by the block's first).
    """
    setup = ensemble_setup(plan, block.params, archive is not None)
    extra = block_extra(plan, block)
    tick = (lambda keys, done, total: progress(block.first + keys[0], len(keys), done)) if progress else None
    sink = archive.feed(block.first, extra) if archive is not None else None
    models = built_chunks(setup, plan.iter_specs(), sweep_line_spans(plan, block.params))
    for keys, model, results in iter_ensemble(setup, models, progress=tick, sink=sink):
        yield chunk_rows(block, [block.first + k for k in keys], model.specs, results, extra)


def chunk_rows(block, keys, specs, results, extra) -> list:
    """The output rows of a finished chunk: resolved spec, indices, shared values, hash."""
    return [dict(result_row(key, spec, r), **block.shared, params_hash=extra["params_hash"])
            for key, spec, r in zip(keys, specs, results)]


def record_chunk(out: SweepOutcome, sink, rows: list, preview_rows: int) -> None:
    """Hand a finished chunk's rows to the sink and count them in the outcome."""
    sink.write(rows)
    out.n_done += len(rows)
    out.n_diverged += sum(r["status"] != "ok" for r in rows)
    out.n_chunks += 1
    room = preview_rows - len(out.preview)
    if room > 0:
        out.preview.extend(rows[:room])


def run_sweep(plan, sink, progress=None, preview_rows: int = 50, archive=None, executor=None) -> SweepOutcome:
    """Run every block of ``plan`` chunk by chunk, streaming rows to ``sink.write(rows)``.

    ``executor``: None runs here; a :class:`~pantotaichi.sweep.dask_run.DaskExecutor` (entered)
    runs the chunks on a Dask cluster with the same outputs, in the same order.
    ``archive``: an :class:`~pantotaichi.io.mcap_io.ArchiveWriter`; histories stream into it
    as the engine produces them, and each instance is marked done after its chunk.
    ``progress(done, total)`` is called per block of engine steps with counts of
    instance-steps (so the bar and its ETA move evenly across chunks). A
    KeyboardInterrupt ends the sweep after the last finished chunk: the outcome says
    ``interrupted`` and the caller decides what to keep.
    """
    if executor is not None:
        return executor.run(plan, sink, progress, preview_rows, archive)
    out = SweepOutcome(plan.n_instances)
    n_steps = steps_per_instance(plan)
    total = plan.n_instances * n_steps
    tick = (lambda first, n, done: progress(first * n_steps + n * done, total)) if progress else None
    t0 = time.perf_counter()
    try:
        for block in plan.blocks():
            for rows in run_block(plan, block, tick, archive):
                record_chunk(out, sink, rows, preview_rows)
                if progress:
                    progress(out.n_done * n_steps, total)
    except KeyboardInterrupt as exc:
        out.interrupted, out.interrupt = True, exc
    out.wall_s = time.perf_counter() - t0
    return out
