"""Kernel pieces of the pantograph accelerations q̈_p: the uplift protocol and the
pantograph's own piece, from its interface (``Pantograph.make_acc_piece``: the multibody
``model/multibody_kernel.py``, the lumped chain in ``model/lumped.py``)."""

import taichi as ti

from .layout import Run


@ti.func
def uplift(t, des: ti.template(), g, full: ti.template(), touch: ti.template(), run: ti.template()):
    """Uplift T0(t) or F_up(t) of the lanes of group g: design column ``touch`` ramped to
    column ``full`` by a smoothstep during the raise phase (as ``Timeline.uplift_ramp``; the
    same for every lane: it depends on t only), ``full`` otherwise."""
    w = 1.0
    if run[Run.RAISING] > 0.5 and t < run[Run.RAISE_TIME]:
        x = ti.max(t, 0.0) / run[Run.RAISE_TIME]
        w = x * x * (3.0 - 2.0 * x)
    return des[g, touch] + w * (des[g, full] - des[g, touch])


def make_pantograph(c: dict, kt):
    """``acc(g, t, q, v, F, fr, des, run)``: q̈_p ((n_p, W)) of the pantograph ``kt.pantograph``
    for contact forces F and friction forces fr ((k, W)), design matrix ``des``, run vector ``run``."""
    return kt.pantograph.make_acc_piece(c, kt, uplift)
