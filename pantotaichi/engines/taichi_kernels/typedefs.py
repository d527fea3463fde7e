"""Taichi types shared by the kernel pieces, from the constants ``c`` of one compilation."""
from __future__ import annotations

from types import SimpleNamespace

import taichi as ti

from ...model.pantographs import pantograph
from .layout import body_slots


def kernel_types(c: dict, lanes: int = 1) -> SimpleNamespace:
    """``real`` (f64 | f32), the lane width ``W`` (instances per thread, ``lanes.py``), the
    lane vector ``lane`` (W reals) and ``ilane`` (W i32) (the ndarray types of the kernel
    arrays follow from these: ``arrays.argpack_type``), the pantograph of ``c["variant"]``
    (``model/pantographs.py``) and what the pieces read of it: ``contact_coords`` (coordinate
    of contact i's point), ``pitch`` (φ4, None without a pitch), ``design_columns`` (columns of
    ``des``) and ``body_slots`` (its slots in the run vector), and the row counts ``n_p``
    (pantograph coordinates) and ``k`` (contacts) of the (rows, W) lane matrices."""
    real = ti.f64 if c["precision"] == "f64" else ti.f32
    panto = pantograph(c["variant"])
    n_p, k, W = c["n_coords"], c["n_contacts"], int(lanes)
    lane = ti.types.vector(W, real)
    return SimpleNamespace(
        real=real, n_p=n_p, k=k, W=W, lane=lane, ilane=ti.types.vector(W, ti.i32),
        pantograph=panto, contact_coords=tuple(panto.contact_coords), pitch=panto.pitch_coord,
        design_columns=panto.design_type.columns(), body_slots=body_slots(panto))
