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
