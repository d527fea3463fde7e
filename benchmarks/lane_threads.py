"""Per-core throughput of both kernel layouts on 1 thread and on every core.

Each thread count runs in its own process (``TI_CPU_MAX_NUM_THREADS``); in each, the scalar
and the lanes layout alternate ``--repeat`` times on the bench model (N instances, 120 km/h
adverse, dt 0.1 ms, 0.5 s of running; ``bench.layout_rates``, as ``pantotaichi bench``
measures them), medians of the wall and process-CPU rates. The CPU
rate on 1 thread against the one on all threads says how much a core loses when its
neighbours run the same code (docs/benchmarks.md).

    python benchmarks/lane_threads.py [--n 256] [--repeat 3]
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys

PROBE = """
import json, sys
from pantotaichi.bench import _model, layout_rates
from pantotaichi.config import EngineConfig
from pantotaichi.engines.taichi_engine import cpu_threads
n, repeat = int(sys.argv[1]), int(sys.argv[2])
r = layout_rates(_model(n, 0.5), EngineConfig(dt=1e-4, snapshot_every=0), repeat)
out = {layout: {"wall": r[f"{layout}_instance_seconds_per_second"],
                "cpu": r[f"{layout}_cpu_instance_seconds_per_second"]} for layout in ("scalar", "lanes")}
out["threads"] = cpu_threads()
print(json.dumps(out))
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=256)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    rows = []
    for threads in (1, os.cpu_count() or 1):
        env = dict(os.environ, TI_CPU_MAX_NUM_THREADS=str(threads), TI_SKIP_VERSION_CHECK="ON",
                   ENABLE_TAICHI_HEADER_PRINT="False")
        res = subprocess.run([sys.executable, "-c", PROBE, str(args.n), str(args.repeat)], env=env,
                             capture_output=True, text=True, check=True)
        rows.append(json.loads(res.stdout.strip().splitlines()[-1]))
    print(f"N = {args.n}: instance-seconds per second, wall (per CPU second)")
    for r in rows:
        print(f"  {r['threads']} thread(s): scalar {r['scalar']['wall']:.1f} ({r['scalar']['cpu']:.1f}), "
              f"lanes {r['lanes']['wall']:.1f} ({r['lanes']['cpu']:.1f}), "
              f"lanes/scalar {r['lanes']['wall'] / r['scalar']['wall']:.2f} "
              f"({r['lanes']['cpu'] / r['scalar']['cpu']:.2f})")
    if len(rows) == 2:
        for layout in ("scalar", "lanes"):
            loss = 1 - rows[1][layout]["cpu"] / rows[0][layout]["cpu"]
            print(f"  {layout}: per-core rate on all threads is {100 * loss:+.1f} % below 1 thread's")
    print(json.dumps(rows))


if __name__ == "__main__":
    main()
