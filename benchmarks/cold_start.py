"""What a user on a fresh machine waits for (issue 16, item 6): every case on an empty cache.

Each case runs in its own process with Taichi's offline cache (``TI_OFFLINE_CACHE_FILE_PATH``)
and pantotaichi's stability store (``PANTOTAICHI_CACHE_DIR``) pointed at empty folders of a
temporary directory, then (``--warm``) once more on the caches the first run filled:

* ``compile_scalar`` / ``compile_cold`` / ``compile_lanes``: ``pantotaichi run --speed 120``
  with ``PANTOTAICHI_LAYOUT=scalar`` / ``cold`` / ``lanes``: the cold compile of each tier
  (``engines/lanetiers.py``: W = 1; W = 4 with Taichi's CFG optimisation off; W = 8)
  (``compile_s``, the first launch, from ``Result.meta``);
* ``run``: ``pantotaichi run --speed 120`` (layout ``auto``);
* ``sweep_256`` / ``sweep_1024``: ``pantotaichi sweep`` of 256 / 1024 instances (kb × cb,
  16 × 16 / 32 × 32; the line's 5 s protocol, 2 s of it simulated);
* ``reproduce``: ``pantotaichi reproduce`` (budget and figures included) with ``--seeds``
  as given (default 1 and the CLI's default 16).

Every ``engines.simulate`` call of a case is logged (layout, lanes, tier, instances,
compile_s, kernel seconds), so the record says which tier ``auto`` chose and what the compile
cost. Where ``auto`` started the fast tier's compile in the background
(``engines/precompile.py``), ``--background wait`` (the default) waits for it before the warm
repeat and records its wall time and the worker's own report (its compile CPU seconds, which
the case's CPU seconds do not contain); ``off`` sets ``PANTOTAICHI_BACKGROUND_COMPILE=0``;
``nowait`` repeats at once.
Wall and CPU seconds (the child's user + system time, all its threads) are both recorded,
with the load average before and after each case: on a shared machine the CPU seconds are
the comparable number.

    nice python benchmarks/cold_start.py [--cases run,sweep_256,...] [--seeds 1,16] [--warm] \
        [--background wait|nowait|off] [--out benchmarks/data/cold_start_<date>.json]
"""
from __future__ import annotations

import argparse
import datetime
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PROBE = """
import json, os, sys
import pantotaichi.engines as engines
_simulate, _log = engines.simulate, os.environ["COLD_START_LOG"]
def simulate(model, *args, **kw):
    results = _simulate(model, *args, **kw)
    meta = results[0].meta if results else {}
    with open(_log, "a") as fh:
        fh.write(json.dumps({"n": model.n_instances, "t_end": model.timeline.t_end, "layout": meta.get("layout"),
                             "lanes": meta.get("lanes"), "tier": meta.get("tier"), "compile_s": meta.get("compile_s"),
                             "kernel_wall_s": meta.get("wall_s"), "kernel_cpu_s": meta.get("cpu_s")}) + "\\n")
    return results
engines.simulate = simulate
from pantotaichi_cli.main import main
main(sys.argv[1:])
"""
SWEEP = ["sweep", "--set", "kb=2500:4500:16", "--set", "cb=60:100:16", "--json"]
CASES = {
    "compile_scalar": (["run", "--speed", "120", "--json"], {"PANTOTAICHI_LAYOUT": "scalar"}),
    "compile_cold": (["run", "--speed", "120", "--json"], {"PANTOTAICHI_LAYOUT": "cold"}),
    "compile_lanes": (["run", "--speed", "120", "--json"], {"PANTOTAICHI_LAYOUT": "lanes"}),
    "run": (["run", "--speed", "120", "--json"], {}),
    "sweep_256": (SWEEP, {}),
    "sweep_1024": (["sweep", "--set", "kb=2500:4500:32", "--set", "cb=60:100:32", "--json"], {}),
}


def _loadavg() -> float:
    return round(os.getloadavg()[0], 2)


def run_case(name: str, args: list, env_extra: dict, caches: Path, work: Path) -> dict:
    """One process of the CLI with the caches in ``caches``; wall, CPU, the launches' log."""
    log = work / f"{name}-{time.monotonic_ns()}.jsonl"
    env = dict(os.environ, TI_OFFLINE_CACHE_FILE_PATH=str(caches / "taichi"),
               PANTOTAICHI_CACHE_DIR=str(caches / "pantotaichi"), COLD_START_LOG=str(log),
               OPENBLAS_NUM_THREADS="1", TI_SKIP_VERSION_CHECK="ON", **env_extra)
    if "PANTOTAICHI_LAYOUT" not in env_extra:
        env.pop("PANTOTAICHI_LAYOUT", None)          # the auto layout, whatever this shell says
    load0, before = _loadavg(), resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-c", PROBE, *args], cwd=work, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    launches = [json.loads(line) for line in log.read_text().splitlines()] if log.exists() else []
    rec = {"case": name, "args": args, "env": env_extra, "rc": p.returncode, "wall_s": round(wall, 2),
           "cpu_s": round(cpu, 2), "load_before": load0, "load_after": _loadavg(), "launches": len(launches),
           "layouts": sorted({f"{x.get('tier') or x['layout']} (W = {x['lanes']})" for x in launches}),
           "compile_s": round(sum(x["compile_s"] or 0.0 for x in launches), 2),
           "first_compile_s": round(launches[0]["compile_s"] or 0.0, 2) if launches else None,
           "kernel_cpu_s": round(sum(x["kernel_cpu_s"] or 0.0 for x in launches), 2),
           "by_launch": launches}
    if p.returncode != 0:
        rec["stderr_tail"] = p.stderr[-2000:]
    return rec


def stop_background(caches: Path) -> int | None:
    """End a background compile still running in ``caches`` (before its folder is removed):
    SIGTERM to the pid in its lock; that pid, or None."""
    import signal
    lock = caches / "taichi" / "pantotaichi-lanes" / "background.lock"
    try:
        pid = int(lock.read_text().strip())
        os.kill(pid, signal.SIGTERM)
    except (OSError, ValueError):
        return None
    for _ in range(100):
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            break
        time.sleep(0.1)
    return pid


def wait_background(caches: Path, timeout: float) -> dict | None:
    """Wait for a background compile in ``caches`` to end (its lock gone); its wall wait and
    the worker's report (a JSON line in ``background.log``), or None when none was started."""
    folder = caches / "taichi" / "pantotaichi-lanes"
    log, lock = folder / "background.log", folder / "background.lock"
    if not log.exists() and not lock.exists():
        return None
    t0 = time.perf_counter()
    while lock.exists() and time.perf_counter() - t0 < timeout:
        time.sleep(1.0)
    reports = [json.loads(x) for x in log.read_text().splitlines() if x.startswith("{")] if log.exists() else []
    return {"waited_s": round(time.perf_counter() - t0, 1), "finished": not lock.exists(), "reports": reports,
            "markers": sorted(p.name for p in folder.iterdir() if len(p.name) == 24)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default="compile_scalar,compile_cold,compile_lanes,run,sweep_256,reproduce")
    ap.add_argument("--seeds", default="1,16", help="--seeds of the reproduce cases")
    ap.add_argument("--warm", action="store_true", help="repeat each case on the caches it filled")
    ap.add_argument("--background", default="wait", choices=("wait", "nowait", "off"),
                    help="the fast tier's background compile: wait for it before the warm repeat, repeat at once, or off")
    ap.add_argument("--background-timeout", type=float, default=1200.0)
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    cases = dict(CASES)
    for s in args.seeds.split(","):
        cases[f"reproduce_seeds{s}"] = (["reproduce", "--seeds", s, "--json", "--out", "reproduction"], {})
    wanted = [c for c in args.cases.split(",") if c]
    names = [n for n in cases if any(n == w or (w == "reproduce" and n.startswith("reproduce")) for w in wanted)]
    records = []
    with tempfile.TemporaryDirectory(prefix="cold-start-") as tmp:
        for name in names:
            caches, work = Path(tmp) / name / "caches", Path(tmp) / name / "work"
            work.mkdir(parents=True)
            cli_args, env_extra = cases[name]
            if args.background == "off":
                env_extra = dict(env_extra, PANTOTAICHI_BACKGROUND_COMPILE="0")
            for state in ("cold", "warm") if args.warm else ("cold",):
                rec = run_case(name, cli_args, env_extra, caches, work)
                rec["cache"] = state
                if state == "cold" and args.background == "wait":
                    rec["background"] = wait_background(caches, args.background_timeout)
                    if rec["background"]:
                        print(f"{name:22s} background compile: waited {rec['background']['waited_s']} s, "
                              f"{rec['background']['reports']}", flush=True)
                records.append(rec)
                if state == ("warm" if args.warm else "cold"):
                    rec["background_stopped"] = stop_background(caches)
                print(f"{name:22s} {state}: {rec['wall_s']:7.1f} s wall {rec['cpu_s']:7.1f} s CPU, "
                      f"compile {rec['compile_s']:6.1f} s, {rec['launches']} launches {', '.join(rec['layouts'])}, "
                      f"load {rec['load_before']}→{rec['load_after']}, rc {rec['rc']}", flush=True)
    import platform
    doc = {"date": datetime.date.today().isoformat(), "machine": platform.processor() or platform.machine(),
           "cpus": os.cpu_count(), "python": platform.python_version(), "records": records}
    out = Path(args.out) if args.out else ROOT / "benchmarks" / "data" / f"cold_start_{doc['date']}.json"
    out.write_text(json.dumps(doc, indent=1) + "\n")
    print(f"wrote {out}")
    return 0 if all(r["rc"] == 0 for r in records) else 1


if __name__ == "__main__":
    sys.exit(main())
