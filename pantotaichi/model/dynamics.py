"""Coupled right-hand side shared by the reference path and the numpy engine (SPEC §2).

Functions take ensemble arrays with a leading instance axis and a :class:`Model`; the
reference path calls them with N = 1, the numpy engine with the whole ensemble.
"""
from __future__ import annotations

import numpy as np

from . import contact, lumped, multibody, scenario


def strip_coords(model, qp: np.ndarray) -> slice:
    """Slice of q_p holding the contact-point heights (strips or lumped head)."""
    return multibody.STRIPS if model.variant == "multibody" else lumped.STRIPS


def contacts(model, qp, vp, qc, vc, t: float) -> dict:
    """Contact kinematics and forces at time t (SPEC §2.1, §2.3).

    Returns s (N,k) [m], yc, ycd (wire displacement/velocity), e, nv, delta [m], F [N],
    mu [-] and fric = μF while sliding (t ≥ t_r), else 0 [N].
    """
    tl = model.timeline
    moving = t >= tl.t_run
    s = contact.contact_positions(model.s0, model.speed, model.offsets, t, tl.t_run)
    yc, ycd, e, nv = contact.wire_at(model.line, qc, vc, s, model.speed, moving)
    sl = strip_coords(model, qp)
    rough = scenario.mu_at(model.roughness, model.mu_spacing, s)
    delta = qp[:, sl] - (model.line.params.wire_height + yc + rough)
    ddot = vp[:, sl] - ycd
    if moving and model.params.contact.damping > 0:
        ddot = ddot - model.speed[:, None] * scenario.slope_at(model.roughness, model.mu_spacing, s)
    cp = model.params.contact
    force = contact.penalty_force(delta, ddot, cp.stiffness, cp.damping)
    mu = scenario.mu_at(model.mu, model.mu_spacing, s)
    fric = mu * force if moving else np.zeros_like(force)
    return {"s": s, "yc": yc, "ycd": ycd, "e": e, "nv": nv, "delta": delta, "F": force,
            "mu": mu, "fric": fric}


def pantograph_accelerations(model, qp, vp, force, fric, t: float) -> np.ndarray:
    """q̈_p for given contact and friction forces (N,k) at time t."""
    if model.variant == "multibody":
        return multibody.accelerations(model.body, model.design, qp, vp, force, fric, model.uplift(t))[0]
    return lumped.accelerations(model.body, model.design, qp, vp, force, model.uplift(t))


def beam_contact_load(model, c: dict) -> np.ndarray:
    """Q_c from the contact forces (N, n_dof)."""
    return contact.beam_load(model.line.n_dof, c["e"], c["nv"], c["F"])


def outputs(model, qp, vp, qc, vc, t: float) -> dict:
    """Recorded quantities at one time: strip force, pitch, strip height, s, μ."""
    c = contacts(model, qp, vp, qc, vc, t)
    pitch = qp[:, multibody.PHI4] if model.variant == "multibody" else np.zeros(qp.shape[0])
    return {"strip_force": c["F"], "pitch": pitch, "strip_height": qp[:, strip_coords(model, qp)],
            "contact_position": c["s"], "friction": c["mu"]}
