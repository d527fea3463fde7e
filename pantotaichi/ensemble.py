"""One ensemble runner: specs in chunks → models on one line → ``simulate`` → results.

Sweeps, studies and archives all run a list of :class:`~pantotaichi.model.InstanceSpec`
the same way: in chunks of at most ``chunk_size`` instances (memory is set by the chunk,
not by the ensemble), every chunk built on a line as long as the whole ensemble needs
(``build_model(..., n_spans=...)``), so an instance's result never depends on which
chunk it ran in, then one ``simulate`` call per chunk.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Callable, Iterable, Iterator, Optional

from . import engines
from .model import Timeline, build_model
from .model.build import line_spans
from .params import Parameters


@dataclass(frozen=True)
class EnsembleSetup:
    """What every chunk of an ensemble shares: parameters, pantograph variant, mesh, protocol,
    engine and its settings (``None``: the engine's defaults)."""

    params: Parameters = field(default_factory=Parameters)
    variant: str = "multibody"
    elements_per_span: int = 4
    timeline: Timeline = field(default_factory=Timeline)
    engine: str = "taichi"
    config: object = None
    chunk_size: int = 2048

    def spans_for(self, specs: Iterable) -> int:
        """Spans of line the whole of ``specs`` needs (its fastest instance, largest l0)."""
        resolved = [s.resolved(self.params) for s in specs]
        return line_spans(self.params, self.timeline, self.variant, max(s.speed for s in resolved),
                          max(s.l0 for s in resolved))


def chunks(specs: Iterable, size: int) -> Iterator[tuple[int, list]]:
    """(index of the first instance, [spec, ...]) per chunk of at most ``size``, in order."""
    it = iter(specs)
    start = 0
    while True:
        block = list(itertools.islice(it, size))
        if not block:
            return
        yield start, block
        start += len(block)


def built_chunks(setup: EnsembleSetup, specs: Iterable, n_spans: Optional[int] = None) -> Iterator[tuple]:
    """(keys, model) per chunk of ``specs``, every model on the line of the whole ensemble.

    ``n_spans``: that line's length; computed from ``specs`` when None (a lazy sweep passes
    it, computed from its axes, so the specs are never materialised).
    """
    if n_spans is None:
        specs = list(specs)
        n_spans = setup.spans_for(specs)
    for first, block in chunks(specs, setup.chunk_size):
        yield range(first, first + len(block)), build_model(block, setup.params, setup.variant,
                                                            setup.elements_per_span, setup.timeline,
                                                            n_spans=n_spans)


def subset_chunks(model, keys: list, size: int) -> Iterator[tuple]:
    """(keys, model.subset(keys)) per chunk of at most ``size`` of an already built model."""
    for start in range(0, len(keys), max(size, 1)):
        part = list(keys[start:start + size])
        yield part, model.subset(part)


def iter_ensemble(setup: EnsembleSetup, models: Iterable, *, progress: Optional[Callable] = None,
                  live: Optional[Callable] = None, extended: bool = False) -> Iterator[tuple]:
    """Simulate each (keys, model) of ``models``; yields (keys, model, results).

    ``progress(keys, done, total)`` per block of engine steps; ``live(keys, model)`` may
    return the chunk's ``on_chunk`` callback (live streaming, archives).
    """
    for keys, model in models:
        on_chunk = live(keys, model) if live is not None else None
        tick = None
        if progress is not None:
            def tick(done, total, keys=keys):
                progress(keys, done, total)
        yield keys, model, engines.simulate(model, engine=setup.engine, config=setup.config,
                                            extended=extended, progress=tick, on_chunk=on_chunk)


def run_ensemble(setup: EnsembleSetup, specs: Iterable, **kw) -> list:
    """Results of every instance of ``specs``, in order (chunked, on one line)."""
    out = []
    for _, _, results in iter_ensemble(setup, built_chunks(setup, specs), **kw):
        out.extend(results)
    return out
