"""Scenario fields: friction μ(s), support heights, wire irregularity (SPEC §3)."""
from __future__ import annotations

import numpy as np
import pytest

from pantotaichi.model import scenario
from pantotaichi.model import InstanceSpec, build_model
from pantotaichi.params import FrictionParams, SupportDeviationParams

FP = FrictionParams()
SP = SupportDeviationParams()


def test_adverse_friction_bounds_and_normalisation():
    # SPEC §3: μ = clip(μ0 (1 + aμ η), μmin, μmax) with max|η| = 1, so μ spans the nominal
    # 0.45–0.75 and touches one end; the clip [0.38, 0.78] never binds (0.45 > 0.38).
    # The field is drawn and normalised over FIELD_LENGTH (≥ any line), then cut.
    eta = scenario.correlated_field(400, FP.sample_spacing, FP.correlation_length, 2026)
    assert np.max(np.abs(eta)) == pytest.approx(1.0, abs=1e-15)
    mu = scenario.friction_samples("adverse", scenario.FIELD_LENGTH, FP, 2026)
    assert np.all((mu >= FP.mu_min) & (mu <= FP.mu_max))
    assert np.max(np.abs(mu - FP.adverse_mu0)) == pytest.approx(FP.adverse_mu0 * FP.adverse_amplitude, rel=1e-12)
    short = scenario.friction_samples("adverse", 100.0, FP, 2026)
    assert len(short) * FP.sample_spacing >= 100.0
    # an instance's field does not depend on the line length of its ensemble
    assert np.array_equal(short, mu[:len(short)])
    assert np.all(np.abs(short - FP.adverse_mu0) <= FP.adverse_mu0 * FP.adverse_amplitude + 1e-15)
    assert np.all(scenario.friction_samples("baseline", 100.0, FP, 2026) == FP.baseline_mu)
    with pytest.raises(ValueError):
        scenario.friction_samples("winter", 100.0, FP, 2026)


def test_friction_field_is_seeded():
    a = scenario.friction_samples("adverse", 100.0, FP, 2026)
    assert np.array_equal(a, scenario.friction_samples("adverse", 100.0, FP, 2026))
    b = scenario.friction_samples("adverse", 100.0, FP, 2117)
    assert np.max(np.abs(a - b)) > 0.05


def test_friction_field_correlation_length():
    # Model (scenario.py): Gaussian kernel of std ℓ/√2 on white noise ⇒ correlation
    # ρ(Δs) = exp(−Δs²/(2ℓ²)); at Δs = ℓ (6 samples of 0.25 m): e^{−1/2} = 0.607, at 2ℓ:
    # e^{−2} = 0.135. Sampling error of the empirical autocorrelation over n samples
    # (Bartlett): var ≈ (1/n) Σ_m ρ(m)² (1 + …) ≤ 2·Σρ²/n, Σ_m ρ(m)² = √π ℓ/Δs ≈ 10.6 →
    # σ ≈ 0.01 for n = 2e5 (50 km); tolerance 4σ = 0.04.
    n, lag = 200_000, int(round(FP.correlation_length / FP.sample_spacing))
    g = scenario.correlated_field(n, FP.sample_spacing, FP.correlation_length, 7, normalise="rms")
    c = g - g.mean()            # the autocorrelation of the stationary field, about its own mean
    rho = [np.mean(c[:-k] * c[k:]) / np.mean(c**2) for k in (lag, 2 * lag)]
    assert rho[0] == pytest.approx(np.exp(-0.5), abs=0.04)
    assert rho[1] == pytest.approx(np.exp(-2.0), abs=0.04)
    # normalised over the first FIELD_LENGTH (zero mean, unit RMS there), and a longer field
    # extends the shorter one sample for sample (the generator's stream is sequential)
    ref = g[: int(np.ceil(scenario.FIELD_LENGTH / FP.sample_spacing)) + 2]
    assert np.mean(ref) == pytest.approx(0, abs=1e-12) and np.mean(ref**2) == pytest.approx(1)
    short = scenario.correlated_field(len(ref) + 100, FP.sample_spacing, FP.correlation_length, 7,
                                      normalise="rms")
    assert np.allclose(short, g[: len(short)], rtol=0, atol=1e-12)


def test_adverse_support_heights():
    # Δh_i = A_h sin(2π x_i/λ_h) + ε_i, |ε_i| ≤ 0.5 mm, seeded; zero in the baseline when
    # the installation irregularity is 0.
    x = np.arange(30) * 8.0
    h = scenario.support_heights("adverse", x, SP, 2026)
    eps = h - SP.height_amplitude * np.sin(2 * np.pi * x / SP.height_wavelength)
    assert np.all(np.abs(eps) <= SP.random_height)
    assert np.std(eps) > 0.3 * SP.random_height / np.sqrt(3)     # a real random part (uniform: σ = b/√3)
    assert np.array_equal(h, scenario.support_heights("adverse", x, SP, 2026))
    assert not np.array_equal(h, scenario.support_heights("adverse", x, SP, 2117))
    assert np.all(scenario.support_heights("baseline", x, SP, 2026) == 0.0)
    irr = scenario.support_heights("baseline", x, SP, 2026, irregularity=1e-3)
    assert 0 < np.max(np.abs(irr)) <= 1e-3
    assert scenario.support_factor("adverse", SP) == pytest.approx(1.10)
    assert scenario.support_factor("baseline", SP) == 1.0


def test_friction_and_heights_use_independent_streams():
    # Same seed, different streams: the fields must not be one another's scaled copy.
    x = np.arange(400) * FP.sample_spacing
    eta = scenario.correlated_field(len(x), FP.sample_spacing, FP.correlation_length, 2026)
    white = scenario.rng_for(2026, scenario.HEIGHT_STREAM).uniform(-1, 1, len(x))
    assert abs(np.corrcoef(eta, white)[0, 1]) < 0.2        # 4/√400 ≈ 0.2 for independent series


def test_wire_irregularity_rms_and_interpolation():
    # unit-RMS field over FIELD_LENGTH scaled by rms (exact over the whole field)
    r = scenario.wire_irregularity(scenario.FIELD_LENGTH, 0.25, 2e-3, 0.75, 2026)
    assert np.sqrt(np.mean(r**2)) == pytest.approx(2e-3, rel=1e-12)
    assert np.array_equal(scenario.wire_irregularity(100.0, 0.25, 2e-3, 0.75, 2026), r[:402])
    assert np.all(scenario.wire_irregularity(100.0, 0.25, 0.0, 0.75, 2026) == 0.0)
    # mu_at is linear interpolation: exact at samples and midpoints; slope_at its slope
    s = np.array([[0.25 * 7, 0.25 * 7.5]])
    vals = scenario.mu_at(r[None], 0.25, s)[0]
    assert vals[0] == r[7] and vals[1] == pytest.approx(0.5 * (r[7] + r[8]))
    assert scenario.slope_at(r[None], 0.25, s)[0, 1] == pytest.approx((r[8] - r[7]) / 0.25)


def test_model_carries_the_scenario():
    # The adverse model uses α_s = 1.10, the seeded field and heights above.
    model = build_model([InstanceSpec(scenario="adverse"), InstanceSpec()])
    assert model.support_factor.tolist() == [pytest.approx(1.10), 1.0]
    assert np.all((model.mu[0] >= 0.45 - 1e-12) & (model.mu[0] <= 0.75 + 1e-12))
    assert np.all(model.mu[1] == FP.baseline_mu)
    h = scenario.support_heights("adverse", model.line.support_x, SP, 2026,
                                 model.params.line.height_irregularity)
    assert np.array_equal(model.support_heights[0], h)


def test_second_irregularity_band_is_centred_on_its_wavelength():
    """Band 2 (long-wave installation error, issue 12): unit-RMS band-pass field scaled to its
    RMS, its spectrum peaking at the centre wavelength; off (zero) by default, so the
    line-test profile is band 1 alone."""
    from dataclasses import replace
    from pantotaichi.params import LineParams
    lp = replace(LineParams(), wire_irregularity_rms=0.0, wire_irregularity2_rms=3e-3,
                 wire_irregularity2_wavelength=12.0, wire_irregularity2_correlation=16.0)
    r = scenario.wire_profile(scenario.FIELD_LENGTH, 0.25, lp, 2026)
    assert np.sqrt(np.mean(r**2)) == pytest.approx(3e-3, rel=0.02)   # normalised to its RMS (sample mean removed)
    spec = np.abs(np.fft.rfft(r - r.mean())) ** 2
    freq = np.fft.rfftfreq(len(r), 0.25)                              # [1/m]
    smooth = np.convolve(spec, np.ones(9) / 9, mode="same")
    peak = freq[1:][np.argmax(smooth[1:])]
    assert 1 / peak == pytest.approx(12.0, rel=0.25)   # a 256 m field resolves 1/λ to ±1/256 per bin
    base = LineParams()
    assert np.array_equal(scenario.wire_profile(100.0, 0.25, base, 7),
                          scenario.wire_irregularity(100.0, 0.25, base.wire_irregularity_rms,
                                                     base.wire_irregularity_correlation, 7))
