"""The calibration behind the ``paper`` preset (docs/calibration.md#paper): ``pantotaichi
calibrate`` against the paper's *own simulation* — Table 1's simulated column and Table 2,
twelve total-force statistics (``examples/calibration/paper_tables_1_2.toml``) — in
stages, because two of the seven free parameters (the frame-mass factor and the balance
linkage's kr) were constants of the Taichi kernels when it ran: every distinct value cost a
compile (≈ 10 s on 2 cores), the other five only change per-instance arrays (one launch for
all). They are runtime values now (docs/scheme.md); the stages are kept as they ran.

1. ``scan``: all seven free, a scrambled Sobol scan of 64 points on 4 seeds, no refinement —
   the basin. Same as::

       pantotaichi calibrate examples/calibration/paper_tables_1_2.toml --objective worst \\
           --seeds 4 --dt 2e-4 --n-scan 64 --no-refine --profile-points 0 --out DIR/stage1

2. ``inner``: the two kernel constants fixed at stage 1's optimum, the five irregularity
   parameters free, 16 seeds, 64 Sobol points + coordinate search (axes only). Same as the
   command with ``--params`` = stage 1's ``calibrated.toml``, ``--free`` the five
   ``line.wire_irregularity*`` bounds of the targets file, ``--seeds 16 --axes-only
   --refine-passes 2 --profile-points 0``.
3. ``final``: all seven free again from stage 2's optimum, 16 seeds, a coordinate search with
   fine steps (``refine_step`` 1/16 of each axis, halved twice, axes only) and the profiles
   (9 points per parameter). The frame factor is relative to the *start* (stage 2's
   masses), so its bounds are the file's 1–3.5 divided by the factor already applied.
4. ``seeds64``: the five irregularity parameters again on 64 seeds from stage 3's optimum
   (16 seeds had let the search find a lucky corner: stage 3's J rose from 25.3 % to 36.3 %
   on 64 seeds), steps 1/8 → 1/32, profiles.
5. ``band1``: the same with band 1's bounds widened (stage 4's optimum lay on them).
6. ``prior``: kr back to its a-priori 500 N·m/rad (stages 3–5 found it not identified: J
   within 1.5 %-points over 100–3000), the five irregularity parameters refined again on the
   same 64 seeds, profiles. Its optimum is the ``paper`` preset.
7. ``check``: the final set (or ``--check-params``) on ``--check-seeds`` seeds at ``--check-dt``.

Every stage writes ``calibrate``'s files into ``--out/stageN``; ``--stage preset --preset FILE``
writes the ``paper`` preset (the fields that differ from ``line-test``, each commented) from
stage 6, keeping the file's comment header. Wall times (2 shared cores): 12, 9, 10, 17, 14
and 13 min (docs/calibration.md#paper).

    python examples/calibrate_paper.py --stage all --out recordings/calibration-paper   # ≈ 75 min
    python examples/calibrate_paper.py --stage check --out recordings/calibration-paper
    python examples/calibrate_paper.py --stage preset --out recordings/calibration-paper \\
        --preset pantotaichi/params/presets/paper.toml
"""
from __future__ import annotations

import argparse
import json
import os
import time
from dataclasses import asdict
from pathlib import Path

from pantotaichi.calibration import CalibrationSetup, calibrate, load_targets, parse_free, write_outputs
from pantotaichi.calibration.evaluate import Evaluator
from pantotaichi.calibration.objective import residual_rows, score
from pantotaichi.config import EngineConfig
from pantotaichi.params import load

HERE = Path(os.path.relpath(Path(__file__).parent))
TARGETS = HERE / "calibration" / "paper_tables_1_2.toml"
FRAME = "scale:pantograph.lower_arm_mass,pantograph.lower_rod_mass,pantograph.upper_arm_mass"
KERNEL = (FRAME, "pantograph.pitch_stiffness")
DT = 2e-4                      # checked against 0.1 ms: docs/calibration.md#paper
FINAL = "stage6"               # the stage whose optimum is the preset
OBJECTIVE = "worst"


def _free_texts(targets) -> dict:
    return dict(t.split("=", 1) for t in targets.free)


def _setup(targets, free, start, dt=DT, **kw) -> CalibrationSetup:
    return CalibrationSetup(targets, tuple(parse_free(f) for f in free), start, objective=OBJECTIVE,
                            config=EngineConfig(dt=dt), **kw)


def _run(setup, out: Path) -> dict:
    t0 = time.perf_counter()
    res = calibrate(setup, log=print)
    wall = time.perf_counter() - t0
    write_outputs(res, out)
    c = res.cost
    print(f"{out.name}: J ({OBJECTIVE}) = {100 * res.J:.2f} % ± {100 * res.seed_se():.2f} % (seed jackknife), "
          f"{c['candidates']} candidates, {c['instances']} instances, {c['launches']} launches, "
          f"compile {c['compile_s']:.0f} s, wall {wall:.0f} s")
    return res.values()


def _best(out: Path) -> dict:
    return json.loads((out / "calibration.json").read_text())["best"]["values"]


def stage_scan(targets, root: Path) -> None:
    free = [f"{k}={v}" for k, v in _free_texts(targets).items()]
    _run(_setup(targets, free, load("line-test"), n_seeds=4, n_scan=64, refine=False, profile_points=0),
         root / "stage1")


def stage_inner(targets, root: Path) -> None:
    start = load(str(root / "stage1" / "calibrated.toml"))
    free = [f"{k}={v}" for k, v in _free_texts(targets).items() if k not in KERNEL]
    _run(_setup(targets, free, start, n_seeds=16, n_scan=64, diagonals=False, refine_passes=2,
                profile_points=0), root / "stage2")


def stage_final(targets, root: Path) -> None:
    start = load(str(root / "stage2" / "calibrated.toml"))
    f1 = _best(root / "stage1")[FRAME]
    texts = _free_texts(targets)
    lo, hi = (float(x) for x in texts[FRAME].split(":")[:2])
    texts[FRAME] = f"{lo / f1!r}:{hi / f1!r}"
    free = [f"{k}={v}" for k, v in texts.items()]
    _run(_setup(targets, free, start, n_seeds=16, n_scan=1, refine_step=1 / 16, refine_steps=3, refine_passes=2,
                diagonals=False, profile_points=9), root / "stage3")


def stage_seeds64(targets, root: Path) -> None:
    """The five irregularity parameters refined again on 64 seeds from stage 3's optimum (the
    kernel constants held: stage 3's profiles identify the frame factor and find kr flat)."""
    start = load(str(root / "stage3" / "calibrated.toml"))
    free = [f"{k}={v}" for k, v in _free_texts(targets).items() if k not in KERNEL]
    _run(_setup(targets, free, start, n_seeds=64, n_scan=1, refine_step=1 / 8, refine_steps=3, refine_passes=2,
                diagonals=False, profile_points=9), root / "stage4")


WIDER_BAND1 = {"line.wire_irregularity_rms": "0:3e-3", "line.wire_irregularity_correlation": "0.3:4:log"}
"""Band 1's bounds of stage 5: stage 4's optimum lay on the file's upper bounds (1.5 mm, 2 m);
3 mm and 4 m are the line-test calibration's own range (rms 2.5 mm alone, correlation 0.25–4 m)."""


def stage_band1(targets, root: Path) -> None:
    """Stage 4 again with band 1's bounds widened (:data:`WIDER_BAND1`), from stage 4's optimum."""
    start = load(str(root / "stage4" / "calibrated.toml"))
    texts = {k: v for k, v in _free_texts(targets).items() if k not in KERNEL} | WIDER_BAND1
    _run(_setup(targets, [f"{k}={v}" for k, v in texts.items()], start, n_seeds=64, n_scan=1, refine_step=1 / 8,
                refine_steps=3, refine_passes=2, diagonals=False, profile_points=9), root / "stage5")


PRIOR_KR = 500.0
"""kr [N m/rad] of line-test (docs/parameters.md: chosen a priori, 3 × the spring boxes' own
pitch stiffness 2 kb l0²). Stage 3's profile finds kr unidentified by the twelve statistics —
J within 1.4 %-points over 100–3000 N m/rad, about the seeds' standard error of J — so the
optimum's kr (the range's lower bound) is the seeds' luck, not information: stage 6 puts kr
back at its a-priori value and refines the five irregularity parameters again."""


def stage_prior(targets, root: Path) -> None:
    """Stage 5's optimum with kr at its a-priori value (:data:`PRIOR_KR`), the five irregularity
    parameters refined again on 64 seeds (the kernel constants held)."""
    import dataclasses
    start = load(str(root / "stage5" / "calibrated.toml"))
    start = start.with_overrides({"pantograph": {"pitch_stiffness": PRIOR_KR}}, "a-priori kr (stage 6)")
    texts = {k: v for k, v in _free_texts(targets).items() if k not in KERNEL} | WIDER_BAND1
    _run(_setup(targets, [f"{k}={v}" for k, v in texts.items()], dataclasses.replace(start, label="stage5+kr"),
                n_seeds=64, n_scan=1, refine_step=1 / 8, refine_steps=3, refine_passes=2, diagonals=False,
                profile_points=9), root / "stage6")


def stage_check(targets, root: Path, n_seeds: int = 64, dt: float = DT, params_spec=None) -> dict:
    """The final set (or ``params_spec``) on ``n_seeds`` seeds (one candidate) at time step
    ``dt``: residuals and J of the seed means."""
    params = load(params_spec or str(root / FINAL / "calibrated.toml"))
    # one free parameter held at its own value: the Evaluator then runs exactly ``params``
    setup = _setup(targets, targets.free[:1], params, dt, n_seeds=n_seeds, n_scan=1)
    ev = Evaluator(setup)
    f = setup.free[0]
    x = f.start_value(params.params)
    t0 = time.perf_counter()
    cand = ev.evaluate([(f.unit_coordinate(x),)], "check", [(x,)])[0]
    wall = time.perf_counter() - t0
    rows = residual_rows(targets.cases, cand.stats)
    out = {"n_seeds": n_seeds, "dt": dt, "params_hash": params.hash, "scores": score(targets.cases, cand.stats),
           "residuals": rows, "wall_s": wall, "instances": ev.cost["instances"]}
    tag = "" if params_spec is None else "_" + Path(params_spec).stem
    (root / f"check{n_seeds}_dt{dt * 1e3:g}ms{tag}.json").write_text(json.dumps(out, indent=1) + "\n")
    print(f"check on {n_seeds} seeds, dt {dt * 1e3:g} ms ({wall:.0f} s): worst {100 * out['scores']['worst']:.2f} %, "
          f"rms {100 * out['scores']['rms']:.2f} %")
    for r in rows:
        print(f"  {r['case']:<18} {r['statistic']:<5} {r['measured']:8.2f} {r['model_mean']:8.2f} "
              f"± {r['seed_spread']:6.2f}  {100 * r['rel_error']:+7.2f} %  seeds met {r['seeds_met']}/{n_seeds}")
    return out


def write_preset(root: Path, path: Path) -> None:
    """The ``paper`` preset: every field of the final stage's set that differs from line-test."""
    final = load(str(root / FINAL / "calibrated.toml"))
    base = asdict(load("line-test").params)
    lines = []
    for group, values in asdict(final.params).items():
        changed = {k: v for k, v in values.items() if v != base[group][k]}
        if changed:
            lines.append(f"\n[{group}]")
            lines += [f"{k} = {v!r}  # calibrated, docs/calibration.md#paper (line-test: {base[group][k]!r})"
                      for k, v in changed.items()]
    text = Path(path).read_text() if Path(path).exists() else ""
    head = [ln for ln in text.splitlines() if ln.startswith("#")] or ["# Preset \"paper\" (docs/parameters.md)"]
    Path(path).write_text("\n".join(head) + '\npreset = "line-test"\n' + "\n".join(lines) + "\n")
    print(f"wrote {path} (hash {load(str(path)).hash}; {FINAL} {final.hash})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stage", default="all", choices=("scan", "inner", "final", "seeds64", "band1", "prior",
                                                       "check", "preset", "all"))
    ap.add_argument("--out", default="recordings/calibration-paper")
    ap.add_argument("--check-seeds", type=int, default=64)
    ap.add_argument("--check-dt", type=float, default=DT, help="time step of the check [s]")
    ap.add_argument("--check-params", default=None, help="check this parameter set instead of the final stage's")
    ap.add_argument("--preset", default=None, help="write the paper preset here (stage 'preset')")
    args = ap.parse_args()
    root = Path(args.out)
    root.mkdir(parents=True, exist_ok=True)
    targets = load_targets(TARGETS)
    stages = (("scan", "inner", "final", "seeds64", "band1", "prior", "check") if args.stage == "all"
              else (args.stage,))
    simple = {"scan": stage_scan, "inner": stage_inner, "final": stage_final, "seeds64": stage_seeds64,
              "band1": stage_band1, "prior": stage_prior}
    for st in stages:
        t0 = time.perf_counter()
        if st in simple:
            simple[st](targets, root)
        elif st == "check":
            stage_check(targets, root, args.check_seeds, args.check_dt, args.check_params)
        elif st == "preset":
            write_preset(root, Path(args.preset))
        print(f"stage {st}: {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
