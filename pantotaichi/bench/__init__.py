"""Throughput benchmark: Taichi engine vs the numpy-vectorised scheme vs the reference path.

Throughput is simulated instance-seconds per wall-second (running phase at 120 km/h,
adverse scenario, static start), measured side by side in one process so ratios are
meaningful on a shared machine. JIT compile time is reported separately. Each engine runs
for its own simulated duration (the slow ones shorter): throughput is a rate.

The Taichi engine runs in both kernel layouts (docs/scheme.md, "Layout and backends"),
alternately ``repeat`` times, medians: ``scalar`` (one instance per thread) and ``lanes``
(lane groups of ``lanes`` instances per thread); ``instance_seconds_per_second`` is the
layout ``auto`` picks for that N (``layout``). Beside the wall rates each record has the
rates per second of process CPU time (all threads): on a loaded shared machine those stay
steady where the wall rates do not.

The reference path is timed over a window of ``reference_window`` s after the static start
and, with ``reference_full``, over the whole 2 s run too: the record shows both rates and
their ratio, so the window's cost per simulated second can be checked against a full run's
(docs/benchmarks.md). The sustained flop rate (counted flops per instance-step,
``bench.flops``, × instance-steps per second) is reported against the machine's f64 peak
measured in the same run (``bench.peak``).
"""
from __future__ import annotations

import statistics
import time
from dataclasses import replace

from ..config import EngineConfig, ReferenceConfig
from ..engines import simulate
from ..engines.taichi_engine import init_backend, layout_lanes
from ..model import InstanceSpec, Timeline, build_model
from ..params import KMH, Range, params_hash
from .flops import flops_per_instance_step
from .peak import measured_peak

DEFAULT_SIZES = (1, 8, 64, 256, 1024)
FULL_RUN = 2.0   # [s] of running in the paper's protocol (3 → 5 s)


def _model(n: int, duration: float, elements_per_span: int = 4, params=None):
    """N adverse instances on the full 5 s line (130 beam dofs), simulated for ``duration``."""
    specs = [InstanceSpec(speed=120 * KMH, scenario="adverse", friction_seed=2026 + i) for i in range(n)]
    full = build_model(specs, params, elements_per_span=elements_per_span, timeline=Timeline())
    return replace(full, timeline=_timeline(duration))


def _throughput(model, engine, config):
    t = time.perf_counter()
    res = simulate(model, engine, config)
    wall = time.perf_counter() - t
    run = res[0].meta.get("wall_s", wall)
    sim = model.timeline.t_end - model.timeline.t_start
    return model.n_instances * sim / run, res[0].meta


def layout_rates(model, config: EngineConfig, repeat: int = 1) -> dict:
    """The Taichi engine on ``model`` in the scalar and the lanes layout, alternately
    ``repeat`` times: per layout the median wall rate ``{layout}_instance_seconds_per_second``,
    CPU rate ``{layout}_cpu_instance_seconds_per_second`` (instance-seconds per second of
    process CPU time) and ``{layout}_compile_s`` (of the first run: compile or cache load)."""
    sim = model.n_instances * (model.timeline.t_end - model.timeline.t_start)
    runs = {"scalar": [], "lanes": []}
    for _ in range(max(int(repeat), 1)):
        for layout in runs:
            runs[layout].append(simulate(model, "taichi", replace(config, layout=layout))[0].meta)
    out = {}
    for layout, metas in runs.items():
        out[f"{layout}_instance_seconds_per_second"] = sim / statistics.median(m["wall_s"] for m in metas)
        out[f"{layout}_cpu_instance_seconds_per_second"] = sim / statistics.median(m["cpu_s"] for m in metas)
        out[f"{layout}_compile_s"] = metas[0]["compile_s"]
    out.update(backend=runs["scalar"][0]["backend"], lanes=runs["lanes"][0]["lanes"],
               speedup_vs_scalar=out["lanes_instance_seconds_per_second"] / out["scalar_instance_seconds_per_second"],
               speedup_vs_scalar_cpu=(out["lanes_cpu_instance_seconds_per_second"]
                                      / out["scalar_cpu_instance_seconds_per_second"]))
    return out


def reference_rates(window: float, full: bool, params=None) -> dict:
    """Reference path instance-seconds per second over ``window`` s and (``full``) the 2 s run."""
    rate, _ = _throughput(_model(1, window, params=params), "reference", ReferenceConfig())
    out = {"reference_window_s": window, "reference_instance_seconds_per_second": rate}
    if full:
        full_rate, _ = _throughput(_model(1, FULL_RUN, params=params), "reference", ReferenceConfig())
        out.update(reference_full_instance_seconds_per_second=full_rate,
                   reference_window_over_full_cost=full_rate / rate)
    return out


def run_benchmark(sizes=DEFAULT_SIZES, *, dt: float = 1e-4, duration: float = 0.5, numpy_duration: float = 0.05,
                  reference_duration: float = 0.2, backend: str = "cpu", precision: str = "f64",
                  numpy_max_n: int = 1024, log=None, params=None, reference_full: bool = True,
                  peak: bool = True, lanes: int = 8, repeat: int = 1, max_cpu_s: float | None = None) -> list:
    """Benchmark records, one per ensemble size (see module docstring); every setting after
    ``sizes`` is keyword-only. Every setting is checked before the first measurement;
    ``max_cpu_s``: refuse a benchmark estimated above it (:mod:`pantotaichi.cost`; None: no guard)."""
    log = log or (lambda msg: None)
    cfg = EngineConfig(dt=dt, backend=backend, precision=precision, snapshot_every=0, steps_per_launch=5000,
                       lanes=lanes)
    runs = dict(taichi=duration, numpy=numpy_duration, reference=reference_duration)
    _check_settings(tuple(sizes), cfg, runs, numpy_max_n, repeat)
    if max_cpu_s is not None:
        _check_cost(tuple(sizes), cfg, dict(runs, reference_full=FULL_RUN if reference_full else None),
                    numpy_max_n, repeat, max_cpu_s)
    log("reference path (one instance)" + (f", {reference_duration:g} s window and the full 2 s run"
                                           if reference_full else ""))
    ref = reference_rates(reference_duration, reference_full, params)
    log("f64 peak (numpy matmul, all cores)" if peak else "")
    machine = measured_peak() if peak else {}
    records = []
    for n in sizes:
        log(f"N = {n}: taichi, scalar and {lanes}-lane layouts" + (f" × {repeat}" if repeat > 1 else ""))
        m = _model(n, duration, params=params)
        taichi = layout_rates(m, cfg, repeat)
        auto_w = layout_lanes(cfg, n, init_backend(backend, precision))
        chosen = "lanes" if auto_w > 1 else "scalar"      # the rate reported: the layout auto takes
        rate = taichi[f"{chosen}_instance_seconds_per_second"]
        np_rate = float("nan")
        if n <= numpy_max_n:
            log(f"N = {n}: numpy")
            np_rate, _ = _throughput(_model(n, numpy_duration, params=params), "numpy",
                                     EngineConfig(dt=dt, snapshot_every=0))
        rec = {"n_instances": n, "instance_seconds_per_second": rate, "numpy_instance_seconds_per_second": np_rate,
               **ref, "speedup_vs_reference": rate / ref["reference_instance_seconds_per_second"],
               "speedup_vs_numpy": rate / np_rate, "compile_s": taichi[f"{chosen}_compile_s"], "layout": chosen,
               "auto_lanes": auto_w,     # auto's lane width (its cold tier may be narrower than the lanes timed)
               "cpu_instance_seconds_per_second": taichi[f"{chosen}_cpu_instance_seconds_per_second"], **taichi,
               "precision": precision, "dt": dt, "n_dof": m.line.n_dof, "params_hash": params_hash(m.params)}
        rec.update(_flop_rates(m, rate, dt, machine))
        if "reference_full_instance_seconds_per_second" in ref:
            rec["speedup_vs_reference_full"] = rate / ref["reference_full_instance_seconds_per_second"]
        records.append(rec)
    return records


def _timeline(duration: float) -> Timeline:
    return Timeline(t_end=3.0 + duration, window_start=3.0, start="static")


def _check_settings(sizes: tuple, cfg: EngineConfig, runs: dict, numpy_max_n: int, repeat: int) -> None:
    """One-line ``ValueError`` for a bad benchmark setting, before anything is measured."""
    from ..engines.common import check_step
    from ..inputs import check_field
    from ..params.groups import POSITIVE
    if not sizes:
        raise ValueError("name at least one ensemble size (--n)")
    for n in sizes:
        check_field("--n", n, {"range": Range(1, 2**31 - 1), "integer": True})
    for name, seconds in runs.items():
        check_field(f"{name} duration", seconds, {"range": POSITIVE, "unit": "s"})
        check_step(_timeline(seconds), cfg.dt)           # dt divides the output interval
    check_field("--numpy-max-n", numpy_max_n, {"range": Range(0, None), "integer": True})
    check_field("--repeat", repeat, {"range": Range(1, 1000), "integer": True})


def _check_cost(sizes: tuple, cfg: EngineConfig, runs: dict, numpy_max_n: int, repeat: int, limit: float) -> None:
    """The cost guard over every measurement: both layouts × ``repeat`` per N, numpy, reference."""
    from ..cost import check_total, estimate
    from ..ensemble import EnsembleSetup

    def est(engine, seconds, n, layout="auto"):
        return estimate(EnsembleSetup(engine=engine, timeline=_timeline(seconds),
                                      config=replace(cfg, layout=layout) if engine == "taichi" else
                                      EngineConfig(dt=cfg.dt)), n)
    parts = [est("reference", s, 1) for s in (runs["reference"], runs["reference_full"]) if s]
    for n in sizes:
        parts += [est("taichi", runs["taichi"], n * repeat, layout) for layout in ("scalar", "lanes")]
        if n <= numpy_max_n:
            parts.append(est("numpy", runs["numpy"], n))
    check_total(parts, limit_s=limit)


def _flop_rates(model, rate: float, dt: float, machine: dict) -> dict:
    """Counted flops per instance-step, the sustained GFlop/s and its share of the measured peak."""
    flops = flops_per_instance_step(model)
    steps_per_s = rate / dt
    out = {"flops_per_instance_step": flops, "instance_steps_per_second": steps_per_s,
           "gflops": flops * steps_per_s / 1e9}
    if machine:
        out.update(peak_gflops=machine["gflops"], peak_threads=machine["threads"],
                   fraction_of_peak=out["gflops"] / machine["gflops"])
    return out


def single_run_time(dt: float = 1e-4, backend: str = "cpu") -> dict:
    """Wall time of one full 5 s, 120 km/h instance (static start: 2 s of running) after compile."""
    m = build_model([InstanceSpec(speed=120 * KMH, scenario="adverse")], timeline=Timeline())
    simulate(m, "taichi", EngineConfig(dt=dt, backend=backend))           # compile / warm
    t = time.perf_counter()
    res = simulate(m, "taichi", EngineConfig(dt=dt, backend=backend))[0]
    return {"wall_s": time.perf_counter() - t, "kernel_s": res.meta["wall_s"], "dt": dt,
            "backend": res.meta["backend"]}
