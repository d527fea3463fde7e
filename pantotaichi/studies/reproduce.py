"""The paper's whole computational study end to end (issue 4 item 7; SPEC §5).

Order, in three stages: Table 2 (+ Figs 5–7), Table 1, Table 3, the spare length, §4.1
sensitivity (Figs 8–10) and, beyond the paper, the fluctuation budget and run-in
(``studies.budget``) → §4.2 optimisation (Tables 4–5, Figs 11–16) → §4.3 seeds (Table 6,
Figs 17–18), weights (Table 7, Fig 19) and cross-condition (Table 8, Fig 20). The studies of
a stage share ensembles where their lines allow, and a run that one study repeats from
another is not simulated twice (``studies.schedule``: bitwise the numbers of each study
alone); the adverse run of Table 2 is the optimisation's baseline. A worker process draws
the figures while the next stage simulates.

With ``seeds`` = S > 1 the paired studies run over S realisations of the random inputs
(``studies.realisations``, one launch per study) and every direction statement gets a
median, a 2.5–97.5 % band and a verdict (``studies.directions``, ``studies.bands``); the
tables get the band beside the paper's value (``summary["bands"]``). The tables' own
numbers (``table2``, ``table5``, …) stay those of the reference realisation (seeds 2026).
:func:`reproduce` returns the JSON summary and, with ``out_dir``, writes ``report.md``,
``summary.json`` and the PNGs.
"""
from __future__ import annotations

import json
import time
from pathlib import Path

from ..io.jsondata import jsonable
from ..params import KMH, EffectiveParams, record
from . import realisations as rz
from .budget import RUN_IN, budget_plan
from .directions import directions
from .objective import Penalty, Weights
from .optimisation import run_optimisation
from .report import write_report
from .response import convergence_plan, spare_length_plan
from .robustness import seeds_plan, weights_table
from .runner import DESIGN_VARS, StudyConfig
from .schedule import Figures, Runs
from .validation import validation_table

RISK_THRESHOLD = 20.0   # [N] poor-contact threshold drawn on the radar chart (Fig 16)


def _log(log, msg):
    if log is not None:
        log(msg)


def _timed(times: dict, log, name: str, fn):
    t0 = time.perf_counter()
    value = fn()
    times[name] = time.perf_counter() - t0
    _log(log, f"{name}: {times[name]:.1f} s")
    return value


def run_all(cfg: StudyConfig, log=None, budget: bool = True, seeds: int = 1, on_stage=None) -> dict:
    """Every study of the paper; returns the raw study outputs and the step timings [s].

    ``seeds``: S realisations of the random inputs (``studies.realisations``); Table 2, Table 1,
    the sensitivity, the optimised design and Table 8 run over all of them (one launch per
    study), the search, Tables 3 and 6, the spare length and the budget on the reference
    realisation only. ``out["over"]`` keeps the per-realisation outputs.

    The studies run in three stages (``studies.schedule``): the ones that need no optimised
    design (the budget too), merged into as few ensembles as their lines allow; the search;
    the ones that need its design r*, merged likewise (reusing Table 2's runs they repeat).
    ``on_stage(name, out)`` is called after each stage (``reproduce`` draws figures then)."""
    times, out = {}, {}
    cfgs = rz.realisation_configs(cfg, seeds)
    over = {"configs": cfgs}
    runs = Runs()
    plans = {"response": rz.response_plan(cfgs), "table1": rz.validation_plan(cfgs),
             "convergence": convergence_plan(cfg), "spare_length": spare_length_plan(cfg),
             "sensitivity": rz.sensitivity_plan(cfgs)}
    if budget:
        plans["budget"] = budget_plan(cfg, run_in=_run_ins(cfg), run_in_speeds=(cfg.speed / KMH,))
    first = _timed(times, log, "+".join(plans), lambda: runs.run_plans(plans))
    over["response"], over["table1"], over["sensitivity"] = first["response"], first["table1"], first["sensitivity"]
    out["response"], out["sensitivity"] = over["response"][0], over["sensitivity"][0]
    out["convergence"], out["spare_length"] = first["convergence"], first["spare_length"]
    out["budget"] = first.get("budget")
    _stage(on_stage, "response", out)
    adverse = cfg.scenario == "adverse"
    base = out["response"]["results"]["adverse"] if adverse else None
    out["optimisation"] = _timed(times, log, "optimisation",
                                 lambda: run_optimisation(cfg, Weights(), Penalty(), base_result=base))
    _stage(on_stage, "optimisation", out)
    r_opt = tuple(out["optimisation"]["summary"]["r"][k] for k in DESIGN_VARS)
    ref = (out["optimisation"]["before"], out["optimisation"]["after"])
    bases = [o["results"]["adverse"] for o in over["response"]] if adverse else None
    second = _timed(times, log, "optimised+seeds+cross", lambda: runs.run_plans({
        "optimised": rz.optimised_plan(cfgs, r_opt, ref, bases), "seeds": seeds_plan(cfg, r_opt),
        "cross": rz.cross_plan(cfgs, r_opt)}))
    over["optimised"], out["seeds"], over["cross"] = second["optimised"], second["seeds"], second["cross"]
    out["cross"] = over["cross"][0]
    out["table7"] = weights_table(out["optimisation"]["before"].indices, out["optimisation"]["after"].indices)
    _stage(on_stage, "robustness", out)
    _log(log, f"{runs.launches} ensembles of {runs.simulated} instances ({runs.reused} repeated instances reused)")
    out["over"] = over
    out["times"] = times
    return out


def _stage(on_stage, name: str, out: dict) -> None:
    if on_stage is not None:
        on_stage(name, out)


def realisation_records(raw: dict) -> list:
    """One record per realisation (``realisations.record``); the reference carries Tables 3–4."""
    over, ws = raw["over"], raw["over"]["configs"][0].timeline.window_start
    extra = {"table3": {"max_abs_change_pct": raw["convergence"]["max_abs_change_pct"]},
             "table4": {"r": raw["optimisation"]["summary"]["r"]}}
    out = []
    for k, c in enumerate(over["configs"]):
        before, after = over["optimised"][k]
        out.append(rz.record((c.friction_seed, c.height_seed), table1=over["table1"][k],
                             response=over["response"][k]["scalars"], sensitivity=over["sensitivity"][k],
                             before=rz.scalars(before, ws), after=rz.scalars(after, ws), cross=over["cross"][k],
                             extra=extra if k == 0 else None))
    return out


def _run_ins(cfg: StudyConfig) -> tuple:
    """The paper's run-ins for the full protocol; the study's own and 0.1 s more for a short one."""
    tl = cfg.timeline
    r0 = tl.window_start - tl.t_run
    return RUN_IN if tl.t_end - tl.t_run >= 2.0 else (r0, r0 + 0.1)


def summarise(raw: dict, cfg: StudyConfig, wall_s: float) -> dict:
    """The JSON summary (issue 4 item 7 keys plus the full study outputs)."""
    opt = raw["optimisation"]["summary"]
    t2 = raw["response"]["table2"]
    sens = raw["sensitivity"]
    out = {"table2": {c: {k: t2[c][k] for k in ("max", "min", "mean", "std")} for c in ("baseline", "adverse")},
            "table3": raw["convergence"],
            "table4": {"r": opt["r"], "baseline": {k: v["baseline"] for k, v in opt["table4"].items()},
                       "optimised": {k: v["optimised"] for k, v in opt["table4"].items()}},
            "table5": opt["table5"], "table6": raw["seeds"], "table7": raw["table7"], "table8": raw["cross"],
            "sensitivity_ranking": sens["ranking"],
            "sensitivity": {k: v for k, v in sens.items() if k != "cases"},
            "optimisation": opt, "config": cfg.describe(), "step_wall_s": raw["times"], "wall_s": wall_s,
            "params": record(EffectiveParams(cfg.params, cfg.params_label)), "budget": raw.get("budget"),
            "spare_length": raw.get("spare_length")}
    records = realisation_records(raw)
    out["table1"] = validation_table(raw["over"]["table1"][0])
    out["seeds"] = {"n": len(records), "pairs": [[r["seeds"]["friction_seed"], r["seeds"]["height_seed"]] for r in records]}
    out["bands"] = rz.band_tables(records)
    out["realisations"] = records
    out["directions"] = directions(records)
    return out


def figure_list(stage: str, raw: dict, cfg: StudyConfig) -> list:
    """(caption, file, module, function, args, extra, runs) of the figures a stage of
    :func:`run_all` can draw (``studies.figures_histories`` / ``figures_studies``: the
    function is called as ``function(*args, path, *extra)``); ``runs``: the results it draws,
    which must not have diverged."""
    ws, fsr = cfg.timeline.window_start, cfg.timeline.sample_rate
    H, S = "figures_histories", "figures_studies"
    if stage == "response":
        rb, ra = raw["response"]["results"]["baseline"], raw["response"]["results"]["adverse"]
        lab, sens = ("baseline", "adverse"), raw["sensitivity"]
        return [("Fig 5 — total contact force, 120 km/h", "fig05_force.png", H, "total_force", (rb, ra, lab, ws),
                 ("Total contact force, 120 km/h",), (rb, ra)),
                ("Fig 6 — strip forces", "fig06_strips.png", H, "strip_forces", ([rb, ra], lab, ws), ("Strip forces",),
                 (rb, ra)),
                ("Fig 7 — panhead pitch", "fig07_pitch.png", H, "pitch", (rb, ra, lab, ws), ("Panhead pitch, 120 km/h",),
                 (rb, ra)),
                ("Fig 8 — sensitivity heat map", "fig08_heatmap.png", S, "heat_map", (sens,), (), ()),
                ("Fig 9 — sensitivity curves", "fig09_curves.png", S, "curves", (sens,), (), ()),
                ("Fig 10 — coupled three-index trajectories", "fig10_coupled.png", S, "coupled", (sens,), (), ())]
    if stage == "optimisation":
        ob, oa = raw["optimisation"]["before"], raw["optimisation"]["after"]
        olab, j_opt = ("before", "optimised"), raw["optimisation"]["summary"]["J"]
        return [("Fig 11 — total force before/after", "fig11_force_opt.png", H, "total_force", (ob, oa, olab, ws),
                 ("Total contact force before/after optimisation",), (ob, oa)),
                ("Fig 12 — strip forces before/after", "fig12_strips_opt.png", H, "strip_forces", ([ob, oa], olab, ws),
                 ("Strip forces",), (ob, oa)),
                ("Fig 13 — poor-contact risk", "fig13_risk.png", H, "poor_contact", (ob, oa, olab), (), (ob, oa)),
                ("Fig 14 — phase portrait φ4 vs F1 − F2", "fig14_phase.png", H, "phase_portrait", (ob, oa, olab, ws),
                 (), (ob, oa)),
                ("Fig 15 — normalised histories and cross-correlation", "fig15_correlation.png", H, "correlation",
                 (ob, oa, olab, ws, fsr), (), (ob, oa)),
                ("Fig 16 — radar chart", "fig16_radar.png", S, "radar", (ob.indices, oa.indices, RISK_THRESHOLD, j_opt),
                 (), (ob, oa))]
    if stage == "robustness":
        return [("Fig 17 — friction seeds", "fig17_seeds.png", S, "robustness", (raw["seeds"],), (), ()),
                ("Fig 18 — +10 % ranking", "fig18_ranking.png", S, "ranking_counts", (raw["seeds"],), (), ()),
                ("Fig 19 — weight sets", "fig19_weights.png", S, "weights", (raw["table7"],), (), ()),
                ("Fig 20 — cross-condition", "fig20_cross.png", S, "cross_condition", (raw["cross"],), (), ())]
    return []


def submit_figures(figures: Figures, stage: str, raw: dict, cfg: StudyConfig) -> None:
    """Queue the figures of ``stage`` (:func:`figure_list`) on the worker; a figure whose runs
    diverged is left out (and so is missing from the report)."""
    for cap, name, module, func, args, extra, runs in figure_list(stage, raw, cfg):
        if not any(r.status != "ok" or len(r.t) == 0 for r in runs):
            figures.submit(cap, name, module, func, args, extra)


def make_figures(raw: dict, cfg: StudyConfig, out: Path) -> dict:
    """All figures of a finished :func:`run_all` as PNG in ``out``; returns caption → file name."""
    figures = Figures(out)
    for stage in ("response", "optimisation", "robustness"):
        submit_figures(figures, stage, raw, cfg)
    return figures.collect()


REPORT_FILES = ("report.md", "summary.json")
"""The files :func:`reproduce` writes into its folder beside the figures (``fig*.png``)."""


def reproduce(cfg: StudyConfig, out_dir=None, figures: bool = True, log=None, budget: bool = True,
              seeds: int = 1) -> dict:
    """Run everything; with ``out_dir`` write report.md, summary.json and the figures.
    ``budget``: also the fluctuation budget and run-in table (``studies.budget``);
    ``seeds``: realisations S of the random inputs (1: the reference realisation only).
    The figures are drawn by a worker process as their studies finish (:class:`~.schedule.Figures`)."""
    t0 = time.perf_counter()
    out = Path(out_dir) if out_dir is not None else None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    drawing = Figures(out) if out is not None and figures else None
    try:
        on_stage = (lambda stage, raw: submit_figures(drawing, stage, raw, cfg)) if drawing is not None else None
        raw = run_all(cfg, log, budget, seeds, on_stage=on_stage)
        summary = summarise(raw, cfg, time.perf_counter() - t0)
        figs = drawing.collect() if drawing is not None else {}
    finally:
        if drawing is not None:
            drawing.close()
    if out is not None:
        summary["wall_s"] = time.perf_counter() - t0
        write_report(summary, figs, out / "report.md")
        with open(out / "summary.json", "w", encoding="utf-8") as fh_:
            json.dump(jsonable(summary), fh_, indent=2)
        summary["report"] = str(out / "report.md")
    return summary
