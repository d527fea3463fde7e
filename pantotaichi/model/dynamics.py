"""Coupled right-hand side shared by the reference path and the numpy engine (SPEC §2).

Functions take a :class:`~.state.State` of ensemble arrays with a leading instance axis and
a :class:`Model`; the reference path calls them with N = 1, the numpy engine with the whole
ensemble. The pantograph's part comes from its interface (``model.pantograph``).
"""
from __future__ import annotations

import numpy as np

from . import contact, scenario
from .state import Contacts, State


def contacts(model, state: State, t: float) -> Contacts:
    """Contact kinematics and forces at time t (SPEC §2.1, §2.3): a :class:`Contacts`."""
    tl = model.timeline
    moving = t >= tl.t_run
    s = contact.contact_positions(model.s0, model.speed, model.offsets, t, tl.t_run)
    yc, ycd, e, nv = contact.wire_at(model.line, state.q_c, state.v_c, s, model.speed, moving)
    points = model.pantograph.contact_index      # the strips' (or the lumped head's) heights
    rough = scenario.mu_at(model.roughness, model.mu_spacing, s)
    delta = state.q_p[:, points] - (model.line.params.wire_height + yc + rough)
    ddot = state.v_p[:, points] - ycd
    if moving and model.params.contact.damping > 0:
        ddot = ddot - model.speed[:, None] * scenario.slope_at(model.roughness, model.mu_spacing, s)
    cp = model.params.contact
    force = contact.penalty_force(delta, ddot, cp.stiffness, cp.damping)
    mu = scenario.mu_at(model.mu, model.mu_spacing, s)
    fric = mu * force if moving else np.zeros_like(force)
    return Contacts(s=s, yc=yc, ycd=ycd, e=e, nv=nv, delta=delta, F=force, mu=mu, fric=fric)


def pantograph_accelerations(model, state: State, c: Contacts, t: float) -> np.ndarray:
    """q̈_p (N, n_p) for the contact forces ``c.F`` and friction forces ``c.fric`` at time t."""
    return model.pantograph.accelerations(model.body, model.design, state.q_p, state.v_p, c.F, c.fric,
                                          model.uplift(t))


def beam_contact_load(model, c: Contacts) -> np.ndarray:
    """Q_c from the contact forces (N, n_dof)."""
    return contact.beam_load(model.line.n_dof, c.e, c.nv, c.F)


def outputs(model, state: State, t: float) -> dict:
    """Recorded quantities at one time: strip force, pitch, strip height, s, μ."""
    c = contacts(model, state, t)
    pc = model.pantograph.pitch_coord
    pitch = np.zeros(state.q_p.shape[0]) if pc is None else state.q_p[:, pc]
    return {"strip_force": c.F, "pitch": pitch, "strip_height": state.q_p[:, model.pantograph.contact_index],
            "contact_position": c.s, "friction": c.mu}
