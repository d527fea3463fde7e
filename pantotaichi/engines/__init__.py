"""Engines behind one interface: ``simulate(model, engine=..., config=...) -> list[Result]``.

``reference``: scipy solve_ivp (stiff, tight tolerances; the truth);
``numpy``: the semi-implicit scheme vectorised over the ensemble with numpy;
``taichi``: the same scheme in Taichi kernels, one instance per thread.

The scheme (docs/scheme.md) owns its stability limit (:mod:`.stability`); both ensemble
engines flag a blown-up instance by one criterion (:mod:`.divergence`).
"""
from __future__ import annotations

ENGINES = ("taichi", "numpy", "reference")


def simulate(model, engine: str = "taichi", config=None, *, extended: bool = False, progress=None,
             on_chunk=None) -> list:
    """Simulate every instance of ``model``; returns one :class:`~pantotaichi.result.Result` each.

    ``progress(done, total)`` and ``on_chunk(chunk)`` (live data, see
    :class:`~pantotaichi.engines.common.ChunkEmitter`) are called per chunk of steps by the
    ensemble engines; the reference path calls ``on_chunk`` once with the whole run.

    The ensemble engines refuse a time step that does not divide the output interval or
    exceeds the scheme's stability limit (:class:`~pantotaichi.engines.stability.UnstableTimeStep`,
    checked on the ensemble's extreme instances) before anything runs.
    """
    if engine not in ENGINES:
        raise ValueError(f"unknown engine {engine!r}; choose from {ENGINES}")
    if engine == "reference":
        from .reference import simulate_reference
        results = simulate_reference(model, config, extended=extended)
        if on_chunk is not None:
            from .common import chunk_from_results
            on_chunk(chunk_from_results(results))
        return results
    from ..config import EngineConfig
    from .common import step_plan
    config = config or EngineConfig()
    config.validate()
    step_plan(model.timeline, config.dt)
    if config.check_stability:
        from .stability import check_time_step
        check_time_step(model, config.dt)
    if engine == "numpy":
        from .numpy_engine import simulate_numpy
        return simulate_numpy(model, config, extended=extended, progress=progress, on_chunk=on_chunk)
    from .taichi_engine import simulate_taichi
    return simulate_taichi(model, config, extended=extended, progress=progress, on_chunk=on_chunk)
