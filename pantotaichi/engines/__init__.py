"""Engines behind one interface: ``simulate(model, engine=..., config=...) -> list[Result]``.

``reference``: scipy solve_ivp (stiff, tight tolerances; the truth);
``numpy``: the semi-implicit scheme vectorised over the ensemble with numpy;
``taichi``: the same scheme in Taichi kernels, one instance per thread.
"""
from __future__ import annotations

ENGINES = ("taichi", "numpy", "reference")


def simulate(model, engine: str = "taichi", config=None, *, extended: bool = False, progress=None) -> list:
    """Simulate every instance of ``model``; returns one :class:`~pantotaichi.result.Result` each."""
    if engine == "reference":
        from ..reference.solver import simulate_reference
        return simulate_reference(model, config, extended=extended)
    if engine == "numpy":
        from .numpy_engine import simulate_numpy
        return simulate_numpy(model, config, extended=extended, progress=progress)
    if engine == "taichi":
        from .taichi_engine import simulate_taichi
        return simulate_taichi(model, config, extended=extended, progress=progress)
    raise ValueError(f"unknown engine {engine!r}; choose from {ENGINES}")
