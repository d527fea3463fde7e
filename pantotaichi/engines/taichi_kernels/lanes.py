"""Lane-wise helpers of the kernel pieces: one thread advances a *lane group* of W instances.

Every per-instance quantity of the pieces is a lane vector ``ti.types.vector(W, real)``
(lane l belongs to instance slot ``g W + l`` of lane group g); the pantograph state and the
per-contact quantities are (rows, W) matrices, one row per coordinate or contact. Taichi
scalarises a lane operation into W identical scalar statements on adjacent values, which
LLVM's SLP vectoriser packs into SIMD instructions (docs/scheme.md, "Layout and
backends"). W = 1 is one instance per thread (the scalar layout, and the GPU's).

Lanes never mix: every lane runs the same operations in the same order as it would alone,
so an instance's results do not depend on its neighbours or its lane (with fast math off,
``taichi_engine.init_backend``). What differs per lane is gathered (a contact's element,
a table entry: :func:`make_lane_ops` ``gather_dof``, ``gather``) or scattered (the
contact loads), and a lane that has diverged is frozen by ``keep`` while the others go on.
"""

from types import SimpleNamespace

import taichi as ti


def make_lane_ops(kt):
    """Helpers for lane width ``kt.W`` (``typedefs.kernel_types``), as ``ti.func``s:

    ``gather(tab, g, col)``: lane l = ``tab[g W + l, col[l]]`` (a per-slot table, e.g. μ(s));
    ``gather_line(tab, idx)``: lane l = ``tab[idx[l]]`` (a table the ensemble shares, e.g. the
    node positions; its dtype: real or i32);
    ``gather_dof(x, g, dof)``: lane l = ``x[g, dof[l]][l]`` (a beam array at per-lane dofs);
    ``scatter_dof(x, g, dof, val)``: ``x[g, dof[l]][l] += val[l]``;
    ``keep(alive, new, old)`` and ``keep_state`` (row-wise, for (n_p, W) pantograph states): ``new``
    where the lane is alive, ``old`` where it is frozen (W = 1: ``new``; a dead instance
    does not step at all); ``any_lane(mask)``: 1 if any lane of ``mask`` is set.
    """
    W, lane = kt.W, kt.lane

    @ti.func
    def gather(tab: ti.template(), g, col):
        out = lane(0.0)
        for l in ti.static(range(W)):
            out[l] = tab[g * W + l, col[l]]
        return out

    @ti.func
    def gather_line(tab: ti.template(), idx):
        out = ti.Vector([tab[0]] * W)
        for l in ti.static(range(W)):
            out[l] = tab[idx[l]]
        return out

    @ti.func
    def gather_dof(x: ti.template(), g, dof):
        out = lane(0.0)
        for l in ti.static(range(W)):
            out[l] = x[g, dof[l]][l]
        return out

    @ti.func
    def scatter_dof(x: ti.template(), g, dof, val):
        for l in ti.static(range(W)):
            x[g, dof[l]][l] += val[l]

    @ti.func
    def keep(alive, new, old):
        out = new
        if ti.static(W > 1):
            out = ti.select(alive, new, old)
        return out

    @ti.func
    def keep_state(alive, new, old):
        out = new
        if ti.static(W > 1):
            for j in ti.static(range(kt.n_p)):
                out[j, :] = ti.select(alive, new[j, :], old[j, :])
        return out

    @ti.func
    def any_lane(mask):
        hit = 0
        for l in ti.static(range(W)):
            hit |= mask[l]
        return hit

    return SimpleNamespace(gather=gather, gather_line=gather_line, gather_dof=gather_dof, scatter_dof=scatter_dof,
                           keep=keep, keep_state=keep_state, any_lane=any_lane)
