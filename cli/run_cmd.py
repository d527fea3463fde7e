"""``pantotaichi run``: simulate one or a few instances, stream to Rerun, archive to MCAP."""
from __future__ import annotations

import itertools
from enum import Enum
from pathlib import Path
from typing import List, Optional

import typer
from rich.console import Console
from rich.table import Table
from rich.text import Text

from pantotaichi.config import BACKENDS, PRECISIONS, WINDOW_AHEAD, WINDOW_BEHIND
from pantotaichi.params import KMH

from .common import (PARAMS, YES, check_options, err_console, guarded, interrupt_exit_code, load_params,
                     param_inputs, print_json)


class Viewer(str, Enum):
    none = "none"
    save = "save"
    serve = "serve"
    spawn = "spawn"


class Engine(str, Enum):
    taichi = "taichi"
    numpy = "numpy"
    reference = "reference"


class Variant(str, Enum):
    multibody = "multibody"
    lumped = "lumped"


class Start(str, Enum):
    static = "static"
    raise_ = "raise"


def build_specs(speeds_kmh, scenario, friction_seeds, height_seeds, design) -> list:
    """One InstanceSpec per (speed, friction seed, height seed) combination; every value is
    checked against its valid range first, the error naming its option."""
    from pantotaichi.model import InstanceSpec
    options = [("scenario", scenario)] + [("speed", v * KMH) for v in speeds_kmh]
    options += [("friction_seed", v) for v in friction_seeds]
    options += [("height_seed", v) for v in height_seeds] + list(design.items())
    for name, value in options:
        try:
            InstanceSpec(**{name: value}).validate()
        except ValueError as exc:
            raise ValueError(f"{exc} (--{name.replace('_', '-')})") from None
    return [InstanceSpec(speed=v * KMH, scenario=scenario, friction_seed=fs, height_seed=hs, **design)
            for v, fs, hs in itertools.product(speeds_kmh, friction_seeds, height_seeds)]


def run_end(t_end, length, speeds_kmh) -> float:
    """t_end [s] of ``--t-end`` or ``--length`` (t_r + length / the slowest speed, so every
    instance covers at least that length); 5 s when neither is given."""
    from pantotaichi.model import Timeline
    if length is None:
        return 5.0 if t_end is None else t_end
    if t_end is not None:
        raise ValueError("give --t-end or --length, not both")
    if not length > 0:
        raise ValueError(f"--length must be > 0 m, got {length:g}")
    return Timeline().t_run + length / (min(speeds_kmh) * KMH)


def print_indices(results, title: str) -> None:
    """Primary indices per instance (SPEC §4) as a table on stdout."""
    from pantotaichi.indices import PRIMARY_KEYS
    t = Table(title=title)
    for col in ("key", "v [km/h]", "scenario", "status", "η_φ [deg]", "η_σ [N]", "η_U [%]", "mean F_Σ [N]"):
        t.add_column(Text(col), justify="right")   # Text: "[km/h]" is not rich markup
    for r in results:
        ind, spec = r.indices, r.meta.get("spec", {})
        t.add_row(str(r.meta.get("key", r.meta.get("instance", ""))), f"{spec.get('speed', float('nan')) / KMH:.1f}",
                  str(spec.get("scenario", "")), r.status,
                  *(f"{ind.get(k, float('nan')):.4g}" for k in PRIMARY_KEYS + ("mean",)))
    Console().print(t)


def result_json(r, timeline=None) -> dict:
    """One instance as JSON: spec, indices, the acceptance summary (EN 50367 style), meta."""
    tl = timeline or {}
    return {"key": r.meta.get("key", r.meta.get("instance")), "status": r.status, "spec": r.meta.get("spec"),
            "indices": r.indices, "acceptance": r.acceptance(tl.get("window_start"), tl.get("sample_rate")),
            "meta": {k: v for k, v in r.meta.items() if k != "spec"}}


def print_acceptance(results, title: str) -> None:
    """The acceptance summary of every instance (``indices.acceptance``) as a table."""
    from .tables import print_acceptance as table
    table([(r.meta.get("key", r.meta.get("instance", "")), r.acceptance()) for r in results], title)


def _simulate(run, model, mcap, logger, progress, deflection_every=1, params_label=None):
    """Run through the ensemble runner, archived if ``mcap`` is set; ``logger`` (Rerun) receives every chunk."""
    from pantotaichi.ensemble import run_archived, run_model
    if mcap is not None:
        return run_archived(run, model, mcap, on_chunk=logger, progress=progress, deflection_every=deflection_every,
                            params_label=params_label)
    return run_model(run, model, progress=progress, on_chunk=logger)


def _with_progress(func):
    """Call ``func(progress)`` under a rich progress bar on stderr, one tick per chunk."""
    from rich.progress import BarColumn, Progress, TimeElapsedColumn
    with Progress("[progress.description]{task.description}", BarColumn(), "{task.percentage:>3.0f}%",
                  TimeElapsedColumn(), console=err_console, transient=True) as bar:
        task = bar.add_task("simulating", total=None)
        return func(lambda done, total: bar.update(task, completed=done, total=total))


@guarded
def run(
    ctx: typer.Context,
    *,
    speed: List[float] = typer.Option([120.0], help="running speed \\[km/h]; repeat for several instances"),
    scenario: str = typer.Option("baseline", help="baseline | adverse (SPEC §3) | adverse components joined by +: "
                                                  "friction, heights, stiffness"),
    friction_seed: List[int] = typer.Option([2026], help="friction field seed; repeatable"),
    height_seed: List[int] = typer.Option([2026], help="support-height seed; repeatable"),
    l0: Optional[float] = typer.Option(None, help="strip half-spacing l0 \\[m]"),
    lk: Optional[float] = typer.Option(None, help="spring-box length lk \\[m]"),
    kb: Optional[float] = typer.Option(None, help="spring-box stiffness kb \\[N/m]"),
    cb: Optional[float] = typer.Option(None, help="spring-box damping cb \\[N s/m]"),
    F0: Optional[float] = typer.Option(None, "--F0", help="spring-box preload F0 \\[N]"),
    variant: Variant = typer.Option(Variant.multibody, case_sensitive=False),
    engine: Engine = typer.Option(Engine.taichi, case_sensitive=False),
    dt: str = typer.Option("1e-4", help="time step \\[s] (ensemble engines), or 'auto': the largest step "
                                        "whose estimated index error is below --tolerance (docs/scheme.md)"),
    tolerance: float = typer.Option(1e-3, help="relative index error allowed by --dt auto"),
    backend: str = typer.Option("cpu", help=f"taichi backend: {' | '.join(BACKENDS)} (falls back to cpu)"),
    precision: str = typer.Option("f64", help=f"taichi precision: {' | '.join(PRECISIONS)}"),
    t_end: Optional[float] = typer.Option(None, help="end of the run \\[s] \\[default: 5, or from --length]"),
    length: Optional[float] = typer.Option(None, help="length of line to cover \\[m]: t_end = t_r + length / "
                                                      "the slowest --speed (instead of --t-end)"),
    start_position: Optional[float] = typer.Option(None, help="start of the stretch of a surveyed line \\[m] "
                                                              "(line.start_position; docs/surveyed-line.md)"),
    window_start: float = typer.Option(3.2, help="start of the statistics window \\[s]"),
    start: Start = typer.Option(Start.static, case_sensitive=False, help="static | raise"),
    elements_per_span: int = typer.Option(4),
    snapshot_every: int = typer.Option(10, help="beam snapshot every n output samples (0: none)"),
    window: bool = typer.Option(False, help="integrate a sliding window of spans around the pantograph, not the "
                                "whole line (ensemble engines; beam snapshots NaN outside the window; docs/scheme.md "
                                "\"Sliding window\")"),
    window_behind: int = typer.Option(WINDOW_BEHIND, help="sliding window: whole spans behind the rear contact"),
    window_ahead: int = typer.Option(WINDOW_AHEAD, help="sliding window: whole spans beyond the front contact"),
    viewer: Viewer = typer.Option(Viewer.none, case_sensitive=False, help="Rerun sink"),
    rrd: Optional[Path] = typer.Option(None, help=".rrd path (implies --viewer save); default recordings/<id>.rrd"),
    log_instances: Optional[str] = typer.Option(None, help="instances to stream to Rerun, e.g. 0,3,7 or all"),
    mcap: Optional[Path] = typer.Option(None, help="write an MCAP archive here"),
    deflection_every: int = typer.Option(1, help="archive every n-th beam snapshot"),
    params_spec: Optional[str] = PARAMS,
    json_out: bool = typer.Option(False, "--json", help="print a JSON object"),
    yes: bool = YES,
):
    """Simulate one instance (or the product of repeated --speed/--*-seed values)."""
    from pantotaichi.config import EngineConfig, parse_dt
    from pantotaichi.cost import check_cost
    from pantotaichi.ensemble import EnsembleSetup, prepare
    from pantotaichi.io.paths import DEFAULT_DIR, Output, check_outputs
    from pantotaichi.model import Timeline, build_model
    check_options(ctx)
    mode = Viewer.save.value if rrd is not None and viewer == Viewer.none else viewer.value
    default_rrd = DEFAULT_DIR / "<id>.rrd" if mode == Viewer.save.value and rrd is None else None
    check_outputs([Output("--mcap", mcap), Output("--rrd", rrd), Output("--viewer save", default_rrd)],
                  param_inputs(params_spec))   # every output before any work (and before any file is made)
    eff = load_params(params_spec)
    if start_position is not None:
        eff = eff.with_overrides({"line": {"start_position": start_position}}, "--start-position")
    design = {k: v for k, v in dict(l0=l0, lk=lk, kb=kb, cb=cb, F0=F0).items() if v is not None}
    specs = build_specs(speed, scenario.strip().lower(), friction_seed, height_seed, design)
    timeline = Timeline(t_end=run_end(t_end, length, speed), window_start=window_start, start=start.value)
    timeline.validate()
    keys = _rerun_keys(mode, log_instances, len(specs))
    if deflection_every < 1:
        raise ValueError(f"--deflection-every must be ≥ 1, got {deflection_every}")
    config = EngineConfig(dt=parse_dt(dt, "--dt"), tolerance=tolerance, snapshot_every=snapshot_every,
                          backend=backend, precision=precision, window=window, window_behind=window_behind,
                          window_ahead=window_ahead)
    setup = EnsembleSetup(eff.params, variant.value, elements_per_span, timeline, engine.value, config)
    spans = setup.spans_for(specs)
    check_cost(setup, len(specs), yes, spans=spans)    # dt auto: at its largest step, a lower bound
    model = build_model(specs, eff.params, variant.value, elements_per_span, timeline)
    run = prepare(setup, [model])   # dt auto chosen, the step plan built: once for the run
    choice = _announce_dt(run, len(specs), yes, spans)
    logger = None
    if mode != Viewer.none.value:
        from pantotaichi.io.rerun_io import RerunLogger
        logger = RerunLogger(model, mode, rrd_path=rrd, keys=keys, params=eff)
    results = _execute(run, model, mcap, logger, deflection_every, eff.label)
    _report(results, logger, mcap, json_out, eff, choice, model.meta.get("stretch"))


def _rerun_keys(mode: str, log_instances: Optional[str], n_instances: int):
    """The instances ``--log-instances`` streams to Rerun (None: the logger's default); rerun is
    imported only when a viewer or the option asks for it (~0.5 s)."""
    if mode == Viewer.none.value and log_instances is None:
        return None
    from pantotaichi.io.rerun_io import parse_instances
    return parse_instances(log_instances, n_instances)


def _announce_dt(run, n_instances: int, yes: bool, spans: int | None = None):
    """The ``--dt auto`` choice of a prepared run (None for a fixed dt): checked against the
    cost guard at the chosen step (on ``spans`` of line), then printed on stderr."""
    from pantotaichi.cost import check_cost
    choice = run.dt_choice
    if choice is not None:
        check_cost(run.setup, n_instances, yes, note=f"--dt auto chose {choice.dt:g} s for --tolerance "
                                                     f"{choice.tolerance:g}: ", spans=spans)
        err_console.print(f"dt auto: {choice.dt:g} s (estimated largest index error {100 * choice.estimated_error:.3g} %, "
                          f"{choice.worst_index}; tolerance {100 * choice.tolerance:g} %)", markup=False, highlight=False,
                          soft_wrap=True)
    return choice


def _execute(run, model, mcap, logger, deflection_every, params_label=None):
    """Simulate; Ctrl-C keeps what was recorded (exit 130), other errors drop the .rrd."""
    try:
        results = _with_progress(lambda p: _simulate(run, model, mcap, logger, p, deflection_every, params_label))
    except KeyboardInterrupt as exc:
        if logger is not None:
            logger.close()
        err_console.print("interrupted" + (f": {mcap} keeps every finished instance" if mcap else ""),
                          markup=False, highlight=False)
        raise typer.Exit(code=interrupt_exit_code(exc))
    except BaseException:
        if logger is not None:
            logger.abort()
        raise
    if logger is not None:
        logger.close()
    return results


def _report(results, logger, mcap, json_out: bool, eff, choice=None, stretch=None) -> None:
    from pantotaichi.params import record
    files = {"mcap": str(mcap) if mcap else None,
             "rrd": str(logger.rrd_path) if logger is not None and logger.rrd_path else None,
             "grpc": logger.url if logger is not None else None}
    if json_out:
        print_json({"instances": [result_json(r) for r in results], "files": files, "params": record(eff),
                    "dt_choice": choice.as_dict() if choice is not None else None, "stretch": stretch})
    else:
        print_indices(results, "pantotaichi run")
        print_acceptance(results, "acceptance (EN 50367 style)")
        if stretch:
            err_console.print(f"stretch: from {stretch['start_position_m']:g} m on {stretch['survey']} "
                              f"(supports {stretch['first_support_m']:g}–{stretch['last_support_m']:g} m)",
                              markup=False, highlight=False, soft_wrap=True)
    for name, value in files.items():
        if value:
            err_console.print(f"{name}: {value}", markup=False, highlight=False)
    if logger is not None and logger.mode == "serve":
        err_console.print("serving the recording; Ctrl-C to stop")
        try:
            import time
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass
