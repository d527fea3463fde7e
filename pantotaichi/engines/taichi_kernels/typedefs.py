"""Taichi types shared by the kernel pieces, from the constants ``c`` of one compilation."""
from __future__ import annotations

from types import SimpleNamespace

import taichi as ti

from ...model import lumped, multibody as mbm


def kernel_types(c: dict) -> SimpleNamespace:
    """``real`` (f64 | f32), the pantograph state vector ``vecp`` (n_p), the per-contact
    vector ``veck`` (k), the ndarray argument types, and the variant's coordinate names:
    ``contact_coords`` (coordinate of contact i's point) and ``pitch`` (φ4, None if lumped)."""
    real = ti.f64 if c["precision"] == "f64" else ti.f32
    multi = c["variant"] == "multibody"
    n_p, k = c["n_coords"], c["n_contacts"]
    return SimpleNamespace(
        real=real, n_p=n_p, k=k, multibody=multi,
        vecp=ti.types.vector(n_p, real), veck=ti.types.vector(k, real),
        arr1=ti.types.ndarray(dtype=real, ndim=1), arr2=ti.types.ndarray(dtype=real, ndim=2),
        arr3=ti.types.ndarray(dtype=real, ndim=3), iarr1=ti.types.ndarray(dtype=ti.i32, ndim=1),
        contact_coords=mbm.CONTACT_COORDS if multi else lumped.CONTACT_COORDS,
        pitch=mbm.PHI4 if multi else None)
