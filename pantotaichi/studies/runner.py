"""What every study shares: its settings and the one way it launches an ensemble.

Studies only talk to the engine interface (STYLE: "Studies use the engine interface
only"), through the one ensemble runner (:mod:`pantotaichi.ensemble`): a study turns its
cases into a list of :class:`~pantotaichi.model.InstanceSpec`, :func:`run_specs` runs them
in launches of at most ``batch_size`` instances on one line, and the study reads
``Result.indices`` back.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..config import EngineConfig
from ..ensemble import EnsembleSetup, run_ensemble
from ..model import DESIGN_FIELDS, InstanceSpec, Timeline
from ..params import KMH, Parameters, params_hash

DESIGN_VARS = ("l0", "lk", "kb", "cb")        # the optimisation vector x (paper eq 28)
QUICK_TIMELINE = Timeline(t_end=3.6, window_start=3.2)


@dataclass(frozen=True)
class StudyConfig:
    """Settings of a study: engine and solver, run protocol, reference operating point.

    Defaults are the paper's reference case (SPEC §5): adverse scenario at 120 km/h,
    friction and support-height seed 2026, 4 elements per span, 0–5 s protocol with
    statistics from 3.2 s (SPEC §2.4).
    """

    engine: str = "taichi"
    engine_config: EngineConfig = field(default_factory=lambda: EngineConfig(snapshot_every=0))
    timeline: Timeline = field(default_factory=Timeline)
    params: Parameters = field(default_factory=Parameters)
    elements_per_span: int = 4
    variant: str = "multibody"
    speed: float = 120.0 * KMH          # [m/s]
    scenario: str = "adverse"
    friction_seed: int = 2026
    height_seed: int = 2026
    batch_size: int = 2048              # most instances per launch (bounds memory)
    params_label: str = "line-test"     # the preset or file ``params`` came from (for reports)

    def with_(self, **kw) -> "StudyConfig":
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
    setup = EnsembleSetup(cfg.params, cfg.variant, cfg.elements_per_span, cfg.timeline, cfg.engine,
                          cfg.engine_config, cfg.batch_size)
    tick = (lambda keys, done, total: progress(done, total)) if progress is not None else None
    return run_ensemble(setup, specs, progress=tick)


def indices_of(results: list) -> list:
    """Scalar indices of each result (lists dropped), NaN for diverged instances."""
    return [{k: float(v) for k, v in r.indices.items() if np.isscalar(v)} for r in results]
