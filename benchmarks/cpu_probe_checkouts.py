"""CPU time of the Taichi kernel's launch loop for several checkouts, alternating, each with
its own Taichi offline cache (so kernels of different commits never share or evict a cache).

    python benchmarks/cpu_probe_checkouts.py ROUNDS NAME=CHECKOUT:CACHE_DIR ... [--layout lanes]
        [--json out.json]

Each measurement is ``compare_bench.CPU_PROBE`` (bench model, N = 256, 0.1 s of running,
dt 0.1 ms; min of 3 runs after a warm-up that compiles or loads the kernel) in a fresh
process with ``PYTHONPATH`` = that checkout and ``TI_OFFLINE_CACHE_FILE_PATH`` = its folder.
Round k runs the checkouts in the given order (k even) or reversed (k odd). Prints, per
checkout, the median of ``kernel_cpu_s_per_instance_second`` and the per-round ratios to the
first checkout (process CPU seconds, all threads: the honest number on a shared machine).
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from compare_bench import CPU_PROBE  # noqa: E402


def probe(checkout: str, cache: str, layout: str, n: int = 256, duration: float = 0.1) -> dict:
    """One CPU probe of ``checkout`` on the offline cache ``cache`` in ``layout``."""
    env = dict(os.environ, PYTHONPATH=checkout, TI_SKIP_VERSION_CHECK="ON", ENABLE_TAICHI_HEADER_PRINT="False",
               PANTOTAICHI_LAYOUT=layout, TI_OFFLINE_CACHE_FILE_PATH=cache)
    t0 = time.time()
    out = subprocess.run([sys.executable, "-c", CPU_PROBE, str(n), str(duration)], cwd=checkout, env=env,
                         capture_output=True, text=True, check=True).stdout
    rec = json.loads(out[out.index("{"):])
    return dict(rec, wall=time.time() - t0, load=os.getloadavg()[0])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("rounds", type=int)
    ap.add_argument("specs", nargs="+", help="NAME=CHECKOUT:CACHE_DIR")
    ap.add_argument("--layout", default="lanes", choices=("scalar", "lanes", "auto"))
    ap.add_argument("--json")
    args = ap.parse_args()
    specs = [(s.split("=", 1)[0], *s.split("=", 1)[1].split(":")) for s in args.specs]
    res = {name: [] for name, _, _ in specs}
    for k in range(args.rounds):
        for name, checkout, cache in (specs if k % 2 == 0 else specs[::-1]):
            res[name].append(probe(checkout, cache, args.layout))
            print(k, name, json.dumps(res[name][-1]), flush=True)
    base = specs[0][0]
    key = "kernel_cpu_s_per_instance_second"
    for name, _, _ in specs:
        ratios = [b[key] / a[key] for a, b in zip(res[base], res[name])]
        print(f"{name}: kernel median {statistics.median(r[key] for r in res[name]):.5f}; ratio to {base} median "
              f"{statistics.median(ratios):.3f} (rounds {' '.join(f'{x:.3f}' for x in ratios)})")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"specs": specs, "layout": args.layout, "runs": res}, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
