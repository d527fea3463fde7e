"""The paper's §3–4 claims as statements, one number per realisation (issue 18; docs/claims.md).

Each :class:`Statement` is one claim of the paper (its line in /work/shared/reference/paper.txt
in ``source``) turned into a number per realisation — a paired change in % (both arms on the
same seeds), a trend in %/%, a ranking margin, a largest deviation — and the side of a
threshold (usually 0) the paper puts it on. ``studies.directions`` evaluates them over the
realisations. :func:`statements` lists the report's original 28 first, in their old order,
then the claims that issue 18 item 3 added (docs/claims.md lists every claim of §3–4 with
its line, its value and whether it is checked). Each reads one realisation's record
(``studies.realisations.record``):

- ``response`` arm → scalars (baseline, adverse, friction = the adverse friction field
  alone), Table 2's runs; ``table1`` the 80 km/h baseline; ``table3`` and ``table4`` the
  reference realisation's convergence check and search;
- ``sensitivity`` (trend, ranking, change_pct at ±10/20/30 %, f0_check);
- ``table5`` before/after scalars of the baseline and optimised design, ``table7``, ``table8``.

Rankings: the value is the margin |s_p| − max_{q≠p} |s_q| of the paper's first factor p
over the runner-up (> 0 ⇔ p ranks first). A paper value of ``None`` means the paper states
the direction but prints no number.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Optional

from . import paper_data as pd
from ..indices import PRIMARY_KEYS
from .runner import DESIGN_VARS

NAMES = {"eta_phi": "η_φ [deg]", "eta_sigma": "η_σ [N]", "eta_U": "η_U [%]"}
CONDITION_ORDER = tuple(pd.TABLE8)


@dataclass(frozen=True)
class Statement:
    """One claim: ``value(record)`` per realisation, on the paper's side of ``threshold``
    when (value − threshold)·sign > 0; sign 0: the paper reports value = threshold exactly."""

    text: str
    source: str                                  # line(s) of reference/paper.txt, e.g. "L133"
    value: Callable[[dict], float]
    sign: int
    paper: object = None                         # the paper's number (or name) for display
    threshold: float = 0.0
    shown: Optional[Callable[[dict], object]] = None   # ``ours`` of the reference (default: value)
    ranking: Optional[Callable[[dict], list]] = None   # the order per realisation (rankings only)


def pct(new, old) -> float:
    """100 (new − old)/|old| [%]."""
    return 100.0 * (new - old) / abs(old)


def margin(trends: dict, first: str, names=DESIGN_VARS) -> float:
    """|t_first| − max over the others of |t| (> 0: ``first`` ranks first by |t|)."""
    others = [abs(trends[p]) for p in names if p != first]
    return abs(trends[first]) - max(others)


def _trend(rec, p, k):
    return rec["sensitivity"]["trend"][p][k]


def _scenario() -> list:
    p2 = pd.TABLE2
    return [Statement(f"adverse raises the {what}", "L133",
                      lambda r, k=k: pct(r["response"]["adverse"][k], r["response"]["baseline"][k]), +1,
                      pct(p2["adverse"][k], p2["baseline"][k])) for k, what in (("std", "force std"), ("max", "max force"))]


def _optimisation() -> list:
    out = []
    for k in PRIMARY_KEYS:
        out.append(Statement(f"optimisation lowers {NAMES[k]}", "L181", lambda r, k=k: r["table5"]["improvement_pct"][k],
                             +1, pd.TABLE5["improvement_pct"][k]))
        for c in CONDITION_ORDER:
            out.append(Statement(f"{c}: optimised design lowers {NAMES[k]}", "L200",
                                 lambda r, c=c, k=k: r["table8"][c][k]["change_pct"], -1, pd.TABLE8[c][k][2]))
    return out


def _sensitivity() -> list:
    out = []
    for k, p in pd.SENSITIVITY_RANKING.items():
        out.append(Statement(f"{p} ranks first for {NAMES[k]}", "L153–156, L196",
                             lambda r, k=k, p=p: margin({q: _trend(r, q, k) for q in DESIGN_VARS}, p), +1, p,
                             shown=lambda r, k=k: r["sensitivity"]["ranking"][k][0],
                             ranking=lambda r, k=k: r["sensitivity"]["ranking"][k]))
    for (p, k), sign in pd.SENSITIVITY_SIGNS.items():
        out.append(Statement(f"trend of {NAMES[k]} in {p} has sign {sign:+d}", "L153–158",
                             lambda r, p=p, k=k: _trend(r, p, k), sign, sign))
    return out


def _design() -> list:
    out = [Statement("φ4 and F1 − F2 anti-correlated before optimisation (Pearson < 0)", "L187",
                     lambda r: r["table5"]["before"]["pearson_pitch_diff"], -1, pd.TABLE5["pearson_before"])]
    for k, paper_r in pd.TABLE4["r"].items():
        sign = 0 if paper_r == 0 else int(math.copysign(1, paper_r))
        out.append(Statement(f"r_{k} has the paper's sign ({paper_r:+.3f})", "L180",
                             lambda r, k=k: r["table4"]["r"][k], sign, paper_r))
    return out


STATS = ("min", "max", "mean", "std")


def _arm(r, name):
    return r["response"][name]


def _adverse_pct(k):
    return lambda r: pct(_arm(r, "adverse")[k], _arm(r, "baseline")[k])


def _line_test_devs(t1: dict) -> dict:
    """|ours − line test| / line test [%] per Table 1 statistic."""
    return {k: abs(pct(t1[k], pd.TABLE1["line_test"][k])) for k in STATS}


def _min_dev_lead(t1: dict) -> float:
    d = _line_test_devs(t1)
    return d["min"] - max(d[k] for k in STATS if k != "min")


def _added_scenario() -> list:
    p2 = pd.TABLE2
    mean_pct = pct(p2["adverse"]["mean"], p2["baseline"]["mean"])
    std_pct = pct(p2["adverse"]["std"], p2["baseline"]["std"])
    out = [
        Statement("adverse raises the mean force", "L133, L208", _adverse_pct("mean"), +1, mean_pct),
        Statement("adverse shifts the mean less than it raises the std (Δstd − |Δmean|, %)", "L133, L138, L208",
                  lambda r: _adverse_pct("std")(r) - abs(_adverse_pct("mean")(r)), +1, std_pct - abs(mean_pct)),
        Statement("adverse lowers the min force [N]", "L133",
                  lambda r: _arm(r, "adverse")["min"] - _arm(r, "baseline")["min"], -1,
                  p2["adverse"]["min"] - p2["baseline"]["min"]),
        Statement("adverse min force is 0 N (momentary contact loss) [N]", "L133, L208",
                  lambda r: _arm(r, "adverse")["min"], 0, p2["adverse"]["min"]),
    ]
    for k, src in (("eta_phi", "L138, L144"), ("eta_U", "L134, L144")):
        out.append(Statement(f"adverse raises {NAMES[k]}", src, _adverse_pct(k), +1, None))
    out.append(Statement("adverse raises the poor-contact risk (mean over thresholds, %-points)", "L138",
                         lambda r: _arm(r, "adverse")["poor_contact_mean"] - _arm(r, "baseline")["poor_contact_mean"],
                         +1, None))
    for k in ("eta_phi", "eta_U"):
        out.append(Statement(f"the adverse friction field alone raises {NAMES[k]}", "L134, L137",
                             lambda r, k=k: pct(_arm(r, "friction")[k], _arm(r, "baseline")[k]), +1, None))
    return out


def _validation() -> list:
    paper_devs = _line_test_devs(pd.TABLE1["paper"])
    return [
        Statement(f"80 km/h baseline: largest deviation from the line test < {pd.VALIDATION_TOLERANCE_PCT:g} % (Table 1)",
                  "L113, L206", lambda r: max(_line_test_devs(r["table1"]).values()), -1, max(paper_devs.values()),
                  threshold=pd.VALIDATION_TOLERANCE_PCT),
        Statement("80 km/h baseline: the min deviates most from the line test (lead over the next, %-points)", "L113",
                  lambda r: _min_dev_lead(r["table1"]), +1, _min_dev_lead(pd.TABLE1["paper"])),
        Statement(f"refinement (8 el./span, dt/2) changes every index by < {pd.CONVERGENCE_MAX_CHANGE_PCT:g} % (Table 3)",
                  "L132", lambda r: r["table3"]["max_abs_change_pct"], -1, max(pd.TABLE3_CHANGES_PCT.values()),
                  threshold=pd.CONVERGENCE_MAX_CHANGE_PCT),
    ]


def _abs_trends(r, k) -> dict:
    return {p: abs(r["sensitivity"]["trend"][p][k]) for p in DESIGN_VARS}


def _change_at(r, p, k, level_pct):
    s = r["sensitivity"]
    return s["change_pct"][p][k][list(s["levels_pct"]).index(level_pct)]


def _lk_monotone(r) -> float:
    """+1 when every lk level converged and η_φ, η_U are monotone over −30 … +30 % (the
    baseline included), −1 otherwise (Fig 10's trajectory in the η_φ–η_U plane)."""
    s = r["sensitivity"]
    levels = list(s["levels_pct"])
    ok = True
    for k in ("eta_phi", "eta_U"):
        curve = list(s["change_pct"]["lk"][k])
        curve.insert(levels.index(10.0), 0.0)   # the baseline between −10 and +10 %
        steps = [b - a for a, b in zip(curve, curve[1:])]
        if any(v != v for v in curve) or not (all(d > 0 for d in steps) or all(d < 0 for d in steps)):
            ok = False
    return 1.0 if ok else -1.0


def _added_sensitivity() -> list:
    out = [Statement(f"trend of {NAMES[k]} in {p} has sign {sign:+d}", "L153, L154",
                     lambda r, p=p, k=k: r["sensitivity"]["trend"][p][k], sign, sign)
           for (p, k), sign in pd.SENSITIVITY_SIGNS_MORE.items()]
    out += [
        Statement("|trend| of η_φ: lk above l0", "L154", lambda r: _abs_trends(r, "eta_phi")["lk"] - _abs_trends(r, "eta_phi")["l0"],
                  +1, None),
        Statement("|trend| of η_φ: cb below l0, lk and kb", "L154",
                  lambda r: min(v for p, v in _abs_trends(r, "eta_phi").items() if p != "cb") - _abs_trends(r, "eta_phi")["cb"],
                  +1, None),
        Statement("|trend| of η_σ: kb and cb above l0 and lk", "L155",
                  lambda r: min(_abs_trends(r, "eta_sigma")[p] for p in ("kb", "cb"))
                  - max(_abs_trends(r, "eta_sigma")[p] for p in ("l0", "lk")), +1, None),
        Statement("|trend| of η_U: kb > lk > l0", "L156",
                  lambda r: min(_abs_trends(r, "eta_U")["kb"] - _abs_trends(r, "eta_U")["lk"],
                                _abs_trends(r, "eta_U")["lk"] - _abs_trends(r, "eta_U")["l0"]), +1, None),
        Statement("lk ±30 %: every case converges, η_φ and η_U monotone in lk (+1 yes, −1 no)", "L158, L159",
                  _lk_monotone, +1, 1.0),
        Statement(f"F0 ±30 % changes no index by more than {pd.F0_IMMATERIAL_PCT:g} %", "L152",
                  lambda r: max(r["sensitivity"]["f0_check"]["max_abs_pct"].values()), -1,
                  max(pd.F0_CHECK_MAX_ABS_PCT.values()), threshold=pd.F0_IMMATERIAL_PCT),
    ]
    for k, p in pd.SENSITIVITY_RANKING.items():
        out.append(Statement(f"+10 %: {p} ranks first for {NAMES[k]} (Fig 18)", "L196",
                             lambda r, k=k, p=p: margin({q: _change_at(r, q, k, 10.0) for q in DESIGN_VARS}, p), +1, p,
                             shown=lambda r, k=k: _first_at_10(r, k), ranking=lambda r, k=k: _order_at_10(r, k)))
    return out


def _order_at_10(r, k) -> list:
    ch = {q: abs(_change_at(r, q, k, 10.0)) for q in DESIGN_VARS}
    return sorted(DESIGN_VARS, key=lambda q: -ch[q] if ch[q] == ch[q] else float("inf"))


def _first_at_10(r, k) -> str:
    return _order_at_10(r, k)[0]


def _t5(r, which):
    return r["table5"][which]


def _opt_diff(key):
    return lambda r: _t5(r, "after")[key] - _t5(r, "before")[key]


def _added_optimisation() -> list:
    t5 = pd.TABLE5
    imp = t5["improvement_pct"]
    return [
        Statement("optimisation lowers all three indices at once (smallest improvement, %)", "L181, L194",
                  lambda r: min(r["table5"]["improvement_pct"][k] for k in PRIMARY_KEYS), +1, min(imp.values())),
        Statement("optimisation shifts the mean less than it lowers η_σ (η_σ improvement − |Δmean|, %)", "L182, L189",
                  lambda r: r["table5"]["improvement_pct"]["eta_sigma"]
                  - abs(pct(_t5(r, "after")["mean"], _t5(r, "before")["mean"])), +1, None),
        Statement("optimisation lowers the max force", "L182",
                  lambda r: pct(_t5(r, "after")["max"], _t5(r, "before")["max"]), -1, None),
        Statement("optimisation raises the lower-loaded strip's minimum [N]", "L184", _opt_diff("lower_strip_min"), +1, None),
        Statement("optimisation lowers the higher-loaded strip's peak [N]", "L184", _opt_diff("upper_strip_max"), -1, None),
        Statement("optimisation lowers the poor-contact risk (mean over thresholds, %-points)", "L185",
                  _opt_diff("poor_contact_mean"), -1, None),
        Statement("optimisation shrinks the φ4–(F1 − F2) phase envelope (range × range, %)", "L186",
                  lambda r: pct(_t5(r, "after")["envelope"], _t5(r, "before")["envelope"]), -1, None),
        Statement("peak |cross-correlation| of φ4 and F1 − F2 at a non-zero lag [s]", "L187",
                  lambda r: abs(_t5(r, "before")["xcorr_lag"]), +1, t5["xcorr_lag_before"]),
        Statement("optimisation lowers |Pearson(φ4, F1 − F2)|", "L187",
                  lambda r: abs(_t5(r, "after")["pearson_pitch_diff"]) - abs(_t5(r, "before")["pearson_pitch_diff"]),
                  -1, abs(t5["pearson_after"]) - abs(t5["pearson_before"])),
        Statement("optimisation lowers the peak |cross-correlation|", "L187",
                  lambda r: abs(_t5(r, "after")["xcorr_max"]) - abs(_t5(r, "before")["xcorr_max"]), -1,
                  t5["xcorr_after"] - t5["xcorr_before"]),
        Statement("φ4 and F1 − F2 anti-correlated after optimisation (Pearson < 0)", "L187",
                  lambda r: _t5(r, "after")["pearson_pitch_diff"], -1, t5["pearson_after"]),
        Statement("optimised design lowers J under W1, W2 and W3 (smallest reduction, %)", "L198",
                  lambda r: min(v["reduction_pct"] for v in r["table7"].values()), +1,
                  min(v["reduction_pct"] for v in pd.TABLE7.values())),
    ]


def added_statements() -> list:
    """Issue 18's statements, after the original 28 (docs/claims.md, "Claims")."""
    return _added_scenario() + _validation() + _added_sensitivity() + _added_optimisation()


def statements() -> list:
    """Every statement: the report's original 28 first, then issue 18's."""
    return _scenario() + _optimisation() + _sensitivity() + _design() + added_statements()
