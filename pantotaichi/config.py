"""Solver settings: they belong to the solvers, not to the physical model (STYLE)."""
from __future__ import annotations

from dataclasses import dataclass

BACKENDS = ("cpu", "gpu", "cuda", "vulkan", "auto")
"""Taichi backends; every one but ``cpu`` falls back to the CPU when no device is usable."""
PRECISIONS = ("f64", "f32")
LAYOUTS = ("auto", "scalar", "lanes")
"""Taichi kernel layouts (docs/scheme.md, "Layout and backends"): ``scalar`` one instance per
thread, ``lanes`` a lane group of ``EngineConfig.lanes`` instances per thread in SIMD
lockstep, ``auto`` lanes on a CPU backend when the ensemble fills every thread with full
lane groups, scalar otherwise and on GPUs. The layout changes the speed, not the results."""
MAX_LANES = 16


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
    layout: str = "auto"        # "auto" | "scalar" | "lanes" (Taichi kernel layout, LAYOUTS)
    lanes: int = 8              # instances per thread of the lanes layout (8: f64 and f32 on AVX2/AVX-512)

    def validate(self) -> None:
        """One-line ``ValueError`` for a bad setting."""
        if self.precision not in PRECISIONS:
            raise ValueError(f"precision must be one of {', '.join(PRECISIONS)}, got {self.precision!r}")
        if self.backend not in BACKENDS:
            raise ValueError(f"unknown backend {self.backend!r}; choose from {', '.join(BACKENDS)}")
        if self.layout not in LAYOUTS:
            raise ValueError(f"layout must be one of {', '.join(LAYOUTS)}, got {self.layout!r}")
        if not (int(self.lanes) == self.lanes and 1 <= self.lanes <= MAX_LANES):
            raise ValueError(f"lanes must be an integer in 1..{MAX_LANES}, got {self.lanes!r}")
        if not (self.dt > 0 and self.dt < float("inf")):
            raise ValueError(f"dt must be > 0 s, got {self.dt:g}")
