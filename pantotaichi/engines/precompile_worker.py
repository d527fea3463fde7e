"""The background compile's worker (started by :func:`.precompile.start_fast_compile`):
``python -m pantotaichi.engines.precompile_worker JOB`` compiles the fast tier of the job's
model, lets Taichi write its offline cache, then marks the kernel compiled
(:mod:`.lanecache`) and releases the lock; it prints one JSON line (key, W, compile wall and
CPU seconds, pid) to ``background.log``."""
from __future__ import annotations

import json
import os
import pickle
import sys
import time
from pathlib import Path

from .precompile import LOCK_NAME, release


def _work(job_path: Path) -> dict:
    """The worker: compile the fast tier of the job's model, write Taichi's cache, mark it."""
    import dataclasses
    import numpy as np
    import taichi as ti
    from . import lanecache, taichi_engine as te
    job = pickle.loads(job_path.read_bytes())
    job_path.unlink(missing_ok=True)
    model, config = job["model"], job["config"]
    config = dataclasses.replace(config, layout="lanes", backend=job["backend"], precision=job["precision"])
    t0, cpu0 = time.perf_counter(), time.process_time()
    state = (model.q_start, np.zeros_like(model.q_start), model.qc_start, np.zeros_like(model.qc_start))
    te.advance_states(model, state, model.timeline.t_start, 0, config)
    marker = lanecache.marker_path(job["key"])
    ti.reset()                                   # Taichi writes its offline cache here
    lanecache.write_marker(marker)
    return {"key": job["key"], "lanes": config.lanes, "compile_s": time.perf_counter() - t0,
            "compile_cpu_s": time.process_time() - cpu0, "pid": os.getpid()}


def main(argv=None) -> int:
    job = Path((argv or sys.argv[1:])[0])
    lock = job.parent / LOCK_NAME
    try:
        print(json.dumps(_work(job)), flush=True)
        return 0
    finally:
        if lock.exists() and lock.read_text().strip() == str(os.getpid()):
            release(lock)


if __name__ == "__main__":
    sys.exit(main())
