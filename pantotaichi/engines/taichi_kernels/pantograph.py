"""Kernel pieces of the pantograph accelerations q̈_p: the uplift protocol, the lumped chain
(SPEC §6; twin of ``model/lumped.py``) and the choice of variant (multibody: ``multibody.py``)."""

import taichi as ti

from ...model import lumped
from .layout import BodySlots, LumpedDesign as D, Run
from .multibody import make_multibody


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


def make_lumped(c: dict, kt):
    """``acc(g, t, q, v, F, fr, des, run)``: q̈ of the three-mass chain (``lumped.accelerations``)."""
    B, real, n_p, W = BodySlots("lumped", kt.n_p), kt.real, kt.n_p, kt.W
    y1, y2, y3 = lumped.HEAD, lumped.UPPER_FRAME, lumped.LOWER_FRAME

    @ti.func
    def acc(g, t, q, v, F, fr, des: ti.template(), run: ti.template()):
        up = uplift(t, des, g, D.F_UP, D.F_TOUCH, run)
        m = ti.Vector([run[B.mass + i] for i in ti.static(range(3))])
        k = ti.Vector([run[B.stiffness + i] for i in ti.static(range(3))])
        damp = ti.Vector([run[B.damping + i] for i in ti.static(range(3))])
        s1 = k[0] * (q[y1, :] - q[y2, :] - des[g, D.E1]) + damp[0] * (v[y1, :] - v[y2, :])
        s2 = k[1] * (q[y2, :] - q[y3, :] - des[g, D.E2]) + damp[1] * (v[y2, :] - v[y3, :])
        s3 = k[2] * (q[y3, :] - des[g, D.E3]) + damp[2] * v[y3, :]
        out = ti.Matrix.zero(real, n_p, W)
        out[y1, :] = (-F[0, :] - s1) / m[0]
        out[y2, :] = (s1 - s2) / m[1]
        out[y3, :] = (s2 - s3 + up) / m[2]
        return out

    return acc


def make_pantograph(c: dict, kt):
    """``acc(g, t, q, v, F, fr, des, run)``: q̈_p ((n_p, W)) of the variant for contact forces F
    and friction forces fr ((k, W)), design matrix ``des``, run vector ``run``."""
    if c["variant"] == "multibody":
        return make_multibody(c, kt, uplift)
    return make_lumped(c, kt)
