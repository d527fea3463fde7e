"""Output paths: fail before a simulation starts, and never leave a half-written file."""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

DEFAULT_DIR = Path("recordings")   # default home of .rrd recordings and archives (git-ignored)


def check_writable(path) -> Path:
    """Return ``path`` as a Path after proving a file can be created next to it.

    Raises ``OSError`` with a one-line message otherwise. A real temporary file is created
    and removed because ``os.access`` lies on some mounts (read-only bind mounts, ACLs).
    """
    path = Path(path)
    if path.is_dir():
        raise OSError(f"{path} is a directory, expected a file path")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise OSError(f"cannot write {path}: directory {parent} does not exist")
    if path.exists() and not os.access(path, os.W_OK):
        raise OSError(f"cannot write {path}: permission denied")
    try:
        fd, probe = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".probe", dir=parent)
    except OSError as exc:
        raise OSError(f"cannot write {path}: {exc.strerror or exc}") from None
    os.close(fd)
    os.unlink(probe)
    return path


def partial_path(path: Path) -> Path:
    """Temporary sibling the writer fills; renamed onto ``path`` only once the file is valid."""
    return path.with_name(f".{path.name}.partial-{os.getpid()}")
