"""Full-length agreement: Taichi engine vs the reference path, 5 s at 120 km/h (issue 3 item 6).

Runs the baseline and adverse cases on both paths (static-equilibrium start, window
3.2–5 s, 1000 Hz) and writes a Markdown table of every index with relative differences.

    python benchmarks/agreement.py --out docs/agreement.md [--dt 1e-4] [--start static]
"""
from __future__ import annotations

import argparse
import time

from pantotaichi import EngineConfig, InstanceSpec, ReferenceConfig, Timeline, build_model, simulate
from pantotaichi.sysinfo import system_info

KEYS = ("eta_phi", "eta_sigma", "eta_U", "max", "min", "mean", "std")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="docs/agreement.md")
    ap.add_argument("--dt", type=float, default=1e-4)
    ap.add_argument("--start", default="static", choices=["static", "raise"])
    ap.add_argument("--elements-per-span", type=int, default=4)
    args = ap.parse_args()
    specs = [InstanceSpec(speed=120 / 3.6, scenario=s) for s in ("baseline", "adverse")]
    model = build_model(specs, elements_per_span=args.elements_per_span, timeline=Timeline(start=args.start))
    t = time.perf_counter()
    ref = simulate(model, "reference", ReferenceConfig())
    t_ref = time.perf_counter() - t
    eng = simulate(model, "taichi", EngineConfig(dt=args.dt))
    lines = ["# Full-length agreement: Taichi engine vs reference path", "",
             f"Command: `python benchmarks/agreement.py --dt {args.dt:g} --start {args.start} "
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
            a, b = r.indices[k], e.indices[k]
            rel = abs(b - a) / abs(a) if a != 0 else abs(b - a)
            if k != "min" or a > 1.0:
                worst = max(worst, rel)
            lines.append(f"| {spec.scenario} | {k} | {a:.4f} | {b:.4f} | {100 * rel:.3f} % |")
    lines += ["", f"Largest relative difference (min excluded when the reference min ≤ 1 N): {100 * worst:.3f} %.",
              f"Reference wall time per 5 s case: {ref[0].meta['wall_s']:.0f} s and {ref[1].meta['wall_s']:.0f} s."]
    with open(args.out, "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
