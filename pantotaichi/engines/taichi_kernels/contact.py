"""Kernel pieces of the moving contacts (SPEC §2.1, §2.3); twin of ``model/contact.py`` and
``model/dynamics.contacts``.

Per lane group g (``lanes.py``), from the kernel arrays ``a`` (``arrays.py``): the beam arrays
(``a.qc``, ``a.vc``, ndarrays of lanes) are read through :func:`make_wire_dot` at each lane's
own element, the design matrix as ``a.des[g, column]``, the sampled profiles (``a.mu``,
``a.rough``: one row per instance slot) by gathers; the pantograph state ``q``, ``v``
((n_p, W) matrices) comes in as values.
"""

import taichi as ti

from .layout import Run


def make_interp(ops):
    """``interp(tab, g, s, spacing)``: value and slope of the sampled profiles ``tab[slot, :]``
    of the lanes of group g (spacing ``spacing`` [m], linear between samples, clamped at the
    ends) at s [m] (a lane)."""
    gather = ops.gather

    @ti.func
    def interp(tab: ti.template(), g, s, spacing):
        u = ti.min(ti.max(s / spacing, 0.0), tab.shape[1] - 1.000001)
        i = ti.cast(ti.floor(u), ti.i32)
        w = u - i
        t0, t1 = gather(tab, g, i), gather(tab, g, i + 1)
        return (1.0 - w) * t0 + w * t1, (t1 - t0) / spacing

    return interp


@ti.func
def hermite(xi, le):
    """Cubic Hermite shape functions N(ξ) of an element of length ``le`` [m]: (4, W)."""
    return ti.Matrix.rows([1 - 3 * xi**2 + 2 * xi**3, le * (xi - 2 * xi**2 + xi**3), 3 * xi**2 - 2 * xi**3,
                           le * (-xi**2 + xi**3)])


@ti.func
def hermite_slope(xi, le):
    """dN/dξ of the Hermite shape functions: (4, W)."""
    return ti.Matrix.rows([-6 * xi + 6 * xi**2, le * (1 - 4 * xi + 3 * xi**2), 6 * xi - 6 * xi**2,
                           le * (-2 * xi + 3 * xi**2)])


def make_wire_dot(ops):
    """``wire_dot(x, g, b, n)``: Nᵀ x over each lane's element, whose first dof is ``b[l]``
    (beam array ``x[g, :]``, shape functions ``n`` (4, W))."""
    gather_dof = ops.gather_dof

    @ti.func
    def wire_dot(x: ti.template(), g, b, n):
        return (n[0, :] * gather_dof(x, g, b) + n[1, :] * gather_dof(x, g, b + 1)
                + n[2, :] * gather_dof(x, g, b + 2) + n[3, :] * gather_dof(x, g, b + 3))

    return wire_dot


def make_strip_offset(kt):
    """``offset(i, des, g)``: contact i's position relative to the reference point [m], the
    pantograph's piece (``Pantograph.make_offset_piece``; multibody: ∓l0 for the rear / front
    strip; lumped: its one contact at 0)."""
    return kt.pantograph.make_offset_piece(kt)


def make_locate(kt, ops, uniform: bool = False):
    """``locate(a, s)`` → element e (i32 lanes), local coordinate ξ and element length L_e
    [m] (lanes) of the points s [m] (a lane), twin of ``LineMesh.locate`` (SPEC §2.3).

    A uniform mesh (run slot ``UNIFORM_MESH`` = 1) keeps e = ⌊s / L_e⌋, ξ = s / L_e − e with
    the one length of slot ``ELEMENT_LENGTH``. Otherwise (unequal spans) the search is
    bounded: the cell ⌊s / h⌋ of a uniform grid of the shortest element's length h (slot
    ``CELL_LENGTH``) names the element at the cell's start (``a.cell_element``); s lies in
    that element or the next (a cell is no longer than any element), and one step down and
    two up also absorb a cell index off by one from rounding; then ξ = (s − x_e) / L_e with
    the element's own length (``a.node_x``, ``a.elem_len``). The flag is the same for every
    lane (a branch, not a select). ``uniform``: the kernel is for uniform meshes only (the
    compile-time constant ``uniform_mesh``), so the search is not compiled at all: it is most
    of the contact code, and at W = 8 it cost ≈ 8 % more compile CPU on lines that never run
    it (docs/benchmarks.md, "Issue 15: the bench side by side (wave 4)")."""
    lane, gather_line = kt.lane, ops.gather_line

    @ti.func
    def locate(a: ti.template(), s):
        n_elements = a.qc.shape[1] // 2 - 1
        le = lane(a.run[Run.ELEMENT_LENGTH])
        e = ti.min(ti.max(ti.cast(ti.floor(s / le), ti.i32), 0), n_elements - 1)
        xi = s / le - e
        if ti.static(not uniform):
            if a.run[Run.UNIFORM_MESH] < 0.5:
                h = a.run[Run.CELL_LENGTH]
                cell = ti.min(ti.max(ti.cast(ti.floor(s / h), ti.i32), 0), a.cell_element.shape[0] - 1)
                e = gather_line(a.cell_element, cell)
                e = ti.select((e > 0) & (s < gather_line(a.node_x, e)), e - 1, e)
                for _up in ti.static(range(2)):
                    e = ti.select((e < n_elements - 1) & (s >= gather_line(a.node_x, e + 1)), e + 1, e)
                le = gather_line(a.elem_len, e)
                xi = (s - gather_line(a.node_x, e)) / le
        return e, xi, le

    return locate


def make_one_contact(c: dict, kt, ops):
    """``one_contact(a, g, s, ys, vs, speed, moving)`` → F, μF, element, shape functions,
    μ, wire height of one contact of the lanes of group g at position s [m] for the contact
    point's height ``ys`` [m] and velocity ``vs`` [m/s] (lanes), train ``speed`` [m/s],
    ``moving`` (t ≥ t_r); the beam, the profiles and the line's runtime constants (wire height,
    K_j, c_j, sample spacing: ``layout.Run``) from ``a``. Only whether the law is damped
    (c_j > 0) is compiled in."""
    damped, lane = c["contact_damped"], kt.lane
    interp, wire_dot, locate = make_interp(ops), make_wire_dot(ops), make_locate(kt, ops, c.get("uniform_mesh", False))

    @ti.func
    def wire_velocity(a: ti.template(), g, b, n, dn, rate, v_slope, moving):
        """ẏ of the wire under the moving contact: Nᵀ v_c, plus V d(Nᵀq_c)/ds + V r'(s) while
        running (``dn`` = dN/dξ, ``rate`` = V / L_e, ``v_slope`` = V r'(s))."""
        ycd = wire_dot(a.vc, g, b, n)
        if moving:
            ycd += rate * wire_dot(a.qc, g, b, dn) + v_slope
        return ycd

    @ti.func
    def one_contact(a: ti.template(), g, s, ys, vs, speed, moving):
        wire0, kj, spacing = a.run[Run.WIRE_HEIGHT], a.run[Run.CONTACT_STIFFNESS], a.run[Run.SAMPLE_SPACING]
        e, xi, le = locate(a, s)
        n = hermite(xi, le)
        b = 2 * e
        # statements in the order of the numpy twin and of earlier kernels (the order fixes
        # the rounding under fast math, docs/scheme.md)
        yc = wire_dot(a.qc, g, b, n)
        r, slope = interp(a.rough, g, s, spacing)
        delta = ys - (wire0 + yc + r)
        f = kj * delta
        if ti.static(damped):
            ycd = wire_velocity(a, g, b, n, hermite_slope(xi, le), speed / le, speed * slope, moving)
            f += a.run[Run.CONTACT_DAMPING] * (vs - ycd)
        force = ti.select(delta > 0, ti.max(f, 0.0), 0.0)     # unilateral: per lane, no branch
        m, _slope = interp(a.mu, g, s, spacing)
        wire = wire0 + yc + r
        fric = lane(0.0)
        if moving:
            fric = m * force
        return force, fric, e, n, m, wire

    return one_contact


def make_contact(c: dict, kt, ops):
    """``contact(a, g, t, q, v)`` → F, friction μF (0 before t_r), elements (i32), shape
    functions (rows 4i..4i+3 for contact i), μ, positions s and wire heights of the k contacts
    of every lane of group g ((k, W) or (4k, W) matrices) at time t [s] for the pantograph
    state q, v ((n_p, W)); the beam (``a.qc``, ``a.vc``), design (``a.des``), profiles
    (``a.mu``, ``a.rough``) and run vector (``a.run``) from the kernel arrays ``a``."""
    cols = kt.design_columns
    k, real, W, coords = kt.k, kt.real, kt.W, kt.contact_coords
    offset = make_strip_offset(kt)
    one_contact = make_one_contact(c, kt, ops)

    @ti.func
    def contact(a: ti.template(), g, t, q, v):
        speed = a.des[g, cols.speed]
        moving = t >= a.run[Run.T_RUN]
        travel = speed * ti.max(t - a.run[Run.T_RUN], 0.0)
        force, fric = ti.Matrix.zero(real, k, W), ti.Matrix.zero(real, k, W)
        muv, sv, wire = ti.Matrix.zero(real, k, W), ti.Matrix.zero(real, k, W), ti.Matrix.zero(real, k, W)
        el = ti.Matrix.zero(ti.i32, k, W)
        nm = ti.Matrix.zero(real, 4 * k, W)
        for i in ti.static(range(k)):
            s = a.run[Run.S0] + travel + offset(i, a.des, g)
            f_i, fr_i, e_i, n, m_i, wire_i = one_contact(a, g, s, q[coords[i], :], v[coords[i], :], speed, moving)
            force[i, :] = f_i
            fric[i, :] = fr_i
            el[i, :] = e_i
            muv[i, :] = m_i
            sv[i, :] = s
            wire[i, :] = wire_i
            for j in ti.static(range(4)):
                nm[4 * i + j, :] = n[j, :]
        return force, fric, el, nm, muv, sv, wire

    return contact
