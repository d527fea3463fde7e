"""Which lane kernels are already compiled on this machine (the ``auto`` layout's memory).

A W = 8 lane kernel costs ≈ 2 min to compile cold (docs/scheme.md, "Layout and backends"),
once per set of compile-time constants (the pantograph's joint geometry, whether the contact
law is damped, precision, W; not its masses or kr, nor the line or the contact stiffness, which
are runtime values: ``taichi_engine._constants``); Taichi's offline cache keeps
it for later processes. ``auto`` therefore uses the lanes on a kernel it knows to be
compiled, or on a run long enough to repay a cold compile.

A kernel counts as compiled when this process compiled it, or when a marker for its key
lies in ``pantotaichi-lanes/`` *inside* Taichi's offline-cache folder (so clearing that cache,
or pointing ``TI_OFFLINE_CACHE_FILE_PATH`` at a fresh folder, forgets the markers with the
kernels). The key hashes the constants, W, the Taichi version and the source of the kernel
package and of the model layer (where each pantograph's kernel piece lives,
``Pantograph.make_acc_piece``), so an edited kernel is a new key. A wrong marker costs one
cold compile, never a different result: both layouts give bitwise the same numbers (docs/scheme.md, fast math off).
"""
from __future__ import annotations

import functools
import hashlib
import os
from pathlib import Path

_COMPILED: set = set()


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


def kernel_key(consts: dict, lanes: int, backend) -> str:
    """Hex key of one compiled kernel: constants, lane width, the Taichi config that keys its
    offline cache (``backend``, a ``taichi_engine.Backend``: arch and CPU threads), Taichi
    version, kernel source."""
    import taichi as ti
    # Taichi's offline cache keys a kernel by its config too: a process with another thread
    # count (a Dask worker given 1 of 2 cores) compiles its own copy (measured: cold, 2 min)
    config = (str(backend.arch), int(backend.threads))
    text = repr((sorted(consts.items()), int(lanes), config, ti.__version__, _source_digest()))
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def _marker(key: str) -> Path | None:
    try:
        import taichi as ti
        folder = ti.lang.impl.current_cfg().offline_cache_file_path
    except Exception:      # noqa: BLE001 - no Taichi config yet: only the process memory counts
        return None
    return Path(folder) / "pantotaichi-lanes" / key if folder else None


def is_compiled(key: str) -> bool:
    """True when this process compiled the kernel or its marker is in the offline cache."""
    if key in _COMPILED:
        return True
    m = _marker(key)
    return m is not None and m.exists()


def mark_compiled(key: str) -> None:
    """Remember a compiled kernel (in the process; on disk where the offline cache is writable)."""
    _COMPILED.add(key)
    m = _marker(key)
    if m is None:
        return
    try:
        m.parent.mkdir(parents=True, exist_ok=True)
        tmp = m.with_name(f".{m.name}.{os.getpid()}")
        tmp.write_text("compiled\n")
        os.replace(tmp, m)
    except OSError:
        pass               # read-only cache: the process memory still counts
