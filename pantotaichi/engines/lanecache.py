"""Which kernels are already compiled on this machine (the ``auto`` layout's memory).

A W = 8 lane kernel costs ≈ 2 min to compile cold (docs/scheme.md, "Layout and backends"),
once per set of compile-time constants (the pantograph's joint geometry, whether the contact
law is damped, precision, W; not its masses or kr, nor the line or the contact stiffness, which
are runtime values: ``taichi_engine._constants``); Taichi's offline cache keeps
it for later processes. ``auto`` therefore uses the lanes on a kernel it knows to be
compiled, or on a run long enough to repay a cold compile.

Every tier is remembered (``lanetiers``: the scalar kernel, the cold tier, the fast lanes), so
``auto`` knows which cold compile a run would pay. A kernel counts as compiled when this
process compiled it, or when a marker for its key
lies in ``pantotaichi-lanes/`` *inside* Taichi's offline-cache folder (so clearing that cache,
or pointing ``TI_OFFLINE_CACHE_FILE_PATH`` at a fresh folder, forgets the markers with the
kernels). A marker written after this process initialised Taichi does not count (Taichi reads
its cache's index when it starts, so a kernel a background compile cached since then would be
compiled again here, cold). The key hashes the constants, W, the CFG option, the Taichi version and the source of the kernel
package and of the model layer (where each pantograph's kernel piece lives,
``Pantograph.make_acc_piece``), so an edited kernel is a new key. A wrong marker costs one
cold compile, never a different result: both layouts give bitwise the same numbers (docs/scheme.md, fast math off).
"""
from __future__ import annotations

import functools
import hashlib
import os
import time
from pathlib import Path

_COMPILED: set = set()
_INIT_TIME = [float("inf")]
"""Wall-clock time [s since the epoch] at which this process last initialised Taichi
(:func:`note_init`); markers newer than that are not trusted in this process."""


def note_init() -> None:
    """Record that Taichi was (re)initialised now (``taichi_engine.init_backend``)."""
    _INIT_TIME[0] = time.time()


@functools.lru_cache(maxsize=1)
def _source_digest() -> str:
    """Digest of the source files of the kernel package and of the model layer, whose
    pantograph modules hold their kernel pieces (read once per process)."""
    h = hashlib.sha256()
    package = Path(__file__).parent.parent
    files = sorted((package / "engines" / "taichi_kernels").glob("*.py")) + sorted((package / "model").glob("*.py"))
    for f in files:
        h.update(f"{f.parent.name}/{f.name}".encode() + b"\0" + f.read_bytes())
    return h.hexdigest()[:16]


def kernel_key(consts: dict, lanes: int, backend, cfg_optimization: bool = True) -> str:
    """Hex key of one compiled kernel: constants, lane width, the Taichi config that keys its
    offline cache (``backend``, a ``taichi_engine.Backend``: arch and CPU threads; the CFG
    optimisation of its tier), Taichi version, kernel source."""
    import taichi as ti
    # Taichi's offline cache keys a kernel by its config too: a process with another thread
    # count (a Dask worker given 1 of 2 cores) compiles its own copy (measured: cold, 2 min)
    config = (str(backend.arch), int(backend.threads)) + (() if cfg_optimization else ("cfg_optimization=False",))
    text = repr((sorted(consts.items()), int(lanes), config, ti.__version__, _source_digest()))
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def marker_path(key: str) -> Path | None:
    """Where the marker of ``key`` lies (None before Taichi is initialised or without a cache)."""
    try:
        import taichi as ti
        folder = ti.lang.impl.current_cfg().offline_cache_file_path
    except Exception:      # noqa: BLE001 - no Taichi config yet: only the process memory counts
        return None
    return Path(folder) / "pantotaichi-lanes" / key if folder else None


def is_compiled(key: str) -> bool:
    """True when this process compiled the kernel or its marker is in the offline cache,
    written before this process initialised Taichi."""
    if key in _COMPILED:
        return True
    m = marker_path(key)
    try:
        return m is not None and m.stat().st_mtime < _INIT_TIME[0]
    except OSError:
        return False


def folder() -> Path | None:
    """The ``pantotaichi-lanes`` folder of the offline cache in use (None: no cache)."""
    m = marker_path("x")
    return m.parent if m is not None else None


def mark_compiled(key: str) -> None:
    """Remember a compiled kernel (in the process; on disk where the offline cache is writable)."""
    _COMPILED.add(key)
    write_marker(marker_path(key))


def write_marker(m: Path | None) -> None:
    """Write the marker file ``m`` atomically (nothing for None or a read-only cache)."""
    if m is None:
        return
    try:
        m.parent.mkdir(parents=True, exist_ok=True)
        tmp = m.with_name(f".{m.name}.{os.getpid()}")
        tmp.write_text("compiled\n")
        os.replace(tmp, m)
    except OSError:
        pass               # read-only cache: the process memory still counts
