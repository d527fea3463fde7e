"""Taichi types shared by the kernel pieces, from the constants ``c`` of one compilation."""
from __future__ import annotations

from types import SimpleNamespace

import taichi as ti

from ...model import lumped, multibody as mbm


def kernel_types(c: dict, lanes: int = 1) -> SimpleNamespace:
    """``real`` (f64 | f32), the lane width ``W`` (instances per thread, ``lanes.py``), the
    lane vector ``lane`` (W reals) and ``ilane`` (W i32) (the kernel arrays' ndarray types
    follow from these: ``arrays.argpack_type``), the variant's coordinate names:
    ``contact_coords`` (coordinate of contact i's point) and ``pitch`` (φ4, None if lumped),
    and the row counts ``n_p`` (pantograph coordinates) and ``k`` (contacts) of the (rows, W)
    lane matrices."""
    real = ti.f64 if c["precision"] == "f64" else ti.f32
    multi = c["variant"] == "multibody"
    n_p, k, W = c["n_coords"], c["n_contacts"], int(lanes)
    lane = ti.types.vector(W, real)
    return SimpleNamespace(
        real=real, n_p=n_p, k=k, W=W, multibody=multi, lane=lane, ilane=ti.types.vector(W, ti.i32),
        contact_coords=mbm.CONTACT_COORDS if multi else lumped.CONTACT_COORDS,
        pitch=mbm.PHI4 if multi else None)
