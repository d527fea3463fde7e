"""Solver settings: they belong to the solvers, not to the physical model (STYLE)."""
from __future__ import annotations

from dataclasses import dataclass

BACKENDS = ("cpu", "gpu", "cuda", "vulkan", "auto")
"""Taichi backends; every one but ``cpu`` falls back to the CPU when no device is usable."""
PRECISIONS = ("f64", "f32")


@dataclass(frozen=True)
class ReferenceConfig:
    """scipy ``solve_ivp`` settings; defaults are the paper's (SPEC §2.4)."""

    method: str = "BDF"
    rtol: float = 1e-7
    atol: float = 1e-9
    max_step: float = 2e-4      # [s]
    first_step: float = 1e-5    # [s]
    snapshot_every: int = 10    # beam snapshot every n output samples


@dataclass(frozen=True)
class EngineConfig:
    """Semi-implicit ensemble engine settings (docs/scheme.md)."""

    dt: float = 1e-4            # time step [s]
    precision: str = "f64"      # "f64" | "f32"
    backend: str = "cpu"        # "cpu" | "gpu" | "cuda" | "vulkan" | "auto"
    snapshot_every: int = 10    # beam snapshot every n output samples (0: none)
    keep_histories: bool = True
    steps_per_launch: int = 1000  # time steps per kernel launch (one progress tick)
    divergence_force: float = 1e5  # |F| above this [N] flags an instance as diverged (engines/divergence.py)
    check_stability: bool = True  # refuse a dt above the stability limit before running

    def validate(self) -> None:
        """One-line ``ValueError`` for a bad setting."""
        if self.precision not in PRECISIONS:
            raise ValueError(f"precision must be one of {', '.join(PRECISIONS)}, got {self.precision!r}")
        if self.backend not in BACKENDS:
            raise ValueError(f"unknown backend {self.backend!r}; choose from {', '.join(BACKENDS)}")
        if not (self.dt > 0 and self.dt < float("inf")):
            raise ValueError(f"dt must be > 0 s, got {self.dt:g}")
