"""Markdown report of the reproduction: every table beside the paper's (``paper_data``).

Relative difference = (ours − paper)/|paper| [%]; for a paper value of 0 the absolute
difference is shown instead. The text states only what the numbers say; directions that
disagree with the paper are flagged in the "Directions" section, computed, not written.
"""
from __future__ import annotations

import math

from . import paper_data as pd
from .directions import NAMES, directions_of_summary
from ..indices import PRIMARY_KEYS

def rel_diff(ours, paper) -> str:
    if ours is None or paper is None or not math.isfinite(ours):
        return "–"
    if paper == 0:
        return f"Δ {ours - paper:+.3g}"
    return f"{100 * (ours - paper) / abs(paper):+.1f} %"


def _f(v, fmt=".3f") -> str:
    return "–" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, fmt)


def _table(header, rows) -> list:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return out + [""]


def table2_md(t2: dict) -> list:
    rows = []
    for case in ("baseline", "adverse"):
        for k in ("max", "min", "mean", "std"):
            ours, paper = t2[case][k], pd.TABLE2[case][k]
            rows.append([case, k, _f(ours, ".2f"), _f(paper, ".2f"), rel_diff(ours, paper)])
    return ["## Table 2 — baseline vs adverse, 120 km/h (total contact force [N])", ""] + \
        _table(["case", "statistic", "ours", "paper", "rel. diff"], rows)


def table3_md(t3: dict) -> list:
    rows = [[r["elements_per_span"], _f(r["dt_ms"], ".3f"), *(_f(r[k], ".4f") for k in PRIMARY_KEYS),
             *(_f(r["change_vs_finest_pct"][k], "+.2f") for k in PRIMARY_KEYS)] for r in t3["table3"]]
    paper = [[r["elements_per_span"], r["max_step_ms"], r["eta_phi"], r["eta_sigma"], r["eta_U"]]
             for r in pd.TABLE3]
    return ["## Table 3 — convergence (adverse, 120 km/h)", "",
            "Ours (dt is the fixed engine step; the paper halves ode15s's max step):", ""] + \
        _table(["el./span", "dt [ms]", *NAMES.values(), *(f"Δ{v.split()[0]} vs finest [%]" for v in NAMES.values())], rows) + \
        [f"Largest change vs the finest run: {t3['max_abs_change_pct']:.3f} % (paper: "
         f"{max(pd.TABLE3_CHANGES_PCT.values()):.2f} %).", "",
         "Paper:", ""] + _table(["el./span", "max step [ms]", *NAMES.values()], paper)


def sensitivity_md(s: dict) -> list:
    rows = [[p, *(_f(s["trend"][p][k], "+.4f") for k in PRIMARY_KEYS)] for p in s["params"]]
    rank = [[NAMES[k], " > ".join(s["ranking"][k]), pd.SENSITIVITY_RANKING[k]] for k in PRIMARY_KEYS]
    out = ["## §4.1 — one-factor sensitivity (adverse, 120 km/h)", "",
           "Mean trend = least-squares slope through the origin of the index change [%] against "
           "the parameter change [%] over ±10/20/30 % (an elasticity).", ""] + \
        _table(["parameter", *(f"trend {v.split()[0]} [%/%]" for v in NAMES.values())], rows) + \
        _table(["index", "our ranking by |trend|", "paper's first (Fig 18, +10 %)"], rank)
    if "f0_check" in s:
        m = s["f0_check"]["max_abs_pct"]
        pm = pd.F0_CHECK_MAX_ABS_PCT
        out += ["F0 ±30 % check, largest |change| [%] (ours / paper): " +
                ", ".join(f"{NAMES[k]} {m[k]:.2f} / {pm[k]:.2f}" for k in PRIMARY_KEYS), ""]
    if s.get("diverged"):
        out += [f"Diverged perturbations (excluded): {s['diverged']}", ""]
    return out


def optimisation_md(o: dict) -> list:
    t4, t5 = o["table4"], o["table5"]
    rows4 = [[k, _f(t4[k]["baseline"], ".4g"), _f(100 * t4[k]["r"], "+.1f"),
              _f(100 * pd.TABLE4["r"][k], "+.1f"), _f(t4[k]["optimised"], ".4g")] for k in t4]
    rows5 = []
    for k in PRIMARY_KEYS:
        rows5.append([NAMES[k], _f(t5["before"][k]), _f(pd.TABLE5["before"][k]), _f(t5["after"][k]),
                      _f(pd.TABLE5["after"][k]), _f(t5["improvement_pct"][k], ".2f"),
                      _f(pd.TABLE5["improvement_pct"][k], ".2f")])
    for k, pk in (("pearson_pitch_diff", "pearson"), ("xcorr_max", "xcorr"), ("xcorr_lag", "xcorr_lag")):
        rows5.append([k, _f(t5[f"{k}_before"]), _f(pd.TABLE5[f"{pk}_before"]), _f(t5[f"{k}_after"]),
                      _f(pd.TABLE5[f"{pk}_after"]), "", ""])
    return ["## Tables 4–5 — coordinate-search optimisation", "",
            f"J0 = {o['J0']:.4f} → J = {o['J']:.4f} ({o['J_reduction_pct']:.2f} % lower), "
            f"{len(o['search']['history'])} passes, {o['n_simulated']} designs simulated in {o['launches']} launches.", ""] + \
        _table(["variable", "baseline", "r ours [%]", "r paper [%]", "optimised"], rows4) + \
        _table(["index", "before", "paper", "after", "paper", "improvement [%]", "paper"], rows5)


def robustness_md(rob: dict, t7: dict, t8: dict, summary: dict | None = None) -> list:
    rows6 = []
    for k in PRIMARY_KEYS:
        s = rob["summary"][k]
        pr = pd.TABLE6["improvement_range_pct"][k]
        pb, po = pd.TABLE6["baseline_mean_sd"][k], pd.TABLE6["optimised_mean_sd"][k]
        rows6.append([NAMES[k], "%.3f ± %.3f" % s["baseline_mean_sd"], "%.3f ± %.3f" % pb,
                      "%.3f ± %.3f" % s["optimised_mean_sd"], "%.3f ± %.3f" % po,
                      f"{s['improvement_mean']:.2f} ({s['improvement_range'][0]:.2f}–{s['improvement_range'][1]:.2f})",
                      f"{pd.TABLE6_MEAN_IMPROVEMENT_PCT[k]:.2f} ({pr[0]:.2f}–{pr[1]:.2f})"])
    cnt = rob["first_ranked_counts"]
    rows18 = [[NAMES[k], ", ".join(f"{p}: {n}" for p, n in cnt[k]["first"].items()),
               " > ".join(cnt[k]["modal_order"]) + f" ({cnt[k]['modal_order_count']}/{len(rob['seeds'])})",
               pd.SENSITIVITY_RANKING[k]] for k in PRIMARY_KEYS]
    rows7 = [[n, str(t7[n]["w"]), _f(t7[n]["J_opt"]), _f(pd.TABLE7[n]["J_opt"]), _f(t7[n]["reduction_pct"], ".2f"),
              _f(pd.TABLE7[n]["reduction_pct"], ".2f")] for n in t7]
    rows8 = [[c, NAMES[k], _f(t8[c][k]["before"]), _f(pd.TABLE8[c][k][0]), _f(t8[c][k]["after"]),
              _f(pd.TABLE8[c][k][1]), _f(t8[c][k]["change_pct"], "+.2f"), _f(pd.TABLE8[c][k][2], "+.2f")]
             for c in t8 for k in PRIMARY_KEYS]
    s = summary or {}
    return ["## Table 6 — friction seeds (support heights fixed)", ""] + \
        _table(["index", "baseline mean ± sd", "paper", "optimised mean ± sd", "paper",
                "improvement mean (range) [%]", "paper"], rows6) + with_bands(s, "table6") + \
        ["### Fig 18 — +10 % ranking per seed", ""] + \
        _table(["index", "seeds ranking first", "most common order", "paper's first"], rows18) + \
        ["## Table 7 — weight sets (fixed optimised design)", ""] + \
        _table(["set", "w", "J_opt", "paper", "reduction [%]", "paper"], rows7) + with_bands(s, "table7") + \
        ["## Table 8 — cross-condition (not re-tuned)", ""] + \
        _table(["condition", "index", "before", "paper", "after", "paper", "change [%]", "paper"], rows8) + \
        with_bands(s, "table8")


VERDICT_MARK = {"holds": "holds", "contradicted": "**contradicted**", "unresolved": "unresolved"}


def _band(c: dict, fmt: str = ".3g") -> str:
    lo, hi = c["band"]
    return f"{_f(c['median'], fmt)} [{_f(lo, fmt)}, {_f(hi, fmt)}]"


def _ours_md(s: dict) -> str:
    ours = _fmt_value(s["ours"])
    frac = s.get("first_fraction")
    if frac and s.get("seeds", 0) > 1:
        ours += " (first: " + ", ".join(f"{p} {v:.2f}" for p, v in frac.items() if v) + ")"
    return ours


def directions_md(summary: dict) -> list:
    """Every statement with its verdict over the realisations (computed, ``directions.py``)."""
    d = directions_of_summary(summary)
    n = d.get("seeds", 1)
    rows = [[s["text"], s["source"], VERDICT_MARK[s["verdict"]], _band(s), s["seeds"], _ours_md(s), _fmt_value(s["paper"])]
            for s in d["statements"]]
    head = (f"Over {n} realisation{'s' if n != 1 else ''} of the random inputs (seeds in `summary.json` → `seeds`): "
            f"{d['held']} of the paper's {d['total']} statements hold, {d['contradicted']} are contradicted and "
            f"{d['unresolved']} unresolved. A statement holds when the 2.5–97.5 % band of its paired value lies on "
            "the paper's side of the threshold (0 unless the statement names one), is contradicted when the band lies "
            "on the other side, and is unresolved otherwise (docs/fidelity.md). \"ours\" is the reference "
            "realisation (seeds 2026); S counts the realisations with a finite value (1: the search and Table 3 run on "
            "the reference only).")
    return ["## Directions vs the paper", "", head, ""] + \
        _table(["statement (paper's direction)", "paper line", "verdict", "median [2.5–97.5 %]", "S", "ours", "paper"],
               rows)


def _fmt_value(v) -> str:
    if v is None:
        return "–"
    return v if isinstance(v, str) else _f(v, "+.3g")


def bands_md(title: str, rows: list, n: int) -> list:
    """A table of band cells: label, our median [2.5–97.5 %], the paper's value, its percentile."""
    body = [[label, _band(c, ".4g"), _f(c.get("paper"), ".4g"), _f(c.get("percentile"), ".0f")] for label, c in rows]
    return [f"Over {n} realisations ({title}): our median and 2.5–97.5 % band, the paper's value and its "
            "percentile within our distribution.", ""] + \
        _table(["quantity", "ours: median [2.5–97.5 %]", "paper", "paper's percentile [%]"], body)


def _band_rows(b: dict, name: str) -> list:
    """(label, cell) rows of one table of ``summary["bands"]``."""
    t = b[name]
    if name == "table1":
        return [(k, t[k]) for k in t] + [(f"{k} (line test {t[k]['line_test']:g})",
                                           {**t[k], "paper": t[k]["line_test"], "percentile": t[k]["line_test_percentile"]})
                                          for k in t]
    if name in ("table2", "table6"):
        return [(f"{c} {k}", t[c][k]) for c in t for k in t[c]]
    if name == "table5":
        return [(f"{w} {k}", t[w][k]) for w in ("before", "after", "improvement_pct") for k in PRIMARY_KEYS] + \
            [(k, t[k]) for k in t if k.endswith(("_before", "_after"))]
    if name == "table7":
        return [(f"{w} {k}", t[w][k]) for w in t for k in t[w]]
    return [(f"{c} {NAMES[k]} {col}", t[c][k][col]) for c in t for k in t[c] for col in t[c][k]]


def with_bands(summary: dict, name: str) -> list:
    """The band table of Table ``name`` when the summary has more than one realisation."""
    b = summary.get("bands")
    if not b or b.get("n", 1) < 2:
        return []
    note = ["Table 6's band is over our realisations of every random input (friction field, support heights, "
            "wire irregularity), beside the paper's five-friction-seed means.", ""] if name == "table6" else []
    return note + bands_md(name.replace("table", "Table "), _band_rows(b, name), b["n"])


def table1_md(t1: dict) -> list:
    """Table 1: the 80 km/h baseline beside the line test and the paper's simulation."""
    rows = [[k, _f(t1[k]["ours"], ".2f"), _f(t1[k]["line_test"], ".2f"), f"{100 * t1[k]['rel_error']:.1f} %",
             _f(t1[k]["paper"], ".2f")] for k in ("min", "max", "mean", "std")]
    return ["## Table 1 — baseline at 80 km/h vs the line test (total contact force [N])", "",
            "On the study's protocol (start and window as above), reference realisation.", ""] + \
        _table(["statistic", "ours", "line test", "|ours − test|/test", "paper's simulation"], rows)


def spare_length_md(sp: dict) -> list:
    """Convergence in the line's spare length (beyond the paper; studies/response.py)."""
    keys = PRIMARY_KEYS + ("max", "min")
    rows = [[str(r["trail_spans"]), *(_f(r[k]) for k in keys),
             *(_f(r["change_vs_longest_pct"][k], "+.3f") for k in keys)] for r in sp["rows"]]
    return ["## Spare length (beyond the paper)", "",
            f"Spans of line beyond the last contact (`line.trail_spans`, used: {sp['trail_spans']}); changes vs the "
            f"longest [%]. Largest change at the setting used: {sp['max_abs_change_pct_at_setting']:.3f} %.", ""] + \
        _table(["spans", *keys, *(f"Δ{k} [%]" for k in keys)], rows)


def budget_md(b: dict) -> list:
    """The fluctuation budget (studies/budget.py) and the run-in table."""
    out = ["## Fluctuation budget: which excitation each statistic rests on", "",
           f"Signed RMS that each source adds over the nominal line (variance differences; window "
           f"{b['window_s']:g} s from 0.2 s after running starts), their quadrature sum against the full case, "
           "and the full case's indices against run-in time over one stretch of line (docs/studies.md).", ""]
    for p in b["points"]:
        rows = [[name, _f(v["eta_sigma"], "+.2f"), _f(v["imbalance_rms"], "+.2f")] for name, v in p["sources"].items()]
        rows.append(["quadrature sum", _f(p["quadrature_sum"]["eta_sigma"], ".2f"),
                     _f(p["quadrature_sum"]["imbalance_rms"], ".2f")])
        rows.append(["full case", _f(p["full"]["eta_sigma"], ".2f"), _f(p["full"]["imbalance_rms"], ".2f")])
        out += [f"**{p['speed_kmh']:g} km/h, {p['case']}**", ""]
        out += _table(["source", "η_σ [N]", "RMS(F1 − F2) [N]"], rows)
        if p["run_in"]:
            out += _table(["run-in [s]", "η_φ [deg]", "η_σ [N]", "η_U [%]", "max [N]", "min [N]"],
                          [[f"{r['actual_run_in_s']:.2f}", _f(r["eta_phi"]), _f(r["eta_sigma"], ".2f"),
                            _f(r["eta_U"], ".2f"), _f(r["max"], ".1f"), _f(r["min"], ".1f")] for r in p["run_in"]])
    ratios = b.get("ratios", {})
    if ratios:
        out += ["Ratios of the full cases' η_σ: " + ", ".join(f"{k} = {v:.3f}" for k, v in ratios.items())
                + " (paper: speed 120/80 = 2.349, adverse/baseline at 120 km/h = 1.257).", ""]
    return out


def write_report(summary: dict, figures: dict, path) -> str:
    """The whole Markdown report; ``figures`` maps a caption to a relative PNG path."""
    c = summary["config"]
    lines = ["# pantotaichi — reproduction of Fu, Guan, Chen (Machines 2026)", "",
             f"Engine `{c['engine']}`, dt = {c['dt'] * 1e3:.3f} ms, timeline 0…{c['t_end']} s "
             f"(running from {c['t_run']} s, statistics from {c['window_start']} s, start `{c['start']}`), "
             f"{c['elements_per_span']} elements per span. Wall time {summary['wall_s']:.1f} s.", "",
             f"Parameters: `{c.get('params_label', 'line-test')}` (hash `{c.get('params_hash', '?')}`; every "
             "value in `summary.json` → `params`, or `pantotaichi params --params "
             f"{c.get('params_label', 'line-test')} --toml`).", "",
             "Our parameters are not the authors' (unpublished), so magnitudes differ; the "
             "directions table at the end says which effects keep the paper's sign; "
             "docs/studies.md discusses what explains the differences.", ""]
    if summary.get("table1"):
        lines += table1_md(summary["table1"]) + with_bands(summary, "table1")
    lines += table2_md(summary["table2"]) + with_bands(summary, "table2") + table3_md(summary["table3"])
    if summary.get("spare_length"):
        lines += spare_length_md(summary["spare_length"])
    lines += sensitivity_md(summary["sensitivity"])
    lines += optimisation_md(summary["optimisation"]) + with_bands(summary, "table5")
    lines += robustness_md(summary["table6"], summary["table7"], summary["table8"], summary)
    if summary.get("budget"):
        lines += budget_md(summary["budget"])
    lines += directions_md(summary)
    lines += ["## Figures", ""] + [f"### {cap}\n\n![{cap}]({rel})\n" for cap, rel in figures.items()]
    text = "\n".join(lines) + "\n"
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(text)
    return str(path)
