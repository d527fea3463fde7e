"""ROS 2 message schemas of the archive and a numpy CDR codec for them.

Foxglove and ``mcap_ros2`` read these channels; encoding whole chunks with numpy keeps the
archive cheap (NOTES-API: numpy CDR gives bytes identical to ``mcap_ros2``'s serializer).
CDR little-endian: a 4-byte encapsulation header ``00 01 00 00``, then fields aligned to
their size relative to the end of that header. Every field is float64 [SI units], so a
replay is bit-exact.
"""
from __future__ import annotations

import numpy as np

CONTACT_TYPE = "pantotaichi/msg/ContactSample"
DEFLECTION_TYPE = "pantotaichi/msg/BeamDeflection"
_HEADER = np.frombuffer(b"\x00\x01\x00\x00", np.uint8)   # CDR_LE encapsulation
ARRAY_FIELDS = ("strip_force", "strip_height", "contact_position", "friction")


def contact_schema(k: int) -> bytes:
    """ROS 2 .msg text of one output sample of an instance with ``k`` contact strips."""
    return (f"# one output sample of a pantograph instance; strips ordered rear, front\n"
            f"float64 t                      # simulated time [s]\n"
            f"float64 pitch                  # panhead pitch phi4 [rad]\n"
            f"float64 total_force            # F_sigma = sum of strip forces [N]\n"
            f"float64[{k}] strip_force         # contact force F_i [N]\n"
            f"float64[{k}] strip_height        # strip contact-point height y_si [m]\n"
            f"float64[{k}] contact_position    # contact position s_i along the line [m]\n"
            f"float64[{k}] friction            # friction coefficient mu_i [-]\n").encode()


DEFLECTION_SCHEMA = (b"# contact-wire displacement at the beam nodes (node_x in the instance metadata)\n"
                     b"float64 t                # simulated time [s]\n"
                     b"float64[] deflection     # vertical displacement y at each node [m]\n")


def contact_rows(t, chunk_or_result: dict, n_contacts: int) -> np.ndarray:
    """(n, 3 + 4k) float64 rows in :func:`contact_schema` field order.

    ``chunk_or_result`` maps pitch (n,) [rad] and the four (n, k) arrays of one instance.
    """
    c = chunk_or_result
    force = np.asarray(c["strip_force"], np.float64).reshape(len(t), n_contacts)
    cols = [np.asarray(t, np.float64)[:, None], np.asarray(c["pitch"], np.float64)[:, None],
            force.sum(axis=1)[:, None]]
    cols += [np.asarray(c[key], np.float64).reshape(len(t), n_contacts) for key in ARRAY_FIELDS]
    return np.concatenate(cols, axis=1)


def _split(buf: np.ndarray) -> list:
    """One ``bytes`` object per row of a (n, L) uint8 array (one copy, then slicing)."""
    n, width = buf.shape
    raw = buf.tobytes()
    return [raw[i * width:(i + 1) * width] for i in range(n)]


def encode_contact(rows: np.ndarray) -> list:
    """CDR payloads of (n, w) float64 rows (fixed arrays need no length prefix)."""
    n = rows.shape[0]
    body = np.ascontiguousarray(rows, dtype="<f8").view(np.uint8).reshape(n, -1)
    return _split(np.concatenate([np.broadcast_to(_HEADER, (n, 4)), body], axis=1))


def encode_deflection(t, y) -> list:
    """CDR payloads of m snapshots: t (m,) [s], y (m, n_nodes) [m].

    Layout after the header: t at 0, uint32 length at 8, 4 pad bytes, elements from 16.
    """
    y = np.ascontiguousarray(y, dtype="<f8")
    m, n = y.shape
    buf = np.zeros((m, 20 + 8 * n), np.uint8)
    buf[:, :4] = _HEADER
    buf[:, 4:12] = np.ascontiguousarray(t, dtype="<f8").view(np.uint8).reshape(m, 8)
    buf[:, 12:16] = np.frombuffer(np.uint32(n).astype("<u4").tobytes(), np.uint8)
    buf[:, 20:] = y.view(np.uint8).reshape(m, -1)
    return _split(buf)


def _stack(payloads: list, what: str) -> np.ndarray:
    """(n, L) uint8 view of equally long CDR payloads; ValueError if they are not."""
    if not payloads:
        return np.empty((0, 4), np.uint8)
    width = len(payloads[0])
    if any(len(p) != width for p in payloads):
        raise ValueError(f"{what} messages of unequal length (corrupted archive)")
    buf = np.frombuffer(b"".join(payloads), np.uint8).reshape(len(payloads), width)
    if np.any(buf[:, :4] != _HEADER):
        raise ValueError(f"{what} message without the CDR little-endian header")
    return buf


def decode_contact(payloads: list, n_contacts: int) -> dict:
    """Inverse of :func:`encode_contact`: t (n,), pitch (n,), the four (n, k) arrays."""
    buf = _stack(payloads, "contact")
    width = 3 + 4 * n_contacts
    if buf.shape[0] and buf.shape[1] != 4 + 8 * width:
        raise ValueError(f"contact messages of {buf.shape[1]} bytes, expected {4 + 8 * width}")
    rows = np.ascontiguousarray(buf[:, 4:]).view("<f8").reshape(-1, width).astype(np.float64)
    return rows_to_channels(rows, n_contacts)


def decode_deflection(payloads: list) -> tuple:
    """Inverse of :func:`encode_deflection`: t (m,) [s], y (m, n_nodes) [m]."""
    buf = _stack(payloads, "deflection")
    if buf.shape[0] == 0:
        return np.empty(0), None
    n = int(np.frombuffer(buf[0, 12:16].tobytes(), "<u4")[0])
    if buf.shape[1] != 20 + 8 * n:
        raise ValueError("deflection message length does not match its element count")
    t = np.ascontiguousarray(buf[:, 4:12]).view("<f8").ravel().astype(np.float64)
    y = np.ascontiguousarray(buf[:, 20:]).view("<f8").reshape(-1, n).astype(np.float64)
    return t, y


# -- block layout: one message per engine chunk, every field a float64 sequence ------------
CONTACT_BLOCK_TYPE = "pantotaichi/msg/ContactBlock"
DEFLECTION_BLOCK_TYPE = "pantotaichi/msg/BeamDeflectionBlock"
CONTACT_BLOCK_SCHEMA = (b"# n consecutive output samples of one instance; (n, k) fields row-major, k strips\n"
                        b"float64[] t                 # simulated time [s], (n,)\n"
                        b"float64[] pitch             # panhead pitch phi4 [rad], (n,)\n"
                        b"float64[] total_force       # F_sigma [N], (n,)\n"
                        b"float64[] strip_force       # F_i [N], (n, k)\n"
                        b"float64[] strip_height      # y_si [m], (n, k)\n"
                        b"float64[] contact_position  # s_i [m], (n, k)\n"
                        b"float64[] friction          # mu_i [-], (n, k)\n")
DEFLECTION_BLOCK_SCHEMA = (b"# m beam snapshots of one instance; deflection row-major (m, n_nodes)\n"
                           b"float64[] t           # simulated time [s], (m,)\n"
                           b"float64[] deflection  # vertical displacement y at the nodes [m]\n")


def _encode_sequences(arrays: list) -> bytes:
    """CDR of a message made of non-empty float64 sequences only.

    Each sequence starts 8-aligned: uint32 length, 4 pad bytes (elements align to 8),
    then the elements, so the next one is 8-aligned again.
    """
    parts = [_HEADER.tobytes()]
    for a in arrays:
        a = np.ascontiguousarray(a, dtype="<f8").ravel()
        parts += [np.uint32(a.size).astype("<u4").tobytes(), b"\x00" * 4, a.tobytes()]
    return b"".join(parts)


def _decode_sequences(payload: bytes, n_fields: int) -> list:
    if payload[:4] != _HEADER.tobytes():
        raise ValueError("block message without the CDR little-endian header")
    out, pos = [], 4
    for _ in range(n_fields):
        n = int(np.frombuffer(payload, "<u4", 1, pos)[0])
        start = pos + 8
        if start + 8 * n > len(payload):
            raise ValueError("block message shorter than its element counts (corrupted archive)")
        out.append(np.frombuffer(payload, "<f8", n, start).astype(np.float64))
        pos = start + 8 * n
    return out


def encode_contact_block(rows: np.ndarray, n_contacts: int) -> bytes:
    """One ContactBlock from (n, 3 + 4k) rows in :func:`contact_rows` order."""
    k = n_contacts
    fields = [rows[:, 0], rows[:, 1], rows[:, 2]] + [rows[:, 3 + j * k: 3 + (j + 1) * k] for j in range(4)]
    return _encode_sequences(fields)


def decode_contact_blocks(payloads: list) -> tuple:
    """(n, 3 + 4k) rows of consecutive ContactBlocks, and k."""
    blocks, k = [], None
    for p in payloads:
        f = _decode_sequences(p, 7)
        n = len(f[0])
        k = len(f[3]) // n if n else k
        blocks.append(np.column_stack(f[:3] + [a.reshape(n, -1) for a in f[3:]]))
    if not blocks:
        return np.empty((0, 3)), k
    return np.concatenate(blocks), k


def encode_deflection_block(t, y) -> bytes:
    return _encode_sequences([t, y])


def decode_deflection_blocks(payloads: list) -> tuple:
    """t (m,) [s], y (m, n_nodes) [m] of consecutive BeamDeflectionBlocks."""
    ts, ys = [], []
    for p in payloads:
        t, y = _decode_sequences(p, 2)
        ts.append(t)
        ys.append(y.reshape(len(t), -1))
    if not ts:
        return np.empty(0), None
    return np.concatenate(ts), np.concatenate(ys)


def rows_to_channels(rows: np.ndarray, n_contacts: int) -> dict:
    """Inverse of :func:`contact_rows`: t, pitch (n,) and the four (n, k) arrays."""
    out = {"t": rows[:, 0].copy(), "pitch": rows[:, 1].copy()}
    for j, key in enumerate(ARRAY_FIELDS):
        out[key] = rows[:, 3 + j * n_contacts: 3 + (j + 1) * n_contacts].copy()
    return out
