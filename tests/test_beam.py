"""Verification of the ROCL beam against closed-form Euler–Bernoulli results (SPEC §2.2, §2.3).

A single span with very stiff end supports and no lumped masses is a simply supported
beam; its closed forms (static deflection, natural frequencies, Frýba's moving force)
are the references. Tolerances come from Hermite-element theory (nodal exactness,
O(h⁴) eigenvalue convergence), the support compliance and the solver tolerances.
"""
from __future__ import annotations

import numpy as np
import pytest
from numpy.polynomial import polynomial as npoly
from scipy.linalg import cho_solve_banded, cholesky_banded, eigh

from pantotaichi.model import beam, contact, line
from pantotaichi.params import G, LineParams
from pantotaichi.verification import moving_load_response

EI, RHO_A, SPAN = 2.2e5, 7.2, 8.0
K_STIFF = 1e10      # [N/m] end supports; compliance 1e-10 m/N vs 4.8e-5 m/N of the beam


def simply_supported(elements: int, support_stiffness: float = K_STIFF, **kw):
    p = LineParams(span=SPAN, mass_per_length=RHO_A, bending_stiffness=EI, support_stiffness=support_stiffness,
                   support_mass=0.0, joint_mass=0.0, **kw)
    return line.build_line(p, n_spans=1, elements_per_span=elements)


def static_solve(mesh, rhs):
    return cho_solve_banded((cholesky_banded(mesh.stiffness_band(1.0), lower=True), True), rhs)


# ------------------------------------------------------------------ statics

@pytest.mark.parametrize("a", [SPAN / 2, 2.9])   # on a node; inside an element
def test_point_load_deflection_is_nodally_exact(a):
    # Reference: simply supported beam, point load P at x = a (b = L − a):
    #   y(x) = −P b x (L² − b² − x²)/(6 L EI) for x ≤ a (mirror for x > a); at midspan
    #   δ = P L³/(48 EI). The springy supports add the rigid motion of the span,
    #   −P (b (L − x) + a x)/(L² k_s). Hermite cubics are nodally exact for a consistent
    #   point load N(ξ_a)ᵀP (the exact solution is piecewise cubic), so the only error
    #   is round-off: cond(K) ~ k_s L_e³/EI ~ 1e7 → ~1e-9 relative.
    mesh = simply_supported(8)
    P = 1000.0
    q = static_solve(mesh, -P * mesh.point_vectors([a])[0])
    x = np.arange(mesh.n_dof // 2) * mesh.element_length
    L, b = SPAN, SPAN - a
    left = P * b * x * (L**2 - b**2 - x**2) / (6 * L * EI)
    xr = L - x
    right = P * a * xr * (L**2 - a**2 - xr**2) / (6 * L * EI)
    exact = -np.where(x <= a, left, right) - P * (b * (L - x) + a * x) / (L**2 * K_STIFF)
    err = np.max(np.abs(q[0::2] - exact)) / (P * L**3 / (48 * EI))
    print(f"measured: point load at a = {a} m, max nodal error / δ_mid = {err:.2e}")
    assert err < 1e-8
    if a == SPAN / 2:
        # the headline closed form, with the support compliance P/(2 k_s) as its tolerance
        mid = q[2 * 4]
        assert abs(-mid - P * L**3 / (48 * EI)) <= P / (2 * K_STIFF) * (1 + 1e-6) + 1e-12


def test_gravity_sag_is_nodally_exact():
    # Reference: uniform load q = ρA g, y(x) = −q x (L³ − 2 L x² + x³)/(24 EI), midspan
    # 5 q L⁴/(384 EI) ≈ 18 mm; each support carries qL/2 so the springs add −qL/(2 k_s).
    # Consistent loads (element_uniform_load) make Hermite nodal values exact: round-off.
    mesh = simply_supported(8)
    q0 = mesh.static_profile(1.0, np.zeros(mesh.n_supports))
    x = np.arange(mesh.n_dof // 2) * mesh.element_length
    qg = RHO_A * G
    exact = -qg * x * (SPAN**3 - 2 * SPAN * x**2 + x**3) / (24 * EI) - qg * SPAN / (2 * K_STIFF)
    sag = 5 * qg * SPAN**4 / (384 * EI)
    print(f"measured: gravity sag, max nodal error / sag = {np.max(np.abs(q0[0::2] - exact)) / sag:.2e}")
    assert np.max(np.abs(q0[0::2] - exact)) < 1e-8 * sag
    assert q0[8] == pytest.approx(-sag - qg * SPAN / (2 * K_STIFF), rel=1e-9)
    # the weight vector is the consistent load: it sums to the total weight
    assert np.sum(mesh.gravity_load[0::2]) == pytest.approx(-qg * SPAN, rel=1e-12)


def test_static_compliance_at_points():
    # LineMesh.compliance_at (used by the static equilibrium, SPEC §2) is N K⁻¹ Nᵀ: at
    # midspan L³/(48 EI) + 1/(2 k_s); between x_a = 2.9 m and x_b = L/2 the beam formula
    # b x (L² − b² − x²)/(6 L EI) (x ≤ a) plus the rigid part; symmetric (Maxwell).
    # Nodally exact elements, so round-off (1e-9 relative with cond(K) ~ 1e7).
    mesh = simply_supported(8)
    g = mesh.compliance_at(1.0, np.array([SPAN / 2, 2.9]))
    L, a, x = SPAN, 2.9, SPAN / 2          # unit load at a, response at x > a (mirror formula)
    xr = L - x
    g_ab = a * xr * (L**2 - a**2 - xr**2) / (6 * L * EI) + ((L - a) * (L - x) + a * x) / (L**2 * K_STIFF)
    assert g[0, 0] == pytest.approx(L**3 / (48 * EI) + 1 / (2 * K_STIFF), rel=1e-9)
    assert g[0, 1] == pytest.approx(g_ab, rel=1e-9) and g[1, 0] == pytest.approx(g[0, 1], rel=1e-12)


def test_support_reference_heights_lift_the_line_rigidly():
    # With no weight, raising both support references by Δh moves the span rigidly by Δh
    # (K q = Σ k_s Δh e_i has the solution q = Δh at every y dof, 0 slopes): exact.
    mesh = simply_supported(4, support_stiffness=5e6)
    free = line.LineMesh(mesh.params, mesh.n_elements, mesh.element_length, mesh.n_dof, mesh.mass_band,
                         mesh.beam_stiffness_band, mesh.support_dof, mesh.support_x, np.zeros(mesh.n_dof))
    q = free.static_profile(1.0, np.full(2, 2e-3))
    assert np.allclose(q[0::2], 2e-3, atol=1e-15) and np.allclose(q[1::2], 0.0, atol=1e-15)


# ------------------------------------------------------------------ unequal spans

def two_spans(elements: int, support_stiffness: float = K_STIFF):
    """Spans of 3 m and 5 m (a surveyed line's unequal spans): elements of 3/n and 5/n m."""
    p = LineParams(span=SPAN, mass_per_length=RHO_A, bending_stiffness=EI, support_stiffness=support_stiffness,
                   support_mass=0.0, joint_mass=0.0)
    return line.build_line_from_supports(p, [0.0, 3.0, SPAN], elements_per_span=elements)


def test_unequal_spans_are_nodally_exact():
    # Hermite elements give the exact nodal values of an Euler–Bernoulli beam for consistent
    # loads on any mesh (the Green's function is piecewise cubic), so the continuous two-span
    # beam meshed with 3 elements per span (1 m and 5/3 m) and with 15 (0.2 m and 1/3 m,
    # whose nodes include the coarse ones) agree at the shared nodes to round-off
    # (cond(K) ~ k_s L_e³/EI ~ 1e8 → ~1e-8 relative), under a point load at 5.5 m (inside an
    # element of both) and under gravity (measured: 2.3e-13).
    coarse, fine = two_spans(3), two_spans(15)
    assert not coarse.uniform and np.allclose(np.diff(coarse.node_x), [1, 1, 1, 5 / 3, 5 / 3, 5 / 3], rtol=1e-15)
    assert np.array_equal(coarse.node_x[coarse.support_dof // 2], [0.0, 3.0, SPAN])
    shared = np.searchsorted(fine.node_x, coarse.node_x)
    assert np.allclose(fine.node_x[shared], coarse.node_x, rtol=0, atol=1e-12)
    for load in (lambda m: -1000.0 * m.point_vectors([5.5])[0], lambda m: m.gravity_load):
        qc, qf = static_solve(coarse, load(coarse)), static_solve(fine, load(fine))
        scale = np.max(np.abs(qf[0::2]))
        err = np.max(np.abs(qc[0::2] - qf[2 * shared])) / scale
        print(f"measured: unequal spans, coarse vs fine nodal deflection {err:.1e}")
        np.testing.assert_allclose(qc[0::2], qf[2 * shared], rtol=0, atol=1e-8 * scale)
        np.testing.assert_allclose(qc[1::2], qf[2 * shared + 1], rtol=0, atol=1e-8 * np.max(np.abs(qf[1::2])))
    assert np.sum(coarse.gravity_load[0::2]) == pytest.approx(-RHO_A * G * SPAN, rel=1e-12)


def test_equal_spans_from_supports_match_the_uniform_line():
    # The same layout from support positions (node positions computed, not multiples of L_e):
    # the same matrices to round-off in the element lengths (1e-15 relative).
    p = LineParams()
    uniform = line.build_line(p, n_spans=5, elements_per_span=3)
    surveyed = line.build_line_from_supports(p, np.arange(6) * p.span, elements_per_span=3)
    assert uniform.uniform and not surveyed.uniform
    assert np.array_equal(uniform.support_dof, surveyed.support_dof) and uniform.n_dof == surveyed.n_dof
    np.testing.assert_allclose(surveyed.node_x, uniform.node_x, rtol=1e-15, atol=1e-13)
    for name in ("mass_band", "beam_stiffness_band", "gravity_load"):
        a, b = getattr(surveyed, name), getattr(uniform, name)
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * np.max(np.abs(b)), err_msg=name)
    with pytest.raises(ValueError, match="increasing"):
        line.build_line_from_supports(p, [0.0, 5.0, 4.0])


def test_locate_on_nodes_matches_the_uniform_rule():
    # beam.locate_nodes on the nodes of a uniform mesh: the element ⌊x / L_e⌋ (a point on a
    # node in the element it starts, clipped at both ends) and ξ to round-off.
    le, n_el = 0.75, 12
    nodes = np.arange(n_el + 1) * le
    rng = np.random.default_rng(3)
    x = np.concatenate([rng.uniform(-1.0, n_el * le + 1.0, 200), nodes])
    e_u, xi_u = beam.locate(x, le, n_el)
    e_n, xi_n, le_n = beam.locate_nodes(x, nodes)
    assert np.array_equal(e_u, e_n) and np.allclose(le_n, le, rtol=1e-15)
    np.testing.assert_allclose(xi_n, xi_u, rtol=0, atol=1e-12)


# ------------------------------------------------------------------ frequencies

def ss_frequencies(elements: int, modes: int) -> np.ndarray:
    """Lowest ω_n of the FE beam with the end y-dofs removed (ideal simple supports)."""
    mesh = simply_supported(elements)
    keep = np.setdiff1d(np.arange(mesh.n_dof), mesh.support_dof)
    k = beam.band_to_dense(mesh.beam_stiffness_band)[np.ix_(keep, keep)]
    m = beam.band_to_dense(mesh.mass_band)[np.ix_(keep, keep)]
    return np.sqrt(eigh(k, m, eigvals_only=True, subset_by_index=[0, modes - 1]))


def test_natural_frequencies_converge_at_fourth_order():
    # Reference: ω_n = (nπ/L)² √(EI/ρA). Consistent-mass cubic Hermite elements converge
    # in eigenvalue as O(h^{2(p+1−m)}) = O(h⁴) (p = 3, m = 2) from above (Rayleigh–Ritz):
    # halving h must cut the error by ≈ 16 and every FE frequency must be ≥ exact.
    n = np.arange(1, 5)
    exact = (n * np.pi / SPAN) ** 2 * np.sqrt(EI / RHO_A)
    errs = [ss_frequencies(e, 4) / exact - 1 for e in (4, 8, 16)]
    assert all(np.all(err > 0) for err in errs)
    ratio = errs[1] / errs[2]
    print("measured: ω error (4, 8, 16 el.):", [np.array2string(e, precision=2) for e in errs],
          "ratio 8→16:", np.array2string(ratio, precision=2))
    assert np.all(np.abs(np.log2(ratio) - 4) < 0.15), ratio
    # the constant of err ≈ C (n h/L)⁴ is the same for every mode (≈ 0.07 for ω) and
    # predicts the 32-element errors from the 16-element ones to the same ±10 %
    c = errs[2] * (16 / n) ** 4
    assert np.ptp(c) < 0.1 * c.mean(), c
    fine = ss_frequencies(32, 4) / exact - 1
    print("measured: ω error on 32 elements:", np.array2string(fine, precision=2))
    assert np.allclose(fine, c * (n / 32) ** 4, rtol=0.1), fine


def test_model_supports_give_simply_supported_frequencies():
    # The model's springy supports (k_s = 1e10 N/m): the spring softens mode n by a
    # relative ~ (end shear)²/(k_s · modal stiffness) ≈ 1e-5 n²; the FE error on 32
    # elements is < 1e-6 (previous test), so 1e-4 bounds the difference.
    mesh = simply_supported(32)
    k = beam.band_to_dense(mesh.stiffness_band(1.0))
    m = beam.band_to_dense(mesh.mass_band)
    w = np.sqrt(eigh(k, m, eigvals_only=True, subset_by_index=[0, 3]))
    n = np.arange(1, 5)
    exact = (n * np.pi / SPAN) ** 2 * np.sqrt(EI / RHO_A)
    print("measured: ω error with k_s = 1e10 supports:", np.array2string(w / exact - 1, precision=2))
    assert np.all(np.abs(w / exact - 1) < 1e-4)


# ------------------------------------------------------------------ element

def test_hermite_interpolation_is_exact_for_cubics():
    # Reference: any cubic p(x) on [0, L_e] equals N(ξ)·[p(0), p'(0), p(L_e), p'(L_e)]
    # and its slope is N'(ξ)/L_e · (same). Exact algebra: round-off only.
    le = 2.0
    rng = np.random.default_rng(1)
    c = rng.standard_normal(4)
    xi = np.linspace(0, 1, 23)
    x = xi * le
    dc = npoly.polyder(c)
    qe = np.array([npoly.polyval(0, c), npoly.polyval(0, dc), npoly.polyval(le, c), npoly.polyval(le, dc)])
    assert np.allclose(beam.shape_functions(xi, le) @ qe, npoly.polyval(x, c), rtol=0, atol=1e-13)
    assert np.allclose(beam.shape_derivatives(xi, le) @ qe / le, npoly.polyval(x, dc), rtol=0, atol=1e-13)
    # partition of unity and nodal interpolation
    assert np.allclose(beam.shape_functions(xi, le)[:, [0, 2]].sum(axis=1), 1.0)
    assert np.allclose(beam.shape_functions([0.0, 1.0], le), [[1, 0, 0, 0], [0, 0, 1, 0]])


def _shape_polynomials(le):
    """Coefficients in x of the four shape functions, fitted from 4 samples (exact: cubics)."""
    x = np.linspace(0, le, 4)
    return [npoly.polyfit(x, beam.shape_functions(x / le, le)[:, i], 3) for i in range(4)]


def test_element_matrices_integrate_shape_functions():
    # References: M_e = ρA ∫ NᵀN dx (degree 6), K_e = EI ∫ N''ᵀN'' dx (degree 2),
    # f_e = q ∫ Nᵀ dx. Gauss–Legendre with 5 points is exact to degree 9: round-off.
    le = 1.7
    polys = _shape_polynomials(le)
    g, w = np.polynomial.legendre.leggauss(5)
    x, w = le / 2 * (g + 1), le / 2 * w
    n = np.array([npoly.polyval(x, p) for p in polys])
    d2 = np.array([npoly.polyval(x, npoly.polyder(p, 2)) for p in polys])
    assert np.allclose(beam.element_mass(RHO_A, le), RHO_A * (n * w) @ n.T, rtol=1e-12, atol=1e-12)
    assert np.allclose(beam.element_stiffness(EI, le), EI * (d2 * w) @ d2.T, rtol=1e-12, atol=1e-6)
    assert np.allclose(beam.element_uniform_load(-3.0, le), -3.0 * n @ w, rtol=1e-12, atol=1e-14)


def test_band_storage_round_trip():
    # band_matvec and band_to_dense must be the same symmetric operator as the assembly.
    mesh = simply_supported(5, support_stiffness=5e6)
    dense = beam.band_to_dense(mesh.mass_band)
    assert np.allclose(dense, dense.T)
    x = np.random.default_rng(0).standard_normal((3, mesh.n_dof))
    assert np.allclose(beam.band_matvec(mesh.mass_band, x), x @ dense, rtol=1e-13, atol=1e-13)
    # total translational mass of the assembled M_c: rigid vertical motion u = [1 0 1 0 ...]
    u = np.zeros(mesh.n_dof)
    u[0::2] = 1.0
    assert u @ dense @ u == pytest.approx(RHO_A * SPAN, rel=1e-12)


# ------------------------------------------------------------------ moving force

def modal_deflection(t, x, P, v, alpha=0.0, beta=0.0, n_modes=199):
    """Modal solution of a simply supported beam under a constant force P moving at v
    from x = 0 at t = 0, beam at rest, Rayleigh damping C = αM + βK (ζ_n = α/(2ω_n) +
    βω_n/2), positive down [m]. Each mode obeys q̈ + 2ζω q̇ + ω² q = (2P/ρAL) sin(nΩt),
    Ω = πv/L, solved exactly from rest; for α = β = 0 this is Frýba's (1999, eq. 1.30)
    y = Σ 2PL³/(EIπ⁴n⁴) [sin nΩt − (nΩ/ω_n) sin ω_n t]/(1 − (nΩ/ω_n)²) sin(nπx/L)."""
    n = np.arange(1, n_modes + 1)[:, None]
    nu = n * np.pi * v / SPAN
    w = (n * np.pi / SPAN) ** 2 * np.sqrt(EI / RHO_A)
    z = alpha / (2 * w) + beta * w / 2
    f0 = 2 * P / (RHO_A * SPAN)
    den = (w**2 - nu**2) ** 2 + (2 * z * w * nu) ** 2
    a_s, a_c = f0 * (w**2 - nu**2) / den, -f0 * 2 * z * w * nu / den       # particular part
    root = np.sqrt((z**2 - 1).astype(complex))                             # over/underdamped alike
    r1, r2 = w * (-z + root), w * (-z - root)
    c1 = (r2 * a_c - a_s * nu) / (r1 - r2)                                 # q(0) = q̇(0) = 0
    c2 = -a_c - c1
    qn = a_s * np.sin(nu * t) + a_c * np.cos(nu * t) + (c1 * np.exp(r1 * t) + c2 * np.exp(r2 * t)).real
    return np.sum(qn * np.sin(n * np.pi * x / SPAN), axis=0)


def test_modal_reference_reduces_to_fryba_undamped():
    # The damped modal reference (used below) against Frýba's undamped closed form typed
    # out separately: identical series, so round-off only.
    v, P = 120 / 3.6, 1000.0
    t = np.linspace(0, SPAN / v, 101)
    n = np.arange(1, 200, 2)[:, None]
    om, wn = np.pi * v / SPAN, (n * np.pi / SPAN) ** 2 * np.sqrt(EI / RHO_A)
    r = n * om / wn
    fryba = np.sum(2 * P * SPAN**3 / (EI * np.pi**4 * n**4) * (np.sin(n * om * t) - r * np.sin(wn * t))
                   / (1 - r**2) * np.sin(n * np.pi / 2), axis=0)
    assert np.allclose(modal_deflection(t, SPAN / 2, P, v), fryba, rtol=0, atol=1e-12 * np.max(fryba))


def _moving_force_error(speed, alpha, beta, **solver):
    mesh = simply_supported(16, rayleigh_alpha=alpha, rayleigh_beta=beta)
    P = 1000.0
    t_pass = SPAN / speed
    t = np.linspace(0, t_pass, 201)
    res = moving_load_response(mesh, 1.0, [-P], speed, [0.0], t_pass, t_eval=t, **solver)
    mid = np.argmin(np.abs(res.node_x - SPAN / 2))
    ref = -modal_deflection(t, SPAN / 2, P, speed, alpha, beta)
    d_st = P * SPAN**3 / (48 * EI)
    assert np.max(np.abs(ref)) > 1.1 * d_st     # dynamic amplification: not a quasi-static test
    return np.max(np.abs(res.deflection[:, mid] - ref)) / d_st


@pytest.mark.parametrize("speed", [120 / 3.6, 60.0])   # α = v/v_cr ≈ 0.49 and 0.87
def test_moving_force_matches_modal_solution_with_rayleigh_damping(speed):
    # Reference: modal_deflection with the model's Rayleigh α_R = 0.0125 1/s, β_R = 1e-4 s
    # (SPEC §6), which damps the FE modes above ~1e4 rad/s so the stiff solver can step
    # over them. Model errors: FE frequency error of mode 1 on 16 elements ≈ 0.07/16⁴ =
    # 1e-6 (O(h⁴), test above); mode n's dynamic part is ∝ (Ω/ω_1) n⁻⁵ of the static
    # deflection and modes past n ≈ n_el/2 = 8 are poorly resolved: ≤ Σ_{n>8} n⁻⁵ ≈
    # 6e-5; support compliance P/(2k_s)/δ_st = 1e-6; solver rtol 1e-9. Tolerance 1e-4.
    err = _moving_force_error(speed, 0.0125, 1e-4)
    print(f"measured: moving force at {speed:.2f} m/s (Rayleigh), max midspan error / δ_st = {err:.2e}")
    assert err < 1e-4, err


@pytest.mark.slow
def test_moving_force_matches_fryba_undamped():
    # Reference: Frýba's undamped solution (α = β = 0). Undamped, the FE modes up to
    # ~2e5 rad/s that every node crossing excites must be resolved in time (minutes of
    # solve_ivp). Same model error budget as above (1e-4); the phase error that the
    # loosened solver (rtol 1e-7) accumulates over ~1e4 periods of those modes acts only on
    # their own amplitude, ≤ Σ_{n>8} n⁻⁵ ≈ 6e-5 of δ_st, and mode 1 sees ~1 period
    # (≈ 1e-7). Tolerance 2e-4.
    err = _moving_force_error(120 / 3.6, 0.0, 0.0, rtol=1e-7, atol=1e-11)
    print(f"measured: moving force undamped (Frýba), max midspan error / δ_st = {err:.2e}")
    assert err < 2e-4, err


def test_moving_loads_superpose_and_damping_dissipates():
    # Linearity: two forces give the sum of the single-force responses (to solver rtol).
    # Rayleigh damping α_R M + β_R K only removes energy: the free vibration after the
    # load leaves decays (checked on the beam energy ½vᵀMv + ½qᵀKq at two later times).
    mesh = line.build_line(LineParams(), n_spans=2, elements_per_span=4)
    v, t_end = 50.0, 0.45
    t = np.linspace(0, t_end, 46)
    a = moving_load_response(mesh, 1.0, [100.0], v, [0.0], t_end, t_eval=t)
    b = moving_load_response(mesh, 1.0, [80.0], v, [-0.3], t_end, t_eval=t)
    ab = moving_load_response(mesh, 1.0, [100.0, 80.0], v, [0.0, -0.3], t_end, t_eval=t)
    scale = np.max(np.abs(ab.deflection))
    assert np.max(np.abs(ab.deflection - a.deflection - b.deflection)) < 1e-6 * scale
    k = beam.band_to_dense(mesh.stiffness_band(1.0))
    m = beam.band_to_dense(mesh.mass_band)
    energy = np.einsum("ti,ij,tj->t", ab.v, m, ab.v) / 2 + np.einsum("ti,ij,tj->t", ab.q, k, ab.q) / 2
    after = t > mesh.length / v + 0.01        # both loads have left the line
    e = energy[after]
    assert e[-1] < e[0]


@pytest.mark.parametrize("spans", ["equal", "unequal"])
def test_convective_term_is_the_time_derivative_of_the_wire_height(spans):
    # SPEC §2.3: d/dt [N(ξ(t)) q_e(t)] = N q̇_e + (v/L_e) N′ q_e. Check contact.wire_at's
    # ẏ_c against a central difference of y_c along a moving-load response (dense
    # solution, step τ = 1e-5 s: O(τ² · d³y/dt³) ≈ 1e-9 m/s, far below |ẏ_c| ~ 1e-3).
    # On unequal spans (elements of 0.75 m and 1.25 m) the contact point crosses from the
    # short span into the long one, so L_e is each element's own.
    if spans == "equal":
        mesh, ahead = simply_supported(8, support_stiffness=5e6), 1.7   # model Rayleigh damping: fast solve
    else:
        mesh, ahead = two_spans(4, support_stiffness=5e6), -1.0
    v, tau = 25.0, 1e-5
    tc = np.array([0.101, 0.173, 0.229])
    t = np.sort(np.concatenate([tc - tau, tc, tc + tau]))
    res = moving_load_response(mesh, 1.0, [-500.0], v, [0.0], 0.25, t_eval=np.concatenate([[0.0], t]))
    q, qd = res.q[1:], res.v[1:]
    s = (ahead + v * t)[:, None]             # a contact point ahead of (or behind) the load
    yc, ycd, _, _ = contact.wire_at(mesh, q, qd, s, np.full(len(t), v), moving=True)
    fd = (yc[2::3, 0] - yc[0::3, 0]) / (2 * tau)
    print(f"measured: convective ẏ_c vs central difference, max rel. error "
          f"{np.max(np.abs(ycd[1::3, 0] - fd) / np.abs(fd)):.2e}")
    assert np.allclose(ycd[1::3, 0], fd, rtol=1e-5, atol=1e-9)
    # without the convective term the same check must fail: the term matters here
    _, ycd_frozen, _, _ = contact.wire_at(mesh, q, qd, s, np.full(len(t), v), moving=False)
    assert np.max(np.abs(ycd_frozen[1::3, 0] - fd)) > 1e-2 * np.max(np.abs(fd))
