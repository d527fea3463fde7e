"""Condense ``pantotaichi reproduce --json`` runs into the small JSON files docs/fidelity.md cites.

    python examples/fidelity_summary.py DIR --out docs/fidelity

``DIR`` holds ``{line-test,paper,deterministic}-{lead,trail}.json`` (``reproduce --json`` of each
parameter set with the knee leading, the default, and trailing: ``docs/fidelity/knee-trailing.toml``,
``docs/fidelity/paper-knee-trailing.toml``, ``docs/fidelity/deterministic-knee-trailing.toml``;
``examples/regenerate_reports.sh`` makes them). For
each file present, ``--out/<name>.json`` keeps: the parameter hash, the seeds, the verdict
totals, every statement's verdict, median, band, paper value, source line and (rankings) the
share of realisations each factor ranks first, and the bands of Tables 1–2. ``orientation.json``
puts the two orientations of each preset side by side: the totals and the statements whose
verdict differs, with both verdicts, medians and bands.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

RUNS = ("line-test-lead", "line-test-trail", "paper-lead", "paper-trail", "deterministic-lead", "deterministic-trail")
"""The runs: each preset with the knee leading (the default) and trailing; ``deterministic`` is the
line of the deterministic-baseline calibration (``docs/calibration/deterministic/calibrated.toml``)."""
KEYS = ("text", "source", "paper", "median", "band", "verdict", "seeds")


def condense(doc: dict) -> dict:
    """The verdicts and Tables 1–2 bands of one ``reproduce --json`` document."""
    d = doc["directions"]
    statements = []
    for s in d["statements"]:
        row = {k: s[k] for k in KEYS}
        if "first_fraction" in s:
            row["first_fraction"] = s["first_fraction"]
        statements.append(row)
    bands = doc["bands"]
    return {"params": {"label": doc["params"]["label"], "hash": doc["params"]["hash"],
                       "knee_direction": doc["params"]["values"]["pantograph"]["knee_direction"]},
            "seeds": doc["seeds"]["n"], "wall_s": doc.get("wall_s"),
            "totals": {k: d[k] for k in ("held", "contradicted", "unresolved", "total")},
            "statements": statements,
            "table1": bands["table1"], "table2": bands["table2"]}


def side_by_side(lead: dict, trail: dict) -> dict:
    """Both orientations' totals, and the statements whose verdict differs (both verdicts, medians, bands)."""
    rows = []
    for a, b in zip(lead["statements"], trail["statements"]):
        assert a["text"] == b["text"], (a["text"], b["text"])
        rows.append({"text": a["text"], "source": a["source"], "paper": a["paper"],
                     "lead": {"verdict": a["verdict"], "median": a["median"], "band": a["band"]},
                     "trail": {"verdict": b["verdict"], "median": b["median"], "band": b["band"]}})
    return {"totals": {"lead": lead["totals"], "trail": trail["totals"]},
            "changed": [r for r in rows if r["lead"]["verdict"] != r["trail"]["verdict"]]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", help="folder with {line-test,paper,deterministic}-{lead,trail}.json")
    ap.add_argument("--out", default="docs/fidelity")
    args = ap.parse_args()
    src, out = Path(args.runs), Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    done = {}
    for name in RUNS:
        path = src / f"{name}.json"
        if path.exists():
            done[name] = condense(json.loads(path.read_text()))
            (out / f"{name}.json").write_text(json.dumps(done[name], indent=1) + "\n")
            t = done[name]["totals"]
            print(f"{name}: {t['held']} hold, {t['contradicted']} contradicted, {t['unresolved']} unresolved "
                  f"of {t['total']} (S = {done[name]['seeds']})")
    both = {}
    for preset in ("line-test", "paper", "deterministic"):
        if f"{preset}-lead" in done and f"{preset}-trail" in done:
            both[preset] = side_by_side(done[f"{preset}-lead"], done[f"{preset}-trail"])
            for r in both[preset]["changed"]:
                print(f"  {preset}: {r['text']}: {r['lead']['verdict']} → {r['trail']['verdict']}")
    if both:
        (out / "orientation.json").write_text(json.dumps(both, indent=1) + "\n")


if __name__ == "__main__":
    main()
