"""Where the time of ``pantotaichi reproduce`` goes, per study (issue 16, item 3).

Runs :func:`pantotaichi.studies.reproduce.reproduce` once and attributes every
``engines.simulate`` call (one launch sequence per chunk) to the study step that made it:

* ``inst_s``: instance-seconds simulated (instances × the chunk's ``t_end``);
* ``launches``: ``engines.simulate`` calls (chunks; each is one compiled kernel set run);
* ``kernel_s``: the engine's own loop of launches and decoding (``Result.meta["wall_s"]``,
  ``cpu_s``), ``load_s``: the first launch, which loads (or compiles) the kernels
  (``meta["compile_s"]``);
* ``build_s``: model builds (``ensemble.build_model``), ``stab_s``: stability checks;
* ``python_s``: the rest of the step (specs, results, indices, analysis);
* ``figures+report``: the summary, the wait for the figure worker
  (``schedule.Figures.collect``: the figures it had not drawn yet when the studies ended) and
  the report;
* ``startup``: imports and ``ti.init`` before the first study.

Wall and process CPU seconds are both given (CPU counts Taichi's worker threads too), and
the load average at the start and the end, so numbers from a shared machine can be read.

    python benchmarks/reproduce_profile.py --seeds 1 [--quick] [--no-budget] [--no-figures] \
        [--json benchmarks/data/reproduce_profile.json]
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from collections import defaultdict

T0_WALL, T0_CPU = time.perf_counter(), time.process_time()


def _clock():
    return time.perf_counter(), time.process_time()


class Profile:
    """Per-step sums of the quantities of the module docstring."""

    def __init__(self):
        self.step = "startup"
        self.rows = defaultdict(lambda: defaultdict(float))
        self.launches = []

    def add(self, key: str, wall: float = 0.0, cpu: float = 0.0, step: str | None = None) -> None:
        row = self.rows[step or self.step]
        row[key + "_wall"] += wall
        row[key + "_cpu"] += cpu

    def count(self, key: str, n: float) -> None:
        self.rows[self.step][key] += n


def _timed_wrapper(prof: Profile, key: str, fn):
    def wrapped(*args, **kw):
        w, c = _clock()
        try:
            return fn(*args, **kw)
        finally:
            w1, c1 = _clock()
            prof.add(key, w1 - w, c1 - c)
    return wrapped


def instrument(prof: Profile) -> None:
    """Wrap the library's functions (module attributes, so every caller sees the wrapper)."""
    from pantotaichi import ensemble, engines
    from pantotaichi.engines import stability
    from pantotaichi.studies import reproduce as rp

    simulate = engines.simulate

    def counted_simulate(model, *args, **kw):
        w, c = _clock()
        results = simulate(model, *args, **kw)
        w1, c1 = _clock()
        prof.add("simulate", w1 - w, c1 - c)
        prof.count("launches", 1)
        prof.count("instances", model.n_instances)
        prof.count("inst_s", model.n_instances * model.timeline.t_end)
        meta = results[0].meta if results else {}
        prof.add("kernel", meta.get("wall_s", 0.0), meta.get("cpu_s", 0.0))
        prof.add("load", meta.get("compile_s", 0.0), 0.0)
        prof.count("lanes_" + str(meta.get("lanes", "?")), 1)
        prof.launches.append({"step": prof.step, "n": model.n_instances, "t_end": model.timeline.t_end,
                              "n_dof": int(model.line.n_dof), "lanes": meta.get("lanes"),
                              "wall_s": round(w1 - w, 3), "cpu_s": round(c1 - c, 3),
                              "kernel_cpu_s": round(meta.get("cpu_s", 0.0), 3)})
        return results

    engines.simulate = counted_simulate
    ensemble.build_model = _timed_wrapper(prof, "build", ensemble.build_model)
    stability.check_time_step = _timed_wrapper(prof, "stab", stability.check_time_step)
    from pantotaichi.studies.schedule import Figures
    Figures.collect = _timed_wrapper(prof, "figures_wait", Figures.collect)

    timed = rp._timed

    def step_timed(times, log, name, fn):
        prof.step = name
        w, c = _clock()
        try:
            return timed(times, log, name, fn)
        finally:
            w1, c1 = _clock()
            prof.add("step", w1 - w, c1 - c)
            prof.step = "figures+report"
    rp._timed = step_timed


def table(prof: Profile) -> list:
    """Rows for the Markdown table: step, inst-s, launches, kernel, load, build, stability,
    Python, total (wall / CPU seconds)."""
    out = []
    for step, r in prof.rows.items():
        total_w, total_c = r.get("step_wall", 0.0), r.get("step_cpu", 0.0)
        python_w = total_w - r.get("kernel_wall", 0.0) - r.get("load_wall", 0.0) - r.get("build_wall", 0.0) \
            - r.get("stab_wall", 0.0)
        out.append({"step": step, "inst_s": r.get("inst_s", 0.0), "launches": int(r.get("launches", 0)),
                    "instances": int(r.get("instances", 0)),
                    "lanes": {k[6:]: int(v) for k, v in r.items() if k.startswith("lanes_")},
                    **{k: round(v, 3) for k, v in r.items() if k.endswith(("_wall", "_cpu"))},
                    "python_wall": round(python_w, 3), "total_wall": round(total_w, 3), "total_cpu": round(total_c, 3)})
    return out


def markdown(rows: list) -> str:
    head = "| step | inst-s | launches | kernel [s] | first launch [s] | build [s] | stability [s] | Python [s] | total wall / CPU [s] |"
    lines = [head, "|" + "---|" * 9]
    for r in rows:
        lines.append(f"| {r['step']} | {r['inst_s']:.1f} | {r['launches']} | {r.get('kernel_wall', 0):.2f} | "
                     f"{r.get('load_wall', 0):.2f} | {r.get('build_wall', 0):.2f} | {r.get('stab_wall', 0):.2f} | "
                     f"{r['python_wall']:.2f} | {r['total_wall']:.2f} / {r['total_cpu']:.2f} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=16)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--no-budget", action="store_true")
    ap.add_argument("--no-figures", action="store_true")
    ap.add_argument("--out", default=None, help="report folder (default: a temporary one)")
    ap.add_argument("--json", default=None, help="write the record here")
    args = ap.parse_args(argv)
    load0 = os.getloadavg()
    prof = Profile()
    w, c = _clock()
    from pantotaichi.engines.taichi_engine import init_backend
    from pantotaichi.studies.reproduce import reproduce
    from pantotaichi.studies.runner import StudyConfig, quick_config
    init_backend("cpu", "f64")
    w1, c1 = _clock()
    prof.add("step", w1 - T0_WALL, c1 - T0_CPU, step="startup")
    instrument(prof)
    cfg = quick_config() if args.quick else StudyConfig()
    out_dir = args.out or tempfile.mkdtemp(prefix="reproduce-profile-")
    w, c = _clock()
    reproduce(cfg, out_dir=out_dir, figures=not args.no_figures, budget=not args.no_budget, seeds=args.seeds)
    w1, c1 = _clock()
    rows = table(prof)
    studies_w = sum(r["total_wall"] for r in rows if r["step"] not in ("startup", "figures+report"))
    rest = {"step": "figures+report"}
    for r in rows:
        if r["step"] == "figures+report":
            rest = r
    rest["total_wall"] = round((w1 - w) - studies_w, 3)
    rest["python_wall"] = rest["total_wall"]
    rows = [r for r in rows if r["step"] != "figures+report"] + [{**{"inst_s": 0.0, "launches": 0}, **rest}]
    import resource
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)     # the figure worker (joined by now)
    total = {"wall_s": round(w1 - T0_WALL, 3), "cpu_s": round(c1 - T0_CPU, 3),
             "children_cpu_s": round(kids.ru_utime + kids.ru_stime, 3)}
    record = {"args": vars(args), "rows": rows, "launches": prof.launches, "total": total, "loadavg_start": load0,
              "loadavg_end": os.getloadavg(), "cpus": os.cpu_count(),
              "layout_env": os.environ.get("PANTOTAICHI_LAYOUT", "auto")}
    print(markdown(rows))
    print(f"\ntotal: {total['wall_s']:.1f} s wall, {total['cpu_s']:.1f} s CPU (+ {total['children_cpu_s']:.1f} s "
          f"in the figure worker); load {load0[0]:.1f} → "
          f"{record['loadavg_end'][0]:.1f} on {record['cpus']} CPUs")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(record, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
