"""Sweep outputs: one flat row per instance, streamed to CSV / JSON, written atomically.

Rows are written chunk by chunk as the sweep runs, so memory does not grow with the
sweep; each file goes to a temporary file next to its target and is moved into place
with ``os.replace`` only when the sweep ends (or is interrupted with finished chunks),
so a reader never sees half a file and a failed run leaves nothing behind.
"""
from __future__ import annotations

import csv
import json
import math
import os
import tempfile

from pathlib import Path

from ..indices import ACCEPTANCE_KEYS, INDEX_KEYS
from ..io.jsondata import jsonable
from ..io.paths import check_writable
from ..params import KMH, to_toml

SPEC_COLUMNS = ("speed_kmh", "scenario", "friction_seed", "height_seed", "l0", "lk", "kb", "cb",
                "F0", "support_factor", "static_uplift")
INDEX_COLUMNS = INDEX_KEYS + ("pearson_pitch_diff", "xcorr_max", "xcorr_lag") + ACCEPTANCE_KEYS
ROW_COLUMNS = ("instance",) + SPEC_COLUMNS + ("status",) + INDEX_COLUMNS + ("divergence", "params_hash")
"""CSV columns: units speed_kmh [km/h], l0 lk [m], kb [N/m], cb [N s/m], F0 static_uplift
[N]; eta_phi [deg], eta_sigma max min mean std [N], eta_U [%], xcorr_lag [s]; the acceptance
summary (``indices.ACCEPTANCE_KEYS``: lp20_* [N] of the 20 Hz low-passed force, contact_loss_pct
[%], low_force_flag 1 when F_m − 3σ ≤ 0); then one column per shared-parameter axis
(``line.support_stiffness``, ``start_position_m`` ..., SI units)."""


def result_row(instance: int, spec, result) -> dict:
    """Flat row of one instance: its resolved spec (user units) and its SPEC §4 indices."""
    row = {"instance": instance, "speed_kmh": spec.speed / KMH}
    for key in SPEC_COLUMNS[1:]:
        row[key] = getattr(spec, key)
    row["status"] = result.status
    nan = float("nan")
    for key in INDEX_COLUMNS:
        row[key] = float(result.indices.get(key, nan))
    row["divergence"] = result.meta.get("divergence", "")
    row["poor_contact_risk"] = list(result.indices.get("poor_contact_risk", []))
    return row



class AtomicFile:
    """A text file written under a temporary name and moved into place on ``commit``."""

    def __init__(self, path):
        self.path = check_writable(path)
        fd, self.tmp = tempfile.mkstemp(prefix=f".{self.path.name}.", suffix=".part",
                                        dir=self.path.parent if str(self.path.parent) else ".")
        self.fh = os.fdopen(fd, "w", newline="", encoding="utf-8")

    def commit(self) -> None:
        self.fh.flush()
        os.fsync(self.fh.fileno())
        self.fh.close()
        os.replace(self.tmp, self.path)

    def abort(self) -> None:
        if not self.fh.closed:
            self.fh.close()
        if os.path.exists(self.tmp):
            os.unlink(self.tmp)


def params_path(csv_path) -> Path:
    """The parameter file written beside a CSV: ``out.csv`` → ``out.params.toml``."""
    p = Path(csv_path)
    return p.with_name(p.stem + ".params.toml")


class CsvSink:
    """Rows as CSV (columns :data:`ROW_COLUMNS` and the shared axes; NaN written as empty),
    and beside it the sweep's parameter set as a ready-to-use ``--params`` file (a CSV has
    no header to hold it; each row's ``params_hash`` names its set)."""

    def __init__(self, path, plan=None):
        shared = list(plan.shared_axes) if plan is not None else []
        self.file = AtomicFile(path)
        self.params_file = None
        try:
            if plan is not None:
                self.params_file = AtomicFile(params_path(path))
                self.params_file.fh.write(_params_text(plan))
        except BaseException:
            self.abort()
            raise
        self.writer = csv.DictWriter(self.file.fh, fieldnames=ROW_COLUMNS + tuple(shared), extrasaction="ignore")
        self.writer.writeheader()

    def write(self, rows: list) -> None:
        for row in rows:
            self.writer.writerow({k: ("" if isinstance(v, float) and not math.isfinite(v) else v)
                                  for k, v in row.items()})
        self.file.fh.flush()

    def finish(self, summary: dict) -> None:
        self.file.commit()
        if self.params_file is not None:
            self.params_file.commit()

    def abort(self) -> None:
        self.file.abort()
        if self.params_file is not None:
            self.params_file.abort()


def _params_text(plan) -> str:
    """The sweep's base parameter file, with its shared axes (if any) as a comment."""
    text = to_toml(plan.effective)
    if plan.shared_axes:
        axes = "; ".join(f"{n} = {plan.axes[n]}" for n in plan.shared_axes)
        text = f"# swept shared parameters (each row's params_hash names its set): {axes}\n" + text
    return text + "\n"


class JsonSink:
    """One JSON document ``{"sweep": ..., "instances": [...], "summary": ...}``, streamed.

    Writes to ``path`` atomically, or to an open text ``stream`` (stdout) as it goes.
    """

    def __init__(self, sweep: dict, path=None, stream=None):
        self.file = AtomicFile(path) if path is not None else None
        self.fh = self.file.fh if self.file is not None else stream
        self.first = True
        self.fh.write('{"sweep": ' + json.dumps(jsonable(sweep)) + ', "instances": [\n')

    def write(self, rows: list) -> None:
        for row in rows:
            self.fh.write(("" if self.first else ",\n") + json.dumps(jsonable(row)))
            self.first = False
        self.fh.flush()

    def finish(self, summary: dict) -> None:
        self.fh.write('\n], "summary": ' + json.dumps(jsonable(summary)) + "}\n")
        if self.file is not None:
            self.file.commit()
        else:
            self.fh.flush()

    def abort(self) -> None:
        if self.file is not None:
            self.file.abort()


class Sinks:
    """Several sinks driven together; ``abort`` removes every temporary file."""

    def __init__(self):
        self.items = []

    def add(self, factory, *args, **kwargs) -> None:
        """Open one more sink; if it fails, the ones already open are aborted."""
        try:
            self.items.append(factory(*args, **kwargs))
        except BaseException:
            self.abort()
            raise

    def write(self, rows: list) -> None:
        for s in self.items:
            s.write(rows)

    def finish(self, summary: dict) -> None:
        for s in self.items:
            s.finish(summary)

    def abort(self) -> None:
        for s in self.items:
            s.abort()


class ArchiveSink:
    """MCAP archive of the sweep (:mod:`pantotaichi.io.mcap_io`): the engine's histories
    stream in through ``writer.chunk_sink`` (see :func:`pantotaichi.sweep.run.run_sweep`) and every
    instance's indices sit in its done mark, so rows need not be written here. The
    header records the sweep's axes; each instance's metadata its spec and key (its
    index in the sweep)."""

    def __init__(self, path, plan):
        from ..io.mcap_io import ArchiveWriter
        s = plan.settings
        config = s.engine_config(archived=True) if s.engine != "reference" else None
        self.writer = ArchiveWriter(path, params=plan.params, variant=s.variant, timeline=s.timeline(),
                                    engine=s.engine, config=config, elements_per_span=s.elements_per_span,
                                    n_planned=plan.n_instances,
                                    extra={"sweep": plan.describe(), "params_label": plan.effective.label})

    def write(self, rows: list) -> None:
        """Nothing to do: the writer already holds the chunk's histories and done marks."""

    def finish(self, summary: dict) -> None:
        self.writer.close(interrupted=bool(summary.get("interrupted")))

    def abort(self) -> None:
        self.writer.abort()
