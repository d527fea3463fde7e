"""Compare the Taichi kernel's throughput and compile time of two checkouts.

Runs ``pantotaichi bench --json`` of each checkout in its own subprocess (its own
``PYTHONPATH``), alternating old/new for ``--rounds`` rounds so that the load of a shared
machine hits both alike, and prints per ensemble size the medians, the per-round ratios
new/old of ``instance_seconds_per_second`` with their median and spread (min–max), and the
compile times (``compile_s`` of each run's first size: the one that compiles).

    python benchmarks/compare_bench.py OLD_DIR NEW_DIR [--n 256 --n 1024] [--rounds 3] [--cold]

``--cold``: every run gets an empty Taichi offline cache (compile from scratch); without it
the cache of each checkout is warm after its first run, so the compile time is the cache load.
The numpy baseline is not run (``--numpy-max-n 0``); the reference path's short run is.

``--cpu N``: also measure, per round and checkout, the process CPU time (all threads) of
the Taichi runs of N instances (min of 3 after a warm-up; bench's model): on a loaded
shared machine wall-clock throughput varies by ±30 % between identical runs, CPU time by ~1 %.
The probe reports the whole ``simulate`` call and the kernel's launch loop alone
(``Result.meta["cpu_s"]``); ``--cpu-layout`` = auto | scalar | lanes sets its layout
(``PANTOTAICHI_LAYOUT``), ``--cpu-only`` skips the bench runs.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

CLI = "import sys; sys.argv = ['pantotaichi'] + sys.argv[1:]; from cli.main import main; main()"
CPU_PROBE = """
import json, sys, time
from pantotaichi.bench import _model
from pantotaichi.config import EngineConfig
from pantotaichi.engines import simulate
n, duration = int(sys.argv[1]), float(sys.argv[2])
model = _model(n, duration)
cfg = EngineConfig(dt=1e-4, snapshot_every=0, steps_per_launch=5000)
simulate(model, "taichi", cfg)
cpu, kernel = [], []
for _ in range(3):
    c0 = time.process_time()
    meta = simulate(model, "taichi", cfg)[0].meta
    cpu.append(time.process_time() - c0)
    kernel.append(meta["cpu_s"])
print(json.dumps({"cpu_s_per_instance_second": min(cpu) / (n * duration),
                  "kernel_cpu_s_per_instance_second": min(kernel) / (n * duration), "layout": meta["layout"]}))
"""


def _run(checkout: str, args: list, cold: bool, layout: str | None = None) -> str:
    """stdout of ``python args`` run in ``checkout`` with that checkout on PYTHONPATH."""
    env = dict(os.environ, PYTHONPATH=os.path.abspath(checkout), TI_SKIP_VERSION_CHECK="ON",
               ENABLE_TAICHI_HEADER_PRINT="False")
    if layout:
        env["PANTOTAICHI_LAYOUT"] = layout
    with tempfile.TemporaryDirectory() as cache:
        if cold:
            env["TI_OFFLINE_CACHE_FILE_PATH"] = cache
        return subprocess.run([sys.executable] + args, cwd=checkout, env=env, capture_output=True, text=True,
                              check=True).stdout


def run_bench(checkout: str, sizes, duration: float, cold: bool) -> list:
    """Bench records of ``checkout`` (a list of dicts, one per size). A bench that measures the
    full reference run and the f64 peak (newer checkouts) is told not to: only the kernel's
    throughput is compared here."""
    args = ["-c", CLI, "bench", "--json", "--numpy-max-n", "0", "--duration", str(duration)]
    if "--reference-full" in _run(checkout, ["-c", CLI, "bench", "--help"], False):
        args += ["--no-reference-full", "--no-peak"]
    for n in sizes:
        args += ["--n", str(n)]
    out = _run(checkout, args, cold)
    return json.loads(out[out.index("["):])


def run_cpu_probe(checkout: str, n: int, duration: float = 0.1, layout: str | None = None) -> dict:
    """CPU seconds (all threads) per simulated instance-second of ``checkout``'s Taichi engine:
    ``cpu_s_per_instance_second`` (the whole ``simulate``), ``kernel_cpu_s_per_instance_second``
    (its launch loop; older checkouts without it: None) and the ``layout`` that ran."""
    out = _run(checkout, ["-c", CPU_PROBE, str(n), str(duration)], False, layout)
    rec = json.loads(out[out.index("{"):])
    return {"cpu_s_per_instance_second": rec["cpu_s_per_instance_second"],
            "kernel_cpu_s_per_instance_second": rec.get("kernel_cpu_s_per_instance_second"),
            "layout": rec.get("layout")}


def _spread(values) -> str:
    return f"{min(values):.3f}–{max(values):.3f}"


def report(sizes, runs: dict) -> None:
    """Print the ratio table from ``runs[label]`` = list over rounds of bench record lists."""
    if runs["old"]:
        print(f"{'N':>6} {'old inst-s/s':>13} {'new inst-s/s':>13} {'ratio median':>13} {'spread':>13}  per round")
    for i, n in enumerate(sizes if runs["old"] else ()):
        old = [r[i]["instance_seconds_per_second"] for r in runs["old"]]
        new = [r[i]["instance_seconds_per_second"] for r in runs["new"]]
        ratios = [b / a for a, b in zip(old, new)]
        print(f"{n:>6} {statistics.median(old):>13.2f} {statistics.median(new):>13.2f} "
              f"{statistics.median(ratios):>13.3f} {_spread(ratios):>13}  " + " ".join(f"{x:.3f}" for x in ratios))
    if runs["old"]:
        old_c = [r[0]["compile_s"] for r in runs["old"]]
        new_c = [r[0]["compile_s"] for r in runs["new"]]
        print(f"compile s (first size): old median {statistics.median(old_c):.2f} ({_spread(old_c)}), "
              f"new median {statistics.median(new_c):.2f} ({_spread(new_c)})")
    for key, what in (("cpu_s_per_instance_second", "whole simulate"),
                      ("kernel_cpu_s_per_instance_second", "kernel launch loop")):
        old = [r[key] for r in runs.get("cpu_old", []) if r[key] is not None]
        new = [r[key] for r in runs.get("cpu_new", []) if r[key] is not None]
        if old and len(old) == len(new):
            ratios = [b / a for a, b in zip(old, new)]
            print(f"CPU s per instance-second, {what} ({runs['cpu_new'][0]['layout']}): old median "
                  f"{statistics.median(old):.4f}, new median {statistics.median(new):.4f}; ratio new/old median "
                  f"{statistics.median(ratios):.3f} (spread {_spread(ratios)}; rounds "
                  + " ".join(f"{x:.3f}" for x in ratios) + ")")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("--n", type=int, action="append", help="ensemble sizes (repeat); default 256 1024")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--duration", type=float, default=0.5, help="simulated running time per measurement [s]")
    ap.add_argument("--cold", action="store_true", help="empty Taichi offline cache for every run")
    ap.add_argument("--cpu", type=int, metavar="N", help="also the CPU-time probe with N instances")
    ap.add_argument("--cpu-layout", choices=["auto", "scalar", "lanes"], help="layout of the CPU probe")
    ap.add_argument("--cpu-only", action="store_true", help="only the CPU probe (needs --cpu), no bench runs")
    ap.add_argument("--json", help="also write the raw records to this file")
    args = ap.parse_args(argv)
    sizes = args.n or [256, 1024]
    runs = {"old": [], "new": [], "cpu_old": [], "cpu_new": []}
    for k in range(args.rounds):
        order = [("old", args.old), ("new", args.new)] if k % 2 == 0 else [("new", args.new), ("old", args.old)]
        for label, checkout in order:
            if not args.cpu_only:
                runs[label].append(run_bench(checkout, sizes, args.duration, args.cold))
            if args.cpu:
                runs["cpu_" + label].append(run_cpu_probe(checkout, args.cpu, layout=args.cpu_layout))
            print(f"round {k + 1}: {label} done", file=sys.stderr, flush=True)
    report(sizes, runs)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(runs, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
