"""Kernel pieces of one time step of one instance: the IMEX Heun/trapezoidal step
(docs/scheme.md; twin of ``numpy_engine.imex_step``), the divergence test (twin of
``engines/divergence.diverged``) and the output of a sample row (layout in ``layout.py``)."""

import taichi as ti

from .. import divergence
from .layout import OutputRow


def make_imex_step(kt, contact, panto_acc, beam_stages):
    """``imex_step(...)`` → q_p, q̇_p at t + h and the stage-2 contact forces, wire heights,
    μ and positions; advances the beam arrays in place."""
    real, vecp, veck, k = kt.real, kt.vecp, kt.veck, kt.k
    implicit_stage, load_change, finish, _scatter = beam_stages

    @ti.func
    def imex_step(s_inst, g, t, dt, cw, q, v, des: ti.template(), qc: ti.template(), vc: ti.template(),
                  qc0: ti.template(), w: ti.template(), x: ti.template(), kband: ti.template(), mband: ti.template(),
                  sfac: ti.template(), mfac: ti.template(), mu: ti.template(), rough: ti.template(),
                  run: ti.template()):
        a1, F1, el1, nm1 = vecp(0.0), veck(0.0), ti.Vector([0] * k), ti.Matrix.zero(real, k, 4)
        q2, v2, q_new, v_new = q, v, q, v
        F2, wire2, mu2, s2 = veck(0.0), veck(0.0), veck(0.0), veck(0.0)
        # the two stages in a runtime loop, so contact and panto_acc are inlined once
        for stage in range(2):
            ts = t + stage * dt
            qs, vs = q, v
            if stage == 1:
                qs, vs = q2, v2
            F, fr, el, nm, muv, sv, wire = contact(s_inst, ts, qs, vs, des, qc, vc, mu, rough, run)
            a = panto_acc(s_inst, ts, qs, vs, F, fr, des, run)
            if stage == 0:      # stage 1 forces; implicit beam; Heun predictor of the pantograph
                implicit_stage(s_inst, g, dt, cw, el, nm, F, qc, vc, qc0, w, x, kband, mband, sfac)
                a1, F1, el1, nm1 = a, F, el, nm
                q2 = q + dt * v
                v2 = v + dt * a
            else:               # stage 2 forces; trapezoidal pantograph; beam velocity correction
                q_new = q + 0.5 * dt * (v + v2)
                v_new = v + 0.5 * dt * (a1 + a)
                load_change(s_inst, el, nm, F, el1, nm1, F1, x, mfac)
                F2, wire2, mu2, s2 = F, wire, muv, sv
        finish(s_inst, dt, vc, x)
        return q_new, v_new, F2, wire2, mu2, s2

    return imex_step


def make_divergence_check(c: dict, kt):
    """``diverged(s_inst, q, v, F, qc)`` → 1 when the state after a step is out of the bounds
    of :mod:`pantotaichi.engines.divergence` (NaN included), else 0."""
    max_q, max_v = divergence.MAX_PANTOGRAPH_COORDINATE, divergence.MAX_PANTOGRAPH_VELOCITY
    max_w, max_f = divergence.MAX_WIRE_DISPLACEMENT, c["divergence_force"]
    n_p, k = kt.n_p, kt.k

    @ti.func
    def diverged(s_inst, q, v, F, qc: ti.template()):
        bad = 0
        for j in ti.static(range(n_p)):
            if not (ti.abs(q[j]) <= max_q and ti.abs(v[j]) <= max_v):
                bad = 1
        for i in ti.static(range(k)):
            if not (ti.abs(F[i]) <= max_f):
                bad = 1
        for node in range(qc.shape[1] // 2):    # displacement dofs only (odd dofs are slopes)
            if not (ti.abs(qc[s_inst, 2 * node]) <= max_w):
                bad = 1
        return bad

    return diverged


def make_record(c: dict, kt, contact):
    """``record(...)``: the output row of sample ``row`` at the new state (t, q, v, beam), and
    the beam snapshot when ``sample`` is a multiple of ``snap_every``."""
    row_of, kj, cj = OutputRow(kt.k), c["kj"], c["cj"]
    k, veck, coords, pitch = kt.k, kt.veck, kt.contact_coords, kt.pitch
    has_pitch = pitch is not None

    @ti.func
    def sample_forces(s_inst, t, q, v, des: ti.template(), qc: ti.template(), vc: ti.template(), mu: ti.template(),
                      rough: ti.template(), run: ti.template(), wire2, mu2, s2):
        # the beam is already final at stage 2, so only the strip heights change (the damped
        # law needs the full contact call)
        F, muv, sv = veck(0.0), mu2, s2
        if ti.static(cj > 0):
            F, _fr, _el, _nm, muv, sv, _wire = contact(s_inst, t, q, v, des, qc, vc, mu, rough, run)
        else:
            for i in ti.static(range(k)):
                F[i] = ti.max(kj * (q[coords[i]] - wire2[i]), 0.0)
        return F, muv, sv

    @ti.func
    def record(out: ti.template(), snap: ti.template(), s_inst, row, sample, snap_every, snap0, t, q, v,
               des: ti.template(),
               qc: ti.template(), vc: ti.template(), mu: ti.template(), rough: ti.template(),
               run: ti.template(), wire2, mu2, s2):
        F, muv, sv = sample_forces(s_inst, t, q, v, des, qc, vc, mu, rough, run, wire2, mu2, s2)
        for i in ti.static(range(k)):
            out[s_inst, row, row_of.strip_force + i] = F[i]
            out[s_inst, row, row_of.strip_height + i] = q[coords[i]]
            out[s_inst, row, row_of.contact_position + i] = sv[i]
            out[s_inst, row, row_of.friction + i] = muv[i]
        if ti.static(has_pitch):
            out[s_inst, row, row_of.pitch] = q[pitch]
        else:
            out[s_inst, row, row_of.pitch] = 0.0
        if snap_every > 0 and sample % snap_every == 0:
            for node in range(snap.shape[2]):
                snap[s_inst, sample // snap_every - snap0, node] = qc[s_inst, 2 * node]

    return record
