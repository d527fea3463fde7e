"""``pantotaichi sweep``: ensemble sweeps from ``--set`` grids/lists or a TOML file.

Thin edge (STYLE): parsing, checks and execution are in ``pantotaichi.sweep`` /
``pantotaichi.sweep.run`` / ``pantotaichi.sweep.sinks``; this module maps options onto them,
prints the table on stdout and the progress bar on stderr.
"""
from __future__ import annotations

import sys
from pathlib import Path
from typing import List, Optional

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from pantotaichi.config import BACKENDS, PRECISIONS, SWEEP_CHUNK_SIZE, WINDOW_AHEAD, WINDOW_BEHIND

from .common import PARAMS, YES, check_options, err_console, guarded, interrupt_exit_code, param_inputs


# The table fits 80 columns with a few axes; max/min and the rest are in the files.
_TABLE_INDICES = (("eta_phi", "η_φ\n[deg]", "{:.3f}"), ("eta_sigma", "η_σ\n[N]", "{:.2f}"),
                  ("eta_U", "η_U\n[%]", "{:.2f}"), ("mean", "mean\n[N]", "{:.1f}"),
                  ("lp20_stat_min", "F_m−3σ\n[N]", "{:.1f}"), ("contact_loss_pct", "loss\n[%]", "{:.2f}"))


def _check_outputs(file, params_spec, csv_path, json_path, mcap_path) -> None:
    """Every output (the CSV's .params.toml too) before anything is built or run; none may
    replace another or an input."""
    from pantotaichi.io.paths import Output, check_outputs
    from pantotaichi.sweep.sinks import params_path
    sidecar = params_path(csv_path) if csv_path is not None else None
    outputs = [Output("--csv", csv_path), Output("--csv (its parameter file)", sidecar),
               Output("--json-out", json_path), Output("--mcap", mcap_path)]
    inputs = ([("--file", file)] if file is not None else []) + param_inputs(params_spec)
    check_outputs(outputs, inputs)


def _open_sinks(plan, csv_path, json_path, json_stdout, mcap_path):
    """Open every output before simulating (their paths were checked before the plan was made)."""
    from pantotaichi.sweep.sinks import ArchiveSink, CsvSink, JsonSink, Sinks
    sinks = Sinks()
    if mcap_path is not None:
        sinks.add(ArchiveSink, mcap_path, plan)
    if csv_path is not None:
        sinks.add(CsvSink, csv_path, plan)
    if json_path is not None:
        sinks.add(JsonSink, plan.describe(), path=json_path)
    if json_stdout:
        sinks.add(JsonSink, plan.describe(), stream=sys.stdout)
    return sinks


def _run(plan, sinks, show: bool, preview_rows: int):
    """Run the sweep here or on a Dask cluster (``--executor``), with the progress bar."""
    if plan.settings.executor != "dask":
        return _run_with_progress(plan, sinks, show, preview_rows, None)
    from pantotaichi.sweep.dask_run import DaskExecutor
    s = plan.settings
    with DaskExecutor(scheduler=s.scheduler, n_workers=s.workers) as executor:
        return _run_with_progress(plan, sinks, show, preview_rows, executor)


def _run_with_progress(plan, sinks, show: bool, preview_rows: int, executor):
    """Run the sweep with a rich progress bar on stderr, advanced per block of steps."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn
    from pantotaichi.sweep.sinks import ArchiveSink
    from pantotaichi.sweep.run import run_sweep
    archive = next((s.writer for s in sinks.items if isinstance(s, ArchiveSink)), None)
    if not show:
        return run_sweep(plan, sinks, None, preview_rows, archive, executor)
    columns = (TextColumn(f"sweep {plan.n_instances} instances"), BarColumn(),
               TextColumn("{task.percentage:>5.1f} %"), TimeElapsedColumn(), TextColumn("ETA"),
               TimeRemainingColumn())
    with Progress(*columns, console=Console(stderr=True), transient=False) as bar:
        task = bar.add_task("sweep", total=1.0)

        def tick(done, total):
            bar.update(task, completed=done, total=total)

        return run_sweep(plan, sinks, tick, preview_rows, archive, executor)


def _print_table(plan, outcome) -> None:
    """Indices of the first instances (user units); the files hold every row.

    Only axes with several values get a column (one-point axes go in the caption), so
    the table fits 80 columns for the usual two or three axes.
    """
    from rich import box
    varying = [n for n, v in plan.axes.items() if len(v) > 1]
    fixed = [f"{n} = {_fmt(v[0])}" for n, v in plan.axes.items() if len(v) == 1]
    table = Table(title=f"sweep: {outcome.n_done} of {outcome.n_total} instances "
                        f"({outcome.n_diverged} diverged)", caption=", ".join(fixed) or None,
                  box=box.SIMPLE_HEAD)
    table.add_column("#", justify="right", no_wrap=True)
    for name in varying:
        table.add_column(escape("speed\n[km/h]" if name == "speed" else name), justify="right", no_wrap=True)
    table.add_column("status", no_wrap=True)
    for _, title, _ in _TABLE_INDICES:
        table.add_column(escape(title), justify="right", no_wrap=True)  # "[deg]" is not markup
    for row in outcome.preview:
        cells = [str(row["instance"])]
        cells += [_fmt(row["speed_kmh" if n == "speed" else n]) for n in varying]
        cells.append(row["status"])
        cells += [fmt.format(row[k]) if row[k] == row[k] else "nan" for k, _, fmt in _TABLE_INDICES]
        table.add_row(*cells)
    Console().print(table)
    if outcome.n_done > len(outcome.preview):
        Console().print(f"… {outcome.n_done - len(outcome.preview)} more rows (write them with --csv / --json-out)")
    worst = worst_row(outcome.preview)
    if worst is not None:
        where = ", ".join(f"{n} = {_fmt(worst['speed_kmh' if n == 'speed' else n])}" for n in varying)
        flag = "; F_m − 3σ ≤ 0" if worst.get("low_force_flag") == 1.0 else ""
        Console().print(f"worst of these: #{worst['instance']}{f' ({where})' if where else ''}: F_m − 3σ = "
                        f"{worst['lp20_stat_min']:.1f} N (20 Hz), σ = {worst['lp20_std']:.2f} N{flag}",
                        markup=False, highlight=False, soft_wrap=True)


def worst_row(rows: list):
    """The row with the lowest statistical minimum F_m − 3σ (EN 50367's acceptance criterion;
    NaN rows skipped), or None."""
    ok = [r for r in rows if r.get("lp20_stat_min") == r.get("lp20_stat_min") and r.get("lp20_stat_min") is not None]
    return min(ok, key=lambda r: r["lp20_stat_min"]) if ok else None


def _fmt(value) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


@guarded
def sweep(
    ctx: typer.Context,
    *,
    set_: List[str] = typer.Option([], "--set", "-s", metavar="NAME=SPEC",
                                   help="sweep axis: NAME=START:STOP:NUM (grid, NUM points) or NAME=v1,v2 (list); "
                                        "repeatable; speed in km/h; NAME is a per-instance parameter (speed, kb, "
                                        "...) or a shared one, GROUP.FIELD (line.support_stiffness, ...), or start_position_m "
                                        "(the stretch of a surveyed line)"),
    file: Optional[Path] = typer.Option(None, "--file", "-f", help="TOML sweep file (tables sweep, run, params.*)"),
    params_spec: Optional[str] = PARAMS,
    param: List[str] = typer.Option([], "--param", metavar="SECTION.FIELD=VALUE",
                                    help="physical parameter override, e.g. line.lead_spans=3"),
    engine: Optional[str] = typer.Option(None, help="taichi | numpy | reference \\[default: taichi]"),
    backend: Optional[str] = typer.Option(None, help=f"taichi backend: {' | '.join(BACKENDS)}"),
    precision: Optional[str] = typer.Option(None, help=f"{' | '.join(PRECISIONS)} (f32: taichi only)"),
    dt: Optional[str] = typer.Option(None, help="time step \\[s], must divide 1 ms, or 'auto' (by accuracy, "
                                                "--tolerance; docs/scheme.md) \\[default: 1e-4]"),
    tolerance: Optional[float] = typer.Option(None, help="relative index error allowed by --dt auto \\[default: 1e-3]"),
    elements_per_span: Optional[int] = typer.Option(None, help="beam elements per 8 m span \\[default: 4]"),
    t_end: Optional[float] = typer.Option(None, help="end of the run \\[s] (running starts at 3 s) \\[default: 5]"),
    window_start: Optional[float] = typer.Option(None, help="statistics window start \\[s] "
                                                            "\\[default: min(3.2, (3 + t_end)/2)]"),
    start: Optional[str] = typer.Option(None, help="static | raise \\[default: static]"),
    variant: Optional[str] = typer.Option(None, help="multibody | lumped \\[default: multibody]"),
    chunk_size: Optional[int] = typer.Option(None, help=f"instances per chunk (bounds memory) \\[default: {SWEEP_CHUNK_SIZE}]"),
    window: Optional[bool] = typer.Option(None, "--window/--no-window",
                                          help="integrate a sliding window of spans around the pantograph, not the "
                                               "whole line (ensemble engines; docs/scheme.md \"Sliding window\") "
                                               "\\[default: no]"),
    window_behind: Optional[int] = typer.Option(None, help=f"sliding window: whole spans behind the rear contact "
                                                           f"\\[default: {WINDOW_BEHIND}]"),
    window_ahead: Optional[int] = typer.Option(None, help=f"sliding window: whole spans beyond the front contact "
                                                          f"\\[default: {WINDOW_AHEAD}]"),
    executor: Optional[str] = typer.Option(None, help="local | dask: run the chunks here or on a Dask cluster "
                                                      "\\[default: local]"),
    scheduler: Optional[str] = typer.Option(None, help="Dask scheduler address (tcp://HOST:8786); "
                                                       "default: a LocalCluster on this machine"),
    workers: Optional[int] = typer.Option(None, help="worker processes of the LocalCluster \\[default: 2]"),
    csv: Optional[Path] = typer.Option(None, "--csv", help="write one CSV row per instance"),
    json_out: Optional[Path] = typer.Option(None, "--json-out", help="write a JSON document"),
    json_stdout: bool = typer.Option(False, "--json", help="print the JSON document on stdout (no table)"),
    mcap: Optional[Path] = typer.Option(None, "--mcap", help="archive histories, beam snapshots and indices "
                                                             "(MCAP; replay with pantotaichi replay)"),
    rows: int = typer.Option(50, min=0, help="instances shown in the table"),
    progress: bool = typer.Option(True, "--progress/--no-progress", help="progress bar on stderr"),
    yes: bool = YES,
):
    """Run an ensemble sweep; print indices per instance, write CSV/JSON."""
    from pantotaichi.cost import GUARD_CPU_S
    from pantotaichi.sweep import make_plan
    settings = {"engine": engine, "backend": backend, "precision": precision, "dt": dt, "tolerance": tolerance,
                "elements_per_span": elements_per_span, "t_end": t_end, "window_start": window_start,
                "start": start, "variant": variant, "chunk_size": chunk_size, "executor": executor,
                "scheduler": scheduler, "workers": workers, "window": window, "window_behind": window_behind,
                "window_ahead": window_ahead}
    check_options(ctx, skip=settings)     # the run settings: make_plan checks them with the file's
    _check_outputs(file, params_spec, csv, json_out, mcap)
    plan = make_plan(set_, file, settings, param, params_spec, max_cpu_s=None if yes else GUARD_CPU_S)
    if plan.dt_choice:
        c = plan.dt_choice
        err_console.print(f"dt auto: {c['dt']:g} s (estimated largest index error {100 * c['estimated_error']:.3g} %, "
                          f"{c['worst_index']}; tolerance {100 * c['tolerance']:g} %)", markup=False, highlight=False,
                          soft_wrap=True)
    sinks = _open_sinks(plan, csv, json_out, json_stdout, mcap)
    try:
        outcome = _run(plan, sinks, progress, rows)
    except BaseException:
        sinks.abort()
        raise
    sinks.finish(outcome.summary())
    if not json_stdout:
        _print_table(plan, outcome)
    for label, path in (("csv", csv), ("json", json_out), ("mcap", mcap)):
        if path is not None:
            err_console.print(f"wrote {label}: {path}", markup=False, highlight=False, soft_wrap=True)
    if outcome.interrupted:
        err_console.print(f"interrupted: kept {outcome.n_done} of {outcome.n_total} instances "
                          f"({outcome.n_chunks} finished chunks)", markup=False, highlight=False, soft_wrap=True)
        raise typer.Exit(code=interrupt_exit_code(outcome.interrupt))
