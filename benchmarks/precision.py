"""Accuracy and speed cost of f32 against f64 in the Taichi engine (docs/scheme.md).

    python benchmarks/precision.py [--dt 1e-4]

5 s at 120 km/h (static start), baseline and adverse; prints the relative index differences,
the largest strip-force difference and the kernel times of both precisions.
"""
from __future__ import annotations

import argparse

import numpy as np

from pantotaichi import EngineConfig, InstanceSpec, Timeline, build_model, simulate

from pantotaichi.indices import INDEX_KEYS as KEYS


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--dt", type=float, default=1e-4)
    args = ap.parse_args()
    m = build_model([InstanceSpec(speed=120 / 3.6, scenario=s) for s in ("baseline", "adverse")], timeline=Timeline())
    f64 = simulate(m, "taichi", EngineConfig(dt=args.dt))
    f32 = simulate(m, "taichi", EngineConfig(dt=args.dt, precision="f32"))
    for a, b in zip(f32, f64):
        rel = {k: f"{100 * abs(a.indices[k] - b.indices[k]) / abs(b.indices[k]):.3g} %" for k in KEYS}
        print(a.meta["spec"]["scenario"], rel, f"max |ΔF| {np.abs(a.strip_force - b.strip_force).max():.3f} N")
    print(f"kernel time f32 {f32[0].meta['wall_s']:.2f} s, f64 {f64[0].meta['wall_s']:.2f} s")


if __name__ == "__main__":
    main()
