"""The Taichi kernels of the ensemble engine, composed from the pieces of this package.

``advance``: every live instance advances ``n_steps`` IMEX steps and records its samples;
``evaluate``: contact forces, pantograph accelerations and beam loads at given states (the
parity test with the numpy right-hand side).
"""

import taichi as ti

from .beam import make_beam_stages
from .contact import make_contact
from .layout import OutputRow
from .pantograph import make_pantograph
from .step import make_divergence_check, make_imex_step, make_record
from .typedefs import kernel_types


def make_row_loads(kt):
    """``load_q(a, s_inst)``: row s_inst of an (N, n_p) array as a state vector;
    ``store_q(a, s_inst, q)``: back."""
    n_p = kt.n_p

    @ti.func
    def load_q(a: ti.template(), s_inst):
        return kt.vecp([a[s_inst, j] for j in ti.static(range(n_p))])

    @ti.func
    def store_q(a: ti.template(), s_inst, q):
        for j in ti.static(range(n_p)):
            a[s_inst, j] = q[j]

    return load_q, store_q


def make_run_instance(c: dict, kt, contact, panto_acc, beam_stages, loads):
    """``run_instance(...)``: one thread's work in ``advance``: load the instance, step it
    ``n_steps`` times (until it diverges), record its samples, store it."""
    imex_step = make_imex_step(kt, contact, panto_acc, beam_stages)
    diverged = make_divergence_check(c, kt)
    record = make_record(c, kt, contact)
    load_q, store_q = loads
    beta_r = c["rayleigh_beta"]

    @ti.func
    def run_instance(s_inst, n_steps, step0, t_start, dt, rec_every, snap_every, sample0, snap0,
                     qp: ti.template(), vp: ti.template(), qc: ti.template(), vc: ti.template(),
                     qc0: ti.template(), w: ti.template(), x: ti.template(), des: ti.template(),
                     mu: ti.template(), rough: ti.template(), group: ti.template(), sfac: ti.template(),
                     kband: ti.template(), mband: ti.template(), mfac: ti.template(), dead: ti.template(),
                     out: ti.template(), snap: ti.template(), run: ti.template()):
        q, v, g = load_q(qp, s_inst), load_q(vp, s_inst), group[s_inst]
        cw = 0.5 * dt * beta_r + 0.25 * dt * dt
        for kk in range(n_steps):
            if dead[s_inst] == 0:
                step = step0 + kk
                t = t_start + step * dt
                q, v, F2, wire2, mu2, s2 = imex_step(s_inst, g, t, dt, cw, q, v, des, qc, vc, qc0, w, x, kband,
                                                     mband, sfac, mfac, mu, rough, run)
                if diverged(s_inst, q, v, F2, qc) == 1:
                    dead[s_inst] = step + 2     # 0: alive; failure time t_start + (dead − 1) dt
                elif (step + 1) % rec_every == 0:
                    sample = (step + 1) // rec_every
                    record(out, snap, s_inst, sample - sample0, sample, snap_every, snap0, t + dt, q, v, des, qc,
                           vc, mu, rough, run, wire2, mu2, s2)
        store_q(qp, s_inst, q)
        store_q(vp, s_inst, v)

    return run_instance


def make_kernels(c: dict) -> dict:
    """Kernels for the constants ``c`` (a dict from ``taichi_engine._constants``):
    ``advance``, ``evaluate``, ``n_channels`` (output row width) and ``real``."""
    kt = kernel_types(c)
    arr1, arr2, arr3, iarr1 = kt.arr1, kt.arr2, kt.arr3, kt.iarr1
    contact, panto_acc = make_contact(c, kt), make_pantograph(c, kt)
    beam_stages = make_beam_stages(c, kt)
    loads = make_row_loads(kt)
    run_instance = make_run_instance(c, kt, contact, panto_acc, beam_stages, loads)
    block = c.get("block_dim", 1)   # CPU: 1 instance per task (all cores busy); GPU: threads per block

    @ti.kernel
    def advance(n_steps: ti.i32, step0: ti.i32, t_start: kt.real, dt: kt.real, rec_every: ti.i32,
                snap_every: ti.i32, sample0: ti.i32, snap0: ti.i32, stride: ti.i32,
                qp: arr2, vp: arr2, qc: arr2, vc: arr2, qc0: arr2, w: arr2, x: arr2,
                des: arr2, mu: arr2, rough: arr2, group: iarr1, sfac: arr3, kband: arr3,
                mband: arr3, mfac: arr3, dead: iarr1, out: arr3, snap: arr3, run: arr1):
        """Advance every live instance by ``n_steps`` IMEX steps and record samples."""
        # Taichi's CPU backend hands out the outer range in blocks of several hundred
        # iterations, so a small ensemble would run on one core: spread the instances over
        # a range ``stride`` times longer (only every stride-th iteration works).
        ti.loop_config(block_dim=block)
        for tid in range(qp.shape[0] * stride):
            s_inst = tid // stride
            if tid % stride == 0 and dead[s_inst] == 0:
                run_instance(s_inst, n_steps, step0, t_start, dt, rec_every, snap_every, sample0, snap0, qp, vp,
                             qc, vc, qc0, w, x, des, mu, rough, group, sfac, kband, mband, mfac, dead, out, snap,
                             run)

    evaluate = make_evaluate(kt, contact, panto_acc, beam_stages[3], loads)
    return {"advance": advance, "evaluate": evaluate, "n_channels": OutputRow(kt.k).width, "real": kt.real}


def make_evaluate(kt, contact, panto_acc, scatter, loads):
    """The ``evaluate`` kernel: right-hand-side pieces at given states (parity test)."""
    arr1, arr2 = kt.arr1, kt.arr2
    load_q, store_q = loads

    @ti.kernel
    def evaluate(t: kt.real, qp: arr2, vp: arr2, qc: arr2, vc: arr2, des: arr2, mu: arr2, rough: arr2,
                 acc: arr2, force: arr2, load: arr2, run: arr1):
        """Accelerations q̈_p, contact forces F and beam loads Q_c at the states (qp, vp, qc, vc)."""
        for s_inst in range(qp.shape[0]):
            q, v = load_q(qp, s_inst), load_q(vp, s_inst)
            F, fr, el, nm, _mu, _s, _wire = contact(s_inst, t, q, v, des, qc, vc, mu, rough, run)
            store_q(acc, s_inst, panto_acc(s_inst, t, q, v, F, fr, des, run))
            for i in ti.static(range(kt.k)):
                force[s_inst, i] = F[i]
            for i in range(qc.shape[1]):
                load[s_inst, i] = 0.0
            scatter(load, s_inst, el, nm, F, 1.0)

    return evaluate
