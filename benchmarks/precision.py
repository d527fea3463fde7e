"""Accuracy and speed cost of f32 against f64 in the Taichi engine (docs/scheme.md, docs/benchmarks.md).

    python benchmarks/precision.py [--dt 1e-4] [--lanes 8] [--n 256] [--json out.json]

The agreement cases (docs/agreement.md: 5 s at 120 km/h, static start, baseline and adverse):
prints the relative index differences of f32 against f64, the largest strip-force difference
and the kernel times of both precisions. ``--lanes W`` runs f32 in the lanes layout of width
W (f64 in its default layout: the layouts are bitwise equal, docs/scheme.md) and checks that
the f32 lanes equal the f32 scalar layout bitwise; ``--n N`` also measures the throughput of
both precisions in the lanes layout at N instances (the bench's model; process CPU time,
best of 3, and wall time).
"""
from __future__ import annotations

import argparse
import json
import time

import numpy as np

from pantotaichi import EngineConfig, InstanceSpec, Timeline, build_model, simulate
from pantotaichi.indices import INDEX_KEYS as KEYS


def agreement(dt: float, lanes: int | None) -> dict:
    """f32 (lanes of width ``lanes``, or the default layout) against f64 on the agreement cases."""
    m = build_model([InstanceSpec(speed=120 / 3.6, scenario=s) for s in ("baseline", "adverse")], timeline=Timeline())
    f64 = simulate(m, "taichi", EngineConfig(dt=dt))
    layout = {"layout": "lanes", "lanes": lanes} if lanes else {}
    f32 = simulate(m, "taichi", EngineConfig(dt=dt, precision="f32", **layout))
    out = {"cases": {}, "f32_layout": f32[0].meta["layout"], "f32_lanes": f32[0].meta["lanes"],
           "f32_wall_s": f32[0].meta["wall_s"], "f64_wall_s": f64[0].meta["wall_s"]}
    for a, b in zip(f32, f64):
        out["cases"][a.meta["spec"]["scenario"]] = {
            **{f"{k}_rel": abs(a.indices[k] - b.indices[k]) / abs(b.indices[k]) for k in KEYS},
            "max_abs_force_diff_n": float(np.abs(a.strip_force - b.strip_force).max())}
    if lanes:
        scalar = simulate(m, "taichi", EngineConfig(dt=dt, precision="f32", layout="scalar"))
        out["f32_lanes_equal_scalar_bitwise"] = all(np.array_equal(a.strip_force, b.strip_force)
                                                     and np.array_equal(a.pitch, b.pitch) for a, b in zip(f32, scalar))
    return out


def throughput(n: int, lanes: int, dt: float, duration: float = 0.2) -> dict:
    """Instance-seconds per second (wall and process CPU, best of 3) of f64 and f32 lanes."""
    from pantotaichi.bench import _model
    model = _model(n, duration)
    out = {}
    for precision in ("f64", "f32"):
        cfg = EngineConfig(dt=dt, precision=precision, layout="lanes", lanes=lanes, snapshot_every=0,
                           steps_per_launch=5000)
        t0 = time.process_time()
        first = simulate(model, "taichi", cfg)[0].meta
        metas = [simulate(model, "taichi", cfg)[0].meta for _ in range(3)]
        sim = n * duration
        out[precision] = {"inst_s_per_s": sim / min(m["wall_s"] for m in metas),
                          "inst_s_per_cpu_s": sim / min(m["cpu_s"] for m in metas),
                          "compile_s": first["compile_s"], "first_run_cpu_s": time.process_time() - t0}
    out["f32_over_f64_cpu"] = out["f32"]["inst_s_per_cpu_s"] / out["f64"]["inst_s_per_cpu_s"]
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--dt", type=float, default=1e-4)
    ap.add_argument("--lanes", type=int, default=0, help="f32 in the lanes layout of this width (0: default layout)")
    ap.add_argument("--n", type=int, default=0, help="also the lanes throughput of both precisions at N instances")
    ap.add_argument("--json", help="write the record to this file")
    args = ap.parse_args()
    rec = {"agreement": agreement(args.dt, args.lanes or None)}
    for scenario, d in rec["agreement"]["cases"].items():
        rel = {k: f"{100 * d[f'{k}_rel']:.3g} %" for k in KEYS}
        print(scenario, rel, f"max |ΔF| {d['max_abs_force_diff_n']:.3f} N")
    a = rec["agreement"]
    print(f"kernel time f32 ({a['f32_layout']}, W = {a['f32_lanes']}) {a['f32_wall_s']:.2f} s, f64 {a['f64_wall_s']:.2f} s")
    if "f32_lanes_equal_scalar_bitwise" in a:
        print(f"f32 lanes equal the f32 scalar layout bitwise: {a['f32_lanes_equal_scalar_bitwise']}")
    if args.n:
        rec["throughput"] = throughput(args.n, args.lanes or 8, args.dt)
        print(json.dumps(rec["throughput"], indent=1))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rec, f, indent=1)


if __name__ == "__main__":
    main()
