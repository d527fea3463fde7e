"""Live Rerun logging of a run: one ``on_chunk`` callback per recording.

Per logged instance ``i`` (entity ``/instance_000i``), on the ``sim_time`` timeline in
integer nanoseconds of simulated time:

* ``forces``: F1, F2 (rear, front) and F_Σ [N] (lumped: F and F_Σ);
* ``pitch``: φ4 [deg]; ``friction``: μ at each contact [-];
* ``line/deflection``: the contact wire along the line as a 2D strip, x [m] and
  displacement [mm] (negated: Rerun's 2D views point y down); ``line/strips``: the two
  contacts, on the wire at the contact positions s_i;
* ``parameters`` (static): the instance's spec as AnyValues and a Markdown table.

Data goes out with ``send_columns`` (one call per entity and chunk; row-wise ``log`` is
~50x slower, NOTES-API), so a connected viewer updates while the engine runs.
"""
from __future__ import annotations

import os
import uuid
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from .paths import DEFAULT_DIR, check_writable, partial_path

VIEWER_MODES = ("none", "save", "serve", "spawn")
APPLICATION_ID = "pantotaichi"
MM = 1e3   # displayed deflection unit: millimetres per metre
_STRIP_COLORS = [[230, 60, 60], [250, 170, 30]]   # rear, front


def entity(key: int, name: str = "") -> str:
    return f"/instance_{key:04d}" + (f"/{name}" if name else "")


def parse_instances(text: str | None, n_instances: int) -> list:
    """``"0,3,7"`` → [0, 3, 7]; ``None``/``""`` → the first instance only; ``"all"`` → all."""
    if not text:
        return [0]
    if text.strip() == "all":
        return list(range(n_instances))
    try:
        keys = sorted({int(v) for v in text.split(",") if v.strip()})
    except ValueError:
        raise ValueError(f"--log-instances expects comma-separated integers, got {text!r}") from None
    bad = [k for k in keys if not 0 <= k < n_instances]
    if bad or not keys:
        raise ValueError(f"--log-instances {text!r}: instances are 0..{n_instances - 1}")
    return keys


def deflection_bounds(model) -> tuple:
    """Fixed 2D view bounds: x over the whole line [m], y around the static profile [mm].

    The margin of ±5 mm around the static sag holds the dynamic uplift seen in the runs of
    SPEC §5 (a few mm for a rigid line); y is negated like the logged data.
    """
    length = model.line.length
    static = -model.qc_start[:, 0::2] * MM
    return (0.0, float(length)), (float(static.min()) - 5.0, float(static.max()) + 5.0)


def default_blueprint(model, keys) -> rrb.Blueprint:
    """Force, pitch and friction time series beside the 2D deflection view."""
    x_range, y_range = deflection_bounds(model)
    series = [rrb.TimeSeriesView(name=name, origin="/", contents=[entity(k, path) for k in keys])
              for name, path in (("strip forces [N]", "forces"), ("pitch φ4 [deg]", "pitch"),
                                 ("friction μ", "friction"))]
    line = rrb.Spatial2DView(name="deflection [mm] along the line [m]", origin="/",
                             contents=[entity(k, "line/**") for k in keys],
                             visual_bounds=rrb.VisualBounds2D(x_range=x_range, y_range=y_range))
    return rrb.Blueprint(rrb.Vertical(rrb.Horizontal(*series[:2]), rrb.Horizontal(series[2], line),
                                      row_shares=[3, 2]), collapse_panels=True)


def default_rrd_path(recording_id: str) -> Path:
    return DEFAULT_DIR / f"{recording_id}.rrd"


class RerunLogger:
    """Streams chunks of ``model``'s run to Rerun; call the object as ``on_chunk``.

    ``mode``: ``save`` (``.rrd`` at ``rrd_path``, default ``recordings/<id>.rrd``),
    ``serve`` (gRPC server, see :attr:`url`), ``spawn`` (native viewer, needs a display),
    ``none`` (nothing; the object still accepts chunks). ``keys``: instances to log.
    """

    def __init__(self, model, mode: str = "save", *, rrd_path=None, keys=None, recording_id=None,
                 grpc_port=None, params=None):
        if mode not in VIEWER_MODES:
            raise ValueError(f"unknown viewer mode {mode!r}; choose from {VIEWER_MODES}")
        self.model, self.mode = model, mode
        self.params = params     # EffectiveParams (label, origins) or None: the model's own set
        self.keys = [0] if keys is None else [int(k) for k in keys]
        if not self.keys or not all(0 <= k < model.n_instances for k in self.keys):
            raise ValueError(f"instances to log must be in 0..{model.n_instances - 1}, got {self.keys}")
        self.recording_id = recording_id or f"pantotaichi-{uuid.uuid4().hex[:12]}"
        self.rrd_path, self.url, self.rec = None, None, None
        if mode == "none":
            return
        self.rec = rr.RecordingStream(APPLICATION_ID, recording_id=self.recording_id)
        blueprint = default_blueprint(model, self.keys)
        if mode == "save":
            # written next to its final path and renamed by close(): no half-written .rrd
            self.rrd_path = check_writable(rrd_path or default_rrd_path(self.recording_id))
            self._tmp = partial_path(self.rrd_path)
            self.rec.save(self._tmp, default_blueprint=blueprint)
        elif mode == "serve":
            # Rerun allows CORS from "localhost" only; a viewer served on 127.0.0.1 needs this
            self.url = self.rec.serve_grpc(grpc_port=grpc_port, default_blueprint=blueprint,
                                           cors_allow_origin=["http://127.0.0.1:*"])
        else:
            self.rec.spawn(default_blueprint=blueprint)
        self.node_x = model.line.node_x
        self._log_static()

    def _log_static(self) -> None:
        k = self.model.n_contacts
        names = ["F1 rear", "F2 front", "F_total"] if k == 2 else ["F", "F_total"]
        mu_names = ["mu1 rear", "mu2 front"] if k == 2 else ["mu"]
        for key in self.keys:
            spec = self.model.specs[key].as_dict()
            self.rec.log(entity(key, "forces"), rr.SeriesLines(names=names), static=True)
            self.rec.log(entity(key, "pitch"), rr.SeriesLines(names=["phi4"]), static=True)
            self.rec.log(entity(key, "friction"), rr.SeriesLines(names=mu_names), static=True)
            # styles are static so each send_columns row carries geometry only; negative radii
            # are UI points (the view's x [m] and y [mm] scales differ)
            self.rec.log(entity(key, "line/deflection"),
                         rr.LineStrips2D.from_fields(radii=[-1.5], colors=[[70, 130, 230]]), static=True)
            self.rec.log(entity(key, "line/strips"),
                         rr.Points2D.from_fields(radii=[-6.0] * k, colors=_STRIP_COLORS[:k], draw_order=10.0,
                                                 labels=["rear", "front"][:k] if k == 2 else ["strip"]),
                         static=True)
            table = "\n".join(["| parameter | value |", "|---|---|"] + [f"| {n} | {v} |" for n, v in spec.items()])
            self.rec.log(entity(key, "parameters"), rr.TextDocument(table, media_type="text/markdown"),
                         rr.AnyValues(**spec, variant=self.model.variant), static=True)
        self._log_params()

    def _log_params(self) -> None:
        """The effective physical parameter set (a ready-to-use ``--params`` file) and its hash."""
        from ..params import EffectiveParams, to_toml
        eff = self.params if self.params is not None else EffectiveParams(self.model.params, "model")
        self.rec.log("params", rr.TextDocument(to_toml(eff), media_type="text/plain"),
                     rr.AnyValues(params_hash=eff.hash, params_label=eff.label), static=True)

    def __call__(self, chunk: dict) -> None:
        """Send one engine chunk (see ``pantotaichi.engines.common.ChunkEmitter``)."""
        if self.rec is None or len(chunk["t"]) == 0:
            return
        t = np.asarray(chunk["t"], np.float64)
        time = rr.TimeColumn("sim_time", duration=np.round(t * 1e9).astype("int64").astype("timedelta64[ns]"))
        for key in self.keys:
            force = np.asarray(chunk["strip_force"][key], np.float64)
            forces = np.concatenate([force, force.sum(axis=1, keepdims=True)], axis=1)
            self.rec.send_columns(entity(key, "forces"), indexes=[time], columns=rr.Scalars.columns(scalars=forces))
            self.rec.send_columns(entity(key, "pitch"), indexes=[time],
                                  columns=rr.Scalars.columns(scalars=np.degrees(chunk["pitch"][key])))
            self.rec.send_columns(entity(key, "friction"), indexes=[time],
                                  columns=rr.Scalars.columns(scalars=chunk["friction"][key]))
        if chunk.get("deflection") is not None and chunk.get("deflection_t") is not None:
            self._send_deflection(chunk, t)

    def _send_deflection(self, chunk: dict, t: np.ndarray) -> None:
        snap_t = np.asarray(chunk["deflection_t"], np.float64)
        if len(snap_t) == 0:
            return
        time = rr.TimeColumn("sim_time", duration=np.round(snap_t * 1e9).astype("int64").astype("timedelta64[ns]"))
        k = self.model.n_contacts
        for key in self.keys:
            y = -np.asarray(chunk["deflection"][key], np.float64) * MM            # (m, n_nodes)
            strips = np.stack([np.broadcast_to(self.node_x, y.shape), y], axis=2)  # (m, n_nodes, 2)
            if not np.isfinite(y).all():      # a sliding window's snapshot: NaN off the window
                strips = [s[np.isfinite(s[:, 1])] for s in strips]
            self.rec.send_columns(entity(key, "line/deflection"), indexes=[time],
                                  columns=rr.LineStrips2D.columns(strips=strips))
            # strip markers sit on the wire at the contact positions s_i of the snapshot time
            # (strip_height is in the pantograph frame, not the wire's)
            s = np.stack([np.interp(snap_t, t, chunk["contact_position"][key][:, j]) for j in range(k)], 1)
            h = np.stack([np.interp(s[m], self.node_x, y[m]) for m in range(len(snap_t))])
            pts = np.stack([s, h], axis=2).reshape(-1, 2)
            self.rec.send_columns(entity(key, "line/strips"), indexes=[time],
                                  columns=rr.Points2D.columns(positions=pts).partition([k] * len(snap_t)))

    def close(self) -> None:
        """Flush everything; a saved .rrd is complete at ``rrd_path`` afterwards.

        A ``serve`` sink keeps its gRPC server (and buffered data) up for late viewers
        until :meth:`stop` or until this logger is garbage-collected.
        """
        if self.rec is None:
            return
        self.rec.flush()
        if self.mode == "save":
            self.rec.disconnect()
            os.replace(self._tmp, self.rrd_path)
            self.rec = None

    def stop(self) -> None:
        """Shut a ``serve``/``spawn`` sink down (a saved recording is closed first)."""
        self.close()
        if self.rec is not None:
            self.rec.disconnect()
            self.rec = None

    def abort(self) -> None:
        """Stop logging after a failure; a saved recording's temporary file is removed."""
        if self.rec is not None and self.mode == "save":
            self.rec.disconnect()
            self._tmp.unlink(missing_ok=True)
        self.rec = None
