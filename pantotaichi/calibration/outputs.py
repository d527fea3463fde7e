"""The files of a calibration, written atomically into ``--out DIR``.

Everything is written into a temporary sibling folder first and moved into place only when
every file is complete: a new (or empty) ``DIR`` is that folder renamed in one step; into a
``DIR`` that already holds files, each file is moved with ``os.replace``. An error or
Ctrl-C before that leaves ``DIR`` as it was. Files: ``calibration.json`` (the whole result), ``calibrated.toml``
(the calibrated parameter set, ready for ``--params``), ``residuals.csv`` (one row per
measured statistic), ``candidates.csv`` (every evaluated candidate) and ``profile.png``.
"""
from __future__ import annotations

import csv
import json
import os
import shutil
import tempfile
from pathlib import Path

from ..io.jsondata import jsonable
from ..io.paths import check_writable
from ..params import to_toml
from .figures import profile_figure

FILES = ("calibration.json", "calibrated.toml", "residuals.csv", "candidates.csv", "profile.png")
_RESIDUAL_COLUMNS = ("case", "statistic", "unit", "measured", "weight", "tolerance", "scale", "side", "model_mean",
                     "seed_spread", "seed_min", "seed_max", "rel_error", "seeds_met", "per_seed")


def check_out_dir(out_dir) -> Path:
    """``out_dir`` as a Path once it is clear the outputs can be written (before anything runs)."""
    out = Path(out_dir).resolve()
    if out.exists() and not out.is_dir():
        raise OSError(f"--out {out_dir} exists and is not a directory")
    if not out.parent.is_dir():
        raise OSError(f"cannot write {out_dir}: directory {out.parent} does not exist")
    check_writable(out.parent / f".{out.name}.probe")     # the staging folder's home
    if out.is_dir():
        check_writable(out / FILES[0])
    return out


def params_toml(result) -> str:
    """The calibrated parameter file: a header with the calibration's summary, then ``to_toml``."""
    head = [f"# Calibrated by `pantotaichi calibrate` on {result.setup.targets.source} "
            f"({result.setup.objective} J = {100 * result.J:.2f} %, worst {100 * result.best.J('worst'):.2f} %)"]
    for name, v in result.values().items():
        head.append(f"#   {name} = {v!r}")
    return "\n".join(head) + "\n" + to_toml(result.params) + "\n"


def write_outputs(result, out_dir) -> dict:
    """Write every file of :data:`FILES` into ``out_dir`` atomically; {name: path}."""
    out = check_out_dir(out_dir)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=out.parent))
    try:
        _umask = os.umask(0)
        os.umask(_umask)
        os.chmod(tmp, 0o777 & ~_umask)    # mkdtemp's 0700 would become the output folder's mode
        data = jsonable(result.as_dict())
        (tmp / "calibration.json").write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
        (tmp / "calibrated.toml").write_text(params_toml(result), encoding="utf-8")
        _write_csv(tmp / "residuals.csv", _RESIDUAL_COLUMNS, result.residuals())
        _write_candidates(tmp / "candidates.csv", data["candidates"], [f.name for f in result.setup.free])
        profile_figure(result, tmp / "profile.png")
        if not out.exists() or not any(out.iterdir()):
            os.replace(tmp, out)          # rename(2) replaces an empty directory in one step
        else:
            for name in FILES:
                os.replace(tmp / name, out / name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return {name: str(out / name) for name in FILES}


def _write_csv(path: Path, columns, rows) -> None:
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=columns, extrasaction="ignore")
        w.writeheader()
        for row in rows:
            w.writerow({k: (" ".join(f"{x:.6g}" for x in v) if isinstance(v, list) else v) for k, v in row.items()})


def _write_candidates(path: Path, cands: list, names: list) -> None:
    cols = ["index", "phase", *names, "J", "J_rms", "J_mean_max", "worst", "status"]
    rows = [{"index": i, "phase": c["phase"], **c["values"], "J": c["J"], "J_rms": c["J_rms"],
             "J_mean_max": c["J_mean_max"], "worst": c["worst"], "status": c["status"]} for i, c in enumerate(cands)]
    _write_csv(path, cols, rows)
