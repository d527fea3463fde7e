"""Kernel pieces of the beam (the implicit part of the scheme, docs/scheme.md step 2 and 5).

Banded storage as in scipy (lower form, half-bandwidth 3): ``band[g, k, j] = A[j + k, j]``
for support-factor group g. Beam arrays are instance-major ndarrays ``x[s_inst, dof]``.
Twin of ``numpy_engine.BeamSolver``.
"""

import taichi as ti

BANDWIDTH = 3   # Hermite beam elements couple the dofs of two neighbouring nodes


@ti.func
def band_mv(band: ti.template(), g, x: ti.template(), s_inst, i):
    """(A x)_i for symmetric A in lower band storage band[g, k, j]."""
    nd = x.shape[1]
    sm = band[g, 0, i] * x[s_inst, i]
    for k in ti.static(range(1, BANDWIDTH + 1)):
        if i - k >= 0:
            sm += band[g, k, i - k] * x[s_inst, i - k]
        if i + k < nd:
            sm += band[g, k, i] * x[s_inst, i + k]
    return sm


@ti.func
def band_solve(fac: ti.template(), g, x: ti.template(), s_inst):
    """In-place solve of L Lᵀ x = b with L in scipy lower band form fac[g, k, j] = L[j+k, j],
    except the diagonal row, which holds 1/L[j, j] (multiplications instead of divisions)."""
    nd = x.shape[1]
    for j in range(nd):
        sm = x[s_inst, j]
        for k in ti.static(range(1, BANDWIDTH + 1)):
            if j - k >= 0:
                sm -= fac[g, k, j - k] * x[s_inst, j - k]
        x[s_inst, j] = sm * fac[g, 0, j]
    for jj in range(nd):
        j = nd - 1 - jj
        sm = x[s_inst, j]
        for k in ti.static(range(1, BANDWIDTH + 1)):
            if j + k < nd:
                sm -= fac[g, k, j] * x[s_inst, j + k]
        x[s_inst, j] = sm * fac[g, 0, j]


def make_scatter(n_contacts: int):
    """``scatter(x, s_inst, el, nm, F, scale)``: x += scale Σ_i N_iᵀ F_i (the contact load Q_c)."""

    @ti.func
    def scatter(x: ti.template(), s_inst, el, nm, F, scale):
        for i in ti.static(range(n_contacts)):
            for j in ti.static(range(4)):
                x[s_inst, 2 * el[i] + j] += scale * nm[i, j] * F[i]

    return scatter


def make_beam_stages(c: dict, kt):
    """The beam's part of one step (same arrays as the ``advance`` kernel):

    ``implicit_stage``: S v² = (1 − α h/2) M v − K[(β h/2 + h²/4) v + h (q − q0)] + h Q¹
    (``cw`` = β h/2 + h²/4), then q_c ← q_c + h/2 (v_c + v²), v_c ← v², x ← 0;
    ``load_change``: x ← M⁻¹ (Q² − Q¹);  ``finish``: v_c ← v_c + h/2 x.
    """
    alpha = c["rayleigh_alpha"]
    scatter = make_scatter(kt.k)

    @ti.func
    def implicit_stage(s_inst, g, dt, cw, el, nm, F, qc: ti.template(), vc: ti.template(), qc0: ti.template(),
                       w: ti.template(), x: ti.template(), kband: ti.template(), mband: ti.template(),
                       sfac: ti.template()):
        nd = qc.shape[1]
        for i in range(nd):
            w[s_inst, i] = cw * vc[s_inst, i] + dt * (qc[s_inst, i] - qc0[s_inst, i])
        for i in range(nd):
            x[s_inst, i] = (1.0 - 0.5 * alpha * dt) * band_mv(mband, 0, vc, s_inst, i) - band_mv(kband, g, w, s_inst, i)
        scatter(x, s_inst, el, nm, F, dt)
        band_solve(sfac, g, x, s_inst)
        for i in range(nd):
            qc[s_inst, i] += 0.5 * dt * (vc[s_inst, i] + x[s_inst, i])
            vc[s_inst, i] = x[s_inst, i]
            x[s_inst, i] = 0.0

    @ti.func
    def load_change(s_inst, el2, nm2, F2, el1, nm1, F1, x: ti.template(), mfac: ti.template()):
        scatter(x, s_inst, el2, nm2, F2, 1.0)
        scatter(x, s_inst, el1, nm1, F1, -1.0)
        band_solve(mfac, 0, x, s_inst)

    @ti.func
    def finish(s_inst, dt, vc: ti.template(), x: ti.template()):
        for i in range(vc.shape[1]):
            vc[s_inst, i] += 0.5 * dt * x[s_inst, i]

    return implicit_stage, load_change, finish, scatter
