"""Report helpers: relative differences beside the paper and the computed directions."""
import pytest

from pantotaichi.studies import paper_data as pd
from pantotaichi.studies.report import directions_md, rel_diff, table2_md


def test_rel_diff_against_paper_and_zero():
    assert rel_diff(110.0, 100.0) == "+10.0 %"
    assert rel_diff(90.0, -100.0) == "+190.0 %"
    assert rel_diff(24.8, 0.0) == "Δ +24.8"          # Table 2 adverse minimum is 0 N
    assert rel_diff(float("nan"), 1.0) == "–"


def test_table2_puts_paper_values_beside_ours():
    ours = {c: {k: 1.0 for k in ("max", "min", "mean", "std")} for c in ("baseline", "adverse")}
    text = "\n".join(table2_md(ours))
    for case in ("baseline", "adverse"):
        for v in pd.TABLE2[case].values():
            assert f"{v:.2f}" in text


def _summary(sign):
    idx = ("eta_phi", "eta_sigma", "eta_U")
    t8 = {c: {k: {"change_pct": -5.0 * sign} for k in idx} for c in pd.TABLE8}
    trend = {p: {k: 0.5 * sign for k in idx} for p in ("l0", "lk", "kb", "cb")}
    return {"table2": {"baseline": {"std": 40.0, "max": 190.0}, "adverse": {"std": 40.0 + sign, "max": 190.0 + sign}},
            "table5": {"improvement_pct": {k: 5.0 * sign for k in idx}, "pearson_pitch_diff_before": -0.5 * sign},
            "table8": t8, "sensitivity_ranking": {k: ["lk", "kb", "l0", "cb"] for k in idx},
            "sensitivity": {"trend": trend}, "table4": {"r": {"l0": 0.0, "lk": -0.3, "kb": -0.3, "cb": 0.05}}}


def test_directions_flag_sign_changes():
    good = "\n".join(directions_md(_summary(+1)))
    bad = "\n".join(directions_md(_summary(-1)))
    assert good.count("**contradicted**") < bad.count("**contradicted**")
    assert "| optimisation lowers η_φ [deg] | L181 | holds |" in good
    assert "| optimisation lowers η_φ [deg] | L181 | **contradicted** |" in bad
    assert "| r_lk has the paper's sign (-0.300) | L180 | holds |" in good


def test_directions_of_the_committed_report():
    """The 28 direction statements of the paper, counted on the committed report
    (docs/report/summary.json, line-test preset, one realisation): 22 hold; the six that fail
    are the ones docs/studies.md names."""
    import json
    from pathlib import Path
    from pantotaichi.studies.directions import directions_of_summary
    summary = json.loads((Path(__file__).resolve().parents[1] / "docs/report/summary.json").read_text())
    d = directions_of_summary(summary)
    first = d["statements"][:28]
    assert d["seeds"] == 1 and sum(s["holds"] for s in first) == 22
    assert all(s["verdict"] == ("holds" if s["holds"] else "contradicted") for s in first)
    failing = {s["text"] for s in first if not s["holds"]}
    assert failing == {"adverse raises the max force", "kb ranks first for η_σ [N]", "kb ranks first for η_U [%]",
                       "trend of η_σ [N] in cb has sign -1", "trend of η_U [%] in cb has sign -1",
                       "r_cb has the paper's sign (+0.050)"}
    # a summary written before issue 18 lacks the new statements' runs: they read unresolved
    missing = [s for s in d["statements"][28:] if s["seeds"] == 0]
    assert missing and all(s["verdict"] == "unresolved" for s in missing)
    adverse_std = d["statements"][0]
    assert adverse_std["text"] == "adverse raises the force std" and adverse_std["paper"] == pytest.approx(25.66, abs=0.01)
