"""Compile the fast lane kernel in a background process while the foreground serves the job
(docs/scheme.md, "Layout and backends": the cold tier), so that the next run finds it in
Taichi's offline cache.

:func:`start` launches, at most one at a time per offline-cache folder, a detached process
(its own session, ``nice`` 19, stdin closed, output to a log beside the lock) that runs
``python -m pantotaichi.engines.precompile_worker JOB`` (:mod:`.precompile_worker`): it loads the one-instance model and engine
settings the foreground pickled into ``JOB``, initialises Taichi as
``taichi_engine.init_backend`` does with the foreground's thread count
(``TI_CPU_MAX_NUM_THREADS``; Taichi keys its cache by it) and offline-cache folder, launches
``advance`` for 0 steps in the fast tier (which compiles it), lets Taichi write its cache
(``ti.reset``) and only then writes the :mod:`.lanecache` marker. The lock file
``pantotaichi-lanes/background.lock`` holds the worker's pid; a lock whose process is gone or
older than :data:`STALE_S` is stale and taken over. The launcher waits for a short-lived
intermediate process (which starts the worker and exits), so the worker is reparented and
never becomes a zombie of the foreground.

``PANTOTAICHI_BACKGROUND_COMPILE=0`` (also ``off``, ``no``, ``false``) turns it off; the test
suite does (tests/conftest.py).
"""
from __future__ import annotations

import os
import pickle
import subprocess
import sys
import time
from pathlib import Path

BACKGROUND_ENV = "PANTOTAICHI_BACKGROUND_COMPILE"
LOCK_NAME = "background.lock"
STALE_S = 3600.0
"""A lock older than this [s] is stale whatever its pid says (a W = 8 compile takes 3–8 min here)."""
NICE = 19

_DETACH = """
import os, subprocess, sys
os.nice(int(sys.argv[1]))
p = subprocess.Popen(sys.argv[3:], start_new_session=True, stdin=subprocess.DEVNULL, close_fds=True)
with open(sys.argv[2], "w") as fh:
    fh.write(str(p.pid))
os._exit(0)
"""
"""The intermediate process: nice itself, start the worker in a session of its own, write
its pid into the lock, exit at once (the worker is then reparented: no zombie here)."""


def enabled() -> bool:
    """False when ``PANTOTAICHI_BACKGROUND_COMPILE`` says 0 / off / no / false."""
    return os.environ.get(BACKGROUND_ENV, "1").strip().lower() not in ("0", "off", "no", "false")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def busy(folder: Path) -> bool:
    """True while a background compile holds the lock of ``folder`` (a ``pantotaichi-lanes``
    folder); a stale lock is removed."""
    lock = Path(folder) / LOCK_NAME
    try:
        text, age = lock.read_text().strip(), time.time() - lock.stat().st_mtime
    except OSError:
        return False
    if text.isdigit() and _alive(int(text)) and age < STALE_S:
        return True
    if not text and age < 60.0:       # being written by a launcher right now
        return True
    try:
        lock.unlink()
    except OSError:
        pass
    return False


def start(command: list, folder: Path, *, env: dict | None = None) -> int | None:
    """Start ``command`` detached and niced with the lock of ``folder`` held (created with
    O_EXCL: one at a time); returns the worker's pid, or None when one is running already or
    the folder is not writable. The worker releases the lock (:func:`release`)."""
    folder = Path(folder)
    if busy(folder):
        return None
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd = os.open(folder / LOCK_NAME, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
    except OSError:
        return None
    os.close(fd)
    lock = folder / LOCK_NAME
    try:
        with open(folder / "background.log", "ab") as log:
            subprocess.run([sys.executable, "-c", _DETACH, str(NICE), str(lock), *command], stdin=subprocess.DEVNULL,
                           stdout=log, stderr=log, env=env, check=True, timeout=60)
        return int(lock.read_text().strip())
    except (OSError, ValueError, subprocess.SubprocessError):
        release(lock)
        return None


def release(lock: Path) -> None:
    """Remove ``lock`` (a worker at its end, or a launcher that failed)."""
    try:
        Path(lock).unlink()
    except OSError:
        pass


def start_fast_compile(model, config, backend, key: str, folder: Path) -> int | None:
    """Start the background compile of the fast tier for ``model``'s constants (``config``: the
    foreground's engine settings; ``backend``: its :class:`~.taichi_engine.Backend`;
    ``key``: the :mod:`.lanecache` key the worker marks); its pid or None."""
    if not enabled() or busy(folder):
        return None
    folder.mkdir(parents=True, exist_ok=True)
    job = folder / f"{key}.job"
    try:
        job.write_bytes(pickle.dumps({"model": model.subset([0]), "config": config, "key": key,
                                      "backend": backend.name, "precision": backend.precision}))
    except OSError:
        return None
    import taichi as ti
    env = dict(os.environ, TI_CPU_MAX_NUM_THREADS=str(backend.threads),
               TI_OFFLINE_CACHE_FILE_PATH=str(ti.lang.impl.current_cfg().offline_cache_file_path))
    pid = start([sys.executable, "-m", "pantotaichi.engines.precompile_worker", str(job)], folder, env=env)
    if pid is None:
        job.unlink(missing_ok=True)
    return pid
