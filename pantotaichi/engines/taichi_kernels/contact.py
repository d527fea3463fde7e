"""Kernel pieces of the moving contacts (SPEC §2.1, §2.3); twin of ``model/contact.py`` and
``model/dynamics.contacts``.

The beam arrays (``qc``, ``vc``, instance-major ndarrays) are read through
:func:`wire_dot`, the design matrix as ``des[s_inst, column]``; the pantograph state
``q``, ``v`` comes in as values.
"""

import taichi as ti

from .layout import DESIGN, Run


def make_interp(spacing: float):
    """``interp(tab, s_inst, s)``: value and slope of the sampled profile ``tab[s_inst, :]``
    (spacing ``spacing`` [m], linear between samples, clamped at the ends) at s [m]."""

    @ti.func
    def interp(tab: ti.template(), s_inst, s):
        u = ti.min(ti.max(s / spacing, 0.0), tab.shape[1] - 1.000001)
        i = ti.cast(ti.floor(u), ti.i32)
        w = u - i
        return (1.0 - w) * tab[s_inst, i] + w * tab[s_inst, i + 1], (tab[s_inst, i + 1] - tab[s_inst, i]) / spacing

    return interp


@ti.func
def hermite(xi, le):
    """Cubic Hermite shape functions N(ξ) of an element of length ``le`` [m]."""
    return ti.Vector([1 - 3 * xi**2 + 2 * xi**3, le * (xi - 2 * xi**2 + xi**3), 3 * xi**2 - 2 * xi**3,
                      le * (-xi**2 + xi**3)])


@ti.func
def hermite_slope(xi, le):
    """dN/dξ of the Hermite shape functions."""
    return ti.Vector([-6 * xi + 6 * xi**2, le * (1 - 4 * xi + 3 * xi**2), 6 * xi - 6 * xi**2,
                      le * (-2 * xi + 3 * xi**2)])


@ti.func
def wire_dot(x: ti.template(), s_inst, b, n):
    """Nᵀ x over the element whose first dof is ``b`` (beam array ``x[s_inst, :]``)."""
    return n[0] * x[s_inst, b] + n[1] * x[s_inst, b + 1] + n[2] * x[s_inst, b + 2] + n[3] * x[s_inst, b + 3]


def make_strip_offset(c: dict):
    """``offset(i, des, s_inst)``: contact i's position relative to the reference point [m]
    (multibody: ∓l0 for the rear / front strip; lumped: its one contact at 0)."""
    if c["variant"] == "multibody":
        l0 = DESIGN["multibody"].L0

        @ti.func
        def offset(i: ti.template(), des: ti.template(), s_inst):
            return (2 * i - 1) * des[s_inst, l0]
    else:
        @ti.func
        def offset(i: ti.template(), des: ti.template(), s_inst):
            return 0.0
    return offset


def make_one_contact(c: dict):
    """``one_contact(...)`` → F, μF, element, shape functions, μ, wire height of one contact
    at position s [m] for the contact point's height ``ys`` and velocity ``vs``."""
    wire0, kj, cj = c["wire_height"], c["kj"], c["cj"]
    interp = make_interp(c["mu_spacing"])

    @ti.func
    def wire_velocity(s_inst, b, xi, n, qc: ti.template(), vc: ti.template(), speed, slope, moving, le):
        """ẏ of the wire under the moving contact: Nᵀ v_c, plus V d(Nᵀq_c)/ds + V r'(s) while running."""
        ycd = wire_dot(vc, s_inst, b, n)
        if moving:
            ycd += speed / le * wire_dot(qc, s_inst, b, hermite_slope(xi, le)) + speed * slope
        return ycd

    @ti.func
    def one_contact(s_inst, s, ys, vs, speed, moving, qc: ti.template(), vc: ti.template(),
                    mu: ti.template(), rough: ti.template(), le, n_elements):
        e = ti.min(ti.max(ti.cast(ti.floor(s / le), ti.i32), 0), n_elements - 1)
        xi = s / le - e
        n = hermite(xi, le)
        b = 2 * e
        # statements in the order of the numpy twin and of earlier kernels: under fast math
        # the order fixes the rounding (docs/scheme.md), so results stay bitwise the same
        yc = wire_dot(qc, s_inst, b, n)
        r, slope = interp(rough, s_inst, s)
        delta = ys - (wire0 + yc + r)
        f = kj * delta
        if ti.static(cj > 0):
            f += cj * (vs - wire_velocity(s_inst, b, xi, n, qc, vc, speed, slope, moving, le))
        force = 0.0
        if delta > 0:
            force = ti.max(f, 0.0)
        m, _slope = interp(mu, s_inst, s)
        wire = wire0 + yc + r
        fric = 0.0
        if moving:
            fric = m * force
        return force, fric, e, n, m, wire

    return one_contact


def make_contact(c: dict, kt):
    """``contact(s_inst, t, q, v, des, qc, vc, mu, rough, run)`` → F, friction μF (0 before t_r),
    elements, shape functions (k, 4), μ, positions s and wire heights of the k contacts."""
    cols = DESIGN[c["variant"]]
    k, real, veck, coords = kt.k, kt.real, kt.veck, kt.contact_coords
    offset = make_strip_offset(c)
    one_contact = make_one_contact(c)

    @ti.func
    def contact(s_inst, t, q, v, des: ti.template(), qc: ti.template(), vc: ti.template(), mu: ti.template(),
                rough: ti.template(), run: ti.template()):
        speed = des[s_inst, cols.SPEED]
        le = run[Run.ELEMENT_LENGTH]
        moving = t >= run[Run.T_RUN]
        travel = speed * ti.max(t - run[Run.T_RUN], 0.0)
        force, fric, muv, sv, wire = veck(0.0), veck(0.0), veck(0.0), veck(0.0), veck(0.0)
        el = ti.Vector([0] * k)
        nm = ti.Matrix.zero(real, k, 4)
        for i in ti.static(range(k)):
            s = run[Run.S0] + travel + offset(i, des, s_inst)
            force[i], fric[i], el[i], n, muv[i], wire[i] = one_contact(
                s_inst, s, q[coords[i]], v[coords[i]], speed, moving, qc, vc, mu, rough, le, qc.shape[1] // 2 - 1)
            sv[i] = s
            for j in ti.static(range(4)):
                nm[i, j] = n[j]
        return force, fric, el, nm, muv, sv, wire

    return contact
