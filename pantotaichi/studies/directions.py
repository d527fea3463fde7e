"""The paper's direction statements judged on a seed ensemble (issue 18; docs/fidelity.md).

Every statement of :mod:`.claims` is evaluated once per realisation (``studies.realisations``);
over the S realisations it gets the median, the 2.5–97.5 % band and a verdict
(``studies.bands``: holds / contradicted / unresolved). ``holds`` and ``ours`` keep their
meaning from before issue 18 — the sign test and the number of the reference realisation
(seeds 2026) — so a one-realisation run reads as before. Rankings also get
``first_fraction``, the share of realisations in which each factor ranks first.
"""
from __future__ import annotations

import math

from . import bands
from .claims import NAMES, Statement, statements
from .runner import DESIGN_VARS

__all__ = ["NAMES", "directions", "directions_of_summary", "evaluate", "record_from_summary"]


def safe(fn, rec) -> float:
    """``fn(rec)`` as a float, NaN where the record lacks what it needs (or it is not a number)."""
    try:
        v = fn(rec)
    except (KeyError, TypeError, IndexError, AttributeError, ValueError, ZeroDivisionError):
        return math.nan
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def _holds(v: float, st: Statement) -> bool:
    """The one-realisation sign test (the report's ``holds`` since issue 4)."""
    if not math.isfinite(v):
        return False
    return v == st.threshold if st.sign == 0 else (v - st.threshold) * st.sign > 0


def evaluate(st: Statement, records: list) -> dict:
    """One statement over the realisations (``records[0]`` the reference)."""
    values = [safe(st.value, r) for r in records]
    lo, hi = bands.band(values)
    ref = values[0]
    shown = ref
    if st.shown is not None:
        try:
            shown = st.shown(records[0])
        except (KeyError, TypeError, IndexError, AttributeError):
            shown = None
    out = {"text": st.text, "holds": _holds(ref, st), "ours": shown, "paper": st.paper, "source": st.source,
           "sign": st.sign, "threshold": st.threshold, **bands.judge(values, st.sign, st.threshold)}
    if st.ranking is not None:
        orders = []
        for r in records:
            try:
                orders.append(list(st.ranking(r)))
            except (KeyError, TypeError, AttributeError):
                orders.append([])
        out["first_fraction"] = bands.first_fractions(orders, DESIGN_VARS)
    return out


def directions(records: list) -> dict:
    """Every statement over the realisations: ``statements`` and the totals per verdict
    (``held``, ``contradicted``, ``unresolved``, ``total``), ``seeds`` = S."""
    out = [evaluate(st, records) for st in statements()]
    return {**bands.totals(s["verdict"] for s in out), "seeds": len(records), "statements": out}


def record_from_summary(summary: dict) -> dict:
    """The reference realisation's record rebuilt from a summary written before issue 18
    (no ``realisations`` key); what such a summary lacks reads NaN."""
    t5 = summary["table5"]

    def side(which):
        d = {**t5.get(which, {}), **t5.get(f"force_{which}", {})}
        d.update({k: t5.get(f"{k}_{which}") for k in ("pearson_pitch_diff", "xcorr_max", "xcorr_lag")})
        return d
    return {"response": summary["table2"], "sensitivity": summary["sensitivity"],
            "table5": {"before": side("before"), "after": side("after"), "improvement_pct": t5["improvement_pct"]},
            "table7": summary.get("table7") or {}, "table8": summary["table8"], "table4": summary["table4"],
            "table3": summary.get("table3")}


def directions_of_summary(summary: dict) -> dict:
    """The directions of a reproduction summary (its realisations, or an old single one)."""
    if summary.get("directions") and "verdict" in summary["directions"]["statements"][0]:
        return summary["directions"]
    records = summary.get("realisations") or [record_from_summary(summary)]
    return directions(records)
