"""Conventional three-mass pantograph with one equivalent contact (SPEC §6), numpy.

Coordinates q = [y1 y2 y3]: absolute heights of head (contact point), upper and lower
frame [m]. Spring i joins mass i to the one below (3 to the roof) with natural lengths
e_i chosen so the springs are unstressed-by-gravity at the full-uplift equilibrium
(gravity is carried by the static uplift, as usual for lumped models):

  m1 ÿ1 = −F − s1,  m2 ÿ2 = s1 − s2,  m3 ÿ3 = s2 − k3 (y3 − e3) − c3 ẏ3 + F_up(t),
  s1 = k1 (y1 − y2 − e1) + c1 (ẏ1 − ẏ2),  s2 = k2 (y2 − y3 − e2) + c2 (ẏ2 − ẏ3).

The whole pantograph in one module: the physics (numpy), the :class:`Lumped` interface
(``model/pantograph.py``) and its Taichi kernel twin (inside the factories, which import
Taichi when a kernel is built). No ``from __future__ import annotations`` here: Taichi
reads the kernel pieces' annotations (``ti.template()``) as objects.
"""
from dataclasses import dataclass

import numpy as np

from . import equilibrium as statics
from ..params import LumpedPantographParams
from .pantograph import DesignRecord, Pantograph, PantographStatics

HEAD, UPPER_FRAME, LOWER_FRAME = range(3)   # coordinates q = [y1 y2 y3]
N_COORDS = 3
STRIPS = slice(HEAD, HEAD + 1)   # the one contact point: the head
CONTACT_COORDS = (HEAD,)         # coordinate of the contact point of contact i
BASE_HEIGHT = 0.5      # lower-frame equilibrium height [m] (any value: only differences act)
FRAME_SPACING = 0.3    # upper- minus lower-frame equilibrium height [m]


@dataclass(frozen=True)
class LumpedDesign(DesignRecord):
    """Per-instance design values of the lumped pantograph, each shape (N,); the field order
    is the order of its kernel design columns (after the speed)."""

    e1: np.ndarray
    """Natural length of spring 1 (head–upper frame) [m]."""
    e2: np.ndarray
    """Natural length of spring 2 (upper–lower frame) [m]."""
    e3: np.ndarray
    """Natural length of spring 3 (lower frame–roof) [m]."""
    F_up: np.ndarray
    """Uplift force at full uplift [N]."""
    F_touch: np.ndarray
    """Uplift force when the raise starts (touch force) [N]."""


@dataclass(frozen=True)
class LumpedDef:
    params: LumpedPantographParams
    mass: np.ndarray       # (3,) [kg]
    stiffness: np.ndarray  # (3,) [N/m]
    damping: np.ndarray    # (3,) [N s/m]


def build_lumped(p: LumpedPantographParams) -> LumpedDef:
    return LumpedDef(p, np.array(p.masses, float), np.array(p.stiffnesses, float), np.array(p.dampings, float))


def accelerations(ld: LumpedDef, design: LumpedDesign, q, v, contact_force, uplift_force):
    """q̈ (N,3) for contact force F (N,1) [N] and uplift F_up (N,) [N]."""
    k, c, m = ld.stiffness, ld.damping, ld.mass
    y1, y2, y3 = HEAD, UPPER_FRAME, LOWER_FRAME      # k[0], c[0], m[0] are k1, c1, m1 (of y1) ...
    s1 = k[0] * (q[:, y1] - q[:, y2] - design.e1) + c[0] * (v[:, y1] - v[:, y2])
    s2 = k[1] * (q[:, y2] - q[:, y3] - design.e2) + c[1] * (v[:, y2] - v[:, y3])
    s3 = k[2] * (q[:, y3] - design.e3) + c[2] * v[:, y3]
    acc = np.empty_like(q)
    acc[:, y1] = (-contact_force[:, 0] - s1) / m[0]
    acc[:, y2] = (s1 - s2) / m[1]
    acc[:, y3] = (s2 - s3 + uplift_force) / m[2]
    return acc


def equilibrium(ld: LumpedDef, wire0: np.ndarray, compliance: np.ndarray, kj: float,
                uplift: np.ndarray, design_uplift: np.ndarray, working_height=None):
    """Static state for uplift ``uplift`` with springs sized for ``design_uplift``.

    ``wire0`` (N,) is the unloaded wire height at the contact, ``compliance`` (N,) the
    line's static compliance there. The springs' natural lengths are set so that the
    static contact force is ``design_uplift`` at ``working_height`` (N,), the loaded wire
    height the pantograph works at — the mean over the line, as lumped models are set up
    (``equilibrium.mean_working_height``); None: the loaded height at the contact itself.
    Returns (q (N,3), natural lengths dict, contact F (N,)).
    """
    k = ld.stiffness
    f = design_uplift
    height = wire0 + compliance * f if working_height is None else working_height
    y1 = height + f / kj
    y3 = np.full_like(y1, BASE_HEIGHT)
    y2 = y3 + FRAME_SPACING
    nat = {"e1": y1 - y2 + f / k[0], "e2": y2 - y3 + f / k[1], "e3": y3.copy()}
    # general uplift: contact force F from the linear chain, geometry from the springs
    reach = nat["e3"] + nat["e2"] + nat["e1"]
    flex = 1 / k[0] + 1 / k[1] + 1 / k[2]
    force = (reach + uplift / k[2] - wire0) / (compliance + 1 / kj + flex)
    q = np.empty((len(y1), N_COORDS))
    q[:, LOWER_FRAME] = nat["e3"] + (uplift - force) / k[2]
    q[:, UPPER_FRAME] = q[:, LOWER_FRAME] + nat["e2"] - force / k[1]
    q[:, HEAD] = q[:, UPPER_FRAME] + nat["e1"] - force / k[0]
    return q, nat, force


class BodySlots:
    """Slots of the lumped body constants in the run vector, from ``base`` on: masses [kg],
    stiffnesses [N/m], dampings [N s/m] of the three stages."""

    def __init__(self, base: int):
        self.mass, self.stiffness, self.damping = base, base + 3, base + 6
        self.width = base + 9


class Lumped(Pantograph):
    """The conventional three-mass pantograph (SPEC §6): one contact at the head, no pitch."""

    name = "lumped"
    coordinates = ("y1", "y2", "y3")
    contact_coords = CONTACT_COORDS
    pitch_coord = None
    design_type = LumpedDesign
    uplift_fields = ("F_up", "F_touch")
    stability_fields = ()
    acc_flops = 25
    """3 springs, 3 masses: counted from the kernel piece."""

    def build_body(self, params) -> LumpedDef:
        return build_lumped(params.lumped)

    def contact_offsets(self, specs) -> np.ndarray:
        """The one contact at the reference point: zeros (N, 1) [m]."""
        return np.zeros((len(specs), 1))

    def contact_reach(self, l0: float) -> float:
        return 0.0

    def equilibrium(self, body, problem) -> PantographStatics:
        """Springs sized for the static uplift at the mean loaded wire height over the stretch
        the contact runs (:func:`equilibrium`); the state at full uplift and at touch."""
        wire0, g, kj = problem.wire0[:, 0], problem.compliance[:, 0, 0], problem.params.contact.stiffness
        uplift, touch = problem.uplift(), problem.touch()
        stretch = np.array([sp.speed for sp in problem.specs]) * (problem.timeline.t_end - problem.timeline.t_run)
        height = statics.mean_working_height(problem.mesh, problem.support_factor, problem.qc0, uplift,
                                             problem.s0, stretch)
        q, nat, f = equilibrium(body, wire0, g, kj, uplift, uplift, height)
        q_t, _, f_t = equilibrium(body, wire0, g, kj, touch, uplift, height)
        return PantographStatics(q, f[:, None], q_t, f_t[:, None], LumpedDesign(**nat, F_up=uplift, F_touch=touch))

    def accelerations(self, body, design, q, v, force, friction, uplift) -> np.ndarray:
        return accelerations(body, design, q, v, force, uplift)

    def body_slots(self, base: int) -> BodySlots:
        return BodySlots(base)

    def body_constants(self, body) -> np.ndarray:
        return np.concatenate([body.mass, body.stiffness, body.damping])

    def kernel_constants(self, body) -> dict:
        return {}

    def make_acc_piece(self, c: dict, kt, uplift):
        """``acc(g, t, q, v, F, fr, des, run)``: q̈ of the three-mass chain (:func:`accelerations`)."""
        import taichi as ti
        B, D, real, n_p, W = kt.body_slots, kt.design_columns, kt.real, kt.n_p, kt.W
        y1, y2, y3 = HEAD, UPPER_FRAME, LOWER_FRAME

        @ti.func
        def acc(g, t, q, v, F, fr, des: ti.template(), run: ti.template()):
            up = uplift(t, des, g, D.F_up, D.F_touch, run)
            m = ti.Vector([run[B.mass + i] for i in ti.static(range(3))])
            k = ti.Vector([run[B.stiffness + i] for i in ti.static(range(3))])
            damp = ti.Vector([run[B.damping + i] for i in ti.static(range(3))])
            s1 = k[0] * (q[y1, :] - q[y2, :] - des[g, D.e1]) + damp[0] * (v[y1, :] - v[y2, :])
            s2 = k[1] * (q[y2, :] - q[y3, :] - des[g, D.e2]) + damp[1] * (v[y2, :] - v[y3, :])
            s3 = k[2] * (q[y3, :] - des[g, D.e3]) + damp[2] * v[y3, :]
            out = ti.Matrix.zero(real, n_p, W)
            out[y1, :] = (-F[0, :] - s1) / m[0]
            out[y2, :] = (s1 - s2) / m[1]
            out[y3, :] = (s2 - s3 + up) / m[2]
            return out

        return acc

    def make_offset_piece(self, kt):
        """``offset(i, des, g)``: 0, the one contact is the reference point."""
        import taichi as ti

        @ti.func
        def offset(i: ti.template(), des: ti.template(), g):
            return 0.0

        return offset

    def describe(self, design, i: int) -> str:
        return ""


LUMPED = Lumped()
