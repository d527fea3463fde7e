"""Adverse vs baseline response at 120 km/h and numerical convergence (SPEC §5; Tables 2–3).

- :func:`run_response`: the baseline scenario (constant μ, nominal supports) and the
  representative adverse scenario at the study speed, one launch of 2 instances; the
  results keep their histories for Figs 5–7.
- :func:`run_convergence`: the adverse case with 4 and 8 beam elements per span at dt,
  and with 8 elements at dt/2 — the paper's "max step 0.2 vs 0.1 ms" becomes the fixed
  step of the ensemble engine halved. Changes are relative to the finest run.
- :func:`run_spare_length` (beyond the paper): the third accuracy setting, the line's spare
  length beyond the last contact (``line.trail_spans``): waves reflected from the far end
  reach the contacts, so the indices converge as it grows (docs/scheme.md).
"""
from __future__ import annotations

from dataclasses import replace

from ..indices import FORCE_KEYS, PRIMARY_KEYS
from .runner import StudyConfig, run_specs, spec
from .schedule import Job, Plan, run_plan
from .sensitivity import change_pct



def run_response(cfg: StudyConfig, progress=None) -> dict:
    """Table 2 (max/min/mean/std of F_Σ [N]) and the two results (``results``)."""
    results = run_specs(cfg, [spec(cfg, scenario="baseline"), spec(cfg, scenario="adverse")], progress)
    table = {}
    for name, r in zip(("baseline", "adverse"), results):
        table[name] = {k: float(r.indices[k]) for k in FORCE_KEYS + PRIMARY_KEYS}
    b, a = table["baseline"], table["adverse"]
    table["change_pct"] = {k: change_pct(a[k], b[k]) for k in FORCE_KEYS}
    return {"table2": table, "results": dict(zip(("baseline", "adverse"), results)),
            "config": cfg.describe()}


def convergence_plan(cfg: StudyConfig) -> Plan:
    """:func:`run_convergence` as a :class:`~.schedule.Plan`: one job per mesh and step."""
    dt = cfg.engine_config.dt
    cases = [(4, dt), (8, dt), (8, dt / 2)]
    jobs = {}
    for n_el, step in cases:
        c = cfg.with_(elements_per_span=n_el, engine_config=replace(cfg.engine_config, dt=step))
        jobs[(n_el, step)] = Job(c, [spec(c)])

    def finish(results):
        rows = [{"elements_per_span": n_el, "dt_ms": step * 1e3,
                 **{k: float(results[(n_el, step)][0].indices[k]) for k in PRIMARY_KEYS}} for n_el, step in cases]
        return _convergence_table(cfg, rows)
    return Plan(jobs, finish)


def run_convergence(cfg: StudyConfig, progress=None) -> dict:
    """Table 3 rows (elements per span, dt [ms], η) and changes vs the finest run [%]."""
    return run_plan(convergence_plan(cfg), progress, run_specs)


def _convergence_table(cfg: StudyConfig, rows: list) -> dict:
    ref = rows[-1]
    for row in rows:
        row["change_vs_finest_pct"] = {k: change_pct(row[k], ref[k]) for k in PRIMARY_KEYS}
    worst = max(abs(v) for row in rows for v in row["change_vs_finest_pct"].values())
    return {"table3": rows, "max_abs_change_pct": worst, "config": cfg.describe()}


SPARE_SPANS = (2, 4, 8, 16)   # line.trail_spans of the spare-length check; the longest is the reference


def spare_length_plan(cfg: StudyConfig, spans=SPARE_SPANS) -> Plan:
    """:func:`run_spare_length` as a :class:`~.schedule.Plan`: one job per spare length."""
    jobs = {}
    for n in spans:
        c = cfg.with_(params=replace(cfg.params, line=replace(cfg.params.line, trail_spans=n)))
        jobs[n] = Job(c, [spec(c)])

    def finish(results):
        rows = [{"trail_spans": n, **{k: float(results[n][0].indices[k]) for k in PRIMARY_KEYS + FORCE_KEYS}}
                for n in spans]
        return _spare_length_table(cfg, rows)
    return Plan(jobs, finish)


def run_spare_length(cfg: StudyConfig, spans=SPARE_SPANS, progress=None) -> dict:
    """Indices of the study case against the spare length, changes vs the longest [%]."""
    return run_plan(spare_length_plan(cfg, spans), progress, run_specs)


def _spare_length_table(cfg: StudyConfig, rows: list) -> dict:
    ref = rows[-1]
    for row in rows:
        row["change_vs_longest_pct"] = {k: change_pct(row[k], ref[k]) for k in PRIMARY_KEYS + FORCE_KEYS}
    used = cfg.params.line.trail_spans
    at_default = next((r for r in rows if r["trail_spans"] == used), None)
    worst = max(abs(v) for v in at_default["change_vs_longest_pct"].values()) if at_default else float("nan")
    return {"rows": rows, "trail_spans": used, "max_abs_change_pct_at_setting": worst, "config": cfg.describe()}
