"""Full-length agreement: Taichi engine vs the reference path, 5 s at 120 km/h (issue 3 item 6).

Runs the baseline and adverse cases on both paths (static-equilibrium start, window
3.2–5 s, 1000 Hz) and writes a Markdown table of every index with relative differences.
``--dt auto`` lets the engine choose its step by accuracy (``engines.autodt``, tolerance
``--tolerance``) and reports the estimate beside the measured difference from the reference.
``--reference-cache FILE`` keeps the reference indices (minutes per case) in a JSON file
and reuses them when the model is unchanged (same parameter hash, mesh and protocol).

    python benchmarks/agreement.py --out docs/agreement.md [--dt 1e-4|auto] [--start static]
"""
from __future__ import annotations

import argparse
import json
import os
import time

from pantotaichi import EngineConfig, InstanceSpec, ReferenceConfig, Timeline, build_model, simulate
from pantotaichi.engines.autodt import choose_time_step
from pantotaichi.params import KMH, params_hash
from pantotaichi.sysinfo import system_info

from pantotaichi.indices import INDEX_KEYS as KEYS


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="docs/agreement.md")
    ap.add_argument("--dt", default="1e-4", help="time step [s] or 'auto'")
    ap.add_argument("--tolerance", type=float, default=1e-3)
    ap.add_argument("--reference-cache", default=None, help="JSON file of reference indices (read/written)")
    ap.add_argument("--start", default="static", choices=["static", "raise"])
    ap.add_argument("--elements-per-span", type=int, default=4)
    args = ap.parse_args()
    specs = [InstanceSpec(speed=120 * KMH, scenario=s) for s in ("baseline", "adverse")]
    model = build_model(specs, elements_per_span=args.elements_per_span, timeline=Timeline(start=args.start))
    ref, t_ref, ref_walls = reference_indices(model, args)
    choice = None
    if args.dt == "auto":
        choice = choose_time_step(model, "taichi", tolerance=args.tolerance)
        args.dt = choice.dt
    args.dt = float(args.dt)
    eng = simulate(model, "taichi", EngineConfig(dt=args.dt))
    lines = ["# Full-length agreement: Taichi engine vs reference path", "",
             f"Command: `python benchmarks/agreement.py --dt {'auto' if choice else f'{args.dt:g}'} --start {args.start} "
             f"--elements-per-span {args.elements_per_span}`", "",
             f"120 km/h, 5 s, window 3.2–5 s, {args.start} start, {args.elements_per_span} elements per span. "
             f"Reference: BDF rtol 1e-7, atol 1e-9, max step 0.2 ms ({t_ref:.0f} s wall for both cases). "
             f"Taichi: dt = {args.dt:g} s, f64, backend {eng[0].meta['backend']} "
             f"({sum(r.meta['wall_s'] for r in eng[:1]):.2f} s kernel time for the ensemble of 2, "
             f"compile {eng[0].meta['compile_s']:.1f} s). Machine: {system_info()['machine']}, "
             f"{system_info()['cpu_count']} cores.", "",
             "| case | index | reference | taichi | rel. diff |", "|---|---|---|---|---|"]
    worst = 0.0
    for spec, r, e in zip(specs, ref, eng):
        for k in KEYS:
            a, b = r[k], e.indices[k]
            rel = abs(b - a) / abs(a) if a != 0 else abs(b - a)
            if k != "min" or a > 1.0:
                worst = max(worst, rel)
            lines.append(f"| {spec.scenario} | {k} | {a:.4f} | {b:.4f} | {100 * rel:.3f} % |")
    lines += ["", f"Largest relative difference (min excluded when the reference min ≤ 1 N): {100 * worst:.3f} %.",
              f"Reference wall time per 5 s case: {ref_walls[0]:.0f} s and {ref_walls[1]:.0f} s."]
    if choice is not None:
        lines += [f"`--dt auto` (tolerance {100 * args.tolerance:g} %) chose dt = {choice.dt:g} s: estimated "
                  f"largest index error {100 * choice.estimated_error:.3f} % ({choice.worst_index}; pilot at "
                  f"{choice.pilot_dt:g} s: {100 * choice.pilot_error:.3f} %), measured against the reference "
                  f"{100 * worst:.3f} %."]
    with open(args.out, "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


def reference_indices(model, args):
    """Reference indices per case (from the cache when it matches), wall time, per-case walls."""
    key = {"params_hash": params_hash(model.params), "elements_per_span": args.elements_per_span,
           "start": args.start, "specs": [s.as_dict() for s in model.specs]}
    path = args.reference_cache
    if path and os.path.exists(path):
        with open(path) as f:
            cached = json.load(f)
        if cached.get("key") == json.loads(json.dumps(key)):
            return cached["indices"], cached["wall_s"], cached["case_wall_s"]
    t = time.perf_counter()
    ref = simulate(model, "reference", ReferenceConfig())
    wall = time.perf_counter() - t
    out = ([{k: float(r.indices[k]) for k in KEYS} for r in ref], wall, [r.meta["wall_s"] for r in ref])
    if path:
        with open(path, "w") as f:
            json.dump({"key": key, "indices": out[0], "wall_s": out[1], "case_wall_s": out[2]}, f, indent=1)
    return out


if __name__ == "__main__":
    main()
