"""What a calibration is asked to do: targets, free parameters, start, method and solver settings."""
from __future__ import annotations

from dataclasses import dataclass, field, replace

from ..config import EngineConfig
from ..ensemble import MESH_RANGE
from ..inputs import check_fields, setting
from ..model import VARIANTS
from ..model.pantographs import pantograph
from ..params import EffectiveParams, Range
from .objective import OBJECTIVES
from .targets import CalibrationTargets

MAX_SEEDS = 64
MAX_SCAN = 2**16


@dataclass(frozen=True)
class CalibrationSetup:
    """A calibration problem and its method settings (docs/calibration.md "Method").

    ``n_scan`` scrambled-Sobol points of the unit box (seed ``scan_seed``); a coordinate
    search from the best of them with ``refine_steps`` halving steps from half the scan's
    spacing (or from ``refine_step``, in unit coordinates, when given: a refinement of an
    earlier calibration's optimum wants steps finer than a small scan's), at most
    ``refine_passes`` passes each (``diagonals``: pairs of parameters moved
    together too); ``profile_points`` points per 1-D line
    scan through the optimum (0: none); the identified range of a parameter is where that
    line scan stays within ``profile_tolerance`` of the optimum's J. ``n_seeds`` realisations
    for every case that lists no seeds of its own. ``config``: the engine's settings, one
    :class:`~pantotaichi.config.EngineConfig` whichever the engine (None: dt 0.1 ms); its
    ``chunk_size`` bounds the instances per launch, and a calibration keeps indices only.
    """

    targets: CalibrationTargets
    free: tuple
    start: EffectiveParams = field(default_factory=EffectiveParams)
    n_seeds: int = setting(3, "", "realisations per case that lists no seeds (--seeds)", Range(1, MAX_SEEDS),
                           integer=True)
    objective: str = setting("rms", "", "the objective J (--objective)", choices=OBJECTIVES)
    n_scan: int = setting(64, "", "scrambled Sobol points of the scan (--n-scan)", Range(1, MAX_SCAN), integer=True)
    scan_seed: int = setting(2026, "", "seed of the scrambled Sobol sequence (--scan-seed)", Range(0, 2**32 - 1),
                             integer=True)
    refine: bool = True
    refine_steps: int = setting(4, "", "halving steps of the coordinate search (--refine-steps)", Range(0, 20),
                                integer=True)
    refine_step: float | None = None
    refine_passes: int = setting(3, "", "most passes per step (--refine-passes)", Range(1, 100), integer=True)
    diagonals: bool = True
    profile_points: int = setting(17, "", "points of each line scan through the optimum, 0: none "
                                  "(--profile-points)", Range(0, 1001), integer=True)
    profile_tolerance: float = setting(0.01, "", "identified range: J within this of J* (--profile-tolerance)",
                                       Range(0.0, 1.0, lo_open=True))
    engine: str = "taichi"
    config: EngineConfig | None = None
    variant: str = setting("multibody", "", "pantograph variant (--variant)", choices=VARIANTS)
    elements_per_span: int = setting(4, "", "beam elements per span (--elements-per-span)", MESH_RANGE,
                                     integer=True)

    @property
    def chunk_size(self) -> int:
        """Most instances per launch (the engine settings' ``chunk_size``)."""
        return self.engine_config().chunk_size

    def refine_step_sizes(self) -> tuple:
        """Steps of the refinement in unit coordinates: ``refine_step`` or half the scan's
        spacing, then halved."""
        h0 = self.refine_step if self.refine_step is not None else 0.5 * scan_spacing(self.n_scan, len(self.free))
        return tuple(h0 / 2**i for i in range(self.refine_steps))

    def engine_config(self) -> EngineConfig:
        """The engine's settings, keeping indices only (no histories, no beam snapshots); the
        histories too when a target is a PSD band of a recorded force (computed from them)."""
        config = (self.config or EngineConfig()).indices_only()
        if any(t.band is not None for c in self.targets.cases for t in c.targets):
            config = replace(config, keep_histories=True)
        return config

    def validate(self) -> None:
        """One-line ``ValueError`` for a bad setting, before anything runs."""
        check_fields(self)
        self.engine_config().check_engine(self.engine)
        if self.profile_points in (1, 2):
            raise ValueError(f"profile_points must be 0 (none) or at least 3, got {self.profile_points}")
        if self.refine_step is not None and not 0 < self.refine_step <= 0.5:
            raise ValueError(f"refine_step must be in (0, 0.5] (unit coordinates), got {self.refine_step!r}")
        if not self.free:
            raise ValueError("name at least one free parameter (--free NAME=LO:HI[:log])")
        for f in self.free:
            f.check(self.start.params)
        if pantograph(self.variant).n_contacts < 2:
            pitch = sorted({t.statistic for c in self.targets.cases for t in c.targets} & {"eta_phi", "eta_U"})
            if pitch:
                raise ValueError(f"{', '.join(pitch)} need two strips: use the multibody variant")


def scan_spacing(n: int, d: int) -> float:
    """Typical distance between n scan points along one of d axes, in unit coordinates: n^(−1/d)."""
    return float(n) ** (-1.0 / d)
