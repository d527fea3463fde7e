"""Cubic Hermite Euler–Bernoulli beam element and banded assembly (SPEC §2.2, §2.3).

Degrees of freedom per node: vertical displacement y [m] and slope θ [rad], ordered
``[y0, θ0, y1, θ1, ...]``, so one element couples four consecutive dofs and every global
matrix has half-bandwidth 3. Banded matrices use scipy's *lower* storage:
``band[k, j] = A[j + k, j]`` for ``k = 0..3`` (``scipy.linalg.cholesky_banded(lower=True)``).
"""
from __future__ import annotations

import numpy as np

HALF_BANDWIDTH = 3


def shape_functions(xi, length):
    """Hermite shape functions N(ξ), SPEC §2.3; ``xi`` any shape, returns (..., 4)."""
    xi = np.asarray(xi, dtype=float)
    return np.stack([1 - 3 * xi**2 + 2 * xi**3,
                     length * (xi - 2 * xi**2 + xi**3),
                     3 * xi**2 - 2 * xi**3,
                     length * (-xi**2 + xi**3)], axis=-1)


def shape_derivatives(xi, length):
    """dN/dξ (not dN/dx), shape (..., 4). dN/dx = N'(ξ)/L_e."""
    xi = np.asarray(xi, dtype=float)
    return np.stack([-6 * xi + 6 * xi**2,
                     length * (1 - 4 * xi + 3 * xi**2),
                     6 * xi - 6 * xi**2,
                     length * (-2 * xi + 3 * xi**2)], axis=-1)


def element_stiffness(ei, length):
    """Bending stiffness of one element [N/m, N, N m] (EI/L^3 · standard Hermite matrix)."""
    L = length
    return ei / L**3 * np.array([[12, 6 * L, -12, 6 * L],
                                 [6 * L, 4 * L**2, -6 * L, 2 * L**2],
                                 [-12, -6 * L, 12, -6 * L],
                                 [6 * L, 2 * L**2, -6 * L, 4 * L**2]])


def element_mass(rho_a, length):
    """Consistent mass of one element [kg, kg m, kg m^2] (ρA L/420 · standard matrix)."""
    L = length
    return rho_a * L / 420.0 * np.array([[156, 22 * L, 54, -13 * L],
                                         [22 * L, 4 * L**2, 13 * L, -3 * L**2],
                                         [54, 13 * L, 156, -22 * L],
                                         [-13 * L, -3 * L**2, -22 * L, 4 * L**2]])


def element_uniform_load(q, length):
    """Consistent nodal load of a uniform distributed load q [N/m] on one element."""
    L = length
    return q * L * np.array([0.5, L / 12.0, 0.5, -L / 12.0])


def add_element_band(band, e, ke):
    """Add a 4x4 element matrix for element ``e`` into lower band storage (in place)."""
    base = 2 * e
    for a in range(4):
        for b in range(a + 1):
            band[a - b, base + b] += ke[a, b]


def locate(x, length, n_elements):
    """Element index and local coordinate ξ ∈ [0, 1] of positions ``x`` on a uniform mesh."""
    x = np.asarray(x, dtype=float)
    e = np.clip(np.floor(x / length).astype(int), 0, n_elements - 1)
    return e, x / length - e


def locate_nodes(x, node_x):
    """Element index e, local coordinate ξ = (x − x_e) / L_e and element length L_e [m] of
    positions ``x`` [m] on the mesh of nodes ``node_x`` (n_nodes,) [m], increasing, elements of
    any length: e is the last element starting at or before x, clipped to the mesh (so a
    point on a node lies in the element it starts, as :func:`locate`)."""
    x = np.asarray(x, dtype=float)
    node_x = np.asarray(node_x, dtype=float)
    e = np.clip(np.searchsorted(node_x, x, side="right") - 1, 0, len(node_x) - 2)
    le = (node_x[1:] - node_x[:-1])[e]
    return e, (x - node_x[e]) / le, le


def band_to_dense(band):
    """Dense symmetric matrix from lower band storage."""
    n = band.shape[1]
    a = np.zeros((n, n))
    for k in range(band.shape[0]):
        idx = np.arange(n - k)
        a[idx + k, idx] = band[k, : n - k]
        a[idx, idx + k] = band[k, : n - k]
    return a


def band_matvec(band, x):
    """y = A x for symmetric A in lower band storage; ``x`` shape (..., n)."""
    n = band.shape[1]
    y = band[0] * x
    for k in range(1, band.shape[0]):
        y[..., k:] += band[k, : n - k] * x[..., : n - k]
        y[..., : n - k] += band[k, : n - k] * x[..., k:]
    return y
