"""Cholesky factor and solves of the line's symmetric positive definite band matrices (the
lower band form of ``model/beam.py``), the setup's ones remembered by their exact inputs.

The factor and solve are LAPACK's ?pbtrf / ?pbtrs through ``scipy.linalg.cholesky_banded``
and ``cho_solve_banded`` (lower). Importing scipy.linalg costs 0.16–0.35 s, a sixth of a warm
single ``run`` (docs/benchmarks.md "Startup"), while a run's setup (the line's static profile,
the compliance at the contacts, the static equilibrium, the kernels' beam factors) factors
and solves the same matrices run after run. :func:`cholesky` and :func:`solve` therefore keep
their results by a digest of the inputs' bytes, dtype and shape, scipy's version and the
machine (its LAPACK gives the bits), in memory (:data:`MEMORY_SIZE`, least recently used out)
and in a bounded folder on disk (:data:`DISK_SIZE` files, ``pantotaichi.diskcache``). A result
read back is the array LAPACK returned for those exact inputs, bit for bit
(``tests/test_banded.py``), and scipy is imported only on a miss. :func:`solve_each` is the
solve of the stepping loops (new right-hand sides every step: never stored).
"""
from __future__ import annotations

import functools
import hashlib
import io
import platform

import numpy as np

from ..diskcache import BoundedCache, DiskStore

MEMORY_SIZE = 64
"""Results kept per process."""
DISK_SIZE = 512
"""Files kept on disk (one array each, 1–40 kB for the lines of the studies)."""


@functools.lru_cache(maxsize=1)
def _machine() -> str:
    """scipy's version and the CPU model: what decides the bits LAPACK returns."""
    import scipy
    cpu = platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as f:
            cpu += next((line.split(":", 1)[1].strip() for line in f if line.startswith("model name")), "")
    except OSError:
        pass
    return f"scipy {scipy.__version__}, numpy {np.__version__}, {cpu}"


class _ArrayStore(DiskStore):
    """Arrays by key (``.npy`` bytes, exact) in ``cache_folder()/banded-<machine digest>/``; a
    file that does not read back as an array counts as absent."""

    def get(self, key) -> np.ndarray | None:
        data = self.get_bytes(key)
        try:
            return None if data is None else np.load(io.BytesIO(data), allow_pickle=False)
        except (OSError, ValueError):
            return None

    def put(self, key, value: np.ndarray) -> None:
        buf = io.BytesIO()
        np.save(buf, value, allow_pickle=False)
        self.put_bytes(key, buf.getvalue())


_STORE = _ArrayStore(lambda: "banded-" + hashlib.sha256(_machine().encode()).hexdigest()[:16], DISK_SIZE)
_CACHE = BoundedCache(MEMORY_SIZE, _STORE)


def _key(op: str, *arrays) -> str:
    h = hashlib.sha256(op.encode())
    for a in arrays:
        a = np.ascontiguousarray(a)
        h.update(f"|{a.dtype.str}{a.shape}|".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def _remembered(key: str, compute) -> np.ndarray:
    """A copy of the result of ``key``: from memory, else from disk, else ``compute()``."""
    return _CACHE.get(key, lambda: np.asarray(compute())).copy()


def cholesky(band: np.ndarray) -> np.ndarray:
    """Lower Cholesky factor, in band form, of the band matrix ``band`` (rows: diagonals)."""
    def compute():
        from scipy.linalg import cholesky_banded
        return cholesky_banded(band, lower=True)
    return _remembered(_key("pbtrf", band), compute)


def solve(factor: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """x with A x = ``rhs`` for the lower band ``factor`` of A (:func:`cholesky`); ``rhs``
    (n,) or (n, m)."""
    return _remembered(_key("pbtrs", factor, rhs), lambda: solve_each(factor, rhs))


def solve_each(factor: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """:func:`solve` without remembering (the stepping loops' solves)."""
    from scipy.linalg import cho_solve_banded
    return cho_solve_banded((factor, True), rhs)


def clear_memory() -> None:
    """Forget the results kept in this process (the disk store stays)."""
    _CACHE.clear()
