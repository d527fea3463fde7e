"""Print the table "The two presets side by side" (docs/studies.md) from two ``reproduce --json``
outputs: the paper's conclusions (Tables 2, 4–8, rankings, trends, directions) for each
preset beside the paper's own numbers, then the directions that differ between the two.

    pantotaichi reproduce --params line-test --out reproduction --json > lt.json
    pantotaichi reproduce --params paper --out docs/report-paper --json > paper.json
    python examples/presets_side_by_side.py lt.json paper.json

Only what the two files hold is printed (no number is typed in here except the paper's
own, which come from the directions each file carries and from SPEC §7 via the report).
"""
from __future__ import annotations

import json
import sys


def _f(x, nd=1):
    return f"{x:.{nd}f}"


def _force(t):
    return " / ".join(_f(t[k]) for k in ("max", "min", "mean", "std"))


def _trip(d, keys=("eta_phi", "eta_sigma", "eta_U"), nd=1):
    return " / ".join(_f(d[k], nd) for k in keys)


def _trend(r, design):
    out = []
    for s in r["directions"]["statements"]:
        if s["text"].startswith("trend of") and f" in {design} " in s["text"]:
            out.append(f"{s['ours']:+.2f}")
    return ", ".join(out)


def rows(r):
    t5, t8, t6 = r["table5"], r["table8"], r["table6"]
    ratios = r.get("budget", {}).get("ratios", {})
    yield "Table 2 baseline max/min/mean/std [N]", _force(r["table2"]["baseline"])
    yield "Table 2 adverse max/min/mean/std [N]", _force(r["table2"]["adverse"])
    yield "adverse η_φ, η_U", f"{t5['before']['eta_phi']:.2f}°, {t5['before']['eta_U']:.1f} %"
    o = t8["ordinary_120"]
    yield "ordinary 120 km/h η_φ, η_U", f"{o['eta_phi']['before']:.2f}°, {o['eta_U']['before']:.1f} %"
    yield "sensitivity ranking η_φ / η_σ / η_U", " / ".join(r["sensitivity_ranking"][k][0]
                                                           for k in ("eta_phi", "eta_sigma", "eta_U"))
    yield "trends cb (η_σ, η_U)", _trend(r, "cb")
    yield "trends kb (η_φ, η_σ, η_U)", _trend(r, "kb")
    yield "Table 4 r (l0, lk, kb, cb)", ", ".join(f"{r['table4']['r'][k]:+.3g}" for k in ("l0", "lk", "kb", "cb"))
    yield "Table 5 improvement η_φ / η_σ / η_U [%]", _trip(t5["improvement_pct"])
    yield ("Pearson(φ4, F1 − F2) before / after",
           f"{t5['pearson_pitch_diff_before']:+.2f} / {t5['pearson_pitch_diff_after']:+.2f}")
    yield "Table 6 improvement ranges [%]", " / ".join(
        f"{t6[k]['improvement_range'][0]:.1f}…{t6[k]['improvement_range'][1]:.1f}" for k in ("eta_phi", "eta_sigma", "eta_U"))
    yield "Table 7 J reduction W1 / W2 / W3 [%]", " / ".join(_f(r["table7"][w]["reduction_pct"]) for w in ("W1", "W2", "W3"))
    for case in ("ordinary_120", "adverse_100"):
        yield f"Table 8 {case} change η_φ / η_σ / η_U [%]", " / ".join(
            f"{t8[case][k]['change_pct']:+.1f}" for k in ("eta_phi", "eta_sigma", "eta_U"))
    if ratios:
        yield "η_σ 120/80 km/h; adverse/baseline at 120", (f"{ratios['speed_ratio_120_80']:.2f}; "
                                                          f"{ratios['adverse_ratio_120']:.3f}")
    d = r["directions"]
    yield "**directions that hold**", f"**{d['held']} of {d['total']}**"


def main(paths):
    runs = [json.load(open(p)) for p in paths]
    labels = [r["params"]["label"] for r in runs]
    print("| | " + " | ".join(labels) + " |")
    print("|---" * (len(runs) + 1) + "|")
    for cells in zip(*(list(rows(r)) for r in runs)):
        print(f"| {cells[0][0]} | " + " | ".join(c[1] for c in cells) + " |")
    if len(runs) == 2:
        a, b = ({s["text"]: s["holds"] for s in r["directions"]["statements"]} for r in runs)
        for want, name in ((True, f"hold with {labels[0]}, fail with {labels[1]}"),
                           (False, f"fail with {labels[0]}, hold with {labels[1]}")):
            diff = [t for t in a if a[t] == want and b.get(t) == (not want)]
            print(f"\n{name} ({len(diff)}): " + "; ".join(diff))
        both = [t for t in a if not a[t] and b.get(t) is False]
        print(f"\nfail with both ({len(both)}): " + "; ".join(both))


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit("usage: python examples/presets_side_by_side.py REPRODUCE.json [REPRODUCE.json]")
    main(sys.argv[1:])
