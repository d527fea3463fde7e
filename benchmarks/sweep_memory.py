"""Peak memory of a chunked sweep vs its size (issue 6, item 4; numbers in docs/cli.md).

Each measurement runs in a fresh subprocess: a sweep of ``n_chunks × chunk`` instances
(numpy engine, 1 s of running at dt = 1 ms, 1000 samples per instance) streamed to a CSV
file, once with ``chunk_size = chunk`` and once as a single chunk. Reported: the
tracemalloc peak of Python/numpy allocations during ``run_sweep`` [MiB] and the
process's max RSS [MiB] (which includes the interpreter and imports, ~105 MiB).

    python benchmarks/sweep_memory.py              # chunk 16; 1 2 4 8 chunks; t_end 4 s, dt 1 ms
    python benchmarks/sweep_memory.py --chunk 8 --chunks 1 2 4 --t-end 3.5
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys

CHILD = r"""
import json, resource, sys, tempfile, tracemalloc
from pantotaichi.sweep import make_plan
from pantotaichi.sweep.sinks import CsvSink
from pantotaichi.sweep.run import run_sweep
n, chunk, t_end, dt = int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
# friction_seed as the swept axis: n distinct instances, all on the same line
plan = make_plan([f"friction_seed=0:{n - 1}:{n}"], settings={"engine": "numpy", "dt": dt,
                 "t_end": t_end, "chunk_size": chunk})
# warm-up: lazy imports (scipy.signal in the indices, ...) must not count as sweep memory
class Discard:
    def write(self, rows):
        pass
run_sweep(make_plan(settings={"engine": "numpy", "dt": 2e-4, "t_end": 3.02}), Discard())
with tempfile.TemporaryDirectory() as d:
    sink = CsvSink(f"{d}/r.csv")
    tracemalloc.start()
    out = run_sweep(plan, sink)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    sink.finish(out.summary())
rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps({"n": n, "chunk": chunk, "peak_mib": peak / 2**20, "maxrss_mib": rss,
                  "wall_s": out.wall_s, "done": out.n_done}))
"""


def measure(n: int, chunk: int, t_end: float, dt: float) -> dict:
    """One sweep in a fresh interpreter, so earlier runs do not inflate its peak."""
    res = subprocess.run([sys.executable, "-c", CHILD, str(n), str(chunk), str(t_end), str(dt)],
                         capture_output=True, text=True, check=True)
    return json.loads(res.stdout.strip().splitlines()[-1])


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--chunk", type=int, default=16, help="instances per chunk")
    ap.add_argument("--chunks", type=int, nargs="+", default=[1, 2, 4, 8], help="numbers of chunks")
    ap.add_argument("--t-end", type=float, default=4.0, help="[s]; running starts at 3 s")
    # 1 ms is within the scheme's stability limit for the default design (~5 ms,
    # engines/stability.py) and keeps the benchmark to seconds on a laptop
    ap.add_argument("--dt", type=float, default=1e-3, help="time step [s]")
    args = ap.parse_args(argv)
    print(f"{'instances':>9} {'chunked peak [MiB]':>19} {'one-chunk peak [MiB]':>21} "
          f"{'chunked maxrss [MiB]':>21} {'one-chunk maxrss [MiB]':>23}")
    for k in args.chunks:
        n = k * args.chunk
        a = measure(n, args.chunk, args.t_end, args.dt)
        b = measure(n, n, args.t_end, args.dt)
        print(f"{n:>9} {a['peak_mib']:>19.2f} {b['peak_mib']:>21.2f} {a['maxrss_mib']:>21.1f} "
              f"{b['maxrss_mib']:>23.1f}", flush=True)


if __name__ == "__main__":
    main()
