"""The machine's measured f64 peak: a large numpy matrix product on every core.

A matmul of two n × n f64 matrices is 2n³ flops and runs at (close to) the BLAS's best rate,
the practical peak a user's code could reach on this machine. It runs in a subprocess with
``OPENBLAS_NUM_THREADS`` (and the MKL/OMP twins) set to the core count, because pantotaichi
pins numpy's BLAS to one thread in its own process (small solves only contend).
"""
from __future__ import annotations

import json
import os
import subprocess
import sys

_CODE = """
import json, time, numpy as np
n = {n}
a = np.random.default_rng(0).standard_normal((n, n)); b = a.T.copy()
a @ b
best = min((lambda t: (a @ b, time.perf_counter() - t)[1])(time.perf_counter()) for _ in range({repeats}))
print(json.dumps({{"gflops": 2 * n**3 / best / 1e9, "n": n, "seconds": best}}))
"""


def measured_peak(threads: int | None = None, n: int = 2048, repeats: int = 3) -> dict:
    """``{"gflops", "n", "seconds", "threads"}`` of the best of ``repeats`` n × n f64 matmuls."""
    threads = threads or os.cpu_count() or 1
    env = dict(os.environ, OPENBLAS_NUM_THREADS=str(threads), MKL_NUM_THREADS=str(threads),
               OMP_NUM_THREADS=str(threads))
    out = subprocess.run([sys.executable, "-c", _CODE.format(n=n, repeats=repeats)], env=env, check=True,
                         capture_output=True, text=True, timeout=600)
    return dict(json.loads(out.stdout.strip().splitlines()[-1]), threads=threads)
