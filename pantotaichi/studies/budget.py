"""Force-fluctuation budget and run-in (issue 12): which excitation each statistic rests on.

For one operating point (speed, baseline or adverse case) the total-force std η_σ and the
strip-force imbalance (RMS of F1 − F2, i.e. η_U·F̄/100) are split by source, each from a
variant that switches one source on over the *nominal line* (sag and support-stiffness
periodicity, constant baseline friction, no wire irregularity, no support deviations):

| source | variant |
|---|---|
| nominal line | baseline components, wire irregularity off, statistics after a long run-in |
| start transient | the same nominal line, statistics 0.2 s after running starts (the paper's window) minus the settled ones |
| wire irregularity | nominal + r(s) of the parameter set (both bands, ``line.wire_irregularity*``) |
| friction field | nominal + the adverse friction field (scenario component ``friction``) |
| support heights | nominal + the adverse support-height deviations (``heights``) |
| support stiffness | nominal + the adverse support-stiffness factor α_s (``stiffness``) |

A source's contribution is the variance it adds, s_i² = σ²(nominal + i) − σ²(nominal),
reported as a signed RMS (negative when the source *lowers* the fluctuation); the
quadrature sum √(σ²_settled + Σ s_i²) is checked against the full case (every source of
the case together, paper window), the difference being the sources' interaction. The
nominal line is periodic, so its settled statistics do not depend on where the window is.

**Run-in.** The indices of the full case against run-in time r (0.2, 1, 3, 10 s) are taken
over the *same stretch of line* for every r: the pantograph starts k = round(v (r_max − r)/span)
spans further back (``line.lead_spans``) and the window opens after the actual run-in
r_max − k·span/v ≈ r, so a difference is the start transient, not another piece of the
random fields. The budget's variants run in two launches (irregularity off / on) for all
operating points together; the run-in table in one launch per (speed, run-in).
"""
from __future__ import annotations

import math
from dataclasses import replace

from .. import indices as idx
from ..indices import INDEX_KEYS
from ..params import KMH
from .runner import StudyConfig, run_specs, spec
from .schedule import Job, Plan, run_plan

RUN_IN = (0.2, 1.0, 3.0, 10.0)          # [s] after running starts (the paper's window: 0.2 s)
CASE_COMPONENTS = {"baseline": (), "adverse": ("friction", "heights", "stiffness")}
SOURCE_NAMES = {"irregularity": "wire irregularity", "friction": "friction field", "heights": "support heights",
                "stiffness": "support stiffness"}
KEYS = ("eta_sigma", "imbalance_rms")


def windowed(result, start: float, length: float, sample_rate: float) -> dict:
    """SPEC §4 indices of ``result`` over [start, start + length] [s], and the RMS of F1 − F2 [N]."""
    keep = result.t <= start + length + 0.5 / sample_rate
    ind = idx.compute(result.t[keep], result.strip_force[keep], result.pitch[keep], start, sample_rate)
    ind["imbalance_rms"] = ind["eta_U"] * ind["mean"] / 100.0
    return ind


def _case_scenario(case: str) -> str:
    return "+".join(CASE_COMPONENTS[case]) or "baseline"


def _keyed_job(cfg: StudyConfig, keyed_specs: list) -> tuple:
    """(keys, :class:`~.schedule.Job`) of one launch of (key, spec) pairs."""
    return [k for k, _ in keyed_specs], Job(cfg, [s for _, s in keyed_specs])


def _window(cfg: StudyConfig) -> tuple:
    """(run-in before the window, window length) of the study's protocol [s] (paper: 0.2, 1.8)."""
    tl = cfg.timeline
    return tl.window_start - tl.t_run, tl.t_end - tl.window_start


def _variant_jobs(cfg: StudyConfig, points: list, settled_run_in: float) -> dict:
    """name → (keys, Job) of the variants: (speed, case, variant) keys at the study's window;
    the nominal line also settled (long run)."""
    p, tl = cfg.params, cfg.timeline
    window = _window(cfg)[1]
    off = cfg.with_(params=replace(p, line=replace(p.line, wire_irregularity_rms=0.0, wire_irregularity2_rms=0.0)))
    pairs = []
    for v, case in points:
        pairs.append(((v, case, "nominal"), spec(cfg, speed=v * KMH, scenario="baseline")))
        pairs += [((v, case, c), spec(cfg, speed=v * KMH, scenario=c)) for c in CASE_COMPONENTS[case]]
        pairs.append(((v, case, "full_off"), spec(cfg, speed=v * KMH, scenario=_case_scenario(case))))
    jobs = {"off": _keyed_job(off, pairs)}
    if _has_irregularity(p):
        jobs["irregularity"] = _keyed_job(cfg, [((v, c, name), spec(cfg, speed=v * KMH, scenario=scen))
                                                for v, c in points
                                                for name, scen in (("irregularity", "baseline"),
                                                                   ("full", _case_scenario(c)))])
    long_off = off.with_(timeline=replace(tl, t_end=tl.t_run + settled_run_in + window, window_start=tl.t_run))
    jobs["settled"] = _keyed_job(long_off, [((v, "-", "settled"), spec(cfg, speed=v * KMH, scenario="baseline"))
                                            for v in sorted({v for v, _ in points})])
    return jobs


def _has_irregularity(params) -> bool:
    """Whether either band of the wire irregularity r(s) is on."""
    return params.line.wire_irregularity_rms > 0 or params.line.wire_irregularity2_rms > 0


def _signed_rms(var: float) -> float:
    return math.copysign(math.sqrt(abs(var)), var)


def _budget_of(stats, case: str, has_irregularity: bool) -> dict:
    """Budget of one operating point; ``stats(variant)`` gives its windowed indices."""
    nominal, settled = stats("nominal"), stats("settled")
    full = stats("full" if has_irregularity else "full_off")
    rows = {"nominal line": {k: settled[k] for k in KEYS}}
    var_sum = {k: settled[k] ** 2 for k in KEYS}
    sources = [("start transient", nominal, settled)]
    if has_irregularity:
        sources.append((SOURCE_NAMES["irregularity"], stats("irregularity"), nominal))
    sources += [(SOURCE_NAMES[c], stats(c), nominal) for c in CASE_COMPONENTS[case]]
    for name, with_, without in sources:
        rows[name] = {}
        for k in KEYS:
            dv = with_[k] ** 2 - without[k] ** 2
            var_sum[k] += dv
            rows[name][k] = _signed_rms(dv)
    quad = {k: _signed_rms(v) for k, v in var_sum.items()}
    return {"sources": rows, "quadrature_sum": quad, "full": {k: full[k] for k in KEYS},
            "quadrature_error_pct": {k: 100.0 * (quad[k] - full[k]) / full[k] for k in KEYS},
            "full_indices": {k: full[k] for k in INDEX_KEYS}}


def _run_in_jobs(cfg: StudyConfig, speed_kmh: float, cases, run_in) -> dict:
    """(speed, run-in) → ((run-in, extra spans, actual run-in), Job): one launch per run-in for
    every case at this speed, each starting further back on its own line (module doc)."""
    tl, lp = cfg.timeline, cfg.params.line
    window = _window(cfg)[1]
    v = speed_kmh * KMH
    r_max = max(run_in)
    jobs = {}
    for r in run_in:
        k = round(v * (r_max - r) / lp.span)
        actual = r_max - k * lp.span / v
        c = cfg.with_(params=replace(cfg.params, line=replace(lp, lead_spans=lp.lead_spans + k)),
                      timeline=replace(tl, t_end=tl.t_run + actual + window, window_start=tl.t_run + actual))
        jobs[(speed_kmh, r)] = ((r, k, actual), Job(c, [spec(cfg, speed=v, scenario=_case_scenario(case))
                                                        for case in cases]))
    return jobs


def _run_in_rows(cfg: StudyConfig, cases, run_in_jobs: dict, results: dict) -> dict:
    """case → the run-in table's rows of one speed, from the results of its jobs."""
    tl, window = cfg.timeline, _window(cfg)[1]
    out = {c: [] for c in cases}
    for key, ((r, k, actual), _) in run_in_jobs.items():
        for case, res in zip(cases, results[key]):
            ind = windowed(res, tl.t_run + actual, window, tl.sample_rate)
            out[case].append(dict(run_in_s=r, actual_run_in_s=actual, extra_spans=k,
                                  **{q: ind[q] for q in INDEX_KEYS}))
    return out


def run_in_table(cfg: StudyConfig, speed_kmh: float, cases=("baseline", "adverse"), run_in=RUN_IN) -> dict:
    """case → indices of the full case against run-in time over one stretch of line (module
    doc); one launch per run-in for every case at this speed."""
    jobs = _run_in_jobs(cfg, speed_kmh, tuple(cases), run_in)
    plan = Plan({key: job for key, (_, job) in jobs.items()}, lambda res: _run_in_rows(cfg, tuple(cases), jobs, res))
    return run_plan(plan, None, run_specs)


def budget_plan(cfg: StudyConfig, speeds_kmh=(80.0, 120.0), cases=("baseline", "adverse"),
                run_in=RUN_IN, run_in_speeds=None) -> Plan:
    """:func:`run_budget` as a :class:`~.schedule.Plan` (its variant launches and run-in
    launches as jobs)."""
    r0, window = _window(cfg)
    run_in = tuple(sorted({r0, *(r for r in run_in if r >= r0)}))
    speeds_kmh = tuple(round(float(v), 6) for v in speeds_kmh)
    cases = tuple(cases)
    points = [(v, c) for v in speeds_kmh for c in cases]
    variants = _variant_jobs(cfg, points, max(run_in))
    table_speeds = speeds_kmh if run_in_speeds is None else tuple(round(float(v), 6) for v in run_in_speeds)
    run_ins = {v: _run_in_jobs(cfg, v, cases, run_in) for v in table_speeds} if len(run_in) > 1 else {}
    jobs = {("variants", name): job for name, (_, job) in variants.items()}
    jobs.update({("run_in", key): job for v in run_ins for key, (_, job) in run_ins[v].items()})

    def finish(results):
        runs = {}
        for name, (keys, _) in variants.items():
            runs.update(zip(keys, results[("variants", name)]))
        tables = {v: _run_in_rows(cfg, cases, run_ins[v], {key: results[("run_in", key)] for key in run_ins[v]})
                  for v in run_ins}
        return _budget_table(cfg, points, run_in, runs, tables)
    return Plan(jobs, finish)


def run_budget(cfg: StudyConfig, speeds_kmh=(80.0, 120.0), cases=("baseline", "adverse"),
               run_in=RUN_IN, run_in_speeds=None) -> dict:
    """The budget of every (speed, case) and the run-in table (module docstring).

    The window is the study's (paper: 0.2 s after running starts, 1.8 s long); ``run_in``
    [s] lists the run-ins of the table, the study's own first; the longest is the settled one.
    ``run_in_speeds`` [km/h]: the speeds with a run-in table (default: every speed).
    """
    return run_plan(budget_plan(cfg, speeds_kmh, cases, run_in, run_in_speeds), None, run_specs)


def _budget_table(cfg: StudyConfig, points: list, run_in: tuple, runs: dict, tables: dict) -> dict:
    """The budget document from the variants' results ``runs`` and the run-in ``tables``."""
    r0, window = _window(cfg)
    has_irr = _has_irregularity(cfg.params)
    tl = cfg.timeline
    out = {"points": []}
    for v, case in points:
        def stats(name, v=v, case=case):
            key = (v, "-", name) if name == "settled" else (v, case, name)
            start = tl.t_run + (max(run_in) if name == "settled" else r0)
            return windowed(runs[key], start, window, tl.sample_rate)
        entry = {"speed_kmh": v, "case": case, **_budget_of(stats, case, has_irr)}
        entry["run_in"] = tables[v][case] if v in tables else []
        out["points"].append(entry)
    out.update(window_s=window, run_in_s=list(run_in), irregularity_rms=cfg.params.line.wire_irregularity_rms,
               irregularity2_rms=cfg.params.line.wire_irregularity2_rms, ratios=budget_ratios(out), config=cfg.describe())
    return out


def budget_ratios(budget: dict) -> dict:
    """The ratios the paper's conclusions rest on: 120/80 km/h and adverse/baseline η_σ."""
    f = {(p["speed_kmh"], p["case"]): p["full"]["eta_sigma"] for p in budget["points"]}
    out = {}
    if (120.0, "baseline") in f and (80.0, "baseline") in f:
        out["speed_ratio_120_80"] = f[(120.0, "baseline")] / f[(80.0, "baseline")]
    for v in (80.0, 120.0):
        if (v, "adverse") in f and (v, "baseline") in f:
            out[f"adverse_ratio_{int(v)}"] = f[(v, "adverse")] / f[(v, "baseline")]
    return out
