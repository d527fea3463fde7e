"""Engines behind one interface: ``simulate(model, engine=..., config=...) -> list[Result]``.

``reference``: scipy solve_ivp (stiff, tight tolerances; the truth);
``numpy``: the semi-implicit scheme vectorised over the ensemble with numpy;
``taichi``: the same scheme in Taichi kernels, one instance per thread.
"""
from __future__ import annotations

ENGINES = ("taichi", "numpy", "reference")


def simulate(model, engine: str = "taichi", config=None, *, extended: bool = False, progress=None,
             on_chunk=None) -> list:
    """Simulate every instance of ``model``; returns one :class:`~pantotaichi.result.Result` each.

    ``progress(done, total)`` and ``on_chunk(chunk)`` (live data, see
    :class:`~pantotaichi.engines.common.ChunkEmitter`) are called per chunk of steps by the
    ensemble engines; the reference path calls ``on_chunk`` once with the whole run.
    """
    if engine == "reference":
        from ..reference.solver import simulate_reference
        results = simulate_reference(model, config, extended=extended)
        if on_chunk is not None:
            from .common import chunk_from_results
            on_chunk(chunk_from_results(results))
        return results
    if engine == "numpy":
        from .numpy_engine import simulate_numpy
        return simulate_numpy(model, config, extended=extended, progress=progress, on_chunk=on_chunk)
    if engine == "taichi":
        from .taichi_engine import simulate_taichi
        return simulate_taichi(model, config, extended=extended, progress=progress, on_chunk=on_chunk)
    raise ValueError(f"unknown engine {engine!r}; choose from {ENGINES}")
