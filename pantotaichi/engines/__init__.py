"""Engines behind one interface: ``simulate(model, engine=..., config=...) -> list[Result]``.

``reference``: scipy solve_ivp (stiff, tight tolerances; the truth);
``numpy``: the semi-implicit scheme vectorised over the ensemble with numpy;
``taichi``: the same scheme in Taichi kernels, one instance per thread.

The scheme (docs/scheme.md) owns its stability limit (:mod:`.stability`) and its step by
accuracy (:mod:`.autodt`); both ensemble engines flag a blown-up instance by one criterion
(:mod:`.divergence`).
"""
from __future__ import annotations

from ..config import ENGINES, EngineConfig, ReferenceConfig

__all__ = ["ENGINES", "simulate"]


def simulate(model, engine: str = "taichi", config=None, *, extended: bool = False, progress=None,
             on_chunk=None, plan=None) -> list:
    """Simulate every instance of ``model``; returns one :class:`~pantotaichi.result.Result` each.

    ``config``: an :class:`~pantotaichi.config.EngineConfig` (None: the defaults; the reference
    path also takes a bare :class:`~pantotaichi.config.ReferenceConfig`). ``dt = "auto"`` is
    resolved here, on this model's extreme instances (:func:`.autodt.resolve`).

    ``progress(done, total)`` and ``on_chunk(chunk)`` (live data, see
    :class:`~pantotaichi.engines.common.ChunkEmitter`) are called per chunk of steps by the
    ensemble engines; the reference path calls ``on_chunk`` once with the whole run.

    The ensemble engines refuse a time step that does not divide the output interval or
    exceeds the scheme's stability limit (:class:`~pantotaichi.engines.stability.UnstableTimeStep`,
    checked on the ensemble's extreme instances) before anything runs. ``plan``: the
    :class:`~pantotaichi.engines.common.StepPlan` of a run prepared by the ensemble runner
    (engine and settings checked, dt chosen, the plan built once for every chunk).

    ``config.window``: the ensemble engines integrate a sliding window of spans around the
    pantograph instead of the whole line (:mod:`.window`); the reference path ignores it.
    """
    if engine not in ENGINES:
        from ..inputs import check_name
        check_name(engine, ENGINES, "engine")
    if engine == "reference":
        from .common import chunk_from_results
        from .reference import simulate_reference
        if not isinstance(config, ReferenceConfig):
            config = config or EngineConfig()
            config.check_engine(engine)
            config = config.reference_settings()
        results = simulate_reference(model, config, extended=extended)
        if on_chunk is not None:
            on_chunk(chunk_from_results(results))
        return results
    config = config or EngineConfig()
    if plan is None:
        from .autodt import resolve
        from .common import step_plan
        config.check_engine(engine)
        config, _ = resolve(config, engine, [model])
        plan = step_plan(model.timeline, config.dt)
    elif plan.dt != config.dt:
        raise ValueError(f"internal: a step plan of dt = {plan.dt:g} s for settings of dt = {config.dt} s")
    if config.window:            # a sliding window of spans (engines/window.py); checks its own dt
        if engine == "taichi":
            from .taichi_debuginfo import install
            install()
        from .window import simulate_windowed
        return simulate_windowed(model, engine, config, extended=extended, progress=progress, on_chunk=on_chunk,
                                 plan=plan)
    if config.check_stability:
        from .stability import check_time_step
        check_time_step(model, config.dt)
    if engine == "numpy":
        from .numpy_engine import simulate_numpy
        return simulate_numpy(model, config, extended=extended, progress=progress, on_chunk=on_chunk, plan=plan)
    from .taichi_debuginfo import install
    install()        # before Taichi is imported: short source positions, a cheap class test (docs/benchmarks.md)
    from .taichi_engine import simulate_taichi
    return simulate_taichi(model, config, extended=extended, progress=progress, on_chunk=on_chunk, plan=plan)
