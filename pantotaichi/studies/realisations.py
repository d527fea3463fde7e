"""The paper's studies over S realisations of the preset's random inputs (issue 18 item 1).

Realisation k (k = 0 … S−1) runs with friction seed f0 + 91 k and height seed h0 + 91 k,
(f0, h0) the study's seeds (2026, 2026): k = 0 is the paper's reference realisation, and
the first five friction seeds are the paper's Table 6 seeds (2026, 2117, 2208, 2299, 2390).
The height seed drives the local support-height component, the support installation
irregularity and both wire-irregularity bands on independent streams (``model/scenario.py``),
so one pair of seeds is one draw of every random input. Both arms of every comparison use
the same realisation (paired), and every study runs all of its realisations in one list of
specs (:func:`run_grouped` → :func:`runner.run_specs`): S realisations cost S times the
instances, not S times the launches. With S = 1 each study runs exactly the specs of its
single-realisation function (``response.run_response``, ``sensitivity.run_sensitivity``,
``robustness.run_cross_condition``).

Each study here returns one entry per realisation; :func:`record` gathers one
realisation's scalars (the record that ``directions`` and the band tables read).
"""
from __future__ import annotations

import math

import numpy as np

from ..indices import window_mask
from ..params import KMH
from . import bands, paper_data as pd
from ..indices import FORCE_KEYS as FORCE_STATS, PRIMARY_KEYS
from .objective import improvement_pct
from .robustness import CONDITIONS, weights_table
from .runner import StudyConfig, design_from_r, indices_of, run_specs, spec
from .schedule import Plan, grouped, run_plan
from .sensitivity import analyse, change_pct, sensitivity_cases

SEED_STEP = 91                       # the paper's Table 6 seed spacing (2026, 2117, …)
RESPONSE_ARMS = ("baseline", "adverse", "friction")   # friction: the adverse friction field alone
VALIDATION_SPEED_KMH = 80.0          # Table 1 (paper §3.1)


def realisation_configs(cfg: StudyConfig, n: int) -> list:
    """``cfg`` with the seeds of realisations 0 … n−1 (module doc); the first is ``cfg`` itself."""
    if n < 1:
        raise ValueError(f"need at least one realisation, got seeds = {n}")
    return [cfg if k == 0 else cfg.with_(friction_seed=cfg.friction_seed + SEED_STEP * k,
                                         height_seed=cfg.height_seed + SEED_STEP * k) for k in range(n)]


def seed_pairs(cfgs: list) -> list:
    """[(friction_seed, height_seed), …] of the realisations."""
    return [(c.friction_seed, c.height_seed) for c in cfgs]


def run_grouped(cfg: StudyConfig, groups: list, progress=None) -> list:
    """Run every group of specs (one per realisation) as one list; results split back by group."""
    flat = [s for g in groups for s in g]
    results = run_specs(cfg, flat, progress) if flat else []
    out, i = [], 0
    for g in groups:
        out.append(results[i:i + len(g)])
        i += len(g)
    return out


def derived(result, window_start: float) -> dict:
    """Window quantities the indices do not carry, from the histories (paper Figs 12–14):
    ``lower_strip_min`` = min_t min(F1, F2) [N], ``upper_strip_max`` = max_t max(F1, F2) [N],
    ``envelope`` = range(φ4) [deg] × range(F1 − F2) [N] (the phase portrait's box), and
    ``poor_contact_mean`` = the poor-contact risk curve averaged over its thresholds [%].
    NaN where the run diverged or kept no histories."""
    risk = result.indices.get("poor_contact_risk")
    out = {"poor_contact_mean": float(np.mean(risk)) if risk else math.nan}
    nan = {k: math.nan for k in ("lower_strip_min", "upper_strip_max", "envelope")}
    if result.status != "ok" or len(result.t) == 0 or result.strip_force.shape[1] < 2:
        return {**out, **nan}
    w = window_mask(result.t, window_start)
    f, ph = result.strip_force[w], np.degrees(result.pitch[w])
    if len(f) == 0:
        return {**out, **nan}
    diff = f[:, 0] - f[:, 1]
    return {**out, "lower_strip_min": float(np.min(f.min(axis=1))), "upper_strip_max": float(np.max(f.max(axis=1))),
            "envelope": float(np.ptp(ph) * np.ptp(diff))}


def scalars(result, window_start: float) -> dict:
    """Scalar indices of one result plus :func:`derived` (NaN for a diverged run)."""
    return {**indices_of([result])[0], **derived(result, window_start)}


def response_plan(cfgs: list) -> Plan:
    """:func:`response_over` as a :class:`~.schedule.Plan` (its results shared: Table 3, the
    spare length, Table 6 and Table 8 repeat some of its instances)."""
    groups = [[spec(c, scenario="baseline"), spec(c, scenario="adverse"), spec(c, scenario="friction")] for c in cfgs]
    ws = cfgs[0].timeline.window_start

    def finish(grouped_results):
        out = []
        for c, res in zip(cfgs, grouped_results):
            table = {name: {k: float(r.indices[k]) for k in FORCE_STATS + PRIMARY_KEYS} for name, r in
                     zip(("baseline", "adverse"), res)}
            b, a = table["baseline"], table["adverse"]
            table["change_pct"] = {k: change_pct(a[k], b[k]) for k in FORCE_STATS}
            out.append({"table2": table, "results": dict(zip(RESPONSE_ARMS, res)), "config": c.describe(),
                        "scalars": {n: scalars(r, ws) for n, r in zip(RESPONSE_ARMS, res)}})
        return out
    return grouped(cfgs[0], groups, finish, share=True)


def response_over(cfgs: list, progress=None) -> list:
    """Per realisation: the Table 2 case table (as ``response.run_response``), the results
    (baseline, adverse, friction-only) and their scalars. One launch for all."""
    return run_plan(response_plan(cfgs), progress, run_specs)


def validation_plan(cfgs: list) -> Plan:
    """:func:`validation_over` as a :class:`~.schedule.Plan` (results shared, as Table 2's)."""
    groups = [[spec(c, scenario="baseline", speed=VALIDATION_SPEED_KMH * KMH)] for c in cfgs]
    return grouped(cfgs[0], groups, lambda res: [{k: float(r[0].indices[k]) for k in FORCE_STATS} for r in res],
                   share=True)


def validation_over(cfgs: list, progress=None) -> list:
    """Table 1 per realisation: the baseline scenario at 80 km/h on the study's protocol
    (static start, window from ``window_start``), min/max/mean/std of F_Σ [N]. One launch."""
    return run_plan(validation_plan(cfgs), progress, run_specs)


def sensitivity_plan(cfgs: list) -> Plan:
    """:func:`sensitivity_over` as a :class:`~.schedule.Plan`."""
    cases = [sensitivity_cases(c) for c in cfgs]

    def finish(results):
        out = []
        for c, cs, res in zip(cfgs, cases, results):
            s = analyse(cs, indices_of(res))
            s["config"] = c.describe()
            s["n_instances"] = len(cs)
            out.append(s)
        return out
    return grouped(cfgs[0], [[x["spec"] for x in cs] for cs in cases], finish)


def sensitivity_over(cfgs: list, progress=None) -> list:
    """§4.1 per realisation (``sensitivity.analyse`` of its 31 cases), all in one launch."""
    return run_plan(sensitivity_plan(cfgs), progress, run_specs)


def optimised_plan(cfgs: list, r_opt, reference: tuple, base_results=None) -> Plan:
    """:func:`optimised_over` as a :class:`~.schedule.Plan`."""
    opt = design_from_r(r_opt, cfgs[0].params)
    groups = []
    for k, c in enumerate(cfgs):
        need_base = k > 0 and base_results is None
        groups.append([] if k == 0 else ([spec(c)] if need_base else []) + [spec(c, opt)])

    def finish(runs):
        out = [reference]
        for k in range(1, len(cfgs)):
            before = runs[k][0] if base_results is None else base_results[k]
            out.append((before, runs[k][-1]))
        return out
    return grouped(cfgs[0], groups, finish)


def optimised_over(cfgs: list, r_opt, reference: tuple, base_results=None, progress=None) -> list:
    """(before, after) results per realisation of the baseline and the optimised design r*.

    ``reference``: the optimisation's own (before, after) results of realisation 0, reused;
    ``base_results``: per realisation, a result of ``spec(cfg_k)`` already run (the adverse
    arm of Table 2 when the study scenario is adverse), reused as "before". One launch for
    the rest."""
    return run_plan(optimised_plan(cfgs, r_opt, reference, base_results), progress, run_specs)


def cross_plan(cfgs: list, r_opt, conditions=CONDITIONS) -> Plan:
    """:func:`cross_over` as a :class:`~.schedule.Plan`."""
    opt = design_from_r(r_opt, cfgs[0].params)
    groups = []
    for c in cfgs:
        g = []
        for scen, kmh in conditions.values():
            g += [spec(c, scenario=scen, speed=kmh * KMH), spec(c, opt, scenario=scen, speed=kmh * KMH)]
        groups.append(g)

    def finish(results):
        out = []
        for res in results:
            ind = indices_of(res)
            out.append({name: {k: {"before": ind[2 * i][k], "after": ind[2 * i + 1][k],
                                   "change_pct": change_pct(ind[2 * i + 1][k], ind[2 * i][k])} for k in PRIMARY_KEYS}
                        for i, name in enumerate(conditions)})
        return out
    return grouped(cfgs[0], groups, finish)


def cross_over(cfgs: list, r_opt, conditions=CONDITIONS, progress=None) -> list:
    """Table 8 per realisation (as ``robustness.run_cross_condition``), one launch for all."""
    return run_plan(cross_plan(cfgs, r_opt, conditions), progress, run_specs)


def record(seeds: tuple, *, table1: dict, response: dict, sensitivity: dict, before: dict, after: dict,
           cross: dict, extra: dict | None = None) -> dict:
    """One realisation's scalars: what the direction statements and band tables read.

    ``response``: arm → scalars; ``before``/``after``: scalars of the baseline and optimised
    design; ``extra``: what only the reference realisation has (``table3``, ``table4``)."""
    sens = {k: sensitivity[k] for k in ("trend", "ranking", "change_pct", "levels_pct", "f0_check", "diverged")
            if k in sensitivity}
    table5 = {"before": before, "after": after,
              "improvement_pct": {k: improvement_pct(before[k], after[k]) for k in PRIMARY_KEYS}}
    return {"seeds": {"friction_seed": int(seeds[0]), "height_seed": int(seeds[1])}, "table1": table1,
            "response": response, "sensitivity": sens, "table5": table5, "table7": weights_table(before, after),
            "table8": cross, **(extra or {})}


def _cells(records: list, get, paper=None) -> dict:
    vals = []
    for r in records:
        try:
            vals.append(get(r))
        except (KeyError, TypeError):
            vals.append(None)
    return bands.cell(vals, paper)


def band_tables(records: list) -> dict:
    """Tables 1, 2 and 5–8 over the realisations: per cell the median, the 2.5–97.5 % band,
    n, the paper's value and its percentile within ours (``bands.cell``). Table 1 also gives
    the line test's percentile; Table 6 compares the paper's five-seed means with our
    realisations (every random input drawn, not the friction field alone)."""
    t1 = {k: {**_cells(records, lambda r, k=k: r["table1"][k], pd.TABLE1["paper"][k]),
              "line_test": pd.TABLE1["line_test"][k],
              "line_test_percentile": _cells(records, lambda r, k=k: r["table1"][k],
                                             pd.TABLE1["line_test"][k])["percentile"]} for k in FORCE_STATS}
    t2 = {c: {k: _cells(records, lambda r, c=c, k=k: r["response"][c][k], pd.TABLE2[c][k]) for k in FORCE_STATS}
          for c in ("baseline", "adverse")}
    t5 = {w: {k: _cells(records, lambda r, w=w, k=k: r["table5"][w][k], pd.TABLE5[w][k]) for k in PRIMARY_KEYS}
          for w in ("before", "after")}
    t5["improvement_pct"] = {k: _cells(records, lambda r, k=k: r["table5"]["improvement_pct"][k],
                                       pd.TABLE5["improvement_pct"][k]) for k in PRIMARY_KEYS}
    for ours, paper in (("pearson_pitch_diff", "pearson"), ("xcorr_max", "xcorr"), ("xcorr_lag", "xcorr_lag")):
        for w in ("before", "after"):
            fn = (lambda r, w=w, o=ours: abs(r["table5"][w][o])) if ours == "xcorr_max" else \
                (lambda r, w=w, o=ours: r["table5"][w][o])
            t5[f"{ours}_{w}"] = _cells(records, fn, pd.TABLE5[f"{paper}_{w}"])
    t6 = {"baseline": {k: _cells(records, lambda r, k=k: r["table5"]["before"][k], pd.TABLE6["baseline_mean_sd"][k][0])
                       for k in PRIMARY_KEYS},
          "optimised": {k: _cells(records, lambda r, k=k: r["table5"]["after"][k], pd.TABLE6["optimised_mean_sd"][k][0])
                        for k in PRIMARY_KEYS},
          "improvement_pct": {k: _cells(records, lambda r, k=k: r["table5"]["improvement_pct"][k],
                                        pd.TABLE6_MEAN_IMPROVEMENT_PCT[k]) for k in PRIMARY_KEYS}}
    t7 = {w: {k: _cells(records, lambda r, w=w, k=k: r["table7"][w][k], pd.TABLE7[w][k]) for k in ("J_opt", "reduction_pct")}
          for w in pd.TABLE7}
    t8 = {c: {k: {col: _cells(records, lambda r, c=c, k=k, col=col: r["table8"][c][k][col], pd.TABLE8[c][k][i])
                  for i, col in enumerate(("before", "after", "change_pct"))} for k in PRIMARY_KEYS} for c in pd.TABLE8}
    return {"n": len(records), "table1": t1, "table2": t2, "table5": t5, "table6": t6, "table7": t7, "table8": t8}
