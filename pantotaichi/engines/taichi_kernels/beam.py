"""Kernel pieces of the beam (the implicit part of the scheme, docs/scheme.md step 2 and 5).

Banded storage as in scipy (lower form, half-bandwidth 3): ``band[grp, k, j] = A[j + k, j]``
for support-factor group grp. Beam arrays are ndarrays of lanes ``x[g, dof]`` (lane group g,
``lanes.py``: dof-major, the W instances of one dof adjacent); every lane of a group shares
the group's factors (the driver groups instances by support factor), so a band entry is a
scalar broadcast to the lanes and each lane's substitution is the scalar one. Twin of
``numpy_engine.BeamSolver``.
"""

import taichi as ti

from .layout import Run

BANDWIDTH = 3   # Hermite beam elements couple the dofs of two neighbouring nodes


@ti.func
def band_mv(band: ti.template(), grp, x: ti.template(), g, i):
    """(A x)_i for symmetric A in lower band storage band[grp, k, j]."""
    nd = x.shape[1]
    sm = band[grp, 0, i] * x[g, i]
    for k in ti.static(range(1, BANDWIDTH + 1)):
        if i - k >= 0:
            sm += band[grp, k, i - k] * x[g, i - k]
        if i + k < nd:
            sm += band[grp, k, i] * x[g, i + k]
    return sm


@ti.func
def band_solve(fac: ti.template(), grp, x: ti.template(), g):
    """In-place solve of L Lᵀ x = b with L in scipy lower band form fac[grp, k, j] = L[j+k, j],
    except the diagonal row, which holds 1/L[j, j] (multiplications instead of divisions)."""
    nd = x.shape[1]
    for j in range(nd):
        sm = x[g, j]
        for k in ti.static(range(1, BANDWIDTH + 1)):
            if j - k >= 0:
                sm -= fac[grp, k, j - k] * x[g, j - k]
        x[g, j] = sm * fac[grp, 0, j]
    for jj in range(nd):
        j = nd - 1 - jj
        sm = x[g, j]
        for k in ti.static(range(1, BANDWIDTH + 1)):
            if j + k < nd:
                sm -= fac[grp, k, j] * x[g, j + k]
        x[g, j] = sm * fac[grp, 0, j]


def make_scatter(kt, ops):
    """``scatter(x, g, el, nm, F, scale)``: x += scale Σ_i N_iᵀ F_i (the contact load Q_c),
    each lane at its own element."""
    k, scatter_dof = kt.k, ops.scatter_dof

    @ti.func
    def scatter(x: ti.template(), g, el, nm, F, scale):
        for i in ti.static(range(k)):
            for j in ti.static(range(4)):
                scatter_dof(x, g, 2 * el[i, :] + j, scale * nm[4 * i + j, :] * F[i, :])

    return scatter


def make_beam_stages(kt, ops):
    """The beam's part of one step, on the arrays ``a`` of the ``advance`` kernel (``arrays.py``):

    ``implicit_stage(a, g, grp, alive, dt, el, nm, F)``:
    S v² = (1 − α h/2) M v − K[(β h/2 + h²/4) v + h (q − q0)] + h Q¹, then
    q_c ← q_c + h/2 (v_c + v²), v_c ← v², x ← 0;
    ``load_change(a, g, el2, nm2, F2, el1, nm1, F1)``: x ← M⁻¹ (Q² − Q¹);
    ``finish(a, g, alive, dt)``: v_c ← v_c + h/2 x. Lanes not ``alive`` keep their q_c, v_c
    (``lanes.keep``). h = ``dt`` [s]; ``el``, ``nm``, ``F``: the contacts' elements, shape
    functions and forces (``contact.py``); α, β: the line's Rayleigh factors, runtime values
    of the run vector (``layout.Run``).
    """
    lane, keep = kt.lane, ops.keep
    scatter = make_scatter(kt, ops)

    @ti.func
    def implicit_stage(a: ti.template(), g, grp, alive, dt, el, nm, F):
        alpha, beta = a.run[Run.RAYLEIGH_ALPHA], a.run[Run.RAYLEIGH_BETA]
        cw = 0.5 * dt * beta + 0.25 * dt * dt
        nd = a.qc.shape[1]
        for i in range(nd):
            a.w[g, i] = cw * a.vc[g, i] + dt * (a.qc[g, i] - a.qc0[g, i])
        for i in range(nd):
            a.x[g, i] = (1.0 - 0.5 * alpha * dt) * band_mv(a.mband, 0, a.vc, g, i) - band_mv(a.kband, grp, a.w, g, i)
        scatter(a.x, g, el, nm, F, dt)
        band_solve(a.sfac, grp, a.x, g)
        for i in range(nd):
            a.qc[g, i] = keep(alive, a.qc[g, i] + 0.5 * dt * (a.vc[g, i] + a.x[g, i]), a.qc[g, i])
            a.vc[g, i] = keep(alive, a.x[g, i], a.vc[g, i])
            a.x[g, i] = lane(0.0)

    @ti.func
    def load_change(a: ti.template(), g, el2, nm2, F2, el1, nm1, F1):
        scatter(a.x, g, el2, nm2, F2, 1.0)
        scatter(a.x, g, el1, nm1, F1, -1.0)
        band_solve(a.mfac, 0, a.x, g)

    @ti.func
    def finish(a: ti.template(), g, alive, dt):
        for i in range(a.vc.shape[1]):
            a.vc[g, i] = keep(alive, a.vc[g, i] + 0.5 * dt * a.x[g, i], a.vc[g, i])

    return implicit_stage, load_change, finish, scatter
