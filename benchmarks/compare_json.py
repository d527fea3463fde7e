"""Compare two JSON outputs (e.g. ``validate --json`` or ``reproduce --json`` of two commits).

Prints the largest relative difference over every number both documents hold at the same
place, ignoring timing and path keys; exits 1 when it exceeds ``--rtol`` (default 1e-9),
or when the documents differ in structure or in a non-numeric value.

    python benchmarks/compare_json.py old.json new.json [--rtol 1e-9]
"""
from __future__ import annotations

import argparse
import json
import math
import sys

IGNORED = {"wall_s", "step_wall_s", "report", "compile_s", "kernel_s"}


def walk(a, b, path, out):
    """Append (path, relative difference) for numbers, (path, None) for mismatches."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k in IGNORED:
                continue
            if k not in a or k not in b:
                out.append((f"{path}/{k}", None))
            else:
                walk(a[k], b[k], f"{path}/{k}", out)
    elif isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b)):
            walk(x, y, f"{path}[{i}]", out)
    elif isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        scale = max(abs(a), abs(b))
        out.append((path, 0.0 if scale == 0 or a == b else abs(a - b) / scale))
    elif a != b:
        out.append((path, None))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("--rtol", type=float, default=1e-9)
    ap.add_argument("--ignore", action="append", default=[], help="another key to leave out (repeatable)")
    args = ap.parse_args(argv)
    IGNORED.update(args.ignore)
    with open(args.old) as f1, open(args.new) as f2:
        diffs = []
        walk(json.load(f1), json.load(f2), "", diffs)
    bad = [p for p, d in diffs if d is None]
    nums = [(d, p) for p, d in diffs if d is not None and math.isfinite(d)]
    worst = max(nums) if nums else (0.0, "")
    print(f"{len(nums)} numbers compared; largest relative difference {worst[0]:.3g} at {worst[1] or '-'}")
    for p in bad[:20]:
        print(f"differs in structure or value: {p}")
    return 1 if bad or worst[0] > args.rtol else 0


if __name__ == "__main__":
    sys.exit(main())
