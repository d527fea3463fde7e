"""Seed-ensemble statistics: medians, 2.5–97.5 % bands and verdicts (issue 18 items 1–2).

A *realisation* is one draw of every random input of the preset: the friction field
(``friction_seed``) and, from the height seed, the local support-height component, the
support installation irregularity and the wire irregularity (``model/scenario.py``). A
paired statement is evaluated once per realisation, both arms of the comparison on the
same seeds, giving S numbers; this module turns those numbers into

- the median and the 2.5–97.5 % band (``numpy.percentile``, linear interpolation between
  order statistics; NaN values — a diverged arm, a quantity the realisation lacks — are
  left out and ``seeds`` counts the finite ones);
- a verdict against the paper's sign s (:func:`verdict`): ``holds`` when the band lies
  strictly on the paper's side of zero, ``contradicted`` when it lies strictly on the other
  side, ``unresolved`` otherwise. For s = 0 (the paper reports *no* change, e.g. r_l0 = 0)
  the statement holds when the band is exactly [0, 0] and is contradicted when the band
  excludes zero;
- the percentile of a paper value within our distribution (:func:`percentile_of`), for
  the tables.

With one realisation the band is [v, v] and the verdict is the sign test of v.
"""
from __future__ import annotations

import math

import numpy as np

BAND = (2.5, 97.5)          # [%] percentiles of the band
VERDICTS = ("holds", "contradicted", "unresolved")


def finite(values) -> np.ndarray:
    """The finite entries of ``values`` as floats (None and NaN dropped)."""
    v = np.array([np.nan if x is None else float(x) for x in values], float)
    return v[np.isfinite(v)]


def band(values) -> tuple:
    """(2.5 %, 97.5 %) percentiles of the finite values; (NaN, NaN) when there are none."""
    v = finite(values)
    if len(v) == 0:
        return (math.nan, math.nan)
    lo, hi = np.percentile(v, BAND)
    return (float(lo), float(hi))


def median(values) -> float:
    v = finite(values)
    return float(np.median(v)) if len(v) else math.nan


def verdict(lo: float, hi: float, sign: int) -> str:
    """holds / contradicted / unresolved of a band [lo, hi] against the paper's sign (module doc)."""
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return "unresolved"
    if sign == 0:
        if lo == 0.0 and hi == 0.0:
            return "holds"
        return "contradicted" if lo > 0.0 or hi < 0.0 else "unresolved"
    lo_s, hi_s = sorted((sign * lo, sign * hi))
    if lo_s > 0.0:
        return "holds"
    if hi_s < 0.0:
        return "contradicted"
    return "unresolved"


def judge(values, sign: int, threshold: float = 0.0) -> dict:
    """``median``, ``band``, ``verdict``, ``seeds`` (finite values) and ``values`` of one
    statement; the verdict compares the band with ``threshold`` (0 for a paired change)."""
    lo, hi = band(values)
    vals = [None if x is None or not math.isfinite(float(x)) else float(x) for x in values]
    return {"median": median(values), "band": [lo, hi], "verdict": verdict(lo - threshold, hi - threshold, sign),
            "seeds": int(len(finite(values))), "values": vals}


def percentile_of(value, values) -> float:
    """Percentile [%] of ``value`` within the finite ``values``: the share below it plus half
    the share equal to it (mid-rank), so a value at the median reads 50 %; NaN when empty."""
    v = finite(values)
    if len(v) == 0 or value is None or not math.isfinite(float(value)):
        return math.nan
    x = float(value)
    return float(100.0 * (np.sum(v < x) + 0.5 * np.sum(v == x)) / len(v))


def cell(values, paper=None) -> dict:
    """One table cell over the realisations: median, band, n, and the paper value's percentile."""
    lo, hi = band(values)
    out = {"median": median(values), "band": [lo, hi], "n": int(len(finite(values)))}
    if paper is not None:
        out["paper"] = float(paper)
        out["percentile"] = percentile_of(paper, values)
    return out


def first_fractions(rankings, names) -> dict:
    """Share of realisations in which each of ``names`` ranks first (``rankings``: one ordered
    list per realisation; empty or missing ones are left out of the denominator)."""
    firsts = [r[0] for r in rankings if r]
    n = len(firsts)
    return {p: (firsts.count(p) / n if n else math.nan) for p in names}


def totals(verdicts) -> dict:
    """``held``, ``contradicted``, ``unresolved`` counts and ``total``."""
    verdicts = list(verdicts)
    return {"held": verdicts.count("holds"), "contradicted": verdicts.count("contradicted"),
            "unresolved": verdicts.count("unresolved"), "total": len(verdicts)}
