"""``pantotaichi calibrate``: fit free parameters to a line test's measured statistics.

Thin edge (STYLE): the file format, the method and the outputs are in
``pantotaichi.calibration`` (docs/calibration.md); this module maps the options onto a
:class:`~pantotaichi.calibration.CalibrationSetup`, shows the progress on stderr and
prints the result (a table, or ``--json``) on stdout. Bad input is one ``error:`` line,
exit code 2, before anything runs or is written.
"""
from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import typer

from pantotaichi.config import BACKENDS, DEFAULT_CHUNK_SIZE, PRECISIONS

from .common import YES, check_options, err_console, guarded, print_json


def _log(msg: str) -> None:
    err_console.print(msg, markup=False, highlight=False, soft_wrap=True)


def _run(setup, show: bool):
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
    from pantotaichi.calibration import calibrate as run_calibration
    if not show:
        return run_calibration(setup, log=_log)
    columns = (TextColumn("{task.description:<18}"), BarColumn(), TextColumn("{task.percentage:>5.1f} %"),
               TimeElapsedColumn())
    with Progress(*columns, console=Console(stderr=True), transient=False) as bar:
        task = bar.add_task("start", total=1.0)

        def tick(phase, done, total):
            bar.update(task, description=phase, completed=done / total if total else 1.0)

        return run_calibration(setup, progress=tick, log=lambda m: bar.console.print(
            m, markup=False, highlight=False, soft_wrap=True))


def _check_cost(setup, yes: bool) -> None:
    """The cost guard on what the scan alone runs: every scan point on every case's seeds."""
    from pantotaichi.cost import check_total, estimate
    from pantotaichi.ensemble import EnsembleSetup
    config = setup.engine_config()
    check_total([estimate(EnsembleSetup(setup.start.params, setup.variant, setup.elements_per_span, case.timeline,
                                        setup.engine, config), setup.n_scan * len(case.seed_pairs(setup.n_seeds)))
                 for case in setup.targets.cases], yes)


def _range_text(rng: dict, unit: str) -> str:
    text = f"{rng['lo']:.4g} – {rng['hi']:.4g} {unit}"
    edge = [side for side in ("lower", "upper") if rng[f"at_{side}_bound"]]
    return text + (f" (to the {' and '.join(edge)} bound)" if edge else "")


def _print_summary(result, files) -> None:
    s = result.setup
    ident = result.identified() if result.profiles else {}
    se = result.seed_se()
    typer.echo(f"calibrated on {s.targets.source} ({s.objective} objective): J = {100 * result.J:.2f} %"
               + (f" ± {100 * se:.2f} % (seed jackknife)" if se == se else "")
               + f", worst {100 * result.best.J('worst'):.2f} %; at the start J = "
               f"{100 * result.start.J(s.objective):.2f} %")
    typer.echo(f"J within {100 * s.profile_tolerance:g} %-points of the optimum: others held (line scan) | "
               "others free (envelope of every candidate)")
    typer.echo(f"{'free parameter':<36} {'start':>11} {'optimum':>11}  ranges")
    for j, f in enumerate(s.free):
        rng = ident.get(f.name)
        text = f"{_range_text(rng, f.unit)} | {_range_text(rng['envelope'], f.unit)}" if rng else "-"
        typer.echo(f"{f.name:<36} {result.start.values[j]:>11.4g} {result.best.values[j]:>11.4g}  {text}")
    typer.echo(f"{'case':<16} {'statistic':<10} {'measured':>9} {'model':>9} {'± seeds':>8} {'rel. error':>10}")
    for row in result.residuals():
        typer.echo(f"{row['case'][:16]:<16} {row['statistic']:<10} {row['measured']:>9.4g} {row['model_mean']:>9.4g} "
                   f"{row['seed_spread']:>8.3g} {100 * row['rel_error']:>+9.2f} %")
    c = result.cost
    typer.echo(f"cost: {c['candidates']} candidates, {c['instances']} instances in {c['launches']} launches, "
               f"{result.wall_s:.1f} s ({c['per_candidate_s']:.2f} s per candidate)")
    for name, path in (files or {}).items():
        typer.echo(f"wrote {name}: {path}")


@guarded
def calibrate(
    ctx: typer.Context,
    targets: Path = typer.Argument(..., help="measured statistics: a TOML targets file (docs/calibration.md)"),
    *,
    free: List[str] = typer.Option([], "--free", metavar="NAME=LO:HI[:log]",
                                   help="free parameter and its bounds [SI], e.g. line.wire_irregularity_rms=0:4e-3 "
                                        "or line.support_stiffness=6e4:6.7e7:log; repeatable (default: the file's "
                                        "[free] table)"),
    params: Optional[str] = typer.Option(None, "--params", help="starting parameters: a preset name or a parameter "
                                                                "file \\[default: line-test]"),
    seeds: int = typer.Option(3, "--seeds", help="random-field seeds per case (2026, 1, 2, …) for cases that list "
                                                 "none"),
    n_scan: int = typer.Option(64, "--n-scan", help="scrambled Sobol points of the scan"),
    objective: str = typer.Option("rms", help="rms (weighted RMS of relative errors of the seed means) | mean-max "
                                              "(mean over seeds of the largest relative error) | worst (largest weighted relative "
                                              "error of the seed means)"),
    refine: bool = typer.Option(True, "--refine/--no-refine", help="coordinate search from the best scan point"),
    refine_steps: int = typer.Option(4, help="halving steps of the coordinate search"),
    refine_passes: int = typer.Option(3, help="at most this many passes per step"),
    diagonals: bool = typer.Option(True, "--diagonals/--axes-only", help="refinement moves pairs of parameters "
                                                                         "together too (follows diagonal valleys)"),
    profile_points: int = typer.Option(17, help="points of each 1-D line scan through the optimum (0: none)"),
    profile_tolerance: float = typer.Option(0.01, help="identified range: J within this of J* (0.01 = 1 %-point)"),
    scan_seed: int = typer.Option(2026, help="seed of the scrambled Sobol sequence"),
    engine: str = typer.Option("taichi", help="taichi | numpy | reference"),
    backend: str = typer.Option("cpu", help=f"taichi backend: {' | '.join(BACKENDS)}"),
    precision: str = typer.Option("f64", help=f"{' | '.join(PRECISIONS)} (f32: taichi only)"),
    dt: float = typer.Option(1e-4, help="time step \\[s], must divide 1 ms"),
    elements_per_span: int = typer.Option(4, help="beam elements per span"),
    variant: str = typer.Option("multibody", help="multibody | lumped"),
    chunk_size: int = typer.Option(DEFAULT_CHUNK_SIZE, help="most instances per launch (bounds memory)"),
    out: Optional[Path] = typer.Option(None, "--out", help="write calibration.json, calibrated.toml, residuals.csv, "
                                                           "candidates.csv and profile.png into this directory"),
    json_out: bool = typer.Option(False, "--json", help="print the result as JSON on stdout"),
    progress: bool = typer.Option(True, "--progress/--no-progress", help="progress bar on stderr"),
    yes: bool = YES,
):
    """Calibrate free parameters against measured line-test statistics (scan, refinement, profiles)."""
    from pantotaichi.calibration import CalibrationSetup, check_out_dir, load_targets, parse_free_list, write_outputs
    from pantotaichi.calibration.outputs import FILES
    from pantotaichi.config import EngineConfig
    from pantotaichi.io.paths import Output, check_outputs
    from pantotaichi.params import load
    from .common import param_inputs
    check_options(ctx)
    check_outputs([Output("--out", out, True, FILES)], [("TARGETS", targets)] + param_inputs(params))
    tg = load_targets(targets)
    check_options(ctx, cases_without_seeds=sum(c.height_seeds is None for c in tg.cases))
    setup = CalibrationSetup(
        tg, parse_free_list(free or tg.free), load(params), n_seeds=seeds, objective=objective, n_scan=n_scan,
        scan_seed=scan_seed, refine=refine, refine_steps=refine_steps, refine_passes=refine_passes,
        diagonals=diagonals, profile_points=profile_points, profile_tolerance=profile_tolerance, engine=engine,
        config=EngineConfig(dt=dt, precision=precision, backend=backend, chunk_size=chunk_size),
        variant=variant, elements_per_span=elements_per_span)
    setup.validate()
    _check_cost(setup, yes)
    if out is not None:
        check_out_dir(out)
    result = _run(setup, progress)
    files = write_outputs(result, out) if out is not None else None
    if json_out:
        print_json(result.as_dict() | ({"files": files} if files else {}))
    else:
        _print_summary(result, files)
