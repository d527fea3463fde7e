"""What every study shares: its settings and the one way it launches an ensemble.

Studies only talk to the engine interface (STYLE: "Studies use the engine interface
only"), through the one ensemble runner (:mod:`pantotaichi.ensemble`): a study turns its
cases into a list of :class:`~pantotaichi.model.InstanceSpec`, :func:`run_specs` runs them
in launches of at most ``batch_size`` instances on one line, and the study reads
``Result.indices`` back.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..config import EngineConfig
from ..ensemble import EnsembleSetup, run_ensemble
from ..model import DESIGN_FIELDS, InstanceSpec, Timeline
from ..params import KMH, Parameters, params_hash

DESIGN_VARS = ("l0", "lk", "kb", "cb")        # the optimisation vector x (paper eq 28)
QUICK_TIMELINE = Timeline(t_end=3.6, window_start=3.2)


STUDY_ENGINE = EngineConfig(snapshot_every=0)
"""A study's engine settings: dt 0.1 ms, no beam snapshots (studies read indices and histories)."""
_SETUP_NAMES = {"engine": "engine", "engine_config": "config", "timeline": "timeline", "params": "params",
                "elements_per_span": "elements_per_span", "variant": "variant"}
"""StudyConfig's names of the fields of its :class:`~pantotaichi.ensemble.EnsembleSetup`."""


@dataclass(frozen=True, init=False)
class StudyConfig:
    """Settings of a study: the ensemble it runs (an :class:`~pantotaichi.ensemble.EnsembleSetup`:
    engine and its settings, run protocol, parameters, mesh) and its reference operating point.

    Defaults are the paper's reference case (SPEC §5): adverse scenario at 120 km/h,
    friction and support-height seed 2026, 4 elements per span, 0–5 s protocol with
    statistics from 3.2 s (SPEC §2.4). The setup's fields are read (and given to the
    constructor and :meth:`with_`) by name: ``engine``, ``engine_config``, ``timeline``,
    ``params``, ``elements_per_span``, ``variant``; ``batch_size`` is the settings' chunk size.
    """

    ensemble: EnsembleSetup
    speed: float                       # [m/s]
    scenario: str
    friction_seed: int
    height_seed: int
    params_label: str                  # the preset or file ``params`` came from (for reports)

    def __init__(self, ensemble: EnsembleSetup | None = None, *, speed: float = 120.0 * KMH,
                 scenario: str = "adverse", friction_seed: int = 2026, height_seed: int = 2026,
                 params_label: str = "line-test", **setup):
        names = set(setup) - set(_SETUP_NAMES)
        if names:
            raise TypeError(f"StudyConfig got unexpected arguments {sorted(names)}")
        kw = {_SETUP_NAMES[k]: v for k, v in setup.items()}
        if ensemble is None:
            ensemble = EnsembleSetup(**{"config": STUDY_ENGINE, **kw})
        elif kw:
            ensemble = replace(ensemble, **kw)
        for name, value in dict(ensemble=ensemble, speed=speed, scenario=scenario, friction_seed=friction_seed,
                                height_seed=height_seed, params_label=params_label).items():
            object.__setattr__(self, name, value)

    engine = property(lambda self: self.ensemble.engine)
    engine_config = property(lambda self: self.ensemble.config, doc="the engine's settings (EngineConfig)")
    timeline = property(lambda self: self.ensemble.timeline)
    params = property(lambda self: self.ensemble.params)
    elements_per_span = property(lambda self: self.ensemble.elements_per_span)
    variant = property(lambda self: self.ensemble.variant)
    batch_size = property(lambda self: self.ensemble.chunk_size, doc="most instances per launch (bounds memory)")

    def with_(self, **kw) -> "StudyConfig":
        """A copy with fields (or setup fields, by their names above) replaced."""
        return replace(self, **kw)

    def describe(self) -> dict:
        """Plain summary for reports and JSON."""
        tl = self.timeline
        return {"engine": self.engine, "dt": self.engine_config.dt, "precision": self.engine_config.precision,
                "t_end": tl.t_end, "t_run": tl.t_run, "window_start": tl.window_start, "start": tl.start,
                "elements_per_span": self.elements_per_span, "speed_kmh": self.speed / KMH,
                "scenario": self.scenario, "friction_seed": self.friction_seed, "height_seed": self.height_seed,
                "params_label": self.params_label, "params_hash": params_hash(self.params)}


def quick_config(engine: str = "taichi", **kw) -> StudyConfig:
    """Short protocol for exercising a pipeline: 0.6 s of running, dt = 0.2 ms."""
    return StudyConfig(engine=engine, engine_config=EngineConfig(dt=2e-4, snapshot_every=0),
                       timeline=QUICK_TIMELINE, **kw)


def baseline_design(params: Parameters | None = None) -> dict:
    """x0: l0 [m], lk [m], kb [N/m], cb [N s/m], F0 [N] from ``Parameters().pantograph``."""
    p = (params or Parameters()).pantograph
    return {k: float(getattr(p, f)) for k, f in DESIGN_FIELDS.items()}


def design_from_r(r, params: Parameters | None = None) -> dict:
    """x_j = x_j0 (1 + r_j) for the four design variables (paper eq 29)."""
    x0 = baseline_design(params)
    return {k: x0[k] * (1.0 + float(rj)) for k, rj in zip(DESIGN_VARS, r)}


def spec(cfg: StudyConfig, design: dict | None = None, **overrides) -> InstanceSpec:
    """InstanceSpec at the study's operating point, with design values and overrides."""
    kw = {"speed": cfg.speed, "scenario": cfg.scenario, "friction_seed": cfg.friction_seed,
          "height_seed": cfg.height_seed}
    kw.update(design or {})
    kw.update(overrides)
    return InstanceSpec(**kw)


def run_specs(cfg: StudyConfig, specs: list, progress=None) -> list:
    """Simulate ``specs`` in launches of at most ``cfg.batch_size`` instances; Result list.

    A diverged instance comes back with status "diverged" and NaN indices; callers treat
    it as infeasible rather than failing the study.
    """
    tick = (lambda keys, done, total: progress(done, total)) if progress is not None else None
    return run_ensemble(cfg.ensemble, specs, progress=tick)


def indices_of(results: list) -> list:
    """Scalar indices of each result (lists dropped), NaN for diverged instances."""
    return [{k: float(v) for k, v in r.indices.items() if np.isscalar(v)} for r in results]
