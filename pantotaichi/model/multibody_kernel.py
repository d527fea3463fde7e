"""Taichi kernel pieces of the multibody pantograph (SPEC §2.1); twin of ``model/multibody.py``.

Imported only by the factories of ``model/multibody_pantograph.py`` (so the model layer
does not import Taichi until a kernel is built); the kernels compose them through the
pantograph interface (``engines/taichi_kernels/pantograph.py``).

q̈_p from the reduced multiplier system (Φ_q M⁻¹ Φ_qᵀ) λ = Φ_q M⁻¹ Q − γ,
γ = γ0 − 2α Φ̇ − β² Φ, q̈ = M⁻¹ (Q − Φ_qᵀ λ), assembled over the statically non-zero
entries of Φ_q only and solved by an unrolled Cholesky factorisation. Coordinates,
bodies and joints by the names of ``model/multibody.py``; the state and forces come in
as values ((rows, W) lane matrices, ``engines/taichi_kernels/lanes.py``), the design as
``des[g, column]`` (columns ``kt.design_columns``), the body constants as ``run[slot]``
(slots ``kt.body_slots``). The
small dense objects are Python containers of lanes, unrolled at compile time: Φ_q as
``jac[r][j]`` over its static non-zeros only, Φ and γ as lists, the lower triangle of the
reduced matrix and its factor as ``a[i][j]`` (j ≤ i).
"""

import taichi as ti

from . import multibody as mbm

NB, NC = mbm.N_BODY_COORDS, mbm.N_CONSTRAINTS


def joint_sides(c: dict) -> list:
    """(row x, row y, sign, x, y, φ coordinates of the body (−1 for ground), u_x, u_y) for
    both sides of every joint, in the order ``multibody.constraint_terms`` adds them."""
    sides = []
    for k in range(mbm.N_JOINTS):
        rx, ry = mbm.joint_rows(k)
        for sign, body, u in ((1.0, c["joint_a"][k], c["joint_ua"][k]), (-1.0, c["joint_b"][k], c["joint_ub"][k])):
            coords = (-1, -1, -1) if body == mbm.GROUND else mbm.body_coords(int(body))
            sides.append((rx, ry, sign) + tuple(coords) + (float(u[0]), float(u[1])))
    return sides


def jacobian_pattern(sides) -> list:
    """Static sparsity of Φ_q: ``nz[row][coordinate]``."""
    nz = [[False] * NB for _ in range(NC)]
    for rx, ry, _sign, x, y, phi, _ux, _uy in sides:
        if x >= 0:
            nz[rx][x] = nz[rx][phi] = True
            nz[ry][y] = nz[ry][phi] = True
    return nz


def sparsity(c: dict):
    """Non-zeros of Φ_q as lists: the coordinates of each row, the rows of each body
    coordinate, and ``common[r][r2]`` (r2 ≤ r): the coordinates rows r and r2 share."""
    nz = jacobian_pattern(joint_sides(c))
    row_cols = [[j for j in range(NB) if nz[r][j]] for r in range(NC)]
    col_rows = [[r for r in range(NC) if nz[r][j]] for j in range(NB)]
    common = [[[j for j in range(NB) if nz[r][j] and nz[r2][j]] for r2 in range(r + 1)] for r in range(NC)]
    return row_cols, col_rows, common


def make_cholesky_solve(n: int, kt):
    """``solve(a, b)``: x with a x = b for SPD n×n ``a`` (lower triangle ``a[i][j]``, j ≤ i;
    ``b``, x: lists of n lanes), unrolled."""
    lane = kt.lane

    @ti.func
    def solve(a, b):
        lo = [[lane(0.0) for _j in ti.static(range(i + 1))] for i in ti.static(range(n))]
        for i in ti.static(range(n)):
            for j in ti.static(range(i + 1)):
                sm = a[i][j]
                for k in ti.static(range(j)):
                    sm -= lo[i][k] * lo[j][k]
                if ti.static(i == j):
                    lo[i][i] = ti.sqrt(sm)
                else:
                    lo[i][j] = sm / lo[j][j]
        y = [lane(0.0) for _i in ti.static(range(n))]
        for i in ti.static(range(n)):
            sm = b[i]
            for k in ti.static(range(i)):
                sm -= lo[i][k] * y[k]
            y[i] = sm / lo[i][i]
        x = [lane(0.0) for _i in ti.static(range(n))]
        for i in ti.static(range(n - 1, -1, -1)):
            sm = y[i]
            for k in ti.static(range(i + 1, n)):
                sm -= lo[k][i] * x[k]
            x[i] = sm / lo[i][i]
        return x

    return solve


def make_generalised_force(c: dict, kt, uplift):
    """``force(g, t, q, v, F, fr, des, run)``: Q_p with gravity, drive (uplift moment T0(t)),
    spring boxes, balance spring, contact forces F and friction moments μF (SPEC §2.1)."""
    B, D, real, lane, n_p, W = kt.body_slots, kt.design_columns, kt.real, kt.lane, kt.n_p, kt.W
    Y4, PHI4, YS1, YS2, PHI1, PHI3 = mbm.Y4, mbm.PHI4, mbm.YS1, mbm.YS2, mbm.PHI1, mbm.PHI3

    @ti.func
    def force(g, t, q, v, F, fr, des: ti.template(), run: ti.template()):
        l0, lk, kb, cb, f0 = des[g, D.l0], des[g, D.lk], des[g, D.kb], des[g, D.cb], des[g, D.F0s]
        bs, kr, cphi, phi40 = run[B.bs], run[B.kr], run[B.cphi], run[B.phi40]
        drive_k, drive_c = run[B.drive_k], run[B.drive_c]
        c4, s4 = ti.cos(q[PHI4, :]), ti.sin(q[PHI4, :])
        fn1 = (f0 + kb * (q[Y4, :] - l0 * s4 + lk + bs - q[YS1, :])
               + cb * (v[Y4, :] - l0 * c4 * v[PHI4, :] - v[YS1, :]))
        fn2 = (f0 + kb * (q[Y4, :] + l0 * s4 + lk + bs - q[YS2, :])
               + cb * (v[Y4, :] + l0 * c4 * v[PHI4, :] - v[YS2, :]))
        m_r = kr * (q[PHI4, :] - phi40) + cphi * v[PHI4, :]
        Q = ti.Matrix.zero(real, n_p, W)
        for j in ti.static(range(n_p)):
            Q[j, :] = lane(run[B.weight + j])
        Q[PHI1, :] += (uplift(t, des, g, D.T0, D.T0_touch, run) - drive_k * (q[PHI1, :] - des[g, D.phi1_ref])
                       - drive_c * v[PHI1, :])
        Q[PHI3, :] += m_r
        Q[Y4, :] -= fn1 + fn2
        Q[PHI4, :] += (l0 * c4 * (fn1 - fn2) + fr[0, :] * (q[YS1, :] - q[Y4, :]) + fr[1, :] * (q[YS2, :] - q[Y4, :])
                       - m_r)
        Q[YS1, :] += fn1 - F[0, :]
        Q[YS2, :] += fn2 - F[1, :]
        return Q

    return force


def make_constraints(c: dict, kt):
    """``constraints(q, v)`` → Φ, Φ_q, γ0 of the five revolute joints (as
    ``multibody.constraint_terms``)."""
    sides, lane = joint_sides(c), kt.lane
    row_cols, _col_rows, _common = sparsity(c)

    @ti.func
    def rot(phi, ux, uy):
        cph, sph = ti.cos(phi), ti.sin(phi)
        return cph * ux - sph * uy, sph * ux + cph * uy, -sph * ux - cph * uy, cph * ux - sph * uy

    @ti.func
    def constraints(q, v):
        jac = [{j: lane(0.0) for j in ti.static(row_cols[r])} for r in ti.static(range(NC))]
        phi = [lane(0.0) for _r in ti.static(range(NC))]
        gam = [lane(0.0) for _r in ti.static(range(NC))]
        for side in ti.static(sides):
            rx, ry, sg, x, y, ang, ux, uy = ti.static(*side)
            if ti.static(x < 0):
                phi[rx] += sg * ux
                phi[ry] += sg * uy
            else:
                ru_x, ru_y, dru_x, dru_y = rot(q[ang, :], ux, uy)
                phi[rx] += sg * (q[x, :] + ru_x)
                phi[ry] += sg * (q[y, :] + ru_y)
                jac[rx][x] += sg
                jac[ry][y] += sg
                jac[rx][ang] += sg * dru_x
                jac[ry][ang] += sg * dru_y
                w2 = v[ang, :] * v[ang, :]
                gam[rx] += sg * ru_x * w2
                gam[ry] += sg * ru_y * w2
        return phi, jac, gam

    return constraints


def make_reduced_system(c: dict, kt):
    """``reduced(jac, phi, gam, v, Q, run)`` → lower triangle of Φ_q M⁻¹ Φ_qᵀ and
    Φ_q M⁻¹ Q − γ with Baumgarte's γ = γ0 − 2α Φ̇ − β² Φ, over the non-zeros of Φ_q."""
    row_cols, _col_rows, common = sparsity(c)
    B, alpha, beta, lane = kt.body_slots, c["baum_alpha"], c["baum_beta"], kt.lane

    @ti.func
    def reduced(jac, phi, gam, v, Q, run: ti.template()):
        a_mat = [[lane(0.0) for _r2 in ti.static(range(r + 1))] for r in ti.static(range(NC))]
        rhs = [lane(0.0) for _r in ti.static(range(NC))]
        for r in ti.static(range(NC)):
            phidot = lane(0.0)
            for j in ti.static(row_cols[r]):
                phidot += jac[r][j] * v[j, :]
                rhs[r] += jac[r][j] * Q[j, :] * run[B.inv_mass + j]
            rhs[r] -= gam[r] - 2 * alpha * phidot - beta * beta * phi[r]
            for r2 in ti.static(range(r + 1)):      # (a ti.func here would copy jac per entry)
                sm = lane(0.0)
                for j in ti.static(common[r][r2]):
                    sm += jac[r][j] * jac[r2][j] * run[B.inv_mass + j]
                a_mat[r][r2] = sm
        return a_mat, rhs

    return reduced


def make_multibody(c: dict, kt, uplift):
    """``acc(g, t, q, v, F, fr, des, run)``: q̈_p of the multibody pantograph (SPEC §2.1)."""
    force = make_generalised_force(c, kt, uplift)
    constraints = make_constraints(c, kt)
    reduced = make_reduced_system(c, kt)
    solve = make_cholesky_solve(NC, kt)
    _row_cols, col_rows, _common = sparsity(c)
    B, real, n_p, W = kt.body_slots, kt.real, kt.n_p, kt.W

    @ti.func
    def acc(g, t, q, v, F, fr, des: ti.template(), run: ti.template()):
        Q = force(g, t, q, v, F, fr, des, run)
        phi, jac, gam = constraints(q, v)
        a_mat, rhs = reduced(jac, phi, gam, v, Q, run)
        lam = solve(a_mat, rhs)
        out = ti.Matrix.zero(real, n_p, W)
        for j in ti.static(range(NB)):         # q̈ = M⁻¹ (Q − Φ_qᵀ λ) on the bodies
            sm = Q[j, :]
            for r in ti.static(col_rows[j]):
                sm -= jac[r][j] * lam[r]
            out[j, :] = sm * run[B.inv_mass + j]
        for j in ti.static((mbm.YS1, mbm.YS2)):  # the strips carry no joint
            out[j, :] = Q[j, :] * run[B.inv_mass + j]
        return out

    return acc


def make_strip_offset(kt):
    """``offset(i, des, g)``: contact i's position relative to the reference point, ∓l0 for
    the rear / front strip [m] (as ``Multibody.contact_offsets``)."""
    l0 = kt.design_columns.l0

    @ti.func
    def offset(i: ti.template(), des: ti.template(), g):
        return (2 * i - 1) * des[g, l0]

    return offset
