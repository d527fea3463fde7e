"""Checking user input before anything runs: names with a suggestion, typed numbers, TOML,
and fields whose unit and valid range are their metadata (:func:`setting`, :func:`check_fields`).

Every failure is a one-line ``ValueError`` (or ``OSError`` for a file) that the CLI prints
as ``error: ...`` with exit code 2 (docs/cli.md).
"""
from __future__ import annotations

import difflib
import math
from dataclasses import field, fields
from pathlib import Path


def did_you_mean(name: str, choices) -> str:
    """`` (did you mean 'x'?)`` for the closest of ``choices``, or the list of choices."""
    close = difflib.get_close_matches(name, list(choices), n=1, cutoff=0.6)
    if close:
        return f" (did you mean {close[0]!r}?)"
    return f"; known: {', '.join(choices)}"


def check_name(name: str, choices, what: str = "name") -> str:
    """Return ``name`` if known, else raise a one-line ``ValueError`` with a suggestion."""
    if name not in choices:
        raise ValueError(f"unknown {what} {name!r}{did_you_mean(name, choices)}")
    return name


def parse_number(name: str, text, kind: str):
    """Parse one value: ``kind`` is "float", "int" or "str"."""
    if kind == "str":
        return str(text).strip()
    if isinstance(text, bool):
        raise ValueError(f"{name}: {text!r} is not a number")
    try:
        value = float(text)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"{name}: {text!r} is not a number") from None
    if not math.isfinite(value):
        raise ValueError(f"{name}: {text!r} is not a finite number")
    if kind == "int":
        if not value.is_integer():
            raise ValueError(f"{name}: {text!r} is not an integer")
        return int(value)
    return value


def read_toml(path: Path, what: str = "file") -> dict:
    """The TOML document at ``path``; one-line errors for a missing, unreadable or malformed file."""
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"malformed TOML in {path}: {exc}") from None
    except FileNotFoundError:
        raise OSError(f"{what} not found: {path}") from None
    except IsADirectoryError:
        raise OSError(f"{what} is a directory: {path}") from None
    except PermissionError:
        raise OSError(f"cannot read {what} {path}: permission denied") from None
    except UnicodeDecodeError:
        raise ValueError(f"malformed TOML in {path}: not UTF-8 text") from None
    try:
        check_finite(data, "")
    except ValueError as exc:
        raise ValueError(f"{Path(path).name}: {exc}") from None
    return data


# ---------------------------------------------------------------- fields with a documented range
def setting(default, unit: str, meaning: str, valid=None, *, choices=None, integer: bool = False):
    """A dataclass field whose unit, meaning and valid range (a :class:`~pantotaichi.params.Range`)
    or choices are its metadata: the one home of that range, which :func:`check_fields` reads."""
    return field(default=default, metadata={"unit": unit, "help": meaning, "range": valid,
                                            "choices": choices, "integer": integer})


def check_field(name: str, value, meta) -> None:
    """One-line ``ValueError`` unless ``value`` fits field ``name``'s metadata (:func:`setting`):
    one of its choices, or a number (a whole number when ``integer``) that is finite and within
    its range. ``bool`` and text are not numbers."""
    if meta.get("choices") is not None:
        check_name(value, meta["choices"], name)
        return
    valid = meta.get("range")
    number = isinstance(value, (int, float)) and not isinstance(value, bool)
    if meta.get("integer"):
        if not number or (isinstance(value, float) and not value.is_integer()):
            raise ValueError(f"{name} must be a whole number, got {value!r}")
    elif not number:
        if valid is not None:
            raise ValueError(f"{name} must be a number, got {value!r}")
        return
    if valid is not None and not valid.contains(_as_float(value)):
        unit = f" {meta['unit']}" if meta.get("unit") not in (None, "", "-") else ""
        raise ValueError(f"{name} must be in {valid.describe()}{unit}, got {value!r}")


def _as_float(value) -> float:
    """``float(value)``; an integer too large for a float counts as infinite."""
    try:
        return float(value)
    except OverflowError:
        return math.inf if value > 0 else -math.inf


def check_fields(obj, skip=()) -> None:
    """:func:`check_field` for every field of dataclass ``obj`` that has a range or choices."""
    for f in fields(obj):
        if f.name not in skip and (f.metadata.get("range") is not None or f.metadata.get("choices") is not None
                                   or f.metadata.get("integer")):
            check_field(f.name, getattr(obj, f.name), f.metadata)


def check_finite(data, where: str) -> None:
    """Every number in a parsed TOML document (tables, arrays, inline tables) is finite: TOML
    allows ``inf`` and ``nan``, and no field of any input file means either (one-line
    ``ValueError`` naming the key)."""
    if isinstance(data, dict):
        for key, value in data.items():
            check_finite(value, f"{where}.{key}" if where else str(key))
    elif isinstance(data, list):
        for i, value in enumerate(data):
            check_finite(value, f"{where}[{i}]")
    elif isinstance(data, float) and not math.isfinite(data):
        raise ValueError(f"{where} = {data!r} is not a finite number")
