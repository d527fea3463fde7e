"""Output paths: fail before a simulation starts, and never leave a half-written file."""
from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass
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
    _probe(str(path), path, parent)
    return path


def partial_path(path: Path) -> Path:
    """Temporary sibling the writer fills; renamed onto ``path`` only once the file is valid."""
    return path.with_name(f".{path.name}.partial-{os.getpid()}")


@dataclass(frozen=True)
class Output:
    """One output of a command: the option that names it, its path, and whether it is a folder
    the command fills with ``files`` (``reproduce --out``, ``calibrate --out``) or one file."""

    option: str
    path: Path | None
    folder: bool = False
    files: tuple = ()


def check_outputs(outputs, inputs=()) -> list:
    """Every output of a command, checked before any work (docs/cli.md "Exit codes"); the
    outputs with a path come back as resolved paths. ``inputs``: (label, path) of the files the
    command reads, which no output may replace.

    A file output: not an existing folder, its parent an existing, writable folder (proved by
    creating a temporary file: ``os.access`` says yes to root and on some read-only mounts);
    an existing file is replaced when the command ends. A folder output: not an existing file;
    created if missing, in an existing, writable parent; the files it will hold not folders.
    No two outputs (a folder's files included) and no output and input on one path. One-line
    ``OSError`` (unwritable) or ``ValueError`` (a clash) naming the option otherwise."""
    claimed: dict = {}
    for label, path in inputs:
        if path is not None:
            claimed[Path(path).resolve()] = f"the input {label} {path}"
    resolved = []
    for out in outputs:
        if out.path is None:
            continue
        path = Path(out.path)
        targets = _check_folder(out, path) if out.folder else [_check_file(out.option, path)]
        for target in targets:
            key = target.resolve()
            if key in claimed:
                raise ValueError(f"{out.option} {path} would overwrite {claimed[key]}; name another path")
            claimed[key] = f"{out.option} {path}"
        resolved.append(path.resolve())
    return resolved


def _check_file(option: str, path: Path) -> Path:
    if path.is_dir():
        raise OSError(f"{option} {path} is a directory; it needs a file path")
    _check_parent(option, path)
    if path.exists() and not os.access(path, os.W_OK):
        raise OSError(f"{option} {path}: permission denied")
    return path


def _check_folder(out: Output, path: Path) -> list:
    if path.exists() and not path.is_dir():
        raise OSError(f"{out.option} {path} is a file; it needs a directory (for {', '.join(out.files)})")
    if not path.exists():
        _check_parent(out.option, path)
    else:
        _probe(f"{out.option} {path}", path, path)
    for name in out.files:
        if (path / name).is_dir():
            raise OSError(f"{out.option} {path}: {name} is a directory where a file is written")
    return [path] + [path / name for name in out.files]


def _check_parent(option: str, path: Path) -> None:
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        first = next((p for p in (parent, *parent.parents) if p.exists()), None)
        if first is not None and not first.is_dir():
            raise OSError(f"{option} {path}: {first} is a file, not a directory")
        raise OSError(f"{option} {path}: directory {parent} does not exist")
    _probe(f"{option} {path}", path, parent)


def _probe(label: str, path: Path, folder: Path) -> None:
    """Create and remove a temporary file in ``folder``: the one proof that it is writable
    (``label`` names the output in the error: the path, or the option and the path)."""
    try:
        fd, probe = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".probe", dir=folder)
    except OSError as exc:
        raise OSError(f"cannot write {label}: {exc.strerror or exc}") from None
    os.close(fd)
    os.unlink(probe)
