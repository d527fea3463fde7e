"""Evaluating candidates: every case × seed of many parameter sets in batched launches.

A candidate is a point u of the unit box of the free parameters. :class:`Evaluator` turns
a list of candidates into models (one per candidate and case, :mod:`.batching` decides
which can share a launch), runs the launches through the one ensemble runner
(:func:`pantotaichi.ensemble.iter_ensemble`), reads the statistics back from
``Result.indices`` (extended indices: the 20 Hz low-pass ones included) and scores each
candidate (:mod:`.objective`). Results are cached by u, so the search never runs a point twice.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..engines.stability import UnstableTimeStep
from ..ensemble import EnsembleSetup, iter_ensemble
from ..model import InstanceSpec, build_model
from ..model.build import line_spans
from .batching import merge_models, split_candidate
from .free import overrides
from .objective import score
from .record import model_value

DECIMALS = 12


@dataclass
class Candidate:
    """One evaluated parameter set: unit coordinates, values [SI], statistics and scores."""

    u: tuple
    values: tuple
    phase: str
    params: object = None                          # the full Parameters (None if invalid)
    stats: list = field(default_factory=list)      # per case: (n_targets, n_seeds) model values
    scores: dict = field(default_factory=dict)     # rms, mean-max, worst
    status: str = "ok"

    def J(self, objective: str) -> float:
        return self.scores.get(objective, math.inf)

    def fail(self, reason: str) -> None:
        if self.status == "ok":
            self.status = reason
        self.scores = {"rms": math.inf, "mean-max": math.inf, "worst": math.inf}


@dataclass
class _Member:
    """The instances of one (candidate, case): built model, seeds."""

    cand: Candidate
    case_index: int
    model: object


def point_key(u) -> tuple:
    return tuple(float(v) + 0.0 for v in np.round(np.asarray(u, float), DECIMALS))


class Evaluator:
    """Evaluates candidates of one :class:`~.setup.CalibrationSetup`; keeps the cost figures."""

    def __init__(self, setup, progress=None):
        self.setup = setup
        self.cases = setup.targets.cases
        self.progress = progress
        self.cache: dict = {}
        self.order: list = []
        self.cost = {"candidates": 0, "instances": 0, "launches": 0, "wall_s": 0.0, "build_s": 0.0,
                     "simulate_s": 0.0, "compile_s": 0.0}
        self._config = setup.engine_config()
        self.max_speed = max(c.speed for c in self.cases)
        self.max_l0 = _max_l0(setup)

    def remember(self, u, cand: Candidate) -> None:
        """Let ``u`` (the same point as ``cand``, up to round-off) answer with ``cand``."""
        self.cache.setdefault(point_key(u), cand)

    def values(self, u) -> tuple:
        return tuple(f.value(x) for f, x in zip(self.setup.free, u))

    def evaluate(self, points, phase: str, values=None) -> list:
        """The :class:`Candidate` of every point (new ones simulated together, in launches).

        ``values``: the physical values of the points, when known exactly (the start), instead
        of their round trip through the unit coordinates."""
        keys = [point_key(u) for u in points]
        exact = dict(zip(keys, values)) if values is not None else {}
        todo = list(dict.fromkeys(k for k in keys if k not in self.cache))
        if todo:
            t0 = time.perf_counter()
            self._run([Candidate(k, tuple(exact.get(k) or self.values(k)), phase) for k in todo], phase)
            self.cost["wall_s"] += time.perf_counter() - t0
        return [self.cache[k] for k in keys]

    def _run(self, cands: list, phase: str) -> None:
        t0 = time.perf_counter()
        groups: dict = {}
        for cand in cands:
            self.cache[cand.u] = cand
            self.order.append(cand)
            self._group(cand, groups)
        launches = [launch for members in groups.values() for launch in self._pack(members)]
        self.cost["build_s"] += time.perf_counter() - t0
        self.cost["candidates"] += len(cands)
        work = [sum(m.model.n_instances for m in la) * _duration(la[0].model) for la in launches]
        done = 0.0
        for launch, w in zip(launches, work):
            self._launch(launch, phase, done, w, sum(work))
            done += w
        for cand in cands:
            if cand.status == "ok":
                cand.scores = score(self.cases, cand.stats)
                if not math.isfinite(cand.scores["rms"]):
                    cand.fail("diverged")

    def _group(self, cand: Candidate, groups: dict) -> None:
        """Build the candidate's models (one per case) into ``groups`` keyed by what a launch shares."""
        s = self.setup
        try:
            full, model_params, spec_kw, key = split_candidate(s.start.params,
                                                               overrides(s.free, cand.values, s.start.params),
                                                               "calibration candidate")
            cand.params = full
            cand.stats = [None] * len(self.cases)
            built = []
            for ci, case in enumerate(self.cases):
                specs = [InstanceSpec(speed=case.speed, scenario=case.scenario, height_seed=h, friction_seed=f,
                                      **spec_kw) for h, f in case.seed_pairs(s.n_seeds)]
                n_spans = line_spans(model_params, case.timeline, s.variant, self.max_speed, self.max_l0)
                model = build_model(specs, model_params, s.variant, s.elements_per_span, case.timeline,
                                    n_spans=n_spans)
                built.append(((key, case.timeline), _Member(cand, ci, model)))
        except ValueError as exc:
            cand.fail(f"invalid: {exc}")
            return
        for gkey, member in built:
            groups.setdefault(gkey, []).append(member)

    def _pack(self, members: list) -> list:
        """Consecutive members in launches of at most ``chunk_size`` instances."""
        out, cur, n = [], [], 0
        for m in members:
            if cur and n + m.model.n_instances > self.setup.chunk_size:
                out.append(cur)
                cur, n = [], 0
            cur.append(m)
            n += m.model.n_instances
        return out + ([cur] if cur else [])

    def _launch(self, members: list, phase: str, done: float, work: float, total: float) -> None:
        """Simulate one launch; an unstable dt falls back to one launch per member."""
        model = merge_models([m.model for m in members])
        tick = None
        if self.progress is not None:
            def tick(keys, d, t):
                self.progress(phase, done + work * d / max(t, 1), total)
        t0 = time.perf_counter()
        s = self.setup
        ensemble = EnsembleSetup(model.params, s.variant, s.elements_per_span, model.timeline, s.engine, self._config)
        try:
            _, _, results = next(iter_ensemble(ensemble, [(range(model.n_instances), model)],
                                               progress=tick, extended=True))
        except UnstableTimeStep as exc:
            if len(members) > 1:
                for m in members:
                    self._launch([m], phase, done, work / len(members), total)
                return
            members[0].cand.fail(f"unstable: {exc}")
            return
        self.cost["simulate_s"] += time.perf_counter() - t0
        self.cost["launches"] += 1
        self.cost["instances"] += model.n_instances
        self.cost["compile_s"] += float(results[0].meta.get("compile_s", 0.0)) if results else 0.0
        i = 0
        for m in members:
            n = m.model.n_instances
            part, i = results[i:i + n], i + n
            case = self.cases[m.case_index]
            m.cand.stats[m.case_index] = np.array([[model_value(t, r, case.timeline) for r in part]
                                                   for t in case.targets])
            if any(r.status != "ok" for r in part):
                m.cand.fail("diverged")


def _duration(model) -> float:
    """Simulated time of one instance [s] (the progress weight of a launch)."""
    tl = model.timeline
    return tl.t_end - tl.t_start


def _max_l0(setup) -> float:
    """Largest strip half-spacing any candidate can have [m] (sizes every candidate's line alike)."""
    base = setup.start.params
    l0 = base.pantograph.half_spacing
    for f in setup.free:
        b = f.field_bounds("pantograph", "half_spacing", base)
        if b is not None:
            l0 = max(l0, b[1])
    return l0
