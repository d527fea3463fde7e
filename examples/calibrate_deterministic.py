"""The deterministic-baseline question (issue 18 item 5; docs/fidelity.md "The deterministic
baseline"): can a plausible *deterministic* line — no wire irregularity, constant μ, nominal
supports, as the paper's baseline — give the paper's baseline fluctuation (Table 1's simulated
std 17.27 N at 80 km/h, Table 2's 40.57 N at 120 km/h)?

``pantotaichi calibrate`` (docs/calibration.md) on the eight baseline statistics of Tables 1–2
only (``docs/calibration/deterministic/targets.toml``), from line-test with the irregularity off
(``start.toml``); free: the line parameters the paper takes from its line-validation case. The
adverse column of Table 2 and every direction statement are held out. Stages:

1. ``fit``: the six line parameters of the targets file's ``[free]`` table; a scrambled Sobol
   scan of 64 points, a coordinate search (axes only, 4 halving steps, ≤ 2 passes each) and
   9-point profiles. Objective ``rms`` (all eight statistics, equal weights). One seed: the
   baseline has no random input left. Same as::

       pantotaichi calibrate docs/calibration/deterministic/targets.toml \\
           --params docs/calibration/deterministic/start.toml --objective rms --dt 2e-4 \\
           --n-scan 64 --axes-only --refine-passes 2 --profile-points 9 --out DIR/fit

2. ``reach``: how large a fluctuation the deterministic line can give at all: the same box plus
   the frame-mass factor (the three frame-link masses tied, 1–3.5 × line-test's, as the paper
   preset's calibration allowed), the objective only the *shortfall* of the two stds below the
   paper's (``side = "at-least"``: a std at or above the paper's costs nothing; the other six
   statistics are reported with weight 0); 64 Sobol points and the same search.
3. ``reach-spec``: ``reach`` with the bending stiffness and the mass per length held to SPEC
   §6's public values (EI 1.7–2.7·10⁵ N·m², 6.1 kg/m rail + 1.07 kg/m wire ± 15 %: 6–8.5 kg/m;
   :data:`SPEC_BOUNDS`): ``reach`` gets the paper's level only with EI ≈ 1.1·10⁵ and 11 kg/m,
   outside them; how far does a line inside them get?
4. ``fit-frame``: ``fit`` with the frame-mass factor free too (issue 18: "add the frame if
   needed": ``fit`` leaves the 80 km/h std 34 % short, ``reach`` needs the frame).
5. ``fit-spec``: the eight statistics again (``fit``'s objective) inside ``reach-spec``'s box,
   from ``reach-spec``'s optimum (it meets both stds inside SPEC §6's EI and mass): a coordinate
   search with fine steps (1/16 of each axis, halved twice, axes only) and the profiles. The
   frame factor is relative to the start (``reach-spec``'s masses), so its bounds are 1–3.5
   divided by the factor already applied. Its optimum is the answer
   (``docs/calibration/deterministic/calibrated.toml``).
6. ``check``: the optima on three seeds (2026, 1, 2: the same statistics,
   or the baseline was not deterministic) and at dt = 0.1 ms (the time step's share).
7. ``summary``: ``docs/calibration/deterministic/summary.json`` — each stage's optimum, J,
   residuals and cost, and the largest std reached at each speed over *every* candidate
   evaluated, with its parameters — and, beside it, fit-spec's ``calibrated.toml`` and
   ``residuals.csv`` and every stage's ``statistics.csv`` (as ``STAGE_statistics.csv``).

Every stage writes ``calibrate``'s files (``calibrated.toml``, ``calibration.json``,
``residuals.csv``, ``candidates.csv``, ``profile.png``) and ``statistics.csv`` (every
candidate's eight statistics) into ``--out/STAGE``.

    nice python examples/calibrate_deterministic.py --stage all --out recordings/calibration-deterministic
"""
from __future__ import annotations

import argparse
import csv
import json
import os
import shutil
import time
from dataclasses import replace
from pathlib import Path

from pantotaichi.calibration import CalibrationSetup, calibrate, load_targets, parse_free, write_outputs
from pantotaichi.calibration.evaluate import Evaluator
from pantotaichi.calibration.objective import residual_rows, score
from pantotaichi.calibration.targets import Target
from pantotaichi.config import EngineConfig
from pantotaichi.params import load

DOCS = Path(os.path.relpath(Path(__file__).resolve().parent.parent / "docs" / "calibration" / "deterministic"))
TARGETS = DOCS / "targets.toml"
START = DOCS / "start.toml"
FRAME = "scale:pantograph.lower_arm_mass,pantograph.lower_rod_mass,pantograph.upper_arm_mass=1:3.5"
DT = 2e-4
"""Time step [s] of the stages, as the paper preset's calibration (docs/calibration.md#paper);
``check`` reruns the optima at 0.1 ms."""
CHECK_SEEDS = (2026, 1, 2)
STAGES = ("fit", "reach", "reach-spec", "fit-frame", "fit-spec")
FINAL = "fit-spec"
"""The stage whose optimum is the answer (``docs/calibration/deterministic/calibrated.toml``)."""
SPEC_BOUNDS = {"line.bending_stiffness": "1.7e5:2.7e5:log", "line.mass_per_length": "6:8.5"}
"""Bounds of ``reach-spec``: SPEC §6's EI range, and its 7.2 kg/m (conductor rail 6.1 + 120 mm²
wire 1.07) within ± 15 %."""


def reach_targets(targets):
    """The targets with each std one-sided (``at-least``: only a shortfall counts) and every
    other statistic at weight 0 (reported, not fitted)."""
    cases = []
    for case in targets.cases:
        ts = tuple(replace(t, side="at-least") if t.statistic == "std" else replace(t, weight=0.0)
                   for t in case.targets)
        cases.append(replace(case, targets=ts))
    return replace(targets, cases=tuple(cases), name=targets.name + " (reach: std at least the paper's)")


def _setup(targets, free, start, **kw) -> CalibrationSetup:
    return CalibrationSetup(targets, tuple(parse_free(f) for f in free), start, objective="rms",
                            config=EngineConfig(dt=kw.pop("dt", DT)), n_seeds=1, **kw)


def _write_statistics(res, path: Path) -> None:
    """Every evaluated candidate: phase, free values, J and each case's seed-mean statistics."""
    names = [f.name for f in res.setup.free]
    stat_cols = [f"{c.name}: {t.statistic}" for c in res.setup.targets.cases for t in c.targets]
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["index", "phase", *names, "J", "status", *stat_cols])
        for i, c in enumerate(res.candidates):
            stats = [float(s[k].mean()) for s in c.stats for k in range(s.shape[0])] if c.status == "ok" else \
                [float("nan")] * len(stat_cols)
            w.writerow([i, c.phase, *[f"{v:.6g}" for v in c.values], f"{c.J('rms'):.6g}", c.status,
                        *[f"{v:.6g}" for v in stats]])


def run_stage(name: str, root: Path) -> None:
    targets = load_targets(TARGETS)
    free = list(targets.free)
    if name in ("reach", "reach-spec"):
        targets = reach_targets(targets)
    if name in ("reach-spec", "fit-spec"):
        free = [f"{k}={SPEC_BOUNDS[k]}" if k in SPEC_BOUNDS else t for t in free for k in [t.split("=")[0]]]
    if name == "fit-spec":
        start = load(str(root / "reach-spec" / "calibrated.toml"))
        f0 = json.loads((root / "reach-spec" / "calibration.json").read_text())["best"]["values"][FRAME.split("=")[0]]
        lo, hi = (float(x) for x in FRAME.split("=")[1].split(":"))
        free = free + [f"{FRAME.split('=')[0]}={lo / f0!r}:{hi / f0!r}"]
        setup = _setup(targets, free, start, n_scan=1, refine_step=1 / 16, refine_steps=3, refine_passes=2,
                       diagonals=False, profile_points=9)
    else:
        free = free if name == "fit" else free + [FRAME]
        setup = _setup(targets, free, load(str(START)), n_scan=64, diagonals=False, refine_passes=2,
                       profile_points=9)
    t0, c0 = time.perf_counter(), time.process_time()
    res = calibrate(setup, log=print)
    out = root / name
    write_outputs(res, out)
    _write_statistics(res, out / "statistics.csv")
    c = res.cost
    (out / "cpu.json").write_text(json.dumps({"wall_s": time.perf_counter() - t0,
                                              "cpu_s": time.process_time() - c0}) + "\n")
    print(f"{name}: rms J = {100 * res.J:.2f} %, worst {100 * res.best.J('worst'):.2f} %, {c['candidates']} "
          f"candidates, {c['instances']} instances, wall {time.perf_counter() - t0:.0f} s, "
          f"CPU {time.process_time() - c0:.0f} s")


def check_stage(root: Path) -> None:
    """Each optimum on :data:`CHECK_SEEDS` at :data:`DT` and on seed 2026 at 0.1 ms."""
    base = load_targets(TARGETS)
    seeded = replace(base, cases=tuple(replace(c, height_seeds=CHECK_SEEDS) for c in base.cases))
    out = {}
    for name in STAGES:
        params = load(str(root / name / "calibrated.toml"))
        for label, targets, dt in (("seeds", seeded, DT), ("dt_0.1ms", base, 1e-4)):
            setup = _setup(targets, targets.free[:1], params, dt=dt, n_scan=1)
            ev = Evaluator(setup)
            f = setup.free[0]
            x = f.start_value(params.params)
            cand = ev.evaluate([(f.unit_coordinate(x),)], "check", [(x,)])[0]
            rows = residual_rows(targets.cases, cand.stats)
            out[f"{name}/{label}"] = {"dt": dt, "seeds": list(targets.cases[0].height_seeds),
                                      "scores": score(targets.cases, cand.stats),
                                      "residuals": [{k: r[k] for k in ("case", "statistic", "measured", "model_mean",
                                                                        "seed_spread", "rel_error", "per_seed")}
                                                    for r in rows]}
            print(f"check {name} {label}: rms {100 * out[f'{name}/{label}']['scores']['rms']:.2f} %")
    (root / "check.json").write_text(json.dumps(out, indent=1) + "\n")


def _stats_rows(path: Path) -> list:
    with open(path, encoding="utf-8") as fh:
        return [r for r in csv.DictReader(fh) if r["status"] == "ok"]


def summary(root: Path, dest: Path) -> None:
    """The stages' optima and the largest std reached at each speed, into ``dest``."""
    doc = {"targets": str(TARGETS), "start": str(START), "dt": DT, "stages": {}}
    for name in STAGES:
        cal = json.loads((root / name / "calibration.json").read_text())
        best = cal["best"]
        rows = _stats_rows(root / name / "statistics.csv")
        largest = {}
        for speed in ("80 km/h baseline", "120 km/h baseline"):
            key = f"{speed}: std"
            top = max(rows, key=lambda r: float(r[key]))
            largest[speed] = {"std": float(top[key]), "phase": top["phase"],
                              "values": {f["name"]: float(top[f["name"]]) for f in cal["free"]},
                              "statistics": {k.split(": ")[1]: float(v) for k, v in top.items()
                                             if k.startswith(speed + ":")}}
        doc["stages"][name] = {
            "free": cal["free"], "objective": cal["objective"], "J_rms": best["J_rms"], "worst": best["worst"],
            "values": best["values"], "start": {"J_rms": cal["start"]["J_rms"], "worst": cal["start"]["worst"],
                                                "residuals": _short(cal["start"]["residuals"])},
            "residuals": _short(best["residuals"]), "identified": cal["identified"],
            "largest_std": largest, "candidates": len(rows), "cost": cal["cost"],
            "cpu": json.loads((root / name / "cpu.json").read_text())}
    check = root / "check.json"
    if check.exists():
        doc["check"] = json.loads(check.read_text())
    dest.write_text(json.dumps(doc, indent=1) + "\n")
    for name in STAGES:
        shutil.copyfile(root / name / "statistics.csv", dest.parent / f"{name}_statistics.csv")
    for name in ("calibrated.toml", "residuals.csv"):
        shutil.copyfile(root / FINAL / name, dest.parent / name)
    print(f"wrote {dest} and the final stage's files beside it")


def _short(rows: list) -> list:
    return [{k: r[k] for k in ("case", "statistic", "measured", "model_mean", "rel_error")} for r in rows]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stage", default="all", choices=(*STAGES, "check", "summary", "all"))
    ap.add_argument("--out", default="recordings/calibration-deterministic")
    ap.add_argument("--summary", default=str(DOCS / "summary.json"), help="where the summary goes")
    args = ap.parse_args()
    root = Path(args.out)
    root.mkdir(parents=True, exist_ok=True)
    stages = (*STAGES, "check", "summary") if args.stage == "all" else (args.stage,)
    for st in stages:
        t0 = time.perf_counter()
        if st in STAGES:
            run_stage(st, root)
        elif st == "check":
            check_stage(root)
        else:
            summary(root, Path(args.summary))
        print(f"stage {st}: {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
