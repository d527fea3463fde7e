"""Spare-length convergence on the full protocol (docs/scheme.md "Spare length").

The 120 km/h baseline of each preset with 2, 4, 8, 16 and 32 spans of line beyond the last
contact; changes of η_σ and the max against 32 spans.

    python benchmarks/spare_length.py [--presets line-test span-8.5]
"""
from __future__ import annotations

import argparse

from pantotaichi.params import load
from pantotaichi.studies.response import run_spare_length
from pantotaichi.studies.runner import StudyConfig


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--presets", nargs="+", default=["line-test", "span-8.5"])
    args = ap.parse_args()
    print("| line | " + " | ".join(f"{n} spans" for n in (2, 4, 8, 16)) + " |")
    for name in args.presets:
        out = run_spare_length(StudyConfig(params=load(name).params, scenario="baseline"), spans=(2, 4, 8, 16, 32))
        cells = [f"{r['change_vs_longest_pct']['eta_sigma']:+.2f} / {r['change_vs_longest_pct']['max']:+.2f} %"
                 for r in out["rows"][:-1]]
        print(f"| {name}: η_σ / max | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
