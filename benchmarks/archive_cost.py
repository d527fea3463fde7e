"""Wall-time overhead and file size of archiving a sweep to MCAP (issue 5, item 6).

    python benchmarks/archive_cost.py --engine numpy --n 64 --run-time 0.5
    python benchmarks/archive_cost.py --engine taichi --n 256 --run-time 2.0

Runs the same ensemble alternately without and with the archive (plain, archived, ...,
plain); the fastest run of each kind is the estimate, so a first-run compile and load
from other processes do not count as archive cost. Reports the wall time spent inside
the archive writer, and the end-to-end wall and process-CPU differences (the wall
difference is noisy on a shared machine). Engine compile time is reported apart.
"""
from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from pantotaichi.config import EngineConfig
from pantotaichi.engines import simulate
from pantotaichi.ensemble import EnsembleSetup, run_archived
from pantotaichi.io import mcap_io
from pantotaichi.model import InstanceSpec, Timeline, build_model
from pantotaichi.sysinfo import system_info


def ensemble(n: int, run_time: float, elements_per_span: int):
    """n instances over 60–140 km/h and n friction seeds, adverse scenario, static start at 3 s."""
    rng = np.random.default_rng(2026)
    specs = [InstanceSpec(speed=v / 3.6, scenario="adverse", friction_seed=int(s))
             for v, s in zip(np.linspace(60, 140, n), rng.integers(0, 2**31, n))]
    tl = Timeline(t_end=3.0 + run_time, window_start=3.0 + run_time / 2)
    return build_model(specs, timeline=tl, elements_per_span=elements_per_span)


def timed_plain(model, engine, config):
    """(wall [s], process CPU [s], meta) of a run without archive."""
    t0, c0 = time.perf_counter(), time.process_time()
    res = simulate(model, engine=engine, config=config)
    return time.perf_counter() - t0, time.process_time() - c0, res[0].meta


def timed_archived(model, engine, config, path, deflection_every, layout):
    """(wall [s], process CPU [s], wall in the writer [s]: open, chunks, done marks, close)."""
    spent = [0.0]
    cls = mcap_io.ArchiveWriter
    originals = {name: getattr(cls, name) for name in ("__init__", "mark_done", "close", "chunk_sink")}

    def timing(func):
        def wrapped(*a, **k):
            t = time.perf_counter()
            try:
                return func(*a, **k)
            finally:
                spent[0] += time.perf_counter() - t
        return wrapped

    for name in ("__init__", "mark_done", "close"):
        setattr(cls, name, timing(originals[name]))
    cls.chunk_sink = lambda self, *a, **k: timing(originals["chunk_sink"](self, *a, **k))
    try:
        t0, c0 = time.perf_counter(), time.process_time()
        run_archived(EnsembleSetup.for_model(model, engine, config), model, path, deflection_every=deflection_every,
                     layout=layout)
        return time.perf_counter() - t0, time.process_time() - c0, spent[0]
    finally:
        for name, func in originals.items():
            setattr(cls, name, func)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--engine", default="numpy")
    ap.add_argument("--n", type=int, default=64, help="instances")
    ap.add_argument("--run-time", type=float, default=0.5, help="simulated running time per instance [s]")
    ap.add_argument("--dt", type=float, default=2e-4)
    ap.add_argument("--snapshot-every", type=int, default=10, help="beam snapshot every n samples")
    ap.add_argument("--deflection-every", type=int, default=1, help="archive every n-th snapshot")
    ap.add_argument("--elements-per-span", type=int, default=4)
    ap.add_argument("--layout", default="auto", choices=mcap_io.LAYOUTS, help="archive message layout")
    ap.add_argument("--repeat", type=int, default=2, help="archived runs (plain runs: one more)")
    args = ap.parse_args()
    model = ensemble(args.n, args.run_time, args.elements_per_span)
    config = EngineConfig(dt=args.dt, snapshot_every=args.snapshot_every, steps_per_launch=1000)
    plain, archived = [], []
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "sweep.mcap"
        for _ in range(args.repeat):   # alternate, so load from other processes hits both
            *times, meta = timed_plain(model, args.engine, config)
            plain.append(times)
            archived.append(timed_archived(model, args.engine, config, path, args.deflection_every, args.layout))
        *times, _ = timed_plain(model, args.engine, config)
        plain.append(times)
        size = path.stat().st_size
    # the least disturbed run of each kind is the estimate (the machine is shared)
    p_wall, p_cpu = min(w for w, _ in plain), min(c for _, c in plain)
    a_wall, a_cpu = min(a[0] for a in archived), min(a[1] for a in archived)
    writer = min(a[2] for a in archived)
    inst_s = args.n * (model.timeline.t_end - model.timeline.t_start)
    out = {"engine": args.engine, "backend": meta.get("backend"), "n_instances": args.n,
           "simulated_s_per_instance": round(model.timeline.t_end - model.timeline.t_start, 6), "dt": args.dt,
           "nodes": model.line.n_dof // 2, "snapshot_every": args.snapshot_every,
           "deflection_every": args.deflection_every, "layout": args.layout, "compile_s": meta.get("compile_s"),
           "plain_wall_s": [round(w, 3) for w, _ in plain], "archived_wall_s": [round(a[0], 3) for a in archived],
           "writer_s": round(writer, 3), "writer_overhead_pct": round(100 * writer / p_wall, 1),
           "end_to_end_wall_overhead_pct": round(100 * (a_wall - p_wall) / p_wall, 1),
           "end_to_end_cpu_overhead_pct": round(100 * (a_cpu - p_cpu) / p_cpu, 1),
           "file_bytes": size, "bytes_per_instance_second": round(size / inst_s),
           "machine": system_info()["machine"], "cpu_count": system_info()["cpu_count"]}
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
