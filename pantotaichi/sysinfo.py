"""Machine and package description (for `pantotaichi info` and benchmark records)."""
from __future__ import annotations

import os
import platform


def system_info() -> dict:
    from importlib.metadata import PackageNotFoundError, version
    vers = {}
    for pkg in ("pantotaichi", "taichi", "numpy", "scipy", "rerun-sdk", "mcap", "typer"):
        try:
            vers[pkg] = version(pkg)
        except PackageNotFoundError:
            vers[pkg] = "not installed"
    return {"version": vers["pantotaichi"], "python": platform.python_version(),
            "machine": f"{platform.machine()} {platform.processor() or ''}".strip(),
            "cpu_count": os.cpu_count(), "platform": platform.platform(),
            "engines": ["taichi", "numpy", "reference"], "packages": vers}
