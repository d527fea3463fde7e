"""The Taichi kernels of the ensemble engine, composed from the pieces of this package.

``advance``: every live instance advances ``launch.n_steps`` IMEX steps and records its samples;
``evaluate``: contact forces, pantograph accelerations and beam loads at given states (the
parity test with the numpy right-hand side). Both for a lane width W (``lanes.py``): one
thread per lane group of W instances; W = 1 is one thread per instance. Their arrays are
one argpack each (the bundle declared in ``arrays.py``), the launch scalars one more argpack.
"""

from dataclasses import dataclass

import taichi as ti

from .arrays import argpack_type, launch_type
from .beam import make_beam_stages
from .contact import make_contact
from .lanes import make_lane_ops
from .layout import OutputRow
from .pantograph import make_pantograph
from .step import make_divergence_check, make_imex_step, make_record
from .typedefs import kernel_types


def make_state_loads(kt):
    """``load_q(x, g)``: row g of an ndarray of lanes x (G, n_p) as an (n_p, W) state;
    ``store_q(x, g, q)``: back."""
    n_p, real, W = kt.n_p, kt.real, kt.W

    @ti.func
    def load_q(x: ti.template(), g):
        q = ti.Matrix.zero(real, n_p, W)
        for j in ti.static(range(n_p)):
            q[j, :] = x[g, j]
        return q

    @ti.func
    def store_q(x: ti.template(), g, q):
        for j in ti.static(range(n_p)):
            x[g, j] = q[j, :]

    return load_q, store_q


def make_run_group(c: dict, kt, ops, pieces, loads):
    """``run_group(a, launch, g, live)``: one thread's work in ``advance`` on the arrays ``a``
    (:mod:`.arrays`) for the :class:`~.arrays.Launch` ``launch``: load lane group g, step it
    ``launch.n_steps`` times (a lane that diverges is flagged in ``a.alive`` / ``a.failed_step``
    and frozen; the group stops when every lane has), record the samples of its live lanes,
    store it. ``pieces`` = (contact, panto_acc, beam_stages)."""
    contact, panto_acc, beam_stages = pieces
    imex_step = make_imex_step(kt, contact, panto_acc, beam_stages)
    diverged = make_divergence_check(c, kt)
    record_row, record_snapshot = make_record(c, kt, contact)
    load_q, store_q = loads
    W, keep_state, any_lane = kt.W, ops.keep_state, ops.any_lane

    @ti.func
    def run_group(a: ti.template(), launch: ti.template(), g, live):
        q, v, grp, alive = load_q(a.qp, g), load_q(a.vp, g), a.group[g], live
        dt = launch.dt
        for kk in range(launch.n_steps):
            if any_lane(alive) == 1:
                step = launch.step0 + kk
                t = launch.t_start + step * dt
                q_new, v_new, F2, strips2 = imex_step(a, g, grp, alive, t, dt, q, v)
                q, v = keep_state(alive, q_new, q), keep_state(alive, v_new, v)
                bad = diverged(a, g, q, v, F2) & alive
                for l in ti.static(range(W)):
                    if bad[l] == 1:
                        a.alive[g * W + l] = 0
                        a.failed_step[g * W + l] = step
                alive &= 1 - bad
                if launch.record == 1 and (step + 1) % launch.rec_every == 0 and any_lane(alive) == 1:
                    sample = (step + 1) // launch.rec_every
                    record_row(a, g, alive, sample - launch.sample0, t + dt, q, v, strips2)
                    record_snapshot(a, launch, g, alive, sample)
        store_q(a.qp, g, q)
        store_q(a.vp, g, v)

    return run_group


@dataclass(frozen=True, kw_only=True)
class KernelSet:
    """The compiled kernels of one constant set and lane width, with their parameter types.

    ``advance(a, launch)``: ``a`` an ``advance_arrays`` argpack (:func:`.arrays.allocate`),
    ``launch`` a ``launch`` argpack (:class:`.arrays.Launch`); ``evaluate(t, e)``: ``e`` an
    ``evaluate_arrays`` argpack, t [s]. ``real``: ti.f64 | ti.f32; ``lanes``: W;
    ``n_channels``: output row width."""

    advance: object
    evaluate: object
    advance_arrays: object
    evaluate_arrays: object
    launch: object
    real: object
    lanes: int
    n_channels: int


def make_kernels(c: dict, lanes: int = 1, block_dim: int = 1) -> KernelSet:
    """Kernels for the constants ``c`` (a dict from ``taichi_engine._constants``), lane width
    ``lanes`` and threads per block ``block_dim`` of the parallel loop (CPU: 1, one lane group
    per task, all cores busy; GPU: threads per block)."""
    kt = kernel_types(c, lanes)
    ops = make_lane_ops(kt)
    W = kt.W
    contact, panto_acc = make_contact(c, kt, ops), make_pantograph(c, kt)
    beam_stages = make_beam_stages(kt, ops)
    loads = make_state_loads(kt)
    run_group = make_run_group(c, kt, ops, (contact, panto_acc, beam_stages), loads)
    advance_arrays, launch_struct = argpack_type("advance", kt), launch_type(kt)

    @ti.kernel
    def advance(a: advance_arrays, launch: launch_struct):
        """Advance every live lane group by ``launch.n_steps`` IMEX steps and record samples."""
        # Taichi's CPU backend hands out the outer range in blocks of several hundred
        # iterations, so a small ensemble would run on one core: spread the lane groups over
        # a range ``stride`` times longer (only every stride-th iteration works).
        ti.loop_config(block_dim=block_dim)
        for tid in range(a.qp.shape[0] * launch.stride):
            g = tid // launch.stride
            live = kt.ilane(0)
            for l in ti.static(range(W)):
                # written as a comparison, not the plain load ``a.alive[…]`` (the same 0 | 1):
                # with the load (or ``alive != 0``) LLVM packs the W = 4 and 8 lane state 8
                # wide and leaves the pantograph block scalar, ≈ 8 % more CPU per step
                # (docs/benchmarks.md, "Issue 15: the bench side by side (wave 4)")
                live[l] = ti.select(a.alive[g * W + l] == 1, 1, 0)
            if tid % launch.stride == 0 and ops.any_lane(live) == 1:
                run_group(a, launch, g, live)

    evaluate, evaluate_arrays = make_evaluate(kt, contact, panto_acc, beam_stages[3], loads)
    return KernelSet(advance=advance, evaluate=evaluate, advance_arrays=advance_arrays,
                     evaluate_arrays=evaluate_arrays, launch=launch_struct, real=kt.real, lanes=W,
                     n_channels=OutputRow(kt.k).width)


def make_evaluate(kt, contact, panto_acc, scatter, loads):
    """The ``evaluate`` kernel (right-hand-side pieces at given states: the parity test) and
    the argpack type of its arrays."""
    k, lane = kt.k, kt.lane
    load_q, store_q = loads
    evaluate_arrays = argpack_type("evaluate", kt)

    @ti.kernel
    def evaluate(t: kt.real, e: evaluate_arrays):
        """Accelerations q̈_p, contact forces F and beam loads Q_c at the states (qp, vp, qc, vc)."""
        for g in range(e.qp.shape[0]):
            q, v = load_q(e.qp, g), load_q(e.vp, g)
            F, fr, el, nm, _mu, _s, _wire = contact(e, g, t, q, v)
            store_q(e.acc, g, panto_acc(g, t, q, v, F, fr, e.des, e.run))
            for i in ti.static(range(k)):
                e.force[g, i] = F[i, :]
            for i in range(e.qc.shape[1]):
                e.load[g, i] = lane(0.0)
            scatter(e.load, g, el, nm, F, 1.0)

    return evaluate, evaluate_arrays
