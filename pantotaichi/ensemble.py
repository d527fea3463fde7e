"""One ensemble runner: specs in chunks → models on one line → ``simulate`` → results → sinks.

``run``, sweeps, studies and calibrations all run their instances here, the same way:

1. :func:`prepare` checks the settings against the engine once, resolves ``dt = "auto"``
   once for the whole ensemble (on the instances it is given as probes: every chunk then
   runs with the same step, so a result never depends on its chunk) and builds the step
   plan once (:class:`Prepared`);
2. the instances go in chunks of at most ``config.chunk_size`` (memory is set by the chunk,
   not by the ensemble), every chunk built on a line as long as the whole ensemble needs
   (``build_model(..., n_spans=...)``), or cut from an already built model
   (:func:`subset_chunks`);
3. one ``engines.simulate`` call per chunk; its live samples and its finished results go to
   an optional *sink* (an archive: :class:`pantotaichi.io.mcap_io.ArchiveFeed`), which has
   ``open_chunk(keys, model) -> on_chunk | None``, ``chunk_done(keys, results)`` and
   ``copy_finished(key, result)`` (a result kept from an earlier, interrupted run).

:func:`run_model` adds resume and batching for an already built model (``pantotaichi run``);
io only writes and reads: :func:`run_archived` composes the archive sink with the runner.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass, field, replace
from typing import Callable, Iterable, Iterator, Optional

from . import engines
from .config import EngineConfig
from .inputs import check_fields, setting
from .model import Timeline, build_model
from .model.build import line_spans
from .params import Parameters, Range


MESH_RANGE = Range(1, 64)
"""Valid beam elements per span (the paper's 4; Table 3's convergence check 8)."""


@dataclass(frozen=True)
class EnsembleSetup:
    """What every chunk of an ensemble shares: parameters, pantograph variant, mesh, protocol,
    engine and its settings (:class:`~pantotaichi.config.EngineConfig`, which holds the chunk
    size). The engine and its settings are checked against each other, and the mesh, the protocol
    and (a numeric) dt against their ranges and the output interval, when the setup is made."""

    params: Parameters = field(default_factory=Parameters)
    variant: str = "multibody"
    elements_per_span: int = setting(4, "", "beam elements per span (64: 12.5 cm elements on an 8 m span, "
                                     "finer than the 0.25 m spacing of the friction and irregularity fields)",
                                     MESH_RANGE, integer=True)
    timeline: Timeline = field(default_factory=Timeline)
    engine: str = "taichi"
    config: EngineConfig = field(default_factory=EngineConfig)

    def __post_init__(self):
        if self.config is None:
            object.__setattr__(self, "config", EngineConfig())
        if not isinstance(self.config, EngineConfig):
            raise TypeError(f"EnsembleSetup.config must be an EngineConfig, got {type(self.config).__name__}")
        self.config.check_engine(self.engine)
        check_fields(self)
        self.timeline.validate()
        if self.engine != "reference" and not self.config.auto_dt:
            from .engines.common import check_step
            check_step(self.timeline, self.config.dt)    # dt divides the output interval: before any build

    @classmethod
    def for_model(cls, model, engine: str = "taichi", config: EngineConfig | None = None) -> "EnsembleSetup":
        """The setup an already built ``model`` was made with (its parameters, variant, mesh and
        protocol), run by ``engine`` with ``config``."""
        return cls(model.params, model.variant, model.meta.get("elements_per_span", 4), model.timeline, engine,
                   config)

    @property
    def chunk_size(self) -> int:
        """Most instances per ``simulate`` call (``config.chunk_size``)."""
        return self.config.chunk_size

    def spans_for(self, specs: Iterable) -> int:
        """Spans of line the whole of ``specs`` needs (its fastest instance, largest l0)."""
        resolved = [s.resolved(self.params) for s in specs]
        return line_spans(self.params, self.timeline, self.variant, max(s.speed for s in resolved),
                          max(s.l0 for s in resolved))


@dataclass(frozen=True)
class Prepared:
    """An ensemble ready to run: its setup with a numeric dt, the step plan of its timeline
    (None on the reference path) and what ``dt = "auto"`` chose (None when dt was given)."""

    setup: EnsembleSetup
    plan: object = None            # engines.common.StepPlan
    dt_choice: object = None       # engines.autodt.StepChoice

    def plan_for(self, model):
        """The step plan of ``model`` (this one when the model runs this setup's timeline)."""
        if self.plan is not None and model.timeline == self.setup.timeline:
            return self.plan
        return None


def prepare(setup: EnsembleSetup, probes: Iterable = ()) -> Prepared:
    """Resolve ``dt = "auto"`` once on ``probes`` (models of the ensemble's instances: the step
    is chosen on their extreme instances) and build the step plan once (the time step must
    divide the output interval); an already prepared ensemble comes back as it is."""
    if isinstance(setup, Prepared):
        return setup
    from .engines.autodt import resolve
    from .engines.common import step_plan
    config, choice = resolve(setup.config, setup.engine, list(probes))
    if config is not setup.config:
        setup = replace(setup, config=config)
    plan = None if setup.engine == "reference" else step_plan(setup.timeline, config.dt)
    return Prepared(setup, plan, choice)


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


def built_chunks(setup, specs: Iterable, n_spans: Optional[int] = None) -> Iterator[tuple]:
    """(keys, model) per chunk of ``specs``, every model on the line of the whole ensemble.

    ``n_spans``: that line's length; computed from ``specs`` when None (a lazy sweep passes
    it, computed from its axes, so the specs are never materialised).
    """
    setup = setup.setup if isinstance(setup, Prepared) else setup
    if n_spans is None:
        specs = list(specs)
        n_spans = setup.spans_for(specs)
    for first, block in chunks(specs, setup.chunk_size):
        yield range(first, first + len(block)), build_model(block, setup.params, setup.variant,
                                                            setup.elements_per_span, setup.timeline,
                                                            n_spans=n_spans)


def subset_chunks(model, keys: list, size: int) -> Iterator[tuple]:
    """(keys, model.subset(keys)) per chunk of at most ``size`` of an already built model
    (the model itself when one chunk holds all of it)."""
    size = max(size, 1)
    if list(keys) == list(range(model.n_instances)) and len(keys) <= size:
        yield list(keys), model
        return
    for start in range(0, len(keys), size):
        part = list(keys[start:start + size])
        yield part, model.subset(part)


def _chain(first, then):
    """One ``on_chunk`` calling ``first`` then ``then`` (either may be None)."""
    if first is None or then is None:
        return first or then

    def on_chunk(chunk):
        first(chunk)
        then(chunk)
    return on_chunk


def iter_ensemble(setup, models: Iterable, *, progress: Optional[Callable] = None,
                  live: Optional[Callable] = None, sink=None, extended: bool = False) -> Iterator[tuple]:
    """Simulate each (keys, model) of ``models``; yields (keys, model, results).

    ``setup``: an :class:`EnsembleSetup` or a :class:`Prepared` one (with ``dt = "auto"`` and
    no preparation, the step is chosen on every chunk's model before the first runs).
    ``progress(keys, done, total)`` per block of engine steps; ``live(keys, model)`` may
    return the chunk's ``on_chunk`` callback (live streaming); ``sink``: module docstring
    (its callback runs before ``live``'s).
    """
    if not isinstance(setup, Prepared) and setup.config.auto_dt:
        models = list(models)
        setup = prepare(setup, [m for _, m in models])
    run = prepare(setup)
    s = run.setup
    for keys, model in models:
        on_chunk = sink.open_chunk(keys, model) if sink is not None else None
        on_chunk = _chain(on_chunk, live(keys, model) if live is not None else None)
        tick = None
        if progress is not None:
            def tick(done, total, keys=keys):
                progress(keys, done, total)
        results = engines.simulate(model, engine=s.engine, config=s.config, extended=extended, progress=tick,
                                   on_chunk=on_chunk, plan=run.plan_for(model))
        if sink is not None:
            sink.chunk_done(keys, results)
        yield keys, model, results


def run_ensemble(setup, specs: Iterable, *, n_spans: Optional[int] = None, **kw) -> list:
    """Results of every instance of ``specs``, in order (chunked, on one line: of ``n_spans``
    spans, by default the one ``specs`` need)."""
    out = []
    for _, _, results in iter_ensemble(setup, built_chunks(setup, specs, n_spans), **kw):
        out.extend(results)
    return out


def run_model(setup, model, *, finished: Optional[dict] = None, sink=None, progress: Optional[Callable] = None,
              on_chunk: Optional[Callable] = None, extended: bool = False) -> list:
    """Every instance of an already built ``model`` (instance i has key i), in batches of at
    most ``config.chunk_size``; returns one Result per instance, in order.

    ``finished``: {key: Result} of an earlier run (resume): handed to the sink
    (``copy_finished``) and not simulated again. A batch is handed to the sink when it is done,
    before the next starts, so an interrupt loses at most one batch. ``progress(done, total)``
    (engine steps) and ``on_chunk(chunk)`` go to ``simulate`` (the chunk's instance i is the
    batch's i-th instance, which is key i when one batch holds the model).
    """
    run = prepare(setup, [model])
    results = dict(finished or {})
    if sink is not None:
        for key, r in results.items():
            sink.copy_finished(key, r)
    todo = [i for i in range(model.n_instances) if i not in results]
    tick = (lambda keys, done, total: progress(done, total)) if progress is not None else None
    live = (lambda keys, sub: on_chunk) if on_chunk is not None else None
    for keys, _, batch in iter_ensemble(run, subset_chunks(model, todo, run.setup.chunk_size), progress=tick,
                                        live=live, sink=sink, extended=extended):
        for key, r in zip(keys, batch):
            r.meta["instance"] = key          # the model's instance, whichever batch ran it
            results[key] = r
    return [results[i] for i in range(model.n_instances)]


def run_archived(setup, model, path, *, resume: bool = False, deflection_every: int = 1, layout: str = "auto",
                 params_label: Optional[str] = None, progress: Optional[Callable] = None,
                 on_chunk: Optional[Callable] = None, extended: bool = False) -> list:
    """:func:`run_model` with an MCAP archive at ``path`` as its sink (:mod:`pantotaichi.io.mcap_io`).

    The archive is a temporary file until it is closed; on KeyboardInterrupt it keeps every
    finished instance, on any other error it is removed. ``resume``: the instances an existing
    archive at ``path`` holds as finished (with the same spec) are copied, not simulated again.
    ``dt = "auto"`` is resolved before the archive is opened, so its header holds the step.
    """
    from .io.mcap_io import ArchiveWriter, finished_results
    from .io.paths import check_writable
    path = check_writable(path)
    run = prepare(setup, [model])
    finished = finished_results(path, model) if resume and path.exists() else {}
    extra = {"params_label": params_label} if params_label else None
    with ArchiveWriter.for_model(path, model, run.setup.engine, run.setup.config, deflection_every=deflection_every,
                                 layout=layout, extra=extra) as writer:
        return run_model(run, model, finished=finished, sink=writer.feed(), progress=progress,
                         on_chunk=on_chunk, extended=extended)
