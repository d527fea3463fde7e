"""Throughput of the Taichi kernel per lane width and precision, each run in a fresh process.

    python benchmarks/lane_width.py [--n 256] [--lanes 8 --lanes 16] [--precision f64] [--rounds 3]

For each round and each width W (alternating, so a shared machine's load hits every width
alike) a subprocess builds the bench's model (``pantotaichi bench``: N adverse instances,
130 beam dofs, dt 0.1 ms), runs ``simulate`` once (compile or offline-cache load: its
``compile_s`` and CPU time are reported) and three more times, and prints the best CPU
seconds per instance-second of the kernel's launch loop (``Result.meta["cpu_s"]``) and of the
whole call, and the best wall rate. A width whose kernel is not compiled yet compiles cold in
its first run (W = 16 f64: ≈ 18 min of CPU; docs/benchmarks.md, "Issue 16").
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

PROBE = "probe"


def probe(n: int, duration: float, lanes: int, precision: str) -> dict:
    """One measurement in this process (see the module docstring)."""
    from pantotaichi.bench import _model
    from pantotaichi.config import EngineConfig
    from pantotaichi.engines import simulate
    model = _model(n, duration)
    cfg = EngineConfig(dt=1e-4, snapshot_every=0, steps_per_launch=5000, layout="lanes", lanes=lanes,
                       precision=precision)
    t0, w0 = time.process_time(), time.perf_counter()
    first = simulate(model, "taichi", cfg)[0].meta
    out = {"compile_s": first["compile_s"], "first_cpu_s": time.process_time() - t0,
           "first_wall_s": time.perf_counter() - w0}
    cpu, wall, whole = [], [], []
    for _ in range(3):
        c0 = time.process_time()
        meta = simulate(model, "taichi", cfg)[0].meta
        whole.append(time.process_time() - c0)
        cpu.append(meta["cpu_s"])
        wall.append(meta["wall_s"])
    sim = n * duration
    return {"n": n, "layout": meta["layout"], "lanes": meta["lanes"], "precision": precision,
            "cpu_s_per_inst_s": min(cpu) / sim, "whole_cpu_s_per_inst_s": min(whole) / sim,
            "inst_s_per_s_wall": sim / min(wall), "inst_s_per_cpu_s": sim / min(cpu), **out}


def main() -> None:
    if len(sys.argv) > 1 and sys.argv[1] == PROBE:
        n, duration, lanes, precision = int(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4]), sys.argv[5]
        print(json.dumps(probe(n, duration, lanes, precision)))
        return
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=256)
    ap.add_argument("--duration", type=float, default=0.1, help="simulated running time per run [s]")
    ap.add_argument("--lanes", type=int, action="append", help="lane widths (repeat); default 8 16")
    ap.add_argument("--precision", default="f64", choices=["f64", "f32"])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--json", help="write the records to this file")
    args = ap.parse_args()
    env = dict(os.environ, TI_SKIP_VERSION_CHECK="ON", OPENBLAS_NUM_THREADS="1")
    records = []
    for _ in range(args.rounds):
        for w in args.lanes or [8, 16]:
            out = subprocess.run([sys.executable, __file__, PROBE, str(args.n), str(args.duration), str(w),
                                  args.precision], env=env, capture_output=True, text=True, check=True).stdout
            records.append(json.loads(out.strip().splitlines()[-1]))
            print(json.dumps(records[-1]), flush=True)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(records, f, indent=1)


if __name__ == "__main__":
    main()
