"""How a reproduction runs its simulations (issue 16, item 3): the instances of several
studies in one ensemble, each distinct simulation once, and the figures drawn in a worker
process while the next study simulates.

A study is a :class:`Plan`: the jobs it simulates (a :class:`Job` is a study configuration
and its list of specs, what one ``runner.run_specs`` call runs) and what it makes of their
results. :func:`run_plan` runs one plan alone (a study called by itself);
:meth:`Runs.run_plans` runs several at once.

**Bitwise safety.** An instance's result depends on its spec, the ensemble setup
(parameters, variant, mesh, protocol, engine settings) and the line it runs on, and on
nothing else: every lane of a launch runs its own instance in the scalar order (fast math
off, docs/scheme.md), whatever its neighbours, its chunk or the layout. The line is the one
thing an ensemble shares that depends on its members (``EnsembleSetup.spans_for``: the fastest
instance, the largest l0). So :class:`Runs` merges jobs only when they have the same setup
*and* each job's own line has the same number of spans, and runs the merged list on that
line: every job gets exactly the line, and so the bits, it would get alone. For the same
reason a simulation already run (same setup, line and spec) is not run again.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Callable

if TYPE_CHECKING:       # the figure worker imports this module: it needs no model, engine or Taichi
    from .runner import StudyConfig


@dataclass(frozen=True)
class Job:
    """The specs of one ``run_specs`` call of a study, with the study's configuration.
    ``share``: keep the results for later plans of the same :class:`Runs` (small jobs whose
    instances other studies repeat: the reference cases of Tables 1 and 2)."""

    cfg: StudyConfig
    specs: tuple
    share: bool = False

    def __init__(self, cfg: StudyConfig, specs, share: bool = False):
        object.__setattr__(self, "cfg", cfg)
        object.__setattr__(self, "specs", tuple(specs))
        object.__setattr__(self, "share", bool(share))


@dataclass(frozen=True)
class Plan:
    """A study as what it simulates (``jobs``: name → :class:`Job`) and what it makes of the
    results (``finish(results)``, results: name → the job's Result list, in spec order)."""

    jobs: dict
    finish: Callable


def run_plan(plan: Plan, progress=None, run=None):
    """The study of ``plan`` by itself: one ``run(cfg, specs, progress)`` call per job
    (default ``runner.run_specs``; a study passes its module's, which tests replace), as the
    study always ran."""
    if run is None:
        from .runner import run_specs as run
    return plan.finish({name: run(job.cfg, list(job.specs), progress) if job.specs else []
                        for name, job in plan.jobs.items()})


def grouped(cfg: StudyConfig, groups: list, finish: Callable, share: bool = False) -> Plan:
    """A plan of one job holding every group of specs (one group per realisation); ``finish``
    gets the results split back by group (``realisations.run_grouped`` as a plan)."""
    flat = [s for g in groups for s in g]

    def split(results: dict):
        res, out, i = results["all"], [], 0
        for g in groups:
            out.append(res[i:i + len(g)])
            i += len(g)
        return finish(out)
    return Plan({"all": Job(cfg, flat, share)}, split)


@dataclass
class Runs:
    """The simulations of one reproduction. ``run_plans`` merges jobs (module docstring) and
    counts what it ran: ``launches`` (ensembles run), ``simulated`` and ``reused`` instances."""

    progress: Callable | None = None
    launches: int = 0
    simulated: int = 0
    reused: int = 0
    _shared: dict = field(default_factory=dict)   # (setup, n_spans, spec) → Result of a shared job

    def run_plans(self, plans: dict) -> dict:
        """name → :class:`Plan` in; name → the plan's output out (plans finished in order)."""
        jobs = {(p, j): job for p, plan in plans.items() for j, job in plan.jobs.items()}
        results = self.run_jobs(jobs)
        return {p: plan.finish({j: results[(p, j)] for j in plan.jobs}) for p, plan in plans.items()}

    def run_jobs(self, jobs: dict) -> dict:
        """key → :class:`Job` in; key → the job's Result list out. Jobs of the same setup and
        line run as one ensemble; every distinct (setup, line, spec) is simulated once."""
        from ..ensemble import run_ensemble
        keys, pending = {}, {}
        for name, job in jobs.items():
            setup = job.cfg.ensemble
            n_spans = setup.spans_for(job.specs) if job.specs else 0
            keys[name] = [(setup, n_spans, s) for s in job.specs]
            for key in keys[name]:
                if key not in self._shared:
                    pending.setdefault((setup, n_spans), {})[key] = None     # ordered, unique
        done = {}
        for (setup, n_spans), group in pending.items():
            group = list(group)
            tick = (lambda k, d, t: self.progress(d, t)) if self.progress is not None else None
            done.update(zip(group, run_ensemble(setup, [k[2] for k in group], n_spans=n_spans, progress=tick)))
            self.launches += 1
            self.simulated += len(group)
        out = {}
        for name, job in jobs.items():
            out[name] = [done[k] if k in done else self._shared[k] for k in keys[name]]
            if job.share:
                self._shared.update(zip(keys[name], out[name]))
        self.reused += sum(len(v) for v in keys.values()) - len(done)
        return out


def draw(module: str, func: str, args: tuple, path: str, extra: tuple = ()) -> str:
    """Draw one figure, in the worker: ``pantotaichi.studies.<module>.<func>(*args, path, *extra)``
    (the figure functions' signature); returns the file's path."""
    import importlib
    fn = getattr(importlib.import_module(f"{__package__}.{module}"), func)
    return fn(*args, path, *extra)


class Figures:
    """Figures drawn in a worker process while the studies go on simulating (matplotlib's Agg
    backend in a *spawned* interpreter: it never touches Taichi's runtime, and the main process
    never imports matplotlib). ``submit`` queues one figure (its inputs are pickled: results
    and plain dicts), ``collect`` waits for every figure and returns caption → file name,
    sorted by file name; a figure that failed raises there."""

    def __init__(self, out):
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor
        from pathlib import Path
        self.out = Path(out)
        self._pool = ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn"))
        self._futures = {}

    def submit(self, caption: str, name: str, module: str, func: str, args: tuple, extra: tuple = ()) -> None:
        self._futures[caption] = (name, self._pool.submit(draw, module, func, tuple(args), str(self.out / name),
                                                          tuple(extra)))

    def collect(self) -> dict:
        try:
            figs = {cap: name for cap, (name, future) in self._futures.items() if future.result() is not None}
        finally:
            self.close()
        return dict(sorted(figs.items(), key=lambda kv: kv[1]))

    def close(self) -> None:
        """Stop the worker (figures not drawn yet are dropped)."""
        self._pool.shutdown(wait=True, cancel_futures=True)
