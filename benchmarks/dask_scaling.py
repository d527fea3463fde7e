"""Scaling of a sweep from 1 to 2 Dask workers on this machine, beside the local executor.

The same sweep (``--n`` adverse instances at 120 km/h, friction seeds, chunks of
``--chunk``) runs locally and on a ``LocalCluster`` of 1 and 2 single-threaded worker
processes (each worker's Taichi pool gets cores / workers threads). Wall times exclude the
cluster's start-up (reported separately) but include the workers' first Taichi compile of
their first chunk (the offline cache makes it ~1–2 s). The results of every run are
checked against the local one.

    python benchmarks/dask_scaling.py [--n 64] [--chunk 8] [--engine taichi] [--t-end 5]
"""
from __future__ import annotations

import argparse
import json
import time

from pantotaichi.sweep import make_plan, run_sweep
from pantotaichi.sweep.dask_run import DaskExecutor
from pantotaichi.sysinfo import system_info


class Rows:
    def __init__(self):
        self.rows = []

    def write(self, rows):
        self.rows.extend(rows)


def timed(plan, executor=None):
    sink = Rows()
    t = time.perf_counter()
    run_sweep(plan, sink, executor=executor)
    return time.perf_counter() - t, sink.rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=64)
    ap.add_argument("--chunk", type=int, default=8)
    ap.add_argument("--engine", default="taichi")
    ap.add_argument("--t-end", type=float, default=5.0)
    args = ap.parse_args()
    settings = {"engine": args.engine, "t_end": args.t_end, "chunk_size": args.chunk}
    plan = make_plan([f"friction_seed=1:{args.n}:{args.n}", "scenario=adverse"], settings=settings)
    timed(make_plan(["friction_seed=1:2:2"], settings=settings))      # compile here first
    out = {"n_instances": plan.n_instances, "chunk_size": args.chunk, "engine": args.engine,
           "machine": system_info()["machine"], "cores": system_info()["cpu_count"]}
    wall, ref = timed(plan)
    out["local_s"] = wall
    for workers in (1, 2):
        t = time.perf_counter()
        with DaskExecutor(n_workers=workers) as ex:
            start = time.perf_counter() - t
            wall, rows = timed(plan, ex)
        same = max(abs(a["eta_sigma"] - b["eta_sigma"]) / b["eta_sigma"] for a, b in zip(rows, ref))
        out[f"dask_{workers}"] = {"wall_s": wall, "cluster_start_s": start, "max_rel_diff_vs_local": same}
    out["speedup_2_vs_1_workers"] = out["dask_1"]["wall_s"] / out["dask_2"]["wall_s"]
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
