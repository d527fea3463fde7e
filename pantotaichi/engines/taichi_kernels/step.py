"""Kernel pieces of one time step of one lane group: the IMEX Heun/trapezoidal step
(docs/scheme.md; twin of ``numpy_engine.imex_step``), the divergence test (twin of
``engines/divergence.diverged``) and the output of a sample row (layout in ``layout.py``),
each lane for its own instance (``lanes.py``)."""

import taichi as ti

from .. import divergence
from .layout import OutputRow, Run


def make_imex_step(kt, contact, panto_acc, beam_stages):
    """``imex_step(a, g, grp, alive, t, dt, q, v)`` → q_p, q̇_p at t + h, the stage-2 contact
    forces and ``strips`` = (wire heights, μ, positions) at stage 2; advances the beam arrays
    of ``a`` in place (lanes not ``alive`` keep theirs). ``grp``: the lane group's support
    group, t [s] the step's start, h = ``dt`` [s]."""
    real, n_p, k, W = kt.real, kt.n_p, kt.k, kt.W
    implicit_stage, load_change, finish, _scatter = beam_stages

    @ti.func
    def imex_step(a: ti.template(), g, grp, alive, t, dt, q, v):
        a1, F1 = ti.Matrix.zero(real, n_p, W), ti.Matrix.zero(real, k, W)
        el1, nm1 = ti.Matrix.zero(ti.i32, k, W), ti.Matrix.zero(real, 4 * k, W)
        q2, v2, q_new, v_new = q, v, q, v
        F2, wire2, mu2, s2 = (ti.Matrix.zero(real, k, W), ti.Matrix.zero(real, k, W), ti.Matrix.zero(real, k, W),
                              ti.Matrix.zero(real, k, W))
        # the two stages in a runtime loop, so contact and panto_acc are inlined once
        for stage in range(2):
            ts = t + stage * dt
            qs, vs = q, v
            if stage == 1:
                qs, vs = q2, v2
            F, fr, el, nm, muv, sv, wire = contact(a, g, ts, qs, vs)
            acc = panto_acc(g, ts, qs, vs, F, fr, a.des, a.run)
            if stage == 0:      # stage 1 forces; implicit beam; Heun predictor of the pantograph
                implicit_stage(a, g, grp, alive, dt, el, nm, F)
                a1, F1, el1, nm1 = acc, F, el, nm
                q2 = q + dt * v
                v2 = v + dt * acc
            else:               # stage 2 forces; trapezoidal pantograph; beam velocity correction
                q_new = q + 0.5 * dt * (v + v2)
                v_new = v + 0.5 * dt * (a1 + acc)
                load_change(a, g, el, nm, F, el1, nm1, F1)
                F2, wire2, mu2, s2 = F, wire, muv, sv
        finish(a, g, alive, dt)
        return q_new, v_new, F2, (wire2, mu2, s2)

    return imex_step


def make_divergence_check(c: dict, kt):
    """``diverged(a, g, q, v, F)`` → per lane 1 when the state after a step (q, v, the beam
    ``a.qc``, contact forces F) is out of the bounds of :mod:`pantotaichi.engines.divergence`
    (NaN included), else 0."""
    max_q, max_v = divergence.MAX_PANTOGRAPH_COORDINATE, divergence.MAX_PANTOGRAPH_VELOCITY
    max_w, max_f = divergence.MAX_WIRE_DISPLACEMENT, c["divergence_force"]
    n_p, k, ilane = kt.n_p, kt.k, kt.ilane

    @ti.func
    def diverged(a: ti.template(), g, q, v, F):
        ok = ilane(1)       # every test is written |x| <= bound: NaN fails it
        for j in ti.static(range(n_p)):
            ok &= (ti.abs(q[j, :]) <= max_q) & (ti.abs(v[j, :]) <= max_v)
        for i in ti.static(range(k)):
            ok &= ti.abs(F[i, :]) <= max_f
        for node in range(a.qc.shape[1] // 2):    # displacement dofs only (odd dofs are slopes)
            ok &= ti.abs(a.qc[g, 2 * node]) <= max_w
        return 1 - ok

    return diverged


def make_record(c: dict, kt, contact):
    """``record_row(a, g, writes, row, t, q, v, strips)``: row ``row`` of ``a.out`` for every
    lane with ``writes[l] == 1`` at the new state (t [s], q, v, the beam; ``strips``: the
    stage-2 wire heights, μ, positions of ``imex_step``); ``record_snapshot(a, launch, g,
    writes, sample)``: the beam snapshot when ``launch.snapshot`` and ``sample`` is a multiple
    of ``launch.snap_every``."""
    row_of, damped = OutputRow(kt.k), c["contact_damped"]
    k, real, W, coords, pitch = kt.k, kt.real, kt.W, kt.contact_coords, kt.pitch
    has_pitch = pitch is not None

    @ti.func
    def sample_forces(a: ti.template(), g, t, q, v, strips):
        # the beam is already final at stage 2, so only the strip heights change (the damped
        # law needs the full contact call)
        wire2, mu2, s2 = strips
        F, muv, sv = ti.Matrix.zero(real, k, W), mu2, s2
        if ti.static(damped):
            F, _fr, _el, _nm, muv, sv, _wire = contact(a, g, t, q, v)
        else:
            kj = a.run[Run.CONTACT_STIFFNESS]
            for i in ti.static(range(k)):
                F[i, :] = ti.max(kj * (q[coords[i], :] - wire2[i, :]), 0.0)
        return F, muv, sv

    @ti.func
    def record_row(a: ti.template(), g, writes, row, t, q, v, strips):
        F, muv, sv = sample_forces(a, g, t, q, v, strips)
        for l in ti.static(range(W)):
            if writes[l] == 1:
                slot = g * W + l
                for i in ti.static(range(k)):
                    a.out[slot, row, row_of.strip_force + i] = F[i, l]
                    a.out[slot, row, row_of.strip_height + i] = q[coords[i], l]
                    a.out[slot, row, row_of.contact_position + i] = sv[i, l]
                    a.out[slot, row, row_of.friction + i] = muv[i, l]
                if ti.static(has_pitch):
                    a.out[slot, row, row_of.pitch] = q[pitch, l]
                else:
                    a.out[slot, row, row_of.pitch] = 0.0

    @ti.func
    def record_snapshot(a: ti.template(), launch: ti.template(), g, writes, sample):
        if launch.snapshot == 1 and sample % launch.snap_every == 0:
            for node in range(a.snap.shape[2]):
                y = a.qc[g, 2 * node]
                for l in ti.static(range(W)):
                    if writes[l] == 1:
                        a.snap[g * W + l, sample // launch.snap_every - launch.snap0, node] = y[l]

    return record_row, record_snapshot
