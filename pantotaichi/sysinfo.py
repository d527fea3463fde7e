"""Machine and package description (for `pantotaichi info` and benchmark records)."""
from __future__ import annotations

import os
import platform

from .config import ENGINES


def system_info() -> dict:
    from importlib.metadata import PackageNotFoundError, version
    vers = {}
    for pkg in ("pantotaichi", "taichi", "numpy", "scipy", "rerun-sdk", "mcap", "typer"):
        try:
            vers[pkg] = version(pkg)
        except PackageNotFoundError:
            vers[pkg] = "not installed"
    return {"version": vers["pantotaichi"], "python": platform.python_version(),
            "backends": available_backends(),
            "machine": f"{platform.machine()} {_cpu_model()}".strip(),
            "cpu_count": os.cpu_count(), "platform": platform.platform(),
            "engines": list(ENGINES), "packages": vers}


def available_backends() -> list:
    """Taichi backends usable here: the CPU always, devices whose driver loads."""
    out = ["cpu"]
    try:
        import contextlib
        import io
        with contextlib.redirect_stderr(io.StringIO()):
            from taichi._lib import core
            for name in ("cuda", "vulkan"):        # probing opengl/metal crashes headless hosts
                if getattr(core, f"with_{name}")():
                    out.append(name)
    except Exception:   # a broken driver must not break `info`
        pass
    return out


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or ""
