"""MCAP archives of runs and sweeps: one file, per-instance ROS 2 CDR channels, zstd chunks.

Layout (format 1), for instance key ``i`` (its index in the sweep):

* metadata ``pantotaichi``: package version, engine, requested backend, dt, precision,
  variant, timeline, the full parameter set and the engine settings (JSON values);
* metadata ``instance`` (one per instance): key, spec, seeds, node positions [m];
* ``/instance_000i/contact`` (``pantotaichi/msg/ContactSample``, one per output sample):
  t [s], φ4 [rad], F_Σ [N], F_i [N], y_si [m], s_i [m], μ_i;
* ``/instance_000i/deflection`` (``pantotaichi/msg/BeamDeflection``): beam snapshots [m],
  optionally decimated;
* ``/instance_000i/done`` (JSON): status, indices and run meta, written after the
  instance finished. Being a message it sits in the chunk stream *after* the instance's
  data, so a truncated file never holds a done mark without the data before it.

Log times are integer nanoseconds of simulated time. The file is written to a temporary
sibling and renamed on success; on KeyboardInterrupt it is finished (valid, with every
finished instance) and renamed, on any other error removed.

This module writes (and :mod:`.replay` reads); it does not run anything: the ensemble
runner feeds an archive through :class:`ArchiveFeed` (``pantotaichi.ensemble.run_archived``).
"""
from __future__ import annotations

import dataclasses
import datetime as _dt
import json
import os
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import numpy as np
from mcap.writer import CompressionType, Writer

from . import cdr
from ..params import params_hash
from .jsondata import jsonable
from .paths import check_writable, partial_path

FORMAT_VERSION = "1"
PROFILE = "ros2"
CHUNK_SIZE = 256 * 1024   # uncompressed bytes per MCAP chunk
LAYOUTS = ("auto", "samples", "blocks")
# mcap's Python writer costs ~7 µs per message (NOTES-API), which per-sample messages of a
# large sweep turn into a noticeable share of a fast engine's wall time
AUTO_BLOCKS_ABOVE = 16
_DONE_SCHEMA = json.dumps({"type": "object", "title": "pantotaichi instance_done", "properties": {
    "key": {"type": "integer"}, "status": {"type": "string"},
    "indices": {"type": "object"}, "meta": {"type": "object"}}}).encode()


def package_version() -> str:
    try:
        return version("pantotaichi")
    except PackageNotFoundError:  # running from a source tree that is not installed
        return "unknown"


def topic(key: int, kind: str) -> str:
    """Channel topic of one instance, e.g. ``/instance_0003/contact``."""
    return f"/instance_{key:04d}/{kind}"


def _dumps(obj) -> str:
    return json.dumps(jsonable(obj), sort_keys=True, allow_nan=False)


def _ns(t) -> np.ndarray:
    """Integer nanoseconds of simulated time [s] (NOTES-API: never float durations)."""
    return np.round(np.asarray(t, np.float64) * 1e9).astype(np.int64)


class ArchiveWriter:
    """Incremental MCAP writer; use as a context manager around the simulation.

    ``chunk_sink(model, keys)`` gives an ``on_chunk`` callback that writes every chunk as
    the engine produces it; ``mark_done(key, result)`` marks an instance finished;
    ``write_result`` writes a whole finished :class:`~pantotaichi.result.Result`.
    ``deflection_every``: keep every n-th beam snapshot (1 keeps all).
    ``layout``: ``samples`` (one message per output sample and snapshot: Foxglove plots the
    fields against time directly), ``blocks`` (one message per engine chunk and instance:
    ~100x fewer messages, for large sweeps) or ``auto`` (blocks above
    :data:`AUTO_BLOCKS_ABOVE` planned instances). Replay reads either.
    """

    def __init__(self, path, *, params, variant: str, timeline, engine: str, config=None,
                 elements_per_span=None, deflection_every: int = 1, n_planned=None, extra=None,
                 layout: str = "auto"):
        if deflection_every < 1:
            raise ValueError(f"deflection_every must be ≥ 1, got {deflection_every}")
        if layout not in LAYOUTS:
            raise ValueError(f"unknown archive layout {layout!r}; choose from {LAYOUTS}")
        if layout == "auto":
            layout = "blocks" if (n_planned or 0) > AUTO_BLOCKS_ABOVE else "samples"
        self.layout = layout
        self.path = check_writable(path)
        self.deflection_every = int(deflection_every)
        self.timeline = timeline
        self.done: dict = {}
        self._instances: set = set()
        self._channels: dict = {}
        self._schemas: dict = {}
        self._tmp = partial_path(self.path)
        self._file = open(self._tmp, "wb")
        try:
            self._start(params, variant, timeline, engine, config, elements_per_span=elements_per_span,
                        n_planned=n_planned, extra=extra)
        except BaseException:
            self.abort()
            raise

    def _start(self, params, variant, timeline, engine, config, *, elements_per_span, n_planned, extra):
        """MCAP header and the ``pantotaichi`` metadata record (JSON values)."""
        # 256 KiB chunks: a truncated file loses at most one chunk of (compressed) data
        self._mcap = Writer(self._file, chunk_size=CHUNK_SIZE, compression=CompressionType.ZSTD)
        self._mcap.start(profile=PROFILE, library=f"pantotaichi {package_version()}")
        cfg = dataclasses.asdict(config) if config is not None else {}
        header = {"format": FORMAT_VERSION, "version": package_version(), "engine": engine,
                  # the backend a taichi run asks for; the one it got is in each done mark
                  "backend": cfg.get("backend") if engine == "taichi" else engine, "dt": cfg.get("dt"),
                  "precision": cfg.get("precision", "f64"), "variant": variant,
                  "elements_per_span": elements_per_span, "n_planned": n_planned,
                  "deflection_every": self.deflection_every, "layout": self.layout,
                  "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
                  "timeline": timeline, "params": params, "params_hash": params_hash(params),
                  "engine_config": cfg, **(extra or {})}
        self._mcap.add_metadata("pantotaichi", {k: _dumps(v) for k, v in header.items()})

    @classmethod
    def for_model(cls, path, model, engine: str, config=None, **kw) -> "ArchiveWriter":
        """Writer whose header describes ``model`` (parameters, variant, timeline, mesh)."""
        return cls(path, params=model.params, variant=model.variant, timeline=model.timeline,
                   engine=engine, config=config, elements_per_span=model.meta.get("elements_per_span"),
                   n_planned=model.n_instances, **kw)

    # -- channels ---------------------------------------------------------------------------
    def _schema(self, name: str, encoding: str, text: bytes) -> int:
        if (name, text) not in self._schemas:
            self._schemas[(name, text)] = self._mcap.register_schema(name, encoding, text)
        return self._schemas[(name, text)]

    def _channel(self, key: int, kind: str, n_contacts: int = 0) -> int:
        if (key, kind) not in self._channels:
            blocks = self.layout == "blocks"
            if kind == "contact" and blocks:
                sid, enc = self._schema(cdr.CONTACT_BLOCK_TYPE, "ros2msg", cdr.CONTACT_BLOCK_SCHEMA), "cdr"
            elif kind == "contact":
                sid, enc = self._schema(cdr.CONTACT_TYPE, "ros2msg", cdr.contact_schema(n_contacts)), "cdr"
            elif kind == "deflection" and blocks:
                sid, enc = self._schema(cdr.DEFLECTION_BLOCK_TYPE, "ros2msg", cdr.DEFLECTION_BLOCK_SCHEMA), "cdr"
            elif kind == "deflection":
                sid, enc = self._schema(cdr.DEFLECTION_TYPE, "ros2msg", cdr.DEFLECTION_SCHEMA), "cdr"
            else:
                sid, enc = self._schema("pantotaichi.InstanceDone", "jsonschema", _DONE_SCHEMA), "json"
            self._channels[(key, kind)] = self._mcap.register_channel(topic(key, kind), enc, sid)
        return self._channels[(key, kind)]

    def add_instance(self, key: int, spec: dict, node_x, n_contacts: int, extra=None) -> None:
        """Metadata record of one instance (once per key): spec, seeds, node positions [m]."""
        if key in self._instances:
            return
        self._instances.add(key)
        data = {"key": key, "spec": spec, "n_contacts": n_contacts, "node_x": np.asarray(node_x),
                "seeds": {s: spec.get(s) for s in ("friction_seed", "height_seed")}, **(extra or {})}
        self._mcap.add_metadata("instance", {k: _dumps(v) for k, v in data.items()})

    def add_model_instances(self, model, keys, extra=None) -> None:
        node_x = model.line.node_x
        for i, key in enumerate(keys):
            self.add_instance(int(key), model.specs[i].as_dict(), node_x, model.n_contacts, extra)

    # -- data -------------------------------------------------------------------------------
    def _write(self, channel: int, t, payloads: list) -> None:
        for ns, data in zip(_ns(t).tolist(), payloads):
            self._mcap.add_message(channel, log_time=ns, data=data, publish_time=ns)

    def write_histories(self, key: int, t, arrays: dict, n_contacts: int) -> None:
        """Output samples of one instance: t (n,) [s]; pitch (n,), the rest (n, k)."""
        if len(t):
            rows = cdr.contact_rows(t, arrays, n_contacts)
            channel = self._channel(key, "contact", n_contacts)
            if self.layout == "blocks":
                self._write(channel, t[:1], [cdr.encode_contact_block(rows, n_contacts)])
            else:
                self._write(channel, t, cdr.encode_contact(rows))

    def write_deflection(self, key: int, t, y) -> None:
        """Beam snapshots of one instance: t (m,) [s], y (m, n_nodes) [m] (already decimated)."""
        if len(t):
            channel = self._channel(key, "deflection")
            if self.layout == "blocks":
                self._write(channel, t[:1], [cdr.encode_deflection_block(t, y)])
            else:
                self._write(channel, t, cdr.encode_deflection(t, y))

    def chunk_sink(self, model, keys=None, then=None, extra=None):
        """``on_chunk`` callback writing every chunk of ``model`` (instance i → ``keys[i]``).

        ``then(chunk)``, if given, is called afterwards (e.g. the Rerun logger); ``extra``:
        more metadata of each instance (e.g. its parameter-set hash in a shared sweep).
        """
        keys = list(range(model.n_instances)) if keys is None else [int(k) for k in keys]
        self.add_model_instances(model, keys, extra)
        seen = {"snapshots": 0}   # global snapshot index, for decimation across chunks

        def on_chunk(chunk):
            k = model.n_contacts
            snap_t = chunk.get("deflection_t")
            keep = None
            if chunk.get("deflection") is not None and snap_t is not None and len(snap_t):
                keep = (seen["snapshots"] + np.arange(len(snap_t))) % self.deflection_every == 0
                seen["snapshots"] += len(snap_t)
            for i, key in enumerate(keys):
                self.write_histories(key, chunk["t"], {c: chunk[c][i] for c in cdr.ARRAY_FIELDS + ("pitch",)}, k)
                if keep is not None:
                    self.write_deflection(key, np.asarray(snap_t)[keep], chunk["deflection"][i][keep])
            if then is not None:
                then(chunk)
        return on_chunk

    def mark_done(self, key: int, result) -> None:
        """Mark instance ``key`` finished: status, indices and run meta (JSON message)."""
        msg = {"key": int(key), "status": result.status, "indices": result.indices,
               "meta": result.meta, "n_samples": len(result.t)}
        ns = int(_ns(self.timeline.t_end))
        self._mcap.add_message(self._channel(int(key), "done"), log_time=ns,
                               data=_dumps(msg).encode(), publish_time=ns)
        self.done[int(key)] = result.status

    def write_result(self, key: int, result, node_x=None, decimate: bool = True, extra=None) -> None:
        """A whole finished result: instance metadata (``extra`` added), histories, snapshots,
        done mark."""
        k = result.strip_force.shape[1]
        spec = result.meta.get("spec", {})
        self.add_instance(int(key), spec, result.node_x if node_x is None else node_x, k, extra)
        if result.status == "ok":
            self.write_histories(key, result.t, {c: getattr(result, c) for c in cdr.ARRAY_FIELDS + ("pitch",)}, k)
            step = self.deflection_every if decimate else 1
            self.write_deflection(key, result.deflection_t[::step], result.deflection[::step])
        self.mark_done(key, result)

    # -- lifecycle --------------------------------------------------------------------------
    def close(self, interrupted: bool = False) -> Path:
        """Finish the MCAP (summary, index) and move it onto ``path``."""
        self._mcap.add_metadata("summary", {"finished": _dumps(sorted(self.done)),
                                            "interrupted": _dumps(interrupted)})
        self._mcap.finish()
        self._file.flush()
        os.fsync(self._file.fileno())
        self._file.close()
        os.replace(self._tmp, self.path)
        return self.path

    def abort(self) -> None:
        """Drop the temporary file: nothing half-written is left behind."""
        self._file.close()
        self._tmp.unlink(missing_ok=True)

    def feed(self, offset: int = 0, extra=None) -> "ArchiveFeed":
        """This archive as a sink of the ensemble runner (:class:`ArchiveFeed`)."""
        return ArchiveFeed(self, offset, extra)

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            self.close()
        elif issubclass(exc_type, KeyboardInterrupt):
            self.close(interrupted=True)   # keep every finished instance, then re-raise
        else:
            self.abort()
        return False


def write_results(path, model, results, *, engine=None, config=None, keys=None,
                  deflection_every: int = 1, layout: str = "auto") -> Path:
    """Archive finished results of ``model`` (instance i → ``keys[i]``) in one MCAP file."""
    engine = engine or (results[0].meta.get("engine", "unknown") if results else "unknown")
    keys = list(range(len(results))) if keys is None else keys
    node_x = model.line.node_x
    with ArchiveWriter.for_model(path, model, engine, config, deflection_every=deflection_every,
                                 layout=layout) as w:
        for key, r in zip(keys, results):
            w.write_result(int(key), r, node_x=node_x)
    return Path(path)


def finished_results(path, model) -> dict:
    """{key: Result} of the instances the archive at ``path`` holds as finished with the spec
    instance ``key`` of ``model`` has (what a resumed run need not simulate again)."""
    from .replay import read_archive
    _, old = read_archive(path)
    specs = [s.as_dict() for s in model.specs]
    return {r.meta["key"]: r for r in old
            if r.meta["key"] < model.n_instances and jsonable(specs[r.meta["key"]]) == r.meta.get("spec")}


class ArchiveFeed:
    """The archive as a sink of the ensemble runner (:mod:`pantotaichi.ensemble`): each chunk's
    samples are written as the engine produces them, each finished instance gets its done
    mark. The runner's key ``k`` is archived as ``offset + k``; ``extra``: more metadata of
    every instance (e.g. its parameter-set hash in a sweep)."""

    def __init__(self, writer: ArchiveWriter, offset: int = 0, extra=None):
        self.writer, self.offset, self.extra = writer, int(offset), extra

    def open_chunk(self, keys, model):
        """``on_chunk`` writing the chunk's live data (instance i of ``model`` → key ``keys[i]``)."""
        return self.writer.chunk_sink(model, [self.offset + k for k in keys], extra=self.extra)

    def chunk_done(self, keys, results) -> None:
        """Mark each finished instance done (its result's meta gets its archive key)."""
        for k, r in zip(keys, results):
            key = self.offset + k
            r.meta.update(instance=key, key=key)
            self.writer.mark_done(key, r)

    def copy_finished(self, key, result) -> None:
        """A result kept from an earlier run: written whole (already decimated when first written)."""
        self.writer.write_result(self.offset + key, result, decimate=False, extra=self.extra)
