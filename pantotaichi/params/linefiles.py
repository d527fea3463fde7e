"""Data files a parameter file names: a support survey, rail joints, a wire profile (issue 19).

CSV with a header row, one value per cell, SI units in the column names (docs/surveyed-line.md):

- survey (``[line] survey``): ``x_m`` (support position along the line) and ``height_offset_m``
  (support reference height about the nominal level), optional ``stiffness_n_per_m`` and
  ``clamp_mass_kg`` per support;
- joints (``[line] joints``): ``x_m`` of every rail joint;
- wire profile (``[line] wire_profile``): ``x_m`` and ``dz_m`` (contact-wire irregularity);
- a recorded force (a calibration case's ``record``): ``t_s`` and ``force_n``, or ``f1_n`` and
  ``f2_n`` per strip.

A parameter set holds a :class:`LineFile` per file — its absolute path and the SHA-256 of its
bytes, nothing else — so the content hash is part of every recorded parameter set and of its
hash (``params.files``) while the data stay out of every output. :func:`load` reads a file
(checked, one-line ``ValueError`` for a file that is refused: no header, an unknown or missing
column, an empty or non-finite cell, positions that do not increase, a value whose magnitude
says it is in the wrong unit); :func:`columns` returns the data of a :class:`LineFile`,
re-read and checked against its hash, from a small cache keyed by that hash.
"""
from __future__ import annotations

import csv
import hashlib
import io
import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from ..inputs import check_name


@dataclass(frozen=True)
class LineFile:
    """A data file of a parameter set: ``kind`` (a key of :data:`KINDS`), absolute ``path``
    and the SHA-256 (hex) of its bytes."""

    kind: str
    path: str
    sha256: str

    @property
    def name(self) -> str:
        return Path(self.path).name

    def __str__(self) -> str:
        return f"{self.path} (sha256 {self.sha256[:12]})"


@dataclass(frozen=True)
class Kind:
    """The columns of one kind of file: required, optional, one-of groups (at least one group
    complete), the column whose values must increase strictly, and magnitude bounds
    (column → (lo, hi, the unit a value outside probably was in))."""

    required: tuple
    optional: tuple = ()
    increasing: str = "x_m"
    bounds: dict | None = None
    one_of: tuple = ()


KINDS = {
    "survey": Kind(("x_m", "height_offset_m"), ("stiffness_n_per_m", "clamp_mass_kg"),
                   bounds={"height_offset_m": (-0.2, 0.2, "mm"), "stiffness_n_per_m": (1e3, 1e9, "kN/m"),
                           "clamp_mass_kg": (0.0, 100.0, "g")}),
    "joints": Kind(("x_m",)),
    "wire_profile": Kind(("x_m", "dz_m"), bounds={"dz_m": (-0.05, 0.05, "mm")}),
    "record": Kind(("t_s",), ("force_n", "f1_n", "f2_n"), increasing="t_s",
                   one_of=(("force_n",), ("f1_n", "f2_n"))),
}
"""The file kinds and their columns (module doc). The magnitude bounds refuse a unit mistake
(a support height of 3 given for 3 mm is 3 m: beyond ±0.2 m), not unusual lines."""

SPAN_BOUNDS = (1.0, 30.0)
"""Distance between consecutive surveyed supports [m]: a rigid line's spans are 6–12 m; a
survey outside these bounds was given in another unit (mm) or has a support missing."""


def load(path, kind: str, base: Path | None = None) -> LineFile:
    """Read and check the ``kind`` file at ``path`` (relative to ``base`` when not absolute);
    its :class:`LineFile`. One-line ``ValueError`` / ``OSError`` naming the file (module doc)."""
    check_name(kind, KINDS, "data file kind")
    p = Path(str(path).strip()).expanduser()
    if not str(path).strip():
        raise ValueError(f"an empty path for a {kind} file")
    if not p.is_absolute():
        p = (base or Path.cwd()) / p
    p = p.resolve()
    try:
        data = p.read_bytes()
    except FileNotFoundError:
        raise OSError(f"{kind} file not found: {p}") from None
    except IsADirectoryError:
        raise OSError(f"{kind} file is a directory: {p}") from None
    except PermissionError:
        raise OSError(f"cannot read {kind} file {p}: permission denied") from None
    sha = hashlib.sha256(data).hexdigest()
    _parse(data, kind, p.name)          # checked now, before anything runs
    return LineFile(kind, str(p), sha)


def columns(ref: LineFile) -> dict:
    """The columns of ``ref`` as read-only float arrays, {name: (n_rows,)}; the file is read
    again (once per content, cached) and must still have the recorded hash."""
    return _cached(ref.kind, ref.path, ref.sha256)


@lru_cache(maxsize=16)
def _cached(kind: str, path: str, sha: str) -> dict:
    """Bounded cache keyed by the content hash: what it returns depends on the bytes only."""
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise OSError(f"{kind} file {path} cannot be read any more: {exc.strerror or exc}") from None
    if hashlib.sha256(data).hexdigest() != sha:
        raise ValueError(f"{kind} file {path} changed since it was loaded (sha256 {sha[:12]}); load the "
                         f"parameters again")
    return _parse(data, kind, Path(path).name)


def _parse(data: bytes, kind: str, name: str) -> dict:
    """Columns of a CSV document of ``kind`` (checked, module doc)."""
    import numpy as np   # lazily: the CLI's --help imports this module
    spec = KINDS[kind]
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise ValueError(f"{name}: not UTF-8 text") from None
    rows = [(i + 1, r) for i, r in enumerate(csv.reader(io.StringIO(text)))
            if r and any(c.strip() for c in r) and not r[0].lstrip().startswith("#")]
    if not rows:
        raise ValueError(f"{name}: no rows (a {kind} file needs a header {','.join(spec.required)} and data)")
    header = [c.strip() for c in rows[0][1]]
    _check_header(header, spec, kind, name)
    if len(rows) < 2:
        raise ValueError(f"{name}: a header and no data rows")
    values = np.empty((len(rows) - 1, len(header)))
    for r, (line, cells) in enumerate(rows[1:]):
        if len(cells) != len(header):
            raise ValueError(f"{name}: line {line} has {len(cells)} values, the header names {len(header)}")
        for c, cell in enumerate(cells):
            values[r, c] = _number(cell, header[c], line, name)
    out = {h: values[:, c] for c, h in enumerate(header)}
    _check_values(out, spec, name, [line for line, _ in rows[1:]])
    if kind == "survey":
        if len(values) < 2:
            raise ValueError(f"{name}: a survey needs at least two supports")
        check_spans(out["x_m"], name)
    for a in out.values():
        a.setflags(write=False)
    return out


def _check_header(header: list, spec: Kind, kind: str, name: str) -> None:
    known = spec.required + spec.optional
    if all(_is_number(c) for c in header):
        raise ValueError(f"{name}: missing header row: the first line must name the columns, e.g. "
                         f"{','.join(spec.required + (spec.one_of[0] if spec.one_of else ()))}")
    for h in header:
        try:
            check_name(h, known, f"column of a {kind} file")
        except ValueError as exc:
            raise ValueError(f"{name}: {exc}") from None
    if len(set(header)) < len(header):
        raise ValueError(f"{name}: a column is named twice in the header {','.join(header)}")
    missing = [h for h in spec.required if h not in header]
    if missing:
        raise ValueError(f"{name}: missing column(s) {', '.join(missing)} (header: {','.join(header)})")
    if spec.one_of and not any(all(h in header for h in group) for group in spec.one_of):
        options = " or ".join("+".join(g) for g in spec.one_of)
        raise ValueError(f"{name}: needs the column(s) {options} (header: {','.join(header)})")


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _number(cell: str, column: str, line: int, name: str) -> float:
    text = cell.strip()
    try:
        v = float(text)
    except ValueError:
        raise ValueError(f"{name}: line {line}, {column}: {text!r} is not a number") from None
    if not math.isfinite(v):
        raise ValueError(f"{name}: line {line}, {column} = {text}: every value must be a finite number")
    return v


def _check_values(cols: dict, spec: Kind, name: str, lines: list) -> None:
    import numpy as np   # lazily: the CLI's --help imports this module
    x = cols[spec.increasing]
    bad = np.flatnonzero(np.diff(x) <= 0)
    if len(bad):
        i = int(bad[0])
        raise ValueError(f"{name}: {spec.increasing} must increase strictly: line {lines[i + 1]} "
                         f"({spec.increasing} = {x[i + 1]:g}) follows {x[i]:g}")
    for column, (lo, hi, unit) in (spec.bounds or {}).items():
        if column not in cols:
            continue
        out = np.flatnonzero((cols[column] < lo) | (cols[column] > hi))
        if len(out):
            i = int(out[0])
            si = column.rsplit("_", 1)[-1].replace("n_per_m", "N/m")
            raise ValueError(f"{name}: line {lines[i]}, {column} = {cols[column][i]:g} is outside [{lo:g}, {hi:g}]: "
                             f"given in {unit}? The column is in {_UNITS.get(column, si)}")


_UNITS = {"height_offset_m": "m", "dz_m": "m", "stiffness_n_per_m": "N/m", "clamp_mass_kg": "kg"}


def check_spans(x, name: str) -> None:
    """Distances between consecutive supports within :data:`SPAN_BOUNDS` (one-line error)."""
    import numpy as np   # lazily: the CLI's --help imports this module
    spans = np.diff(np.asarray(x, float))
    lo, hi = SPAN_BOUNDS
    out = np.flatnonzero((spans < lo) | (spans > hi))
    if len(out):
        i = int(out[0])
        raise ValueError(f"{name}: the span from x_m = {x[i]:g} to {x[i + 1]:g} is {spans[i]:g} m, outside "
                         f"[{lo:g}, {hi:g}] m: positions in mm? The column is in m")
