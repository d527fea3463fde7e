"""The paper's whole computational study end to end (issue 4 item 7; SPEC §5).

Order: Table 2 (+ Figs 5–7) → Table 1 → Table 3 → §4.1 sensitivity (Figs 8–10) → §4.2
optimisation (Tables 4–5, Figs 11–16) → §4.3 seeds (Table 6, Figs 17–18), weights (Table 7,
Fig 19), cross-condition (Table 8, Fig 20) → beyond the paper: the fluctuation budget and
run-in (``studies.budget``). The adverse run of Table 2 is the optimisation's
baseline (same spec), so it is not simulated twice.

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
from . import figures_histories as fh, figures_studies as fs, realisations as rz
from .budget import RUN_IN, run_budget
from .directions import directions
from .objective import Penalty, Weights
from .optimisation import run_optimisation
from .report import write_report
from .response import run_convergence, run_spare_length
from .robustness import run_seeds, weights_table
from .runner import DESIGN_VARS, StudyConfig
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


def run_all(cfg: StudyConfig, log=None, budget: bool = True, seeds: int = 1) -> dict:
    """Every study of the paper; returns the raw study outputs and the step timings [s].

    ``seeds``: S realisations of the random inputs (``studies.realisations``); Table 2, Table 1,
    the sensitivity, the optimised design and Table 8 run over all of them (one launch per
    study), the search, Tables 3 and 6, the spare length and the budget on the reference
    realisation only. ``out["over"]`` keeps the per-realisation outputs."""
    times, out = {}, {}
    cfgs = rz.realisation_configs(cfg, seeds)
    over = {"configs": cfgs}
    over["response"] = _timed(times, log, "response", lambda: rz.response_over(cfgs))
    out["response"] = over["response"][0]
    over["table1"] = _timed(times, log, "table1", lambda: rz.validation_over(cfgs))
    out["convergence"] = _timed(times, log, "convergence", lambda: run_convergence(cfg))
    out["spare_length"] = _timed(times, log, "spare_length", lambda: run_spare_length(cfg))
    over["sensitivity"] = _timed(times, log, "sensitivity", lambda: rz.sensitivity_over(cfgs))
    out["sensitivity"] = over["sensitivity"][0]
    adverse = cfg.scenario == "adverse"
    base = out["response"]["results"]["adverse"] if adverse else None
    out["optimisation"] = _timed(times, log, "optimisation",
                                 lambda: run_optimisation(cfg, Weights(), Penalty(), base_result=base))
    r_opt = tuple(out["optimisation"]["summary"]["r"][k] for k in DESIGN_VARS)
    ref = (out["optimisation"]["before"], out["optimisation"]["after"])
    bases = [o["results"]["adverse"] for o in over["response"]] if adverse else None
    over["optimised"] = _timed(times, log, "optimised", lambda: rz.optimised_over(cfgs, r_opt, ref, bases))
    out["seeds"] = _timed(times, log, "seeds", lambda: run_seeds(cfg, r_opt))
    over["cross"] = _timed(times, log, "cross", lambda: rz.cross_over(cfgs, r_opt))
    out["cross"] = over["cross"][0]
    out["budget"] = _timed(times, log, "budget", lambda: run_budget(cfg, run_in=_run_ins(cfg),
                                                                    run_in_speeds=(cfg.speed / KMH,))
                           if budget else None)
    out["table7"] = weights_table(out["optimisation"]["before"].indices, out["optimisation"]["after"].indices)
    out["over"] = over
    out["times"] = times
    return out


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


def _history_figures(raw: dict, cfg: StudyConfig) -> list:
    """(caption, file, function, args) of the history figures (Figs 5–7, 11–16)."""
    ws, fsr = cfg.timeline.window_start, cfg.timeline.sample_rate
    rb, ra = raw["response"]["results"]["baseline"], raw["response"]["results"]["adverse"]
    ob, oa = raw["optimisation"]["before"], raw["optimisation"]["after"]
    lab, olab = ("baseline", "adverse"), ("before", "optimised")
    j_opt = raw["optimisation"]["summary"]["J"]
    return [
        ("Fig 5 — total contact force, 120 km/h", "fig05_force.png", fh.total_force,
         (rb, ra, lab, ws), "Total contact force, 120 km/h", (rb, ra)),
        ("Fig 6 — strip forces", "fig06_strips.png", fh.strip_forces, ([rb, ra], lab, ws), "Strip forces", (rb, ra)),
        ("Fig 7 — panhead pitch", "fig07_pitch.png", fh.pitch, (rb, ra, lab, ws), "Panhead pitch, 120 km/h", (rb, ra)),
        ("Fig 11 — total force before/after", "fig11_force_opt.png", fh.total_force, (ob, oa, olab, ws),
         "Total contact force before/after optimisation", (ob, oa)),
        ("Fig 12 — strip forces before/after", "fig12_strips_opt.png", fh.strip_forces, ([ob, oa], olab, ws),
         "Strip forces", (ob, oa)),
        ("Fig 13 — poor-contact risk", "fig13_risk.png", fh.poor_contact, (ob, oa, olab), None, (ob, oa)),
        ("Fig 14 — phase portrait φ4 vs F1 − F2", "fig14_phase.png", fh.phase_portrait, (ob, oa, olab, ws),
         None, (ob, oa)),
        ("Fig 15 — normalised histories and cross-correlation", "fig15_correlation.png", fh.correlation,
         (ob, oa, olab, ws, fsr), None, (ob, oa)),
        ("Fig 16 — radar chart", "fig16_radar.png", fs.radar, (ob.indices, oa.indices, RISK_THRESHOLD, j_opt),
         None, (ob, oa)),
    ]


def make_figures(raw: dict, cfg: StudyConfig, out: Path) -> dict:
    """All figures as PNG in ``out``; returns caption → file name. A figure whose runs
    diverged is left out (and so is missing from the report)."""
    figs = {}
    for cap, name, fn, args, title, runs in _history_figures(raw, cfg):
        if any(r.status != "ok" or len(r.t) == 0 for r in runs):
            continue
        fn(*args, out / name, *(() if title is None else (title,)))
        figs[cap] = name
    summary_figs = (("Fig 8 — sensitivity heat map", "fig08_heatmap.png", fs.heat_map, raw["sensitivity"]),
                    ("Fig 9 — sensitivity curves", "fig09_curves.png", fs.curves, raw["sensitivity"]),
                    ("Fig 10 — coupled three-index trajectories", "fig10_coupled.png", fs.coupled, raw["sensitivity"]),
                    ("Fig 17 — friction seeds", "fig17_seeds.png", fs.robustness, raw["seeds"]),
                    ("Fig 18 — +10 % ranking", "fig18_ranking.png", fs.ranking_counts, raw["seeds"]),
                    ("Fig 19 — weight sets", "fig19_weights.png", fs.weights, raw["table7"]),
                    ("Fig 20 — cross-condition", "fig20_cross.png", fs.cross_condition, raw["cross"]))
    for cap, name, fn, arg in summary_figs:
        fn(arg, out / name)
        figs[cap] = name
    return dict(sorted(figs.items(), key=lambda kv: kv[1]))


REPORT_FILES = ("report.md", "summary.json")
"""The files :func:`reproduce` writes into its folder beside the figures (``fig*.png``)."""


def reproduce(cfg: StudyConfig, out_dir=None, figures: bool = True, log=None, budget: bool = True,
              seeds: int = 1) -> dict:
    """Run everything; with ``out_dir`` write report.md, summary.json and the figures.
    ``budget``: also the fluctuation budget and run-in table (``studies.budget``);
    ``seeds``: realisations S of the random inputs (1: the reference realisation only)."""
    t0 = time.perf_counter()
    raw = run_all(cfg, log, budget, seeds)
    summary = summarise(raw, cfg, time.perf_counter() - t0)
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        figs = make_figures(raw, cfg, out) if figures else {}
        summary["wall_s"] = time.perf_counter() - t0
        write_report(summary, figs, out / "report.md")
        with open(out / "summary.json", "w", encoding="utf-8") as fh_:
            json.dump(jsonable(summary), fh_, indent=2)
        summary["report"] = str(out / "report.md")
    return summary
