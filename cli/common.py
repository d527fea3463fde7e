"""Shared CLI plumbing: one-line errors with exit code 2, JSON output, stderr console."""
from __future__ import annotations

import functools
import json
import sys

import typer
from rich.console import Console

err_console = Console(stderr=True)

PARAMS = typer.Option(None, "--params", metavar="FILE|PRESET",
                      help="physical parameters: a TOML parameter file or a preset name (line-test, span-8.5, "
                           "...; `pantotaichi params` lists them) \\[default: line-test]")


YES = typer.Option(False, "--yes", help="run even when the estimated cost is above one CPU-hour "
                                         "(pantotaichi/cost.py)")


def check_options(ctx, skip=(), **values) -> None:
    """Refuse an option the command was given but would not use (``pantotaichi.needs``: one
    table for every command). ``values`` override the command's own (e.g. merged settings);
    ``skip``: options the library checks itself (a sweep's run settings)."""
    from enum import Enum
    from pantotaichi.needs import check_needs
    given = [name for name in ctx.params if name not in skip
             and ctx.get_parameter_source(name).name in ("COMMANDLINE", "ENVIRONMENT", "PROMPT")]
    effective = {k: v.value if isinstance(v, Enum) else v for k, v in ctx.params.items()}
    check_needs(given, effective | values)


def param_inputs(spec) -> list:
    """(label, path) of ``--params`` when it names a file: no output may replace it."""
    from pathlib import Path
    return [("--params", Path(spec))] if spec is not None and Path(str(spec)).is_file() else []


def load_params(spec):
    """The :class:`~pantotaichi.params.EffectiveParams` of ``--params`` (None: the default preset)."""
    from pantotaichi.params import load
    return load(spec)


class Terminated(KeyboardInterrupt):
    """SIGTERM (what batch schedulers, containers and ``timeout`` send), handled like Ctrl-C:
    finished work kept, archives closed, no temporary file left; exit code 128 + 15."""

    exit_code = 143


def interrupt_exit_code(exc) -> int:
    """130 for Ctrl-C (128 + SIGINT), 143 for SIGTERM (128 + SIGTERM)."""
    return getattr(exc, "exit_code", 130)


def install_sigterm_handler():
    """Turn SIGTERM into :class:`Terminated` in the main thread; returns the previous handler
    (None when this is not the main thread, where handlers cannot be installed)."""
    import signal
    import threading
    if threading.current_thread() is not threading.main_thread():
        return None

    def handler(signum, frame):
        raise Terminated()
    return signal.signal(signal.SIGTERM, handler)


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
    from pantotaichi.io.jsondata import jsonable   # numpy: not on the path of --help
    sys.stdout.write(json.dumps(jsonable(obj), indent=2) + "\n")
