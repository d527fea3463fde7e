"""Checking user input before anything runs: names with a suggestion, typed numbers, TOML.

Every failure is a one-line ``ValueError`` (or ``OSError`` for a file) that the CLI prints
as ``error: ...`` with exit code 2 (docs/cli.md).
"""
from __future__ import annotations

import difflib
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
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: {text!r} is not a number") from None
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
            return tomllib.load(fh)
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
