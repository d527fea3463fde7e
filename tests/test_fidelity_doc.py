"""docs/fidelity.md, the README headline and the committed reports agree with the runs they cite
(issue 18: "docs/fidelity.md exists and matches the JSON"; "the committed report uses S = 32").

The page's verdict table is parsed and compared with docs/fidelity/*.json (condensed from the
`reproduce --json` runs by examples/fidelity_summary.py); docs/report/summary.json and
docs/report-paper/summary.json must carry the same totals as the line-test and paper runs
(they are those runs' reports)."""
import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "fidelity.md"
RUN_OF_ROW = {  # the table's (parameter set, knee) → the run file of docs/fidelity/
    ("line-test", "leads"): "line-test-lead", ("line-test", "trails"): "line-test-trail",
    ("paper", "leads"): "paper-lead", ("paper", "trails"): "paper-trail",
    ("deterministic", "leads"): "deterministic-lead", ("deterministic", "trails"): "deterministic-trail",
}
SEEDS = 32


def _run(name: str) -> dict:
    return json.loads((ROOT / "docs" / "fidelity" / f"{name}.json").read_text())


def _table_rows() -> dict:
    """(set, knee) → (held, contradicted, unresolved, of) from the page's verdict table."""
    rows = {}
    for line in DOC.read_text().splitlines():
        m = re.match(r"\|\s*(line-test|paper|deterministic)[^|]*\|\s*(leads|trails)[^|]*\|"
                     r"\s*(\d+)\s*\|\s*(\d+)\s*\|\s*(\d+)\s*\|\s*(\d+)\s*\|", line)
        if m:
            rows[(m[1], m[2])] = tuple(int(m[i]) for i in range(3, 7))
    return rows


def test_verdict_table_matches_the_runs():
    rows = _table_rows()
    assert set(rows) == set(RUN_OF_ROW)
    for key, name in RUN_OF_ROW.items():
        t = _run(name)["totals"]
        assert rows[key] == (t["held"], t["contradicted"], t["unresolved"], t["total"]), key


@pytest.mark.parametrize("name", sorted(RUN_OF_ROW.values()))
def test_runs_use_32_seeds_and_their_orientation(name):
    run = _run(name)
    assert run["seeds"] == SEEDS
    # the coordinate search (Table 4: the four r signs) and Table 3 run on the reference
    # realisation only (docs/claims.md), every other statement on all S
    single = {s["text"] for s in run["statements"] if s["seeds"] == 1}
    assert len(single) == 5 and all(t.startswith(("r_", "refinement")) for t in single)
    assert all(s["seeds"] == SEEDS for s in run["statements"] if s["text"] not in single)
    assert run["params"]["knee_direction"] == (1.0 if name.endswith("lead") else -1.0)
    t = run["totals"]
    assert t["held"] + t["contradicted"] + t["unresolved"] == t["total"] == len(run["statements"])
    assert t["held"] == sum(s["verdict"] == "holds" for s in run["statements"])


@pytest.mark.parametrize("report,name", [("report", "line-test-lead"), ("report-paper", "paper-lead")])
def test_committed_reports_are_those_runs(report, name):
    from pantotaichi.studies.directions import directions_of_summary
    summary = json.loads((ROOT / "docs" / report / "summary.json").read_text())
    run = _run(name)
    assert summary["params"]["hash"] == run["params"]["hash"]
    d = directions_of_summary(summary)
    assert d["seeds"] == SEEDS
    assert {k: d[k] for k in ("held", "contradicted", "unresolved", "total")} == run["totals"]
    assert [s["verdict"] for s in d["statements"]] == [s["verdict"] for s in run["statements"]]


def test_readme_and_page_cite_the_counts():
    lead, paper = _run("line-test-lead")["totals"], _run("paper-lead")["totals"]
    readme = " ".join((ROOT / "README.md").read_text().split())
    assert f"Judged on {SEEDS} seed realisations" in readme
    assert (f"{lead['held']} hold, {lead['contradicted']} are contradicted and "
            f"{lead['unresolved']} unresolved") in readme
    assert f"{paper['held']} / {paper['contradicted']} / {paper['unresolved']} with the `paper` preset" in readme
    page = " ".join(DOC.read_text().split())
    assert f"--seeds {SEEDS}" in page and f"S = {SEEDS}" in page
