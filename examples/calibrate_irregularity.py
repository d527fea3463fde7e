"""Calibration of the contact-wire irregularity on the 80 km/h line test (docs/parameters.md).

Scans the rms and correlation length of r(s) on the 80 km/h baseline only (three height
seeds, static start, window 3.2–5 s, numpy or taichi engine) and prints the relative errors
of min, max, mean and std against the line test (Table 1).

    python examples/calibrate_irregularity.py --engine taichi
"""
from __future__ import annotations

import argparse
from dataclasses import replace

from pantotaichi import EngineConfig, InstanceSpec, Parameters, Timeline, build_model, simulate
from pantotaichi.studies.paper_data import TABLE1

SEEDS = (2026, 1, 2)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--engine", default="taichi")
    ap.add_argument("--rms", type=float, nargs="+", default=[1.0e-3, 1.5e-3, 2.0e-3, 2.5e-3, 3.0e-3, 4.0e-3])
    ap.add_argument("--corr", type=float, nargs="+", default=[0.5, 0.75, 1.0, 2.0, 3.0, 4.0, 6.0])
    args = ap.parse_args()
    test = TABLE1["line_test"]
    print("rms[mm] corr[m] seed   min    max    mean   std   | max rel. error")
    summary = []
    for corr in args.corr:
        for rms in args.rms:
            base = Parameters()
            p = replace(base, line=replace(base.line, wire_irregularity_rms=rms, wire_irregularity_correlation=corr))
            specs = [InstanceSpec(speed=80 / 3.6, height_seed=s) for s in SEEDS]
            res = simulate(build_model(specs, params=p, timeline=Timeline()), args.engine, EngineConfig(dt=1e-4))
            errs = []
            for s, r in zip(SEEDS, res):
                i = r.indices
                err = max(abs(i[k] - test[k]) / test[k] for k in ("min", "max", "mean", "std"))
                errs.append(err)
                print(f"{rms * 1e3:6.2f} {corr:6.2f} {s:5d} {i['min']:6.1f} {i['max']:6.1f} {i['mean']:6.1f} "
                      f"{i['std']:5.1f} | {100 * err:5.1f} %")
            summary.append((sum(errs) / len(errs), max(errs), rms, corr))
    print("\nbest by mean over seeds of the largest relative error (80 km/h only):")
    for mean_err, worst, rms, corr in sorted(summary)[:5]:
        print(f"  rms {rms * 1e3:.2f} mm, correlation {corr:.2f} m: mean {100 * mean_err:.1f} %, worst seed {100 * worst:.1f} %")


if __name__ == "__main__":
    main()
