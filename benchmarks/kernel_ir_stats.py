"""Counts in the optimised LLVM IR of the ``advance`` kernel: where its loads and its scalar
and vector floating-point operations are (issue 15: the W = 8 kernel's extra CPU).

Get the IR of a checkout (a cold compile: empty cache folder; W = 8 costs 3–5 min of CPU):

    mkdir ir && cd ir && TI_OFFLINE_CACHE_FILE_PATH=$(mktemp -d) PYTHONPATH=CHECKOUT \\
        python ../benchmarks/kernel_ir_stats.py --dump --lanes 8

which runs the bench model once with ``print_kernel_llvm_ir_optimized`` (Taichi writes
``taichi_kernel_cpu_llvm_ir_optimized_NNNN.ll`` into the working folder). Then

    python benchmarks/kernel_ir_stats.py OLD.ll NEW.ll

prints, per file, for the innermost loops (LLVM's loop info, ``opt -passes='print<loops>'``)
the loads of pointers, of i32 (shapes) and of doubles, and for the whole task body the
floating-point multiplies, adds and subtracts by width (scalar ``double`` or ``<N x double>``).
Needs ``opt`` (LLVM ≥ 14) on the PATH.
"""
from __future__ import annotations

import argparse
import collections
import re
import subprocess
import sys

_LOOP = re.compile(r"\s*Loop at depth (\d+) containing: (.*)")
_BLOCK = re.compile(r"^([A-Za-z0-9._\-]+):")


def _blocks(body: str) -> dict:
    out, cur = {"allocs": []}, "allocs"
    for line in body.splitlines()[1:]:
        m = _BLOCK.match(line)
        if m:
            cur = m.group(1)
            out[cur] = []
        else:
            out[cur].append(line)
    return out


def stats(path: str) -> dict:
    """Load and f-op counts of the task body ``function_body`` of one ``.ll`` file."""
    text = open(path).read()
    body = re.search(r"^define internal void @function_body.*?^}", text, re.S | re.M).group(0)
    blocks = _blocks(body)
    info = subprocess.run(["opt", "-passes=print<loops>", "-disable-output", path], capture_output=True,
                          text=True, check=True).stderr
    loops = [(int(m.group(1)), set(re.findall(r"%([A-Za-z0-9._\-]+)", m.group(2))))
             for m in map(_LOOP.match, info.splitlines()) if m]
    inner = [b for d, b in loops if not any(o is not b and o < b for _, o in loops)]
    loads = collections.Counter()
    for names in inner:
        for name in names:
            for line in blocks.get(name, []):
                m = re.search(r"= load ([^,]+), ", line)
                if m:
                    ty = m.group(1).strip()
                    loads["ptr" if ty.endswith("*") else ("i32" if ty == "i32" else "double")] += 1
    fops = collections.Counter(f"{op} {ty}" for op, ty in
                               re.findall(r"= (fmul|fadd|fsub) (double|<\d+ x double>) ", body))
    return {"innermost_loops": len(inner), "innermost_loads": dict(loads), "fops": dict(sorted(fops.items()))}


def dump(lanes: int) -> None:
    """Run the bench model once in the layout of ``lanes`` with the optimised IR printed."""
    import taichi as ti
    init = ti.init
    ti.init = lambda *a, **kw: init(*a, **{**kw, "print_kernel_llvm_ir_optimized": True})
    from pantotaichi.bench import _model
    from pantotaichi.config import EngineConfig
    from pantotaichi.engines import simulate
    layout = "scalar" if lanes == 1 else "lanes"
    simulate(_model(16, 0.01), "taichi", EngineConfig(dt=1e-4, snapshot_every=0, layout=layout, lanes=lanes))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="*")
    ap.add_argument("--dump", action="store_true", help="write the IR of this PYTHONPATH's kernels here")
    ap.add_argument("--lanes", type=int, default=8)
    args = ap.parse_args()
    if args.dump:
        dump(args.lanes)
    for path in args.files:
        print(path, stats(path))
    return 0


if __name__ == "__main__":
    sys.exit(main())
