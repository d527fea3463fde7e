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
_ARRAYS = ("strip_force", "strip_height", "contact_position", "friction")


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
    cols += [np.asarray(c[key], np.float64).reshape(len(t), n_contacts) for key in _ARRAYS]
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
    out = {"t": rows[:, 0].copy(), "pitch": rows[:, 1].copy()}
    for j, key in enumerate(_ARRAYS):
        out[key] = rows[:, 3 + j * n_contacts: 3 + (j + 1) * n_contacts].copy()
    return out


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
