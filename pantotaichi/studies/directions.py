"""The paper's 28 direction statements, checked against a reproduction summary.

Each statement is a sign the paper reports (the adverse case raises the force std, the
optimised design lowers the pitch, kb ranks first for η_σ, more cb lowers η_σ, ...). A
statement *holds* when our number has the paper's sign; ``ours`` and ``paper`` give the two
numbers (a change in %, a trend in %/%, a ranking, a change ratio) so a reader sees by how
much. Used by the report (``report.directions_md``) and ``reproduce --json``.
"""
from __future__ import annotations

from . import paper_data as pd
from ..indices import PRIMARY_KEYS

NAMES = {"eta_phi": "η_φ [deg]", "eta_sigma": "η_σ [N]", "eta_U": "η_U [%]"}


def _pct(new, old) -> float:
    return 100.0 * (new - old) / abs(old)


def _statement(text: str, holds: bool, ours, paper) -> dict:
    return {"text": text, "holds": bool(holds), "ours": ours, "paper": paper}


def _scenario(summary) -> list:
    t2, p2 = summary["table2"], pd.TABLE2
    out = []
    for k, what in (("std", "force std"), ("max", "max force")):
        ours = _pct(t2["adverse"][k], t2["baseline"][k])
        out.append(_statement(f"adverse raises the {what}", ours > 0, ours, _pct(p2["adverse"][k], p2["baseline"][k])))
    return out


def _optimisation(summary) -> list:
    out = []
    for k in PRIMARY_KEYS:
        imp = summary["table5"]["improvement_pct"][k]
        out.append(_statement(f"optimisation lowers {NAMES[k]}", imp > 0, imp, pd.TABLE5["improvement_pct"][k]))
        for c in summary["table8"]:
            ch = summary["table8"][c][k]["change_pct"]
            out.append(_statement(f"{c}: optimised design lowers {NAMES[k]}", ch < 0, ch, pd.TABLE8[c][k][2]))
    return out


def _sensitivity(summary) -> list:
    out = []
    for k, p in pd.SENSITIVITY_RANKING.items():
        first = summary["sensitivity_ranking"][k][0]
        out.append(_statement(f"{p} ranks first for {NAMES[k]}", first == p, first, p))
    for (p, k), sign in pd.SENSITIVITY_SIGNS.items():
        trend = summary["sensitivity"]["trend"][p][k]
        out.append(_statement(f"trend of {NAMES[k]} in {p} has sign {sign:+d}", trend * sign > 0, trend, sign))
    return out


def _design(summary) -> list:
    out = []
    pear = summary["table5"].get("pearson_pitch_diff_before")
    if pear is not None:
        out.append(_statement("φ4 and F1 − F2 anti-correlated before optimisation (Pearson < 0)", pear < 0, pear,
                              pd.TABLE5["pearson_before"]))
    for k, paper_r in pd.TABLE4["r"].items():
        ours = summary["table4"]["r"][k]
        same = (ours == 0 and paper_r == 0) or ours * paper_r > 0
        out.append(_statement(f"r_{k} has the paper's sign ({paper_r:+.3f})", same, ours, paper_r))
    return out


def directions(summary: dict) -> dict:
    """``{"held": n, "total": 28, "statements": [{"text", "holds", "ours", "paper"}, ...]}``."""
    statements = _scenario(summary) + _optimisation(summary) + _sensitivity(summary) + _design(summary)
    return {"held": sum(s["holds"] for s in statements), "total": len(statements), "statements": statements}
