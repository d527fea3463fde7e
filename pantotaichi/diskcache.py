"""pantotaichi's bounded caches: the on-disk folder, a store of bytes by key, and the bounded
memory in front of a store.

Two stores use it: the stability check's spectral radii (``engines/stability.py``) and the
banded factors and static solves of a run's setup (``model/banded.py``). Each is a folder of
small files under :func:`cache_folder`, at most ``maxsize`` of them (the least recently used
go first). Writes are atomic (a temporary file moved into place), so concurrent processes (a
Dask worker per core, parallel sweeps) share a store safely, and any OS error leaves the value
unstored (a read-only home still runs).
"""
from __future__ import annotations

import contextlib
import hashlib
import os
import shutil
from collections import OrderedDict
from pathlib import Path
from typing import Callable

CACHE_DIR_ENV = "PANTOTAICHI_CACHE_DIR"
"""Environment variable: the folder of pantotaichi's on-disk caches (default
``$XDG_CACHE_HOME/pantotaichi``, else ``~/.cache/pantotaichi``); ``off`` keeps them in memory."""


def cache_folder() -> Path | None:
    """The folder of the on-disk caches (:data:`CACHE_DIR_ENV`), None when they are off."""
    value = os.environ.get(CACHE_DIR_ENV, "").strip()
    if value.lower() == "off":
        return None
    if value:
        return Path(value)
    base = os.environ.get("XDG_CACHE_HOME", "").strip()
    return (Path(base) if base else Path.home() / ".cache") / "pantotaichi"


SIBLINGS = 4
"""Folders of one store kept side by side (``<prefix>-<digest>``: one per code or machine
digest, e.g. two checkouts in use); the least recently written go first beyond it."""


class DiskStore:
    """Bytes by key, one file each, in ``cache_folder()/<subfolder()>/``, at most ``maxsize``
    files. ``subfolder`` is called on each access: ``<prefix>-<digest>``, where the digest may
    name the code, so an edit starts a new folder (at most :data:`SIBLINGS` of one prefix
    stay). Reading a value touches its file: the pruning removes the least recently used first."""

    def __init__(self, subfolder: Callable[[], str], maxsize: int):
        self.subfolder, self.maxsize = subfolder, int(maxsize)

    def _path(self, key) -> Path | None:
        folder = cache_folder()
        if folder is None:
            return None
        name = hashlib.sha256(repr(key).encode()).hexdigest()[:32]
        return folder / self.subfolder() / name

    def get_bytes(self, key) -> bytes | None:
        """The stored bytes of ``key``, None if there are none (or the store is off)."""
        path = self._path(key)
        if path is None:
            return None
        try:
            data = path.read_bytes()
        except OSError:
            return None
        with contextlib.suppress(OSError):
            os.utime(path)
        return data

    def put_bytes(self, key, data: bytes) -> None:
        """Store ``data`` under ``key`` (nothing on an OS error or with the store off)."""
        path = self._path(key)
        if path is None:
            return
        try:
            new_folder = not path.parent.is_dir()
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_name(f".{path.name}.{os.getpid()}")
            tmp.write_bytes(data)
            os.replace(tmp, path)
            self._prune(path.parent)
            if new_folder:
                _prune_siblings(path.parent)
        except OSError:
            pass

    def _prune(self, folder: Path) -> None:
        entries = [e for e in os.scandir(folder) if e.is_file() and not e.name.startswith(".")]
        if len(entries) <= self.maxsize:
            return
        entries.sort(key=lambda e: e.stat().st_mtime)
        for e in entries[: len(entries) - self.maxsize]:
            with contextlib.suppress(OSError):
                os.remove(e.path)


def _prune_siblings(folder: Path) -> None:
    """Remove the oldest folders named like ``folder`` (same prefix before the last ``-``)
    beyond :data:`SIBLINGS`."""
    prefix = folder.name.rsplit("-", 1)[0] + "-"
    siblings = [e for e in os.scandir(folder.parent) if e.is_dir() and e.name.startswith(prefix)]
    if len(siblings) <= SIBLINGS:
        return
    siblings.sort(key=lambda e: e.stat().st_mtime)
    for e in siblings[: len(siblings) - SIBLINGS]:
        if e.path != str(folder):
            shutil.rmtree(e.path, ignore_errors=True)


class BoundedCache:
    """Least-recently-used memory of at most ``maxsize`` results, in front of an optional
    ``store`` with ``get(key)`` (None: not there) and ``put(key, value)`` (a :class:`DiskStore`
    that encodes its values)."""

    def __init__(self, maxsize: int, store=None):
        self.maxsize, self._data, self.store = int(maxsize), OrderedDict(), store

    def get(self, key, compute):
        """The value of ``key``: from memory, else from the store, else ``compute()`` (kept in both)."""
        if key in self._data:
            self._data.move_to_end(key)
            return self._data[key]
        value = self.store.get(key) if self.store is not None else None
        if value is None:
            value = compute()
            if self.store is not None:
                self.store.put(key, value)
        self._data[key] = value
        if len(self._data) > self.maxsize:
            self._data.popitem(last=False)
        return value

    def __len__(self) -> int:
        return len(self._data)

    def clear(self) -> None:
        self._data.clear()
