"""Write the golden file of the short protocol's headline numbers (tests/test_golden.py).

    python tests/data/make_golden.py            # rewrites tests/data/reproduce_quick.json

The file holds ``results``: what ``pantotaichi reproduce --quick --json --no-figures``
prints (every table, the sensitivity ranking, the optimisation, the budget, the spare-length
rows, the direction statements, the parameter set and its hash), less the keys that are not
results: timings and the report's path (:data:`NOT_RESULTS`); and ``environment``: what the
bits of those numbers depend on besides the code (:func:`environment`). Regenerate it only
for a change that is meant to move the numbers (the physics, a parameter default, the
protocol), and say so in the commit; a refactor must leave it as it is.
"""
from __future__ import annotations

import json
import os
import platform
import sys
import tempfile
from pathlib import Path

GOLDEN = Path(__file__).with_name("reproduce_quick.json")
COMMAND = ["reproduce", "--quick", "--json", "--no-figures", "--seeds", "1"]
NOT_RESULTS = {"wall_s", "step_wall_s", "report", "compile_s", "kernel_s", "cpu_s"}
"""Keys left out at any depth: seconds of this machine and paths (benchmarks/compare_json.py
ignores the same)."""


def strip(doc):
    """``doc`` without the :data:`NOT_RESULTS` keys, at any depth."""
    if isinstance(doc, dict):
        return {k: strip(v) for k, v in doc.items() if k not in NOT_RESULTS}
    if isinstance(doc, list):
        return [strip(v) for v in doc]
    return doc


def environment() -> dict:
    """What the last bits of the results depend on besides the code: the Python, numpy,
    scipy and Taichi builds, the C library, and the CPU (Taichi's LLVM and numpy's SIMD
    dispatch compile for its features; OpenBLAS picks its kernels by it, or by
    ``OPENBLAS_CORETYPE``). Not the thread count or the layout: they change no bit."""
    import numpy
    import scipy
    import taichi
    cpu = {}
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = line.partition(":")
            if key.strip() in ("model name", "flags") and key.strip() not in cpu:
                cpu[key.strip()] = value.strip()
    except OSError:
        pass
    return {"python": platform.python_version(), "numpy": numpy.__version__, "scipy": scipy.__version__,
            "taichi": ".".join(map(str, taichi.__version__)), "libc": " ".join(platform.libc_ver()), "machine": platform.machine(),
            "cpu": cpu.get("model name", platform.processor()),
            "cpu_flags": " ".join(sorted(cpu.get("flags", "").split())),
            "openblas_coretype": os.environ.get("OPENBLAS_CORETYPE", "")}


def golden_document() -> dict:
    """A fresh run of :data:`COMMAND` (in this process, through the CLI), stripped."""
    from typer.testing import CliRunner
    from pantotaichi_cli.main import app
    with tempfile.TemporaryDirectory() as out:
        res = CliRunner().invoke(app, [*COMMAND, "--out", out])
        if res.exit_code != 0:
            raise RuntimeError(f"pantotaichi {' '.join(COMMAND)} failed ({res.exit_code}):\n{res.output}")
        return strip(json.loads(res.stdout))


def main() -> int:
    doc = {"environment": environment(), "results": golden_document()}
    GOLDEN.write_text(json.dumps(doc, indent=1, sort_keys=True, ensure_ascii=False) + "\n", encoding="utf-8")
    print(f"wrote {GOLDEN}")
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
    sys.exit(main())
