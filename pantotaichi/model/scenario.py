"""Scenarios: friction fields and support deviations (SPEC §3).

Random components are seeded and reproducible. Friction and support heights draw from
independent streams of the same seed (``numpy.random.SeedSequence([seed, stream])``),
so the paper's "seed 2026 for both" does not make them share random numbers.

Friction field model (documented choice, docs/model.md): η is a stationary Gaussian
field with squared-exponential correlation ρ(Δs) = exp(−Δs²/(2ℓ²)), ℓ = 1.5 m, obtained
by convolving white noise sampled every 0.25 m with a Gaussian kernel of standard
deviation ℓ/√2, then normalised by its maximum absolute value over the sampled length
(max(line, FIELD_LENGTH)), so max|η| = 1 (SPEC §3). μ(s) between samples is linear.
"""
from __future__ import annotations

import numpy as np

from ..params import FrictionParams, SupportDeviationParams

FRICTION_STREAM = 1
HEIGHT_STREAM = 2
IRREGULARITY_STREAM = 3
FIELD_LENGTH = 256.0
"""Random fields are drawn and normalised over at least this length [m] from s = 0, then cut
to the line, so an instance's fields do not depend on the line length of its ensemble
(which follows the fastest instance)."""
WIRE_STREAM = 4
WIRE2_STREAM = 5
SCENARIOS = ("baseline", "adverse")
COMPONENTS = ("friction", "heights", "stiffness")
"""The three parts of the adverse scenario (SPEC §3), which can be switched on one by one:
``friction`` (the random friction field instead of the constant baseline μ), ``heights``
(the support reference-height deviations Δh_i), ``stiffness`` (the support-stiffness factor
α_s). A scenario name is ``baseline``, ``adverse`` (all three) or components joined by ``+``
(``friction+heights``): the fluctuation budget (``studies.budget``) switches them apart."""


def components(scenario: str) -> frozenset:
    """The adverse components a scenario name switches on (one-line error if unknown)."""
    if scenario == "baseline":
        return frozenset()
    if scenario == "adverse":
        return frozenset(COMPONENTS)
    parts = [p.strip() for p in str(scenario).split("+")]
    bad = [p for p in parts if p not in COMPONENTS]
    if bad or not parts:
        from ..inputs import did_you_mean
        hint = did_you_mean(str(scenario), SCENARIOS + COMPONENTS)
        if hint.startswith(";"):
            hint = f"; choose from {', '.join(SCENARIOS)} or components {', '.join(COMPONENTS)} joined by '+'"
        raise ValueError(f"unknown scenario {scenario!r}{hint}")
    return frozenset(parts)


def rng_for(seed: int, stream: int) -> np.random.Generator:
    """Independent generator for (seed, stream)."""
    return np.random.default_rng(np.random.SeedSequence([int(seed), int(stream)]))


def correlated_field(n_samples: int, spacing: float, correlation_length: float, seed: int,
                     stream: int = FRICTION_STREAM, normalise: str = "max", wavelength: float = 0.0) -> np.ndarray:
    """Correlated Gaussian field, shape (n_samples,): max|η| = 1 (``normalise="max"``) or
    unit sample RMS (``"rms"``).

    The statistics that normalise it are those of the first ``FIELD_LENGTH`` [m]: beyond, the
    same stream goes on (and max|η| may exceed 1 there; μ is clipped to [μmin, μmax] anyway).

    ``wavelength`` λ_c > 0 modulates the Gaussian kernel by cos(2π x/λ_c): a band-pass field
    whose spectrum is centred on the wavenumber 2π/λ_c with the Gaussian's width (correlation
    ≈ exp(−Δs²/(2ℓ²))·cos(2πΔs/λ_c) for λ_c ≪ ℓ); 0 keeps the low-pass field."""
    rng = rng_for(seed, stream)
    sigma = correlation_length / np.sqrt(2.0) / spacing      # kernel std in samples
    half = int(np.ceil(4 * sigma))
    x = np.arange(-half, half + 1)
    k = np.exp(-0.5 * (x / sigma) ** 2)
    if wavelength > 0:
        k = k * np.cos(2 * np.pi * x * spacing / wavelength)
    white = rng.standard_normal(n_samples + 2 * half)
    g = np.convolve(white, k / np.sqrt(np.sum(k**2)), mode="valid")
    # normalised over the first FIELD_LENGTH only: the generator's stream is sequential, so a
    # longer field extends the same one and a line longer than FIELD_LENGTH (long run-ins,
    # spare length) sees the same field where they overlap
    ref = g[: min(len(g), int(np.ceil(FIELD_LENGTH / spacing)) + 2)]
    if normalise == "rms":
        g = g - ref.mean()
        return g / np.sqrt(np.mean((ref - ref.mean()) ** 2))
    return g / np.max(np.abs(ref))


def wire_irregularity(line_length: float, spacing: float, rms: float, correlation: float, seed: int,
                      wavelength: float = 0.0, stream: int = WIRE_STREAM) -> np.ndarray:
    """One band of the contact-wire irregularity [m] sampled every ``spacing`` (zero if rms = 0)."""
    n, n_field = _n_samples(line_length, spacing)
    if rms == 0.0:
        return np.zeros(n)
    return rms * correlated_field(n_field, spacing, correlation, seed, stream, "rms", wavelength)[:n]


def wire_profile(line_length: float, spacing: float, lp, seed: int) -> np.ndarray:
    """The contact-wire surface irregularity r(s) [m]: band 1 (short-wave wear, the line-test
    calibration) + band 2 (long-wave installation error; off by default), independent
    streams of the height seed (``LineParams.wire_irregularity*``)."""
    r = wire_irregularity(line_length, spacing, lp.wire_irregularity_rms, lp.wire_irregularity_correlation,
                          seed, lp.wire_irregularity_wavelength, WIRE_STREAM)
    return r + wire_irregularity(line_length, spacing, lp.wire_irregularity2_rms,
                                 lp.wire_irregularity2_correlation, seed, lp.wire_irregularity2_wavelength,
                                 WIRE2_STREAM)


def _n_samples(line_length: float, spacing: float) -> tuple:
    """(samples covering the line, samples of the field drawn: ≥ FIELD_LENGTH)."""
    n = int(np.ceil(line_length / spacing)) + 2
    return n, max(n, int(np.ceil(FIELD_LENGTH / spacing)) + 2)


def n_samples(line_length: float, spacing: float) -> int:
    """Samples of a field (μ, r) covering a line of ``line_length`` [m] every ``spacing`` [m]."""
    return _n_samples(line_length, spacing)[0]


def measured_profile(ref, origin: float, n: int, spacing: float, path: tuple) -> np.ndarray:
    """A measured wire profile (``LineParams.wire_profile``: x_m line positions, dz_m [m])
    resampled onto the irregularity grid s_k = k·spacing of the mesh (line positions
    origin + s_k), (n,) [m] — the kernels sample r(s) on that grid, linearly between samples.

    Resampling (docs/surveyed-line.md "The wire profile"): a profile no finer than the grid
    (median spacing ≥ ``spacing``) is interpolated linearly at the grid points, so a profile
    given on the grid itself is taken bit for bit; a finer profile is averaged over each grid
    cell [s_k − h/2, s_k + h/2] (the exact mean of its linear interpolant), which removes most
    of what the grid cannot hold (wavelengths below 2h). Beyond its ends the profile keeps its
    end values; the reference point's ``path`` (s_start, s_end) [m, mesh coordinates] must lie
    within it."""
    from ..params import linefiles
    cols = linefiles.columns(ref)
    x, z = cols["x_m"], cols["dz_m"]
    lo, hi = origin + path[0], origin + path[1]
    if lo < x[0] or hi > x[-1]:
        raise ValueError(f"{ref.name}: the wire profile covers {x[0]:g}–{x[-1]:g} m; the run goes from "
                         f"{lo:g} to {hi:g} m (line positions)")
    grid = origin + np.arange(n) * spacing
    inside = (grid >= x[0]) & (grid <= x[-1])
    out = np.interp(grid, x, z)           # the end values beyond the profile's ends
    if len(x) > 1 and np.median(np.diff(x)) < spacing:
        a, b = grid - spacing / 2, grid + spacing / 2
        cell = inside & (a >= x[0]) & (b <= x[-1])
        out[cell] = (_integral(x, z, b[cell]) - _integral(x, z, a[cell])) / spacing
    return out


def _integral(x: np.ndarray, z: np.ndarray, s: np.ndarray) -> np.ndarray:
    """∫ from x_0 to s of the linear interpolant of (x, z), at points s inside [x_0, x_end]."""
    seg = np.concatenate([[0.0], np.cumsum(0.5 * (z[1:] + z[:-1]) * np.diff(x))])
    j = np.clip(np.searchsorted(x, s, side="right") - 1, 0, len(x) - 2)
    d = s - x[j]
    slope = (z[j + 1] - z[j]) / (x[j + 1] - x[j])
    return seg[j] + z[j] * d + 0.5 * slope * d * d


def friction_samples(scenario: str, line_length: float, p: FrictionParams, seed: int) -> np.ndarray:
    """μ sampled every ``p.sample_spacing`` from 0 to ≥ line_length (SPEC §3)."""
    n, n_field = _n_samples(line_length, p.sample_spacing)
    if "friction" not in components(scenario):
        return np.full(n, p.baseline_mu)
    eta = correlated_field(n_field, p.sample_spacing, p.correlation_length, seed)[:n]
    return np.clip(p.adverse_mu0 * (1.0 + p.adverse_amplitude * eta), p.mu_min, p.mu_max)


def support_heights(scenario: str, support_x: np.ndarray, p: SupportDeviationParams, seed: int,
                    irregularity: float = 0.0) -> np.ndarray:
    """Reference-height deviations of the supports [m] (SPEC §3).

    Adverse: Δh_i = A_h sin(2π x_i/λ_h) + ε_i with ε_i uniform in [−random_height,
    +random_height] (choice: "0.5 mm local deviation" read as its bound). Every scenario
    adds the line's installation irregularity, uniform in ±``irregularity`` (its own
    stream of the same seed; 0 disables it).
    """
    n = len(support_x)
    dev = rng_for(seed, IRREGULARITY_STREAM).uniform(-1.0, 1.0, n) * irregularity
    if "heights" in components(scenario):
        eps = rng_for(seed, HEIGHT_STREAM).uniform(-p.random_height, p.random_height, n)
        dev = dev + p.height_amplitude * np.sin(2 * np.pi * support_x / p.height_wavelength) + eps
    return dev


def support_factor(scenario: str, p: SupportDeviationParams) -> float:
    """Support-stiffness factor α_s of a scenario (1 in the baseline)."""
    return p.stiffness_factor if "stiffness" in components(scenario) else 1.0


def mu_at(samples: np.ndarray, spacing: float, s: np.ndarray) -> np.ndarray:
    """Linear interpolation of samples (…, n_mu) (μ or r) at positions s (…, k) [m]."""
    u = np.clip(np.asarray(s) / spacing, 0.0, samples.shape[-1] - 1.000001)
    i = np.floor(u).astype(int)
    w = u - i
    lo = np.take_along_axis(samples, i, axis=-1)
    hi = np.take_along_axis(samples, i + 1, axis=-1)
    return (1 - w) * lo + w * hi


def slope_at(samples: np.ndarray, spacing: float, s: np.ndarray) -> np.ndarray:
    """d/ds of the linear interpolation of samples at s [1/m · unit]."""
    u = np.clip(np.asarray(s) / spacing, 0.0, samples.shape[-1] - 1.000001)
    i = np.floor(u).astype(int)
    lo = np.take_along_axis(samples, i, axis=-1)
    hi = np.take_along_axis(samples, i + 1, axis=-1)
    return (hi - lo) / spacing
