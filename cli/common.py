"""Shared CLI plumbing: one-line errors with exit code 2, JSON output, stderr console."""
from __future__ import annotations

import functools
import json
import sys

import typer
from rich.console import Console

from pantotaichi.io.jsondata import jsonable

err_console = Console(stderr=True)


class UserError(Exception):
    """A bad input that the CLI reports as one line (exit code 2)."""


def fail(message: str) -> None:
    """Print ``error: message`` on stderr and exit with code 2."""
    # soft_wrap: rich would otherwise break a long message over lines at the console width
    err_console.print(f"error: {message}", markup=False, highlight=False, soft_wrap=True)
    raise typer.Exit(code=2)


def guarded(func):
    """Turn the library's input errors into one-line messages and exit code 2."""
    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        try:
            return func(*args, **kwargs)
        except typer.Exit:
            raise
        except (UserError, ValueError, OSError, KeyError) as exc:
            msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            suggested = getattr(exc, "suggested_dt", None)    # engines.stability.UnstableTimeStep
            if suggested is not None:
                msg += f"; use --dt {suggested:g} or smaller"
            fail(msg)
    return wrapper


def print_json(obj) -> None:
    """Results on stdout as JSON (NaN becomes null)."""
    sys.stdout.write(json.dumps(jsonable(obj), indent=2) + "\n")
