"""Conventional three-mass pantograph with one equivalent contact (SPEC §6), numpy.

Coordinates q = [y1 y2 y3]: absolute heights of head (contact point), upper and lower
frame [m]. Spring i joins mass i to the one below (3 to the roof) with natural lengths
e_i chosen so the springs are unstressed-by-gravity at the full-uplift equilibrium
(gravity is carried by the static uplift, as usual for lumped models):

  m1 ÿ1 = −F − s1,  m2 ÿ2 = s1 − s2,  m3 ÿ3 = s2 − k3 (y3 − e3) − c3 ẏ3 + F_up(t),
  s1 = k1 (y1 − y2 − e1) + c1 (ẏ1 − ẏ2),  s2 = k2 (y2 − y3 − e2) + c2 (ẏ2 − ẏ3).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..params import LumpedPantographParams

HEAD, UPPER_FRAME, LOWER_FRAME = range(3)   # coordinates q = [y1 y2 y3]
N_COORDS = 3
STRIPS = slice(HEAD, HEAD + 1)   # the one contact point: the head
CONTACT_COORDS = (HEAD,)         # coordinate of the contact point of contact i
BASE_HEIGHT = 0.5      # lower-frame equilibrium height [m] (any value: only differences act)
FRAME_SPACING = 0.3    # upper- minus lower-frame equilibrium height [m]


@dataclass(frozen=True)
class LumpedDef:
    params: LumpedPantographParams
    mass: np.ndarray       # (3,) [kg]
    stiffness: np.ndarray  # (3,) [N/m]
    damping: np.ndarray    # (3,) [N s/m]


def build_lumped(p: LumpedPantographParams) -> LumpedDef:
    return LumpedDef(p, np.array(p.masses, float), np.array(p.stiffnesses, float), np.array(p.dampings, float))


def accelerations(ld: LumpedDef, design: dict, q, v, contact_force, uplift_force):
    """q̈ (N,3) for contact force F (N,1) [N] and uplift F_up (N,) [N]."""
    k, c, m = ld.stiffness, ld.damping, ld.mass
    y1, y2, y3 = HEAD, UPPER_FRAME, LOWER_FRAME      # k[0], c[0], m[0] are k1, c1, m1 (of y1) ...
    s1 = k[0] * (q[:, y1] - q[:, y2] - design["e1"]) + c[0] * (v[:, y1] - v[:, y2])
    s2 = k[1] * (q[:, y2] - q[:, y3] - design["e2"]) + c[1] * (v[:, y2] - v[:, y3])
    s3 = k[2] * (q[:, y3] - design["e3"]) + c[2] * v[:, y3]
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
    (equilibrium.mean_working_height); None: the loaded height at the contact itself.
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
