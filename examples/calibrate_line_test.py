"""Reproduce the project's own calibration with ``pantotaichi calibrate`` (docs/calibration.md).

The paper's line at 80 km/h against the Guangzhou Metro line test (Table 1), free: the rms
and the correlation length of the contact-wire irregularity (bounds in
``examples/calibration/line_test.toml``), three height seeds (2026, 1, 2), 64 scrambled
Sobol points, coordinate search, profiles, starting from the line-test preset with its
irregularity removed (``examples/calibration/uncalibrated.toml``) and, by default, with the
documented calibration's criterion (``mean-max``). Checks that the optimum lies within the
scan's resolution of the documented values (2.5 mm, 1.0 m; docs/parameters.md), evaluates
the documented point with the same seeds for comparison, and writes the outputs
(profile.png, calibrated.toml, ...) into ``--out``. The calibration itself is the same as

    pantotaichi calibrate examples/calibration/line_test.toml --objective mean-max \
        --params examples/calibration/uncalibrated.toml --out recordings/calibration-line-test

    python examples/calibrate_line_test.py                  # taichi, CPU: about 1.5 minutes on 2 cores
    python examples/calibrate_line_test.py --objective rms  # the command's default objective
"""
from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

from pantotaichi.calibration import CalibrationSetup, calibrate, load_targets, parse_free_list, write_outputs
from pantotaichi.calibration.evaluate import Evaluator
from pantotaichi.calibration.objective import seed_jackknife
from pantotaichi.calibration.setup import scan_spacing
from pantotaichi.config import EngineConfig
from pantotaichi.params import load

HERE = Path(os.path.relpath(Path(__file__).parent))
DOCUMENTED = {"line.wire_irregularity_rms": 2.5e-3, "line.wire_irregularity_correlation": 1.0}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--targets", default=str(HERE / "calibration" / "line_test.toml"))
    ap.add_argument("--objective", default="mean-max", choices=("rms", "mean-max"),
                    help="mean-max: the criterion of the documented calibration (default); rms: the command's default")
    ap.add_argument("--n-scan", type=int, default=64)
    ap.add_argument("--engine", default="taichi")
    ap.add_argument("--backend", default="cpu")
    ap.add_argument("--params", default=str(HERE / "calibration" / "uncalibrated.toml"),
                    help="starting parameters (default: line-test without its irregularity)")
    ap.add_argument("--out", default="recordings/calibration-line-test")
    args = ap.parse_args()
    targets = load_targets(args.targets)
    setup = CalibrationSetup(targets, parse_free_list(targets.free), load(args.params), objective=args.objective,
                             n_scan=args.n_scan, engine=args.engine,
                             config=EngineConfig(dt=1e-4, backend=args.backend))
    t0 = time.perf_counter()
    result = calibrate(setup, log=print)
    wall = time.perf_counter() - t0
    files = write_outputs(result, args.out)
    report(result, wall, files)


def report(result, wall: float, files: dict) -> None:
    s = result.setup
    h = scan_spacing(s.n_scan, len(s.free))
    print(f"\n{s.objective} J = {100 * result.J:.2f} % ± {100 * result.seed_se():.2f} % (seed jackknife), worst "
          f"{100 * result.best.J('worst'):.2f} % (start: {100 * result.start.J(s.objective):.2f} %); wall {wall:.0f} s, "
          f"{result.cost['candidates']} candidates, {result.cost['per_candidate_s']:.2f} s per candidate")
    ident = result.identified()
    for j, f in enumerate(s.free):
        doc = DOCUMENTED.get(f.name)
        du = abs(f.unit_coordinate(doc) - result.best.u[j])
        verdict = "within" if du <= h else "OUTSIDE"
        held, free = ident[f.name], ident[f.name]["envelope"]
        print(f"  {f.name}: {result.best.values[j]:.4g} {f.unit} (documented {doc:g}: {verdict} the scan "
              f"resolution {f.resolution(h)}, Δu = {du:.3f} vs {h:.3f}); J ≤ J* + {100 * s.profile_tolerance:g} % "
              f"for {held['lo']:.4g} – {held['hi']:.4g} (others held), {free['lo']:.4g} – {free['hi']:.4g} "
              f"(others free)")
    # the documented point itself, with the same seeds (one more candidate)
    doc = Evaluator(s).evaluate([tuple(f.unit_coordinate(DOCUMENTED[f.name]) for f in s.free)], "documented")[0]
    se = seed_jackknife(s.targets.cases, doc.stats, s.objective)
    print(f"  J at the documented values: {100 * doc.J(s.objective):.2f} % ± {100 * se:.2f} % "
          f"(rms {100 * doc.J('rms'):.2f} %, mean-max {100 * doc.J('mean-max'):.2f} %, worst {100 * doc.J('worst'):.2f} %)")
    for row in result.residuals():
        print(f"  {row['statistic']:<5} measured {row['measured']:7.2f}  model {row['model_mean']:7.2f} "
              f"± {row['seed_spread']:5.2f}  error {100 * row['rel_error']:+6.2f} %")
    for name, path in files.items():
        print(f"  wrote {path}")


if __name__ == "__main__":
    main()
