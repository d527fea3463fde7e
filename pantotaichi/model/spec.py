"""What one instance is and how a run proceeds: :class:`InstanceSpec` and :class:`Timeline`.

An ensemble is a list of InstanceSpec (speed, design, scenario, seeds) sharing one
Timeline (the run protocol, SPEC §2.4); :func:`pantotaichi.model.build.build_model`
turns them into the constant arrays of a :class:`~pantotaichi.model.build.Model`.
"""
from __future__ import annotations

from dataclasses import dataclass, fields, replace
from typing import Optional

import numpy as np

from . import scenario
from ..inputs import check_fields, setting
from ..params import KMH, Parameters, Range, field_info

DESIGN_FIELDS = {"l0": "half_spacing", "lk": "spring_box_length", "kb": "spring_box_stiffness",
                 "cb": "spring_box_damping", "F0": "spring_box_preload"}
"""Per-instance design name (paper symbol) → field of :class:`~pantotaichi.params.PantographParams`."""


MAX_SPEED = 400.0 * KMH
"""Fastest running speed accepted [m/s]: 400 km/h, far above metro service (80–120 km/h);
beyond it the planar, quasi-rigid-line assumptions of SPEC §2 are not meant to hold."""


def _design_range(name):
    group, fname = ("support", "stiffness_factor") if name == "support_factor" else \
        ("pantograph", DESIGN_FIELDS.get(name, name))
    info = field_info(group, fname)
    return info["range"], info["unit"], 1.0


SPEC_RANGES = {
    "speed": (Range(0.0, MAX_SPEED, lo_open=True), "km/h", 1.0 / KMH),
    "friction_seed": (Range(0, 2**32 - 1), "-", 1.0),
    "height_seed": (Range(0, 2**32 - 1), "-", 1.0),
    **{k: _design_range(k) for k in (*DESIGN_FIELDS, "support_factor", "static_uplift")},
}
"""name → (valid range [SI], unit shown, factor SI → shown) of every InstanceSpec field."""


@dataclass(frozen=True)
class InstanceSpec:
    """One instance of an ensemble. ``None`` design values take the parameter defaults."""

    speed: float = 120.0 * KMH     # running speed v [m/s]
    scenario: str = "baseline"      # "baseline" | "adverse" (SPEC §3) | components "friction+heights"
    friction_seed: int = 2026
    height_seed: int = 2026
    l0: Optional[float] = None      # strip half-spacing [m]
    lk: Optional[float] = None      # nominal spring-box length [m]
    kb: Optional[float] = None      # spring-box stiffness [N/m]
    cb: Optional[float] = None      # spring-box damping [N s/m]
    F0: Optional[float] = None      # spring-box preload F0s [N]
    support_factor: Optional[float] = None   # α_s; None = scenario's value
    static_uplift: Optional[float] = None    # static total contact force [N]

    def resolved(self, params: Parameters) -> "InstanceSpec":
        """Copy with every ``None`` replaced by its default, after validation."""
        p = params.pantograph
        kw = {k: getattr(self, k) if getattr(self, k) is not None else getattr(p, f)
              for k, f in DESIGN_FIELDS.items()}
        if self.support_factor is None:
            kw["support_factor"] = scenario.support_factor(self.scenario, params.support)
        if self.static_uplift is None:
            kw["static_uplift"] = p.static_uplift
        out = replace(self, **kw)
        out.validate()
        return out

    def validate(self) -> None:
        """One-line ``ValueError`` for a value outside its valid range (:data:`SPEC_RANGES`,
        docs/parameters.md "Valid ranges"), naming the value, the range and the unit."""
        scenario.components(self.scenario)     # one-line error for an unknown name
        for name, (rng, unit, scale) in SPEC_RANGES.items():
            v = getattr(self, name)
            if v is None:
                continue
            if name.endswith("_seed") and (not float(v).is_integer() or isinstance(v, bool)):
                raise ValueError(f"{name} must be a whole number, got {v!r}")
            if not rng.contains(float(v)):
                u = "" if unit == "-" else f" {unit}"
                raise ValueError(f"{name} = {v * scale:g}{u} is outside the valid range {rng.describe(scale)}{u}")

    def as_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


_SECONDS = Range(0.0, None)
_POSITIVE = Range(0.0, None, lo_open=True)


@dataclass(frozen=True)
class Timeline:
    """Run protocol shared by all engines (SPEC §2.4). Every field's unit and range is its
    metadata (finite values; :meth:`validate` adds t_run ≤ window_start < t_end)."""

    t_end: float = setting(5.0, "s", "end of the run", _POSITIVE)
    t_run: float = setting(3.0, "s", "t_r: start of running", _SECONDS)
    window_start: float = setting(3.2, "s", "start of the statistics window", _SECONDS)
    sample_rate: float = setting(1000.0, "Hz", "resampling rate of the outputs", _POSITIVE)
    start: str = setting("static", "", "static (equilibrium at t_r) | raise (simulate 0..t_r)",
                         choices=("static", "raise"))
    raise_time: float = setting(1.0, "s", "uplift ramp duration in the raise phase", _POSITIVE)
    touch_force: float = setting(20.0, "N", "total contact force when the raise phase starts", _SECONDS)

    def validate(self) -> None:
        """One-line ``ValueError`` for a field outside its range or an impossible protocol."""
        if self.start not in ("static", "raise"):
            raise ValueError(f"start must be 'static' or 'raise', got {self.start!r}")
        check_fields(self)
        if not (0 <= self.t_run < self.t_end and self.t_run <= self.window_start < self.t_end):
            raise ValueError("need 0 ≤ t_run ≤ window_start < t_end")
        if self.start == "raise" and not (0 < self.raise_time <= self.t_run):
            raise ValueError("raise_time must be in (0, t_run]")

    @property
    def n_samples(self) -> int:
        """Number of output samples from the start of the simulation to t_end (both included)."""
        return int(round((self.t_end - self.t_start) * self.sample_rate)) + 1

    @property
    def t_start(self) -> float:
        return 0.0 if self.start == "raise" else self.t_run

    def sample_times(self) -> np.ndarray:
        """Output times from the start of the simulation to t_end [s]."""
        return self.t_start + np.arange(self.n_samples) / self.sample_rate

    def uplift_ramp(self, t: float) -> float:
        """Share of the working uplift applied at time t (smoothstep during the raise)."""
        if self.start != "raise" or t >= self.raise_time:
            return 1.0
        x = max(t, 0.0) / self.raise_time
        return x * x * (3.0 - 2.0 * x)
