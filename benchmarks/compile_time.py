"""Cold compile time of the ``advance`` kernel, in a fresh process on an empty Taichi cache.

Each measurement runs in its own child process with ``TI_OFFLINE_CACHE_FILE_PATH`` pointed at
a new temporary folder (nothing cached), so the first launch compiles the kernel from
scratch. The child builds the bench model (adverse, 120 km/h, dt 0.1 ms; ``bench._model``),
runs a short ensemble in the chosen layout and reports:

- ``compile_s``: wall time of the compile (``Result.meta["compile_s"]``: kernel build and the
  first launch);
- ``compile_cpu_s``: process CPU time of the first ``simulate`` call less the CPU of its run
  (all threads; the honest number on a shared machine);
- ``digest``: SHA-256 of every instance's histories of that run (forces, pitch, heights,
  positions, friction), equal across layouts and options only when the results are bitwise
  equal (docs/scheme.md, fast math off);
- with ``--rate-n N``: the warm rate of the same kernel on N instances (median of
  ``--repeat`` runs of ``--duration`` s of running), wall and per CPU second.

Taichi compile options (``--option name=value``, repeatable) are added to the engine's own
``ti.init`` arguments (``taichi_engine.init_backend``), e.g. ``--option cfg_optimization=False``.

    python benchmarks/compile_time.py --layout lanes --lanes 4 [--option opt_level=1] \\
        [--rate-n 256] [--repeat 3] [--profile]
"""
from __future__ import annotations

import argparse
import ast
import contextlib
import json
import os
import subprocess
import sys
import tempfile

CHILD = """
import hashlib, json, statistics, sys, time
import numpy as np
import taichi as ti
args = json.loads(sys.argv[1])
_init = ti.init
ti.init = lambda *a, **kw: _init(*a, **{**kw, **args["options"]})   # the engine's arguments, these win
from pantotaichi.bench import _model
from pantotaichi.config import EngineConfig
from pantotaichi.engines import simulate
layout = "auto" if args["layout"] == "cold" else args["layout"]   # cold: PANTOTAICHI_LAYOUT=cold
cfg = EngineConfig(dt=1e-4, snapshot_every=0, steps_per_launch=5000, layout=layout, lanes=args["lanes"])
model = _model(args["n"], args["run_s"])
cpu0 = time.process_time()
res = simulate(model, "taichi", cfg)
cpu = time.process_time() - cpu0 - res[0].meta["cpu_s"]
h = hashlib.sha256()
for r in res:
    for a in (r.strip_force, r.pitch, r.strip_height, r.contact_position, r.friction):
        h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
out = {"compile_s": res[0].meta["compile_s"], "compile_cpu_s": cpu, "digest": h.hexdigest()[:16],
       "layout": res[0].meta["layout"], "lanes": res[0].meta["lanes"], "tier": res[0].meta.get("tier")}
if args["rate_n"]:
    big = _model(args["rate_n"], args["duration"])
    sim = big.n_instances * args["duration"]
    simulate(big, "taichi", cfg)                         # warm: arrays, caches
    metas = [simulate(big, "taichi", cfg)[0].meta for _ in range(args["repeat"])]
    out.update(rate_n=args["rate_n"], rate=sim / statistics.median(m["wall_s"] for m in metas),
               cpu_rate=sim / statistics.median(m["cpu_s"] for m in metas))
print("RESULT " + json.dumps(out), flush=True)
if args["profile"]:
    ti.profiler.print_scoped_profiler_info()
"""


def _value(text: str):
    """``False`` / ``3`` / ``1.5`` / a string, from the text after ``=``."""
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return text


def measure(layout: str, lanes: int, options: dict, *, n: int = 16, run_s: float = 0.01, rate_n: int = 0,
            duration: float = 0.5, repeat: int = 3, profile: bool = False, cache: str | None = None) -> dict:
    """One cold compile (and optional warm rate) in a fresh process on an empty cache
    (``cache``: this folder instead, kept: a second call loads the kernel from it)."""
    args = dict(layout=layout, lanes=lanes, options=options, n=n, run_s=run_s, rate_n=rate_n,
                duration=duration, repeat=repeat, profile=profile)
    with (contextlib.nullcontext(cache) if cache else tempfile.TemporaryDirectory(prefix="ti-cold-")) as cache:
        env = dict(os.environ, TI_OFFLINE_CACHE_FILE_PATH=cache, TI_SKIP_VERSION_CHECK="ON",
                   ENABLE_TAICHI_HEADER_PRINT="False", PANTOTAICHI_LAYOUT="cold" if layout == "cold" else "auto",
                   PANTOTAICHI_BACKGROUND_COMPILE="0")
        proc = subprocess.run([sys.executable, "-c", CHILD, json.dumps(args)], env=env, capture_output=True,
                              text=True, check=False)
    if proc.returncode != 0:
        return {"layout": layout, "lanes": lanes, "options": options, "error": proc.stderr.strip()[-2000:]}
    lines = proc.stdout.splitlines()
    out = json.loads(next(x for x in lines if x.startswith("RESULT "))[7:])
    out["options"] = options
    if profile:
        out["profile"] = proc.stdout[proc.stdout.rfind("RESULT "):].split("\n", 1)[-1] + proc.stderr
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--layout", default="lanes", choices=("scalar", "lanes", "cold"),
                    help="cold: the cold tier of engines/lanetiers.py (W = 4, CFG optimisation off for that kernel only)")
    ap.add_argument("--lanes", type=int, default=8)
    ap.add_argument("--option", action="append", default=[], help="Taichi init option name=value (repeat)")
    ap.add_argument("--n", type=int, default=16, help="instances of the compile run")
    ap.add_argument("--rate-n", type=int, default=0, help="also measure the warm rate on this many instances")
    ap.add_argument("--duration", type=float, default=0.5, help="simulated running time of a rate run [s]")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--profile", action="store_true", help="print Taichi's scoped profiler (compile passes)")
    ap.add_argument("--cache", help="use (and keep) this offline-cache folder instead of an empty temporary one")
    args = ap.parse_args()
    options = dict((k, _value(v)) for k, v in (o.split("=", 1) for o in args.option))
    rec = measure(args.layout, args.lanes, options, n=args.n, rate_n=args.rate_n, duration=args.duration,
                  repeat=args.repeat, profile=args.profile, cache=args.cache)
    if "profile" in rec:
        print(rec.pop("profile"))
    print(json.dumps(rec))


if __name__ == "__main__":
    main()
