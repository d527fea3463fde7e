"""The Taichi kernels of the ensemble engine, composed from the pieces of this package.

``advance``: every live instance advances ``n_steps`` IMEX steps and records its samples;
``evaluate``: contact forces, pantograph accelerations and beam loads at given states (the
parity test with the numpy right-hand side). Both for a lane width W (``lanes.py``): one
thread per lane group of W instances; W = 1 is one thread per instance.
"""

import taichi as ti

from .beam import make_beam_stages
from .contact import make_contact
from .lanes import make_lane_ops
from .layout import OutputRow
from .pantograph import make_pantograph
from .step import make_divergence_check, make_imex_step, make_record
from .typedefs import kernel_types


def make_state_loads(kt):
    """``load_q(a, g)``: row g of an ndarray of lanes (G, n_p) as an (n_p, W) state;
    ``store_q(a, g, q)``: back."""
    n_p, real, W = kt.n_p, kt.real, kt.W

    @ti.func
    def load_q(a: ti.template(), g):
        q = ti.Matrix.zero(real, n_p, W)
        for j in ti.static(range(n_p)):
            q[j, :] = a[g, j]
        return q

    @ti.func
    def store_q(a: ti.template(), g, q):
        for j in ti.static(range(n_p)):
            a[g, j] = q[j, :]

    return load_q, store_q


def make_run_group(c: dict, kt, ops, contact, panto_acc, beam_stages, loads):
    """``run_group(...)``: one thread's work in ``advance``: load lane group g, step it
    ``n_steps`` times (a lane that diverges is flagged and frozen; the group stops when
    every lane has), record the samples of its live lanes, store it."""
    imex_step = make_imex_step(kt, contact, panto_acc, beam_stages)
    diverged = make_divergence_check(c, kt)
    record = make_record(c, kt, contact)
    load_q, store_q = loads
    beta_r, W, keep_state, any_lane = c["rayleigh_beta"], kt.W, ops.keep_state, ops.any_lane

    @ti.func
    def run_group(g, live, n_steps, step0, t_start, dt, rec_every, snap_every, sample0, snap0,
                  qp: ti.template(), vp: ti.template(), qc: ti.template(), vc: ti.template(),
                  qc0: ti.template(), w: ti.template(), x: ti.template(), des: ti.template(),
                  mu: ti.template(), rough: ti.template(), group: ti.template(), sfac: ti.template(),
                  kband: ti.template(), mband: ti.template(), mfac: ti.template(), dead: ti.template(),
                  out: ti.template(), snap: ti.template(), run: ti.template()):
        q, v, grp, alive = load_q(qp, g), load_q(vp, g), group[g], live
        cw = 0.5 * dt * beta_r + 0.25 * dt * dt
        for kk in range(n_steps):
            if any_lane(alive) == 1:
                step = step0 + kk
                t = t_start + step * dt
                q_new, v_new, F2, wire2, mu2, s2 = imex_step(g, grp, alive, t, dt, cw, q, v, des, qc, vc, qc0, w, x,
                                                             kband, mband, sfac, mfac, mu, rough, run)
                q, v = keep_state(alive, q_new, q), keep_state(alive, v_new, v)
                bad = diverged(g, q, v, F2, qc) & alive
                for l in ti.static(range(W)):
                    if bad[l] == 1:
                        dead[g * W + l] = step + 2     # 0: alive; failure time t_start + (dead − 1) dt
                alive &= 1 - bad
                if (step + 1) % rec_every == 0 and any_lane(alive) == 1:
                    sample = (step + 1) // rec_every
                    record(out, snap, g, alive, sample - sample0, sample, snap_every, snap0, t + dt, q, v, des,
                           qc, vc, mu, rough, run, wire2, mu2, s2)
        store_q(qp, g, q)
        store_q(vp, g, v)

    return run_group


def make_kernels(c: dict, lanes: int = 1) -> dict:
    """Kernels for the constants ``c`` (a dict from ``taichi_engine._constants``) and lane
    width ``lanes``: ``advance``, ``evaluate``, ``n_channels`` (output row width), ``real``
    and ``lanes``."""
    kt = kernel_types(c, lanes)
    ops = make_lane_ops(kt)
    lanes2, arr1, arr2, arr3, iarr1, W = kt.lanes2, kt.arr1, kt.arr2, kt.arr3, kt.iarr1, kt.W
    contact, panto_acc = make_contact(c, kt, ops), make_pantograph(c, kt)
    beam_stages = make_beam_stages(c, kt, ops)
    loads = make_state_loads(kt)
    run_group = make_run_group(c, kt, ops, contact, panto_acc, beam_stages, loads)
    block = c.get("block_dim", 1)   # CPU: 1 lane group per task (all cores busy); GPU: threads per block

    @ti.kernel
    def advance(n_steps: ti.i32, step0: ti.i32, t_start: kt.real, dt: kt.real, rec_every: ti.i32,
                snap_every: ti.i32, sample0: ti.i32, snap0: ti.i32, stride: ti.i32,
                qp: lanes2, vp: lanes2, qc: lanes2, vc: lanes2, qc0: lanes2, w: lanes2, x: lanes2,
                des: lanes2, mu: arr2, rough: arr2, group: iarr1, sfac: arr3, kband: arr3,
                mband: arr3, mfac: arr3, dead: iarr1, out: arr3, snap: arr3, run: arr1):
        """Advance every live lane group by ``n_steps`` IMEX steps and record samples."""
        # Taichi's CPU backend hands out the outer range in blocks of several hundred
        # iterations, so a small ensemble would run on one core: spread the lane groups over
        # a range ``stride`` times longer (only every stride-th iteration works).
        ti.loop_config(block_dim=block)
        for tid in range(qp.shape[0] * stride):
            g = tid // stride
            live = kt.ilane(0)
            for l in ti.static(range(W)):
                live[l] = ti.select(dead[g * W + l] == 0, 1, 0)
            if tid % stride == 0 and ops.any_lane(live) == 1:
                run_group(g, live, n_steps, step0, t_start, dt, rec_every, snap_every, sample0, snap0, qp, vp,
                          qc, vc, qc0, w, x, des, mu, rough, group, sfac, kband, mband, mfac, dead, out, snap, run)

    evaluate = make_evaluate(kt, contact, panto_acc, beam_stages[3], loads)
    return {"advance": advance, "evaluate": evaluate, "n_channels": OutputRow(kt.k).width, "real": kt.real,
            "lanes": W}


def make_evaluate(kt, contact, panto_acc, scatter, loads):
    """The ``evaluate`` kernel: right-hand-side pieces at given states (parity test)."""
    lanes2, arr1, arr2, k, lane = kt.lanes2, kt.arr1, kt.arr2, kt.k, kt.lane
    load_q, store_q = loads

    @ti.kernel
    def evaluate(t: kt.real, qp: lanes2, vp: lanes2, qc: lanes2, vc: lanes2, des: lanes2, mu: arr2,
                 rough: arr2, acc: lanes2, force: lanes2, load: lanes2, run: arr1):
        """Accelerations q̈_p, contact forces F and beam loads Q_c at the states (qp, vp, qc, vc)."""
        for g in range(qp.shape[0]):
            q, v = load_q(qp, g), load_q(vp, g)
            F, fr, el, nm, _mu, _s, _wire = contact(g, t, q, v, des, qc, vc, mu, rough, run)
            store_q(acc, g, panto_acc(g, t, q, v, F, fr, des, run))
            for i in ti.static(range(k)):
                force[g, i] = F[i, :]
            for i in range(qc.shape[1]):
                load[g, i] = lane(0.0)
            scatter(load, g, el, nm, F, 1.0)

    return evaluate
