"""pantotaichi command line (Typer). Thin: parse, call the library, print."""
from __future__ import annotations

import os

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")   # small dense solves: threads only contend

import typer  # noqa: E402

from typing import Optional  # noqa: E402

from .common import PARAMS, guarded, install_sigterm_handler, interrupt_exit_code, load_params, print_json  # noqa: E402

app = typer.Typer(no_args_is_help=True, add_completion=False,
                  help="Dual-strip pantograph – rigid overhead contact line simulator.")


@app.callback()
def _signals(ctx: typer.Context):
    """Dual-strip pantograph – rigid overhead contact line simulator."""
    previous = install_sigterm_handler()       # SIGTERM is handled like Ctrl-C (exit 143)
    if previous is not None:
        import signal
        ctx.call_on_close(lambda: signal.signal(signal.SIGTERM, previous))

from .sweep_cmd import sweep as _sweep  # noqa: E402

app.command("sweep")(_sweep)

from .run_cmd import run as _run  # noqa: E402
from .replay_cmd import replay as _replay  # noqa: E402

app.command("run")(_run)
app.command("replay")(_replay)

from .study_cmd import reproduce as _reproduce, study_app as _study_app  # noqa: E402

app.add_typer(_study_app, name="study")
app.command("reproduce")(_reproduce)

from .calibrate_cmd import calibrate as _calibrate  # noqa: E402

app.command("calibrate")(_calibrate)


@app.command()
@guarded
def validate(
    engine: str = typer.Option("taichi", help="taichi | numpy | reference (the reference result is in docs/parameters.md)"),
    start: str = typer.Option("raise", help="raise (paper protocol) | static"),
    params_spec: Optional[str] = PARAMS,
    json_out: bool = typer.Option(False, "--json", help="print a JSON object"),
):
    """80 km/h baseline vs the Guangzhou Metro line test and the paper (Table 1)."""
    from pantotaichi.params import record
    from pantotaichi.studies.validation import run_validation
    from .tables import print_validation
    eff = load_params(params_spec)
    table, result = run_validation(engine=engine, start=start, params=eff.params)
    if json_out:
        print_json(dict(table, params=record(eff)))
    else:
        print_validation(table, result.meta)
        typer.echo(f"parameters: {eff.label} (hash {eff.hash})")


@app.command()
@guarded
def info(json_out: bool = typer.Option(False, "--json", help="print a JSON object")):
    """Version, available engines and backends, machine."""
    from pantotaichi.sysinfo import system_info
    data = system_info()
    if json_out:
        print_json(data)
    else:
        for k, v in data.items():
            typer.echo(f"{k}: {v}")


from .bench_cmd import bench  # noqa: E402
from .params_cmd import params as _params  # noqa: E402

app.command()(bench)
app.command("params")(_params)


def main(argv=None) -> None:
    """Console entry point: Typer's own usage errors (unknown option, bad value type) become
    the same one-line ``error: ...`` with exit code 2 as the library's input errors."""
    import sys
    try:
        code = app(args=argv, standalone_mode=False)
    except KeyboardInterrupt as exc:
        sys.stderr.write("interrupted\n")
        sys.exit(interrupt_exit_code(exc))
    except Exception as exc:   # click's UsageError/Abort live in typer's vendored click
        if type(exc).__name__ == "Abort":     # click's wrapper of a KeyboardInterrupt
            sys.stderr.write("interrupted\n")
            sys.exit(interrupt_exit_code(exc.__cause__ or exc.__context__))
        if getattr(exc, "exit_code", None) == 2 and hasattr(exc, "format_message"):
            msg = " ".join(exc.format_message().split())
            if msg:                      # empty for "no arguments": the help was printed
                sys.stderr.write(f"error: {msg}\n")
            sys.exit(2)
        raise
    sys.exit(code if isinstance(code, int) else 0)


def console() -> None:
    """The installed ``pantotaichi`` script: :func:`main`, then a prompt exit.

    Once a command has returned, its outputs are closed (every file is written atomically),
    and the interpreter's own teardown — clearing every module and collecting what Taichi's
    frontend built, 0.1–0.2 s of a warm ``run`` (docs/benchmarks.md "Startup") — does nothing
    the command needs. So the streams are flushed, the ``atexit`` handlers run (Rerun's flush
    among them), Taichi's program is finalised (it writes its offline cache then), and the
    process ends with the command's exit code. With another non-daemon thread still running
    the normal exit is kept (it waits for the thread)."""
    import sys
    try:
        main()
        code = 0
    except SystemExit as exc:
        code = exc.code
    if code is None:
        code = 0
    elif not isinstance(code, int):
        sys.stderr.write(f"{code}\n")
        code = 1
    import threading
    if any(t.is_alive() and not t.daemon and t is not threading.main_thread() for t in threading.enumerate()):
        sys.exit(code)
    _finish(code)


def _finish(code: int) -> None:
    """Flush, run the exit handlers, finalise Taichi if it ran, end the process with ``code``."""
    import atexit
    import sys
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    atexit._run_exitfuncs()        # what the interpreter's exit would run first
    if "taichi" in sys.modules:
        from taichi.lang import impl
        if impl.get_runtime().prog is not None:
            import taichi as ti
            ti.reset()             # writes the offline cache of the kernels compiled in this process
    os._exit(code)
