"""Copies between numpy and Taichi ndarrays without a Taichi launch where the ndarray lives
in host memory (the CPU backend).

Taichi 1.7.4's ``Ndarray.from_numpy`` / ``to_numpy`` are kernels (``ext_arr_to_ndarray``,
``ndarray_to_ext_arr``, one per dtype and rank): each process builds their IR from the
Python AST and loads them from the offline cache before the first copy, and every copy is a
launch. A warm single ``run`` spent ≈ 0.2 s in them (docs/benchmarks.md "Startup"). On the
CPU backend an ndarray is one C-ordered block of host memory (array of structures: a lane
vector's W components are contiguous, so its layout is that of ``total_shape``), and numpy
copies it directly, byte for byte: the values are the same bits either way
(``tests/test_hostcopy.py``). Elsewhere (a GPU) both functions fall back to Taichi's copies.
"""
from __future__ import annotations

import ctypes
import math

import numpy as np

_CTYPES = {np.dtype(np.float64): ctypes.c_double, np.dtype(np.float32): ctypes.c_float,
           np.dtype(np.int32): ctypes.c_int32}


def _host_view(nd) -> np.ndarray | None:
    """A numpy view of the ndarray ``nd``'s memory (shape ``total_shape``: element
    dimensions last), or None where it is not host memory or of a dtype not listed here.
    The view does not keep ``nd`` alive: use it at once, while ``nd`` is referenced."""
    import taichi as ti
    from taichi.lang import impl
    from taichi.lang.util import to_numpy_type
    if impl.current_cfg().arch not in (ti.x64, ti.arm64):
        return None
    dtype = np.dtype(to_numpy_type(nd.dtype))
    if dtype not in _CTYPES:
        return None
    shape = tuple(nd.arr.total_shape())
    n = math.prod(shape)
    if n == 0:
        return np.empty(shape, dtype)
    ptr = impl.get_runtime().prog.get_ndarray_data_ptr_as_int(nd.arr)
    return np.frombuffer((_CTYPES[dtype] * n).from_address(ptr), dtype=dtype).reshape(shape)


def write(nd, data: np.ndarray) -> None:
    """Fill ``nd`` with ``data`` (its ``total_shape``, its dtype: no conversion here)."""
    from taichi.lang import impl
    data = np.asarray(data)
    view = _host_view(nd)
    if view is None:
        nd.from_numpy(data)
        return
    if view.shape != data.shape or view.dtype != data.dtype:
        raise ValueError(f"ndarray of shape {view.shape} and dtype {view.dtype} cannot take "
                         f"an array of shape {data.shape} and dtype {data.dtype}")
    impl.get_runtime().sync()      # no kernel may still be writing it
    view[...] = data


def read(nd, index=...) -> np.ndarray:
    """A copy of ``nd[index]`` as numpy (``index`` on the ``total_shape``; default: all of it),
    after every launch before has finished."""
    from taichi.lang import impl
    view = _host_view(nd)
    if view is None:
        return nd.to_numpy()[index]
    impl.get_runtime().sync()
    return np.array(view[index])
