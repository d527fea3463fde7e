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
    """The committed report (docs/report/summary.json, line-test preset, S = 32 realisations,
    issue 18): its verdicts by count, the named contradicted and unresolved sets among the
    paper's 28 direction statements (docs/fidelity.md), the reference realisation's sign test
    (22 of 28, the six docs/studies.md names), and the verdicts recomputed from the stored
    realisations equal the stored ones."""
    import json
    from pathlib import Path
    from pantotaichi.studies.directions import directions, directions_of_summary
    summary = json.loads((Path(__file__).resolve().parents[1] / "docs/report/summary.json").read_text())
    d = directions_of_summary(summary)
    assert d["seeds"] == 32 and len(summary["realisations"]) == 32
    assert (d["held"], d["contradicted"], d["unresolved"], d["total"]) == (35, 8, 19, 62)
    first = d["statements"][:28]
    by = {v: {s["text"] for s in first if s["verdict"] == v} for v in ("holds", "contradicted", "unresolved")}
    assert len(by["holds"]) == 19
    assert by["contradicted"] == {"kb ranks first for η_U [%]", "trend of η_U [%] in cb has sign -1",
                                  "r_cb has the paper's sign (+0.050)"}
    assert by["unresolved"] == {"adverse raises the force std", "adverse raises the max force",
                                "lk ranks first for η_φ [deg]", "kb ranks first for η_σ [N]",
                                "trend of η_φ [deg] in kb has sign +1", "trend of η_σ [N] in cb has sign -1"}
    # the reference realisation (seeds 2026) alone: the single-realisation sign test of before
    failing = {s["text"] for s in first if not s["holds"]}
    assert failing == {"adverse raises the max force", "kb ranks first for η_σ [N]", "kb ranks first for η_U [%]",
                       "trend of η_σ [N] in cb has sign -1", "trend of η_U [%] in cb has sign -1",
                       "r_cb has the paper's sign (+0.050)"}
    again = directions(summary["realisations"])
    assert [s["verdict"] for s in again["statements"]] == [s["verdict"] for s in d["statements"]]
    adverse_std = d["statements"][0]
    assert adverse_std["text"] == "adverse raises the force std" and adverse_std["paper"] == pytest.approx(25.66, abs=0.01)
