"""Kernel pieces of the pantograph accelerations q̈_p: the uplift protocol, the lumped chain
(SPEC §6; twin of ``model/lumped.py``) and the choice of variant (multibody: ``multibody.py``)."""

import taichi as ti

from ...model import lumped
from .layout import LumpedDesign as D, Run
from .multibody import make_multibody


@ti.func
def uplift(t, des: ti.template(), s_inst, full: ti.template(), touch: ti.template(), run: ti.template()):
    """Uplift T0(t) or F_up(t): design column ``touch`` ramped to column ``full`` by a
    smoothstep during the raise phase (as ``Timeline.uplift_ramp``), ``full`` otherwise."""
    w = 1.0
    if run[Run.RAISING] > 0.5 and t < run[Run.RAISE_TIME]:
        x = ti.max(t, 0.0) / run[Run.RAISE_TIME]
        w = x * x * (3.0 - 2.0 * x)
    return des[s_inst, touch] + w * (des[s_inst, full] - des[s_inst, touch])


def make_lumped(c: dict, kt):
    """``acc(s_inst, t, q, v, F, fr, des, run)``: q̈ of the three-mass chain (``lumped.accelerations``)."""
    m, k, damp, vecp = c["lmass"], c["lstiff"], c["ldamp"], kt.vecp
    y1, y2, y3 = lumped.HEAD, lumped.UPPER_FRAME, lumped.LOWER_FRAME

    @ti.func
    def acc(s_inst, t, q, v, F, fr, des: ti.template(), run: ti.template()):
        up = uplift(t, des, s_inst, D.F_UP, D.F_TOUCH, run)
        s1 = k[0] * (q[y1] - q[y2] - des[s_inst, D.E1]) + damp[0] * (v[y1] - v[y2])
        s2 = k[1] * (q[y2] - q[y3] - des[s_inst, D.E2]) + damp[1] * (v[y2] - v[y3])
        s3 = k[2] * (q[y3] - des[s_inst, D.E3]) + damp[2] * v[y3]
        out = vecp(0.0)
        out[y1] = (-F[0] - s1) / m[0]
        out[y2] = (s1 - s2) / m[1]
        out[y3] = (s2 - s3 + up) / m[2]
        return out

    return acc


def make_pantograph(c: dict, kt):
    """``acc(s_inst, t, q, v, F, fr, des, run)``: q̈_p of the variant for contact forces F and
    friction forces fr (k,), design matrix ``des``, run vector ``run``."""
    if c["variant"] == "multibody":
        return make_multibody(c, kt, uplift)
    return make_lumped(c, kt)
