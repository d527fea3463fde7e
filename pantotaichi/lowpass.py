"""Zero-phase Butterworth low-pass in numpy: the 20 Hz filter of the acceptance summary.

Why not ``scipy.signal``: importing it costs ≈ 1.5 s of CPU (it pulls in ``scipy.stats``),
which alone broke the 2 s budget of a single warm ``pantotaichi run`` (issue 16, item 4);
every run filters its force for the acceptance summary (issue 19, item 6). This module
computes what ``scipy.signal.sosfiltfilt(butter(order, cutoff, fs=fs, output="sos"), x)``
computes, with the same design, padding and initial conditions, so the results agree to
rounding (``tests/test_lowpass.py`` compares them at 1e-9 of the signal's range):

- design: the analog Butterworth prototype, its poles pre-warped and mapped by the bilinear
  transform (zeros at z = −1, unit gain at DC), as two-pole sections in transposed direct
  form II (the form ``sosfilt`` uses);
- zero phase: forward, then backward, over the series extended at both ends by
  ``3 (2 n_sections + 1)`` samples of odd reflection; each pass starts from the steady state of
  a unit step scaled by the first sample (``sosfilt_zi``).

The recursion runs in blocks of :data:`BLOCK` samples through the cascade's state-space form
(x_{k+1} = A x_k + B u_k, y_k = C x_k + D u_k): one matrix product per block for the
outputs and one 4×4 step per block for the state, instead of a Python loop per sample.
"""
from __future__ import annotations

import functools

import numpy as np

BLOCK = 64
"""Samples per block of the state-space recursion (the result does not depend on it but for
rounding)."""


def butter_sections(order: int, cutoff: float, fs: float) -> list:
    """Digital Butterworth low-pass of even ``order`` with ``cutoff`` [Hz] at sample rate
    ``fs`` [Hz] as sections (b0, b1, b2, a1, a2) (a0 = 1). Raises ValueError unless
    0 < cutoff < fs/2 (as scipy does)."""
    if order < 2 or order % 2:
        raise ValueError(f"order must be even and ≥ 2, got {order}")
    if not 0.0 < cutoff < fs / 2.0:
        raise ValueError(f"cutoff {cutoff} Hz must lie in (0, {fs / 2.0}) Hz (the Nyquist rate)")
    fs2 = 2.0 * fs
    warped = fs2 * np.tan(np.pi * cutoff / fs)
    m = np.arange(-order + 1, order, 2)
    poles = -np.exp(1j * np.pi * m / (2 * order)) * warped          # analog, left half plane
    zp = (fs2 + poles) / (fs2 - poles)                                # bilinear transform
    upper = sorted(zp[zp.imag > 0], key=lambda p: abs(p))             # one of each conjugate pair
    sections = []
    for p in upper:
        a1, a2 = -2.0 * p.real, abs(p) ** 2
        g = (1.0 + a1 + a2) / 4.0                                     # unit DC gain per section
        sections.append((g, 2.0 * g, g, a1, a2))
    return sections


def _state_space(sections) -> tuple:
    """The cascade of transposed-direct-form-II sections as (A, B, C, D)."""
    n = 2 * len(sections)
    A, B, C, D = np.zeros((n, n)), np.zeros(n), np.zeros(n), 1.0
    for i, (b0, b1, b2, a1, a2) in enumerate(sections):
        j = 2 * i
        # the section's input is the cascade so far: u_i = C x + D u
        A[j:j + 2] += np.outer([b1 - a1 * b0, b2 - a2 * b0], C)
        A[j, j], A[j, j + 1], A[j + 1, j] = -a1, 1.0, -a2
        B[j:j + 2] = np.array([b1 - a1 * b0, b2 - a2 * b0]) * D
        C = b0 * C
        C[j] += 1.0
        D = b0 * D
    return A, B, C, D


def _filter(ss, blocks, x, s0) -> np.ndarray:
    """Run the state space ``ss`` over ``x`` (n,) from state ``s0`` (blocked)."""
    A, B, C, D = ss
    T, G, O, AL = blocks
    n = len(x)
    nb = -(-n // BLOCK)
    X = np.zeros(nb * BLOCK)
    X[:n] = x
    X = X.reshape(nb, BLOCK)
    XG = X @ G.T
    S = np.empty((nb, len(B)))
    s = s0
    for k in range(nb):
        S[k] = s
        s = AL @ s + XG[k]
    return (X @ T.T + S @ O.T).reshape(-1)[:n]


def _blocks(ss) -> tuple:
    """Per-block operators: Toeplitz of the impulse response, input-to-state G, state-to-output
    O and A^BLOCK."""
    A, B, C, D = ss
    powers = [np.eye(len(B))]
    for _ in range(BLOCK):
        powers.append(A @ powers[-1])
    h = np.array([D] + [C @ powers[m - 1] @ B for m in range(1, BLOCK)])
    i = np.arange(BLOCK)
    T = np.where(i[:, None] >= i[None, :], h[np.clip(i[:, None] - i[None, :], 0, None)], 0.0)
    G = np.stack([powers[BLOCK - 1 - j] @ B for j in range(BLOCK)], axis=1)
    O = np.stack([C @ powers[k] for k in range(BLOCK)])
    return T, G, O, powers[BLOCK]


@functools.lru_cache(maxsize=16)
def _design(order: int, cutoff: float, fs: float) -> tuple:
    """State space, block operators and the unit step's steady state ``zi`` of the filter
    (cached: a sweep filters every instance at the same rate)."""
    ss = _state_space(butter_sections(order, cutoff, fs))
    A, B = ss[0], ss[1]
    return ss, _blocks(ss), np.linalg.solve(np.eye(len(B)) - A, B)


def filtfilt(x: np.ndarray, fs: float, cutoff: float, order: int = 4) -> np.ndarray:
    """Zero-phase Butterworth low-pass of ``x`` (n,) or (n, m) along axis 0, sampled at ``fs``
    [Hz], ``cutoff`` [Hz]: scipy's ``sosfiltfilt(butter(order, cutoff, fs=fs, output="sos"), x,
    axis=0)``. Raises ValueError for a series of ≤ 3 (order + 1) samples (too short for the
    padding) or a cutoff outside (0, fs/2)."""
    ss, blocks, zi = _design(order, float(cutoff), float(fs))   # checks the order and cutoff
    x = np.asarray(x, float)
    pad = 3 * (order + 1)                     # 3 (2 n_sections + 1), as scipy pads
    if x.shape[0] <= pad:
        raise ValueError(f"the series has {x.shape[0]} samples; the filter's padding needs more than {pad}")
    if x.ndim == 2:
        return np.stack([filtfilt(x[:, j], fs, cutoff, order) for j in range(x.shape[1])], axis=1)
    ext = np.concatenate((2 * x[0] - x[pad:0:-1], x, 2 * x[-1] - x[-2:-(pad + 2):-1]))
    y = _filter(ss, blocks, ext, zi * ext[0])
    y = _filter(ss, blocks, y[::-1], zi * y[-1])[::-1]
    return y[pad:-pad]
