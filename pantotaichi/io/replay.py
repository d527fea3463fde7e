"""Read an MCAP archive (see :mod:`pantotaichi.io.mcap_io`) back into Result objects.

The archive is read record by record with ``mcap``'s stream reader rather than through the
summary index, so a truncated file still yields everything before the cut; a chunk whose
CRC or compression is damaged is skipped and reading goes on with the next one.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from mcap.exceptions import EndOfFile, InvalidMagic
from mcap.reader import breakup_chunk
from mcap.records import Channel, Chunk, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from ..result import Result, diverged_result
from . import cdr


class ArchiveError(ValueError):
    """A missing, foreign, truncated or corrupted archive (one-line message)."""


@dataclass
class _Scan:
    """Raw content of an archive, grouped by instance key."""

    header: dict = field(default_factory=dict)
    instances: dict = field(default_factory=dict)   # key -> instance metadata
    contact: dict = field(default_factory=dict)     # key -> [CDR payload]
    deflection: dict = field(default_factory=dict)
    schemas: dict = field(default_factory=dict)     # (key, kind) -> message type name
    done: dict = field(default_factory=dict)        # key -> done message
    summary: dict | None = None
    problem: str | None = None


def _loads(data: dict) -> dict:
    return {k: json.loads(v) for k, v in data.items()}


def _dispatch(scan: _Scan, record, channels: dict, schemas: dict) -> None:
    if isinstance(record, Schema):
        schemas[record.id] = record.name
    elif isinstance(record, Channel):
        channels[record.id] = (record.topic, schemas.get(record.schema_id, ""))
    elif isinstance(record, Message):
        name, schema = channels.get(record.channel_id, ("", ""))
        parts = name.strip("/").split("/")
        if len(parts) != 2 or not parts[0].startswith("instance_"):
            return   # a foreign channel: not ours to interpret
        key, kind = int(parts[0][len("instance_"):]), parts[1]
        if kind == "done":
            scan.done[key] = json.loads(record.data)
        elif kind in ("contact", "deflection"):
            getattr(scan, kind).setdefault(key, []).append(record.data)
            scan.schemas[(key, kind)] = schema
    elif isinstance(record, Metadata):
        if record.name == "pantotaichi":
            scan.header = _loads(record.metadata)
        elif record.name == "instance":
            meta = _loads(record.metadata)
            scan.instances[int(meta["key"])] = meta
        elif record.name == "summary":
            scan.summary = _loads(record.metadata)


def scan_archive(path) -> _Scan:
    """Every record up to the end of the file or to the first damaged one."""
    path = Path(path)
    if not path.is_file():
        raise ArchiveError(f"{path}: no such file")
    scan, channels, schemas = _Scan(), {}, {}
    bad_chunks = []
    with open(path, "rb") as f:
        try:
            for record in StreamReader(f, validate_crcs=True, emit_chunks=True).records:
                if not isinstance(record, Chunk):
                    _dispatch(scan, record, channels, schemas)
                    continue
                try:   # the chunk record was framed correctly: damage inside it is local
                    inner = breakup_chunk(record, validate_crc=True)
                except Exception:  # noqa: BLE001 (CRC mismatch, zstd frame error, ...)
                    bad_chunks.append(f.tell())
                    continue
                for rec in inner:
                    _dispatch(scan, rec, channels, schemas)
        except InvalidMagic:
            raise ArchiveError(f"{path}: not an MCAP file") from None
        except EndOfFile:
            scan.problem = f"{path}: truncated after {f.tell()} bytes"
        # Any other failure while framing a record (lengths, opcodes, JSON) means the bytes
        # are damaged beyond resynchronising; what was read before it is still good.
        except Exception as exc:  # noqa: BLE001
            scan.problem = f"{path}: corrupted near byte {f.tell()} ({type(exc).__name__}: {exc})"
    if bad_chunks:
        skipped = f"{path}: corrupted, {len(bad_chunks)} damaged chunk(s) skipped (first ending at byte {bad_chunks[0]})"
        scan.problem = skipped + (f"; {scan.problem.split(': ', 1)[1]}" if scan.problem else "")
    if not scan.header:
        raise ArchiveError(scan.problem or f"{path}: no pantotaichi header (not a pantotaichi archive)")
    if scan.problem is None and scan.summary is None:
        scan.problem = f"{path}: the file ends without its summary (writer did not finish)"
    return scan


def _restore_nan(indices: dict) -> dict:
    """JSON stored NaN as null; scalar indices are floats again."""
    return {k: (math.nan if v is None else v) for k, v in indices.items()}


def _histories(scan: _Scan, key: int, k: int):
    """Decoded channels of one instance in either layout (see ``ArchiveWriter``)."""
    contact, deflection = scan.contact.get(key, []), scan.deflection.get(key, [])
    if scan.schemas.get((key, "contact")) == cdr.CONTACT_BLOCK_TYPE:
        rows, _ = cdr.decode_contact_blocks(contact)
        h = cdr.rows_to_channels(rows.reshape(-1, 3 + 4 * k), k)
    else:
        h = cdr.decode_contact(contact, k)
    if scan.schemas.get((key, "deflection")) == cdr.DEFLECTION_BLOCK_TYPE:
        snap_t, snaps = cdr.decode_deflection_blocks(deflection)
    else:
        snap_t, snaps = cdr.decode_deflection(deflection)
    return h, snap_t, snaps


def _rebuild(scan: _Scan, key: int, finished: bool) -> Result:
    """Result of one instance from its raw messages."""
    inst = scan.instances.get(key, {})
    k = int(inst.get("n_contacts", 2))
    node_x = np.asarray(inst.get("node_x", []), np.float64)
    done = scan.done.get(key, {})
    meta = dict(done.get("meta") or {"spec": inst.get("spec", {})}, key=key)
    if finished and done.get("status") == "diverged":
        return diverged_result(meta, meta.get("divergence", "diverged"), k, len(node_x))
    h, snap_t, snaps = _histories(scan, key, k)
    snaps = np.empty((0, len(node_x))) if snaps is None else snaps
    r = Result(h["t"], h["strip_force"], h["pitch"], h["strip_height"], h["contact_position"],
               h["friction"], snap_t, snaps, node_x, meta=meta, status="ok" if finished else "partial")
    if finished:
        r.indices = _restore_nan(done.get("indices", {}))
        tl = scan.header.get("timeline", {})
        if "window_start" in tl and len(r.t) > 1:   # the acceptance summary of an older archive
            r.indices.update(r.acceptance(tl["window_start"], tl["sample_rate"]))
    else:
        tl = scan.header.get("timeline", {})
        if len(r.t) > 1 and r.t[-1] > tl.get("window_start", math.inf):
            r.compute_indices(tl["window_start"], tl["sample_rate"])   # indices of the part recovered
    return r


def _intact(scan: _Scan, key: int) -> bool:
    """A done mark counts only if every sample it announces was read (a skipped chunk
    may have held some of them)."""
    done = scan.done[key]
    if done.get("status") != "ok":
        return True
    k = int(scan.instances.get(key, {}).get("n_contacts", 2))
    return len(_histories(scan, key, k)[0]["t"]) == done.get("n_samples")


def read_archive(path, *, strict: bool = False, include_partial: bool = False):
    """``(metadata, results)`` of an archive; results of finished instances, ordered by key.

    ``metadata`` holds the header (version, engine, params, timeline, ...) plus
    ``archive``: ``complete``, ``problem``, ``finished`` and ``unfinished`` keys,
    ``interrupted``. A damaged file raises :class:`ArchiveError` if ``strict``; otherwise
    it returns what was recovered (``complete`` False, ``problem`` set).
    ``include_partial`` adds unfinished instances (status ``"partial"``).
    """
    scan = scan_archive(path)
    finished = [key for key in sorted(scan.done) if _intact(scan, key)]
    if strict and scan.problem:
        raise ArchiveError(f"{scan.problem}; {len(finished)} finished instance(s) recoverable")
    unfinished = sorted(set(scan.contact) - set(finished))
    results = [_rebuild(scan, key, True) for key in finished]
    if include_partial:
        results += [_rebuild(scan, key, False) for key in unfinished]
    meta = dict(scan.header)
    meta["archive"] = {"path": str(path), "complete": scan.problem is None, "problem": scan.problem,
                       "finished": finished, "unfinished": unfinished,
                       "interrupted": bool((scan.summary or {}).get("interrupted", False))}
    meta["backends_used"] = sorted({str(r.meta.get("backend")) for r in results if "backend" in r.meta})
    meta["instances"] = {key: scan.instances[key].get("spec") for key in sorted(scan.instances)}
    return meta, results


def finished_instances(path) -> dict:
    """``{key: spec dict}`` of the instances an archive holds as finished (for resuming)."""
    scan = scan_archive(path)
    return {key: scan.instances.get(key, {}).get("spec") for key in sorted(scan.done) if _intact(scan, key)}
