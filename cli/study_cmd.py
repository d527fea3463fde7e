"""``pantotaichi study …`` and ``pantotaichi reproduce``: the paper's studies (SPEC §5).

Thin edge (STYLE): every command maps its options onto a
:class:`~pantotaichi.studies.runner.StudyConfig` and calls one library function of
``pantotaichi.studies``; ``--json`` prints its result on stdout, progress goes to stderr.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Optional

import typer

from .common import PARAMS, YES, check_options, err_console, guarded, load_params, param_inputs, print_json

study_app = typer.Typer(no_args_is_help=True, add_completion=False,
                        help="The paper's studies, each as ensemble launches (SPEC §5).")

ENGINE = typer.Option("taichi", "--engine", help="taichi | numpy | reference")
QUICK = typer.Option(False, "--quick", help="short protocol: run 3.0–3.6 s, dt 0.2 ms")
DT = typer.Option(None, "--dt", help="engine time step \\[s] (default: engine default, 0.2 ms with --quick)")
T_END = typer.Option(None, "--t-end", help="end of the simulation \\[s] (default 5.0, 3.6 with --quick)")
JSON = typer.Option(False, "--json", help="print a JSON object on stdout")
R_OPT = typer.Option(None, "--r", help="optimised change ratios 'l0,lk,kb,cb' (default: run the optimisation)")


def _config(engine: str, quick: bool, dt: Optional[float], t_end: Optional[float], params_spec=None, **kw):
    from dataclasses import replace
    from pantotaichi.studies.runner import StudyConfig, quick_config
    eff = load_params(params_spec)
    kw.update(params=eff.params, params_label=eff.label)
    cfg = quick_config(engine, **kw) if quick else StudyConfig(engine=engine, **kw)
    if dt is not None:
        cfg = cfg.with_(engine_config=replace(cfg.engine_config, dt=dt))
    if t_end is not None:
        cfg = cfg.with_(timeline=replace(cfg.timeline, t_end=t_end))
    cfg.timeline.validate()
    return cfg


def _prepare(ctx, engine: str, quick: bool, dt, t_end, params_spec, *, yes: bool, n_instances: int = 1,
             outputs=()):
    """Every check before a study runs: options that need another (``pantotaichi.needs``), every
    output, the settings (:func:`_config`) and the cost guard on the ``n_instances`` the study
    runs at least (``pantotaichi.cost``); the study's :class:`StudyConfig`."""
    from pantotaichi.cost import check_cost
    from pantotaichi.io.paths import check_outputs
    check_options(ctx)
    check_outputs(outputs, param_inputs(params_spec))
    cfg = _config(engine, quick, dt, t_end, params_spec)
    check_cost(cfg.ensemble, n_instances, yes)
    return cfg


def _file_out(path):
    from pantotaichi.io.paths import Output
    return [Output("--out", path)]


def _log(msg: str) -> None:
    err_console.print(msg, markup=False, highlight=False)


def _r_vector(cfg, text: Optional[str]) -> tuple:
    """Parse ``--r`` or run the optimisation to get it."""
    if text is None:
        from pantotaichi.studies.optimisation import run_optimisation
        _log("no --r given: running the optimisation first")
        r = run_optimisation(cfg)["summary"]["r"]
        return tuple(r[k] for k in ("l0", "lk", "kb", "cb"))
    from pantotaichi.studies.search import BOUND, validate_change_ratio
    parts = text.split(",")
    usage = f"--r needs four comma-separated ratios in [-{BOUND:.2f}, {BOUND:.2f}] (l0,lk,kb,cb)"
    if len(parts) != 4:
        raise ValueError(usage)
    try:
        return tuple(validate_change_ratio(v) for v in parts)
    except ValueError as exc:
        raise ValueError(f"{usage}: {exc}") from None


def _emit(data: dict, json_out: bool, lines) -> None:
    if json_out:
        print_json(data)
    else:
        for line in lines(data):
            typer.echo(line)


def _fmt_idx(d: dict) -> str:
    return f"η_φ {d['eta_phi']:.3f}°  η_σ {d['eta_sigma']:.2f} N  η_U {d['eta_U']:.2f} %"


@study_app.command("response")
@guarded
def response(ctx: typer.Context, *, engine: str = ENGINE, quick: bool = QUICK, dt: Optional[float] = DT,
             t_end: Optional[float] = T_END, json_out: bool = JSON, params_spec: Optional[str] = PARAMS,
             yes: bool = YES):
    """Baseline vs adverse at 120 km/h: max/min/mean/std of the total force (Table 2)."""
    from pantotaichi.studies.response import run_response
    out = run_response(_prepare(ctx, engine, quick, dt, t_end, params_spec, yes=yes))
    data = {"table2": out["table2"], "config": out["config"]}
    _emit(data, json_out, lambda d: [f"{c}: " + "  ".join(f"{k} {d['table2'][c][k]:.2f} N"
                                                           for k in ("max", "min", "mean", "std"))
                                     for c in ("baseline", "adverse")])


@study_app.command("convergence")
@guarded
def convergence(ctx: typer.Context, *, engine: str = ENGINE, quick: bool = QUICK, dt: Optional[float] = DT,
                t_end: Optional[float] = T_END, json_out: bool = JSON, params_spec: Optional[str] = PARAMS,
                yes: bool = YES):
    """4 vs 8 elements per span and dt vs dt/2 (Table 3)."""
    from pantotaichi.studies.response import run_convergence
    out = run_convergence(_prepare(ctx, engine, quick, dt, t_end, params_spec, yes=yes))
    _emit(out, json_out, lambda d: [f"{r['elements_per_span']} el/span, dt {r['dt_ms']:.3f} ms: {_fmt_idx(r)}"
                                    for r in d["table3"]] + [f"max |change| {d['max_abs_change_pct']:.3f} %"])


@study_app.command("sensitivity")
@guarded
def sensitivity(ctx: typer.Context, *, engine: str = ENGINE, quick: bool = QUICK, dt: Optional[float] = DT,
                t_end: Optional[float] = T_END, json_out: bool = JSON, params_spec: Optional[str] = PARAMS,
                yes: bool = YES,
                no_f0: bool = typer.Option(False, "--no-f0", help="leave out the F0 ±30 % check")):
    """One-factor-at-a-time l0, lk, kb, cb at ±10/20/30 % as one ensemble (§4.1)."""
    from pantotaichi.indices import PRIMARY_KEYS
    from pantotaichi.studies.sensitivity import run_sensitivity
    out = run_sensitivity(_prepare(ctx, engine, quick, dt, t_end, params_spec, yes=yes), include_f0=not no_f0)
    data = {k: v for k, v in out.items() if k != "cases"}
    _emit(data, json_out, lambda d: [f"{p}: trends " + "  ".join(f"{k} {d['trend'][p][k]:+.3f}"
                                                                 for k in PRIMARY_KEYS)
                                     for p in d["params"]] +
          [f"ranking {k}: {' > '.join(v)}" for k, v in d["ranking"].items()])


@study_app.command("optimise")
@guarded
def optimise(ctx: typer.Context, *, engine: str = ENGINE, quick: bool = QUICK, dt: Optional[float] = DT,
             t_end: Optional[float] = T_END, json_out: bool = JSON, params_spec: Optional[str] = PARAMS,
             yes: bool = YES,
             weights: str = typer.Option("W1", "--weights", help="W1 | W2 | W3 (Table 7)")):
    """Coordinate search over l0, lk, kb, cb (§4.2; Tables 4–5)."""
    from pantotaichi.studies.objective import Weights
    from pantotaichi.studies.optimisation import run_optimisation
    cfg = _prepare(ctx, engine, quick, dt, t_end, params_spec, yes=yes)
    out = run_optimisation(cfg, Weights.named(weights))["summary"]
    _emit(out, json_out, lambda d: ["r: " + "  ".join(f"{k} {v:+.3f}" for k, v in d["r"].items()),
                                    f"J {d['J0']:.4f} → {d['J']:.4f} ({d['J_reduction_pct']:.2f} %)",
                                    "before: " + _fmt_idx(d["table5"]["before"]),
                                    "after:  " + _fmt_idx(d["table5"]["after"])])


@study_app.command("robustness")
@guarded
def robustness(ctx: typer.Context, *, engine: str = ENGINE, quick: bool = QUICK, dt: Optional[float] = DT,
               t_end: Optional[float] = T_END, json_out: bool = JSON, params_spec: Optional[str] = PARAMS,
               yes: bool = YES, r: Optional[str] = R_OPT):
    """Friction seeds with +10 % ranking, weight sets, cross-condition (Tables 6–8)."""
    from pantotaichi.studies.objective import Weights
    from pantotaichi.studies.optimisation import DesignEvaluator
    from pantotaichi.studies.robustness import run_cross_condition, run_seeds, weights_table
    cfg = _prepare(ctx, engine, quick, dt, t_end, params_spec, yes=yes)
    r_opt = _r_vector(cfg, r)
    ev = DesignEvaluator(cfg, Weights())
    ev.simulate([(0.0,) * 4, r_opt])
    data = {"r": list(r_opt), "table6": run_seeds(cfg, r_opt),
            "table7": weights_table(ev.results[(0.0,) * 4].indices, ev.results[r_opt].indices),
            "table8": run_cross_condition(cfg, r_opt)}
    _emit(data, json_out, lambda d: [f"{k}: improvement {v['improvement_range'][0]:.2f}–{v['improvement_range'][1]:.2f} %"
                                     for k, v in d["table6"]["summary"].items()] +
          [f"{n}: J reduction {v['reduction_pct']:.2f} %" for n, v in d["table7"].items()])


@study_app.command("montecarlo")
@guarded
def montecarlo(ctx: typer.Context, *, engine: str = ENGINE, quick: bool = QUICK, dt: Optional[float] = DT,
               t_end: Optional[float] = T_END, json_out: bool = JSON, params_spec: Optional[str] = PARAMS,
               yes: bool = YES, r: Optional[str] = R_OPT,
               n: int = typer.Option(1000, "--n", min=2, help="number of friction/support realisations"),
               seed: int = typer.Option(2026, "--seed", min=0, max=2**32 - 1, help="master seed of the realisations"),
               out: Optional[Path] = typer.Option(None, "--out", help="write the full result (JSON) here")):
    """Beyond the paper: improvement distributions over n random realisations."""
    from pantotaichi.studies.montecarlo import run_monte_carlo
    cfg = _prepare(ctx, engine, quick, dt, t_end, params_spec, yes=yes, n_instances=2 * n, outputs=_file_out(out))
    res = run_monte_carlo(cfg, _r_vector(cfg, r), n, seed)
    _write(out, res)
    data = {k: v for k, v in res.items() if k not in ("improvements_pct", "seeds")}
    _emit(data, json_out, lambda d: [f"{k}: mean {v['mean']:.2f} %, 95 % range {v['p2_5']:.2f}…{v['p97_5']:.2f} %, "
                                     f"P(better) {v['p_better']:.3f}" for k, v in d["improvement"].items()] +
          [f"P(all three better) {d['p_all_better']:.3f}"])


@study_app.command("scan")
@guarded
def scan(ctx: typer.Context, *, engine: str = ENGINE, quick: bool = QUICK, dt: Optional[float] = DT,
         t_end: Optional[float] = T_END, json_out: bool = JSON, params_spec: Optional[str] = PARAMS,
         yes: bool = YES, r: Optional[str] = R_OPT,
         n: int = typer.Option(10000, "--n", min=2, help="number of designs in the ±30 % box"),
         method: str = typer.Option("sobol", "--method", help="sobol | grid"),
         out: Optional[Path] = typer.Option(None, "--out", help="write every design's result (JSON) here")):
    """Beyond the paper: dense scan of the design box, best design and Pareto front."""
    from pantotaichi.studies.montecarlo import run_scan
    cfg = _prepare(ctx, engine, quick, dt, t_end, params_spec, yes=yes, n_instances=n, outputs=_file_out(out))
    res = run_scan(cfg, _r_vector(cfg, r), n, method)
    _write(out, res)
    data = {k: v for k, v in res.items() if k not in ("r", "J", "feasible", "eta")}
    _emit(data, json_out, lambda d: [f"{d['n_feasible']} of {d['n_designs']} designs feasible",
                                     f"search J {d['J_search']:.4f}; best scanned {d['best']}",
                                     f"search is best: {d['search_is_best']}; Pareto front {len(d['pareto'])} designs"])


@study_app.command("budget")
@guarded
def budget(ctx: typer.Context, *, engine: str = ENGINE, quick: bool = QUICK, dt: Optional[float] = DT,
           t_end: Optional[float] = T_END, json_out: bool = JSON, params_spec: Optional[str] = PARAMS, yes: bool = YES,
           speeds: str = typer.Option("80,120", "--speeds", help="operating speeds \\[km/h], comma-separated"),
           cases: str = typer.Option("baseline,adverse", "--cases", help="baseline and/or adverse"),
           run_in: str = typer.Option("0.2,1,3,10", "--run-in", help="run-in times \\[s] of the run-in table")):
    """Beyond the paper: the force-fluctuation budget by source, and indices vs run-in time."""
    from dataclasses import replace
    from pantotaichi.cost import check_cost
    from pantotaichi.model import InstanceSpec
    from pantotaichi.params import KMH
    from pantotaichi.studies.budget import CASE_COMPONENTS, run_budget
    cfg = _prepare(ctx, engine, quick, dt, t_end, params_spec, yes=yes)
    case_list = [c.strip() for c in cases.split(",") if c.strip()]
    for c in case_list:
        if c not in CASE_COMPONENTS:
            raise ValueError(f"--cases: unknown case {c!r}; choose from baseline, adverse")
    speed_list, run_in_list = _floats("--speeds", speeds), _floats("--run-in", run_in)
    for v in speed_list:
        try:
            InstanceSpec(speed=v * KMH).validate()
        except ValueError as exc:
            raise ValueError(f"{exc} (--speeds)") from None
    tl = cfg.timeline     # the settled run: the longest run-in, then the window
    longest = replace(tl, t_end=tl.t_run + max(run_in_list) + tl.t_end - tl.window_start, window_start=tl.t_run)
    settled = replace(cfg.ensemble, timeline=longest)    # its line: the longest run-in at the top speed
    check_cost(settled, 1, yes, spans=settled.spans_for([InstanceSpec(speed=max(speed_list) * KMH)]))
    out = run_budget(cfg, speed_list, case_list, run_in_list)
    _emit(out, json_out, _budget_lines)


def _floats(option: str, text: str) -> tuple:
    """Comma-separated positive, finite numbers."""
    from pantotaichi.inputs import parse_number
    try:
        values = tuple(parse_number(option, v, "float") for v in text.split(",") if v.strip())
    except ValueError:
        raise ValueError(f"{option} needs comma-separated numbers, got {text!r}") from None
    if not values or any(v <= 0 for v in values):
        raise ValueError(f"{option} needs positive numbers, got {text!r}")
    return values


def _budget_lines(d: dict) -> list:
    lines = []
    for p in d["points"]:
        lines.append(f"{p['speed_kmh']:g} km/h {p['case']}: η_σ {p['full']['eta_sigma']:.2f} N "
                     f"(quadrature {p['quadrature_sum']['eta_sigma']:.2f} N), RMS(F1−F2) "
                     f"{p['full']['imbalance_rms']:.2f} N")
        lines += [f"  {name:18s} η_σ {v['eta_sigma']:+7.2f} N   RMS(F1−F2) {v['imbalance_rms']:+7.2f} N"
                  for name, v in p["sources"].items()]
        if p["run_in"]:
            lines.append("  run-in [s] → η_σ [N]: " + ", ".join(f"{r['actual_run_in_s']:.2f} → {r['eta_sigma']:.2f}"
                                                            for r in p["run_in"]))
    return lines + [", ".join(f"{k} {v:.3f}" for k, v in d["ratios"].items())]


def _write(path: Optional[Path], obj) -> None:
    """The result as JSON at ``path`` (checked before the study ran), atomically."""
    if path is not None:
        from pantotaichi.io.jsondata import jsonable
        from pantotaichi.sweep.sinks import AtomicFile
        f = AtomicFile(path)
        try:
            f.fh.write(json.dumps(jsonable(obj), indent=1))
            f.commit()
        except BaseException:
            f.abort()
            raise


REPRODUCE_KEYS = ("table2", "table3", "table4", "table5", "table7", "table8", "sensitivity_ranking", "config",
                  "step_wall_s", "wall_s", "report", "params", "directions", "budget", "spare_length",
                  "table1", "seeds", "bands")


@guarded
def reproduce(ctx: typer.Context, *, engine: str = ENGINE, quick: bool = QUICK, dt: Optional[float] = DT,
              t_end: Optional[float] = T_END, json_out: bool = JSON, params_spec: Optional[str] = PARAMS,
              yes: bool = YES,
              out: Path = typer.Option(Path("reproduction"), "--out", help="report folder"),
              figures: bool = typer.Option(True, "--figures/--no-figures", help="draw the PNG figures"),
              budget: bool = typer.Option(True, "--budget/--no-budget", help="also the fluctuation budget and run-in"),
              seeds: int = typer.Option(16, "--seeds", min=1,
                                        help="realisations of the random inputs each statement is judged on (1: seed 2026 only)")):
    """Every study of the paper end to end; writes OUT/report.md, summary.json, figures."""
    from pantotaichi.studies.reproduce import reproduce as run
    from pantotaichi.io.paths import Output
    from pantotaichi.studies.reproduce import REPORT_FILES
    cfg = _prepare(ctx, engine, quick, dt, t_end, params_spec, yes=yes, n_instances=seeds,
                   outputs=[Output("--out", out, True, REPORT_FILES)])
    summary = run(cfg, out_dir=out, figures=figures, log=_log,
                  budget=budget, seeds=seeds)
    data = {k: summary[k] for k in REPRODUCE_KEYS if k in summary}
    data["table6"] = summary["table6"]["summary"]
    _emit(data, json_out, lambda d: [f"report: {d['report']}", f"wall: {d['wall_s']:.1f} s"])
