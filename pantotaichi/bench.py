"""Throughput benchmark: Taichi engine vs the numpy-vectorised scheme vs the reference path.

Throughput is simulated instance-seconds per wall-second (running phase at 120 km/h,
adverse scenario, static start), measured side by side in one process so ratios are
meaningful on a shared machine. JIT compile time is reported separately. Each engine runs
for its own simulated duration (the slow ones shorter): throughput is a rate.
"""
from __future__ import annotations

import time
from dataclasses import replace

from .config import EngineConfig, ReferenceConfig
from .engines import simulate
from .model import InstanceSpec, Timeline, build_model
from .params import KMH, params_hash

DEFAULT_SIZES = (1, 8, 64, 256, 1024)


def _model(n: int, duration: float, elements_per_span: int = 4, params=None):
    """N adverse instances on the full 5 s line (106 beam dofs), simulated for ``duration``."""
    specs = [InstanceSpec(speed=120 * KMH, scenario="adverse", friction_seed=2026 + i) for i in range(n)]
    full = build_model(specs, params, elements_per_span=elements_per_span, timeline=Timeline())
    return replace(full, timeline=Timeline(t_end=3.0 + duration, window_start=3.0, start="static"))


def _throughput(model, engine, config):
    t = time.perf_counter()
    res = simulate(model, engine, config)
    wall = time.perf_counter() - t
    run = res[0].meta.get("wall_s", wall)
    sim = model.timeline.t_end - model.timeline.t_start
    return model.n_instances * sim / run, res[0].meta


def run_benchmark(sizes=DEFAULT_SIZES, dt: float = 1e-4, duration: float = 0.5, numpy_duration: float = 0.05,
                  reference_duration: float = 0.1, backend: str = "cpu", precision: str = "f64",
                  numpy_max_n: int = 1024, log=None, params=None) -> list:
    """Benchmark records, one per ensemble size (see module docstring)."""
    log = log or (lambda msg: None)
    cfg = EngineConfig(dt=dt, backend=backend, precision=precision, snapshot_every=0, steps_per_launch=5000)
    log("reference path (one instance)")
    ref_rate, _ = _throughput(_model(1, reference_duration, params=params), "reference", ReferenceConfig())
    records = []
    for n in sizes:
        log(f"N = {n}: taichi")
        m = _model(n, duration, params=params)
        rate, meta = _throughput(m, "taichi", cfg)
        np_rate = float("nan")
        if n <= numpy_max_n:
            log(f"N = {n}: numpy")
            np_rate, _ = _throughput(_model(n, numpy_duration, params=params), "numpy",
                                     EngineConfig(dt=dt, snapshot_every=0))
        records.append({"n_instances": n, "instance_seconds_per_second": rate,
                        "numpy_instance_seconds_per_second": np_rate,
                        "reference_instance_seconds_per_second": ref_rate,
                        "speedup_vs_reference": rate / ref_rate, "speedup_vs_numpy": rate / np_rate,
                        "compile_s": meta["compile_s"], "backend": meta["backend"], "precision": precision,
                        "dt": dt, "n_dof": m.line.n_dof, "params_hash": params_hash(m.params)})
    return records


def single_run_time(dt: float = 1e-4, backend: str = "cpu") -> dict:
    """Wall time of one full 5 s, 120 km/h instance (static start: 2 s of running) after compile."""
    m = build_model([InstanceSpec(speed=120 * KMH, scenario="adverse")], timeline=Timeline())
    simulate(m, "taichi", EngineConfig(dt=dt, backend=backend))           # compile / warm
    t = time.perf_counter()
    res = simulate(m, "taichi", EngineConfig(dt=dt, backend=backend))[0]
    return {"wall_s": time.perf_counter() - t, "kernel_s": res.meta["wall_s"], "dt": dt,
            "backend": res.meta["backend"]}

