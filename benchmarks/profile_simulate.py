"""cProfile of one warm ``simulate`` of the bench model (where the CPU of a whole run goes,
kernel launches and the Python result assembly; issue 15 wave 3).

    PYTHONPATH=CHECKOUT TI_OFFLINE_CACHE_FILE_PATH=CACHE python benchmarks/profile_simulate.py
        [--layout lanes] [--n 256] [--duration 0.1] [--top 45]

Runs the model twice (compile or cache load, warm-up), then profiles the third call and
prints its process CPU seconds and the ``--top`` entries by cumulative time. Run it once per
checkout to compare them (the profiler inflates the times; compare within one run only).
"""
from __future__ import annotations

import argparse
import cProfile
import io
import pstats
import sys
import time


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--layout", default="lanes", choices=("scalar", "lanes", "auto"))
    ap.add_argument("--n", type=int, default=256)
    ap.add_argument("--duration", type=float, default=0.1)
    ap.add_argument("--top", type=int, default=45)
    args = ap.parse_args()
    from pantotaichi.bench import _model
    from pantotaichi.config import EngineConfig
    from pantotaichi.engines import simulate
    model = _model(args.n, args.duration)
    cfg = EngineConfig(dt=1e-4, snapshot_every=0, steps_per_launch=5000, layout=args.layout)
    for _ in range(2):
        simulate(model, "taichi", cfg)
    prof = cProfile.Profile()
    c0 = time.process_time()
    prof.enable()
    simulate(model, "taichi", cfg)
    prof.disable()
    print(f"process CPU of the profiled simulate: {time.process_time() - c0:.3f} s")
    out = io.StringIO()
    pstats.Stats(prof, stream=out).sort_stats("cumulative").print_stats(args.top)
    print(out.getvalue())
    return 0


if __name__ == "__main__":
    sys.exit(main())
