"""Indices on synthetic signals with known answers (SPEC §4).

Signals span whole periods on the uniform 1000 Hz grid, where the sample mean of
sin² is exactly 1/2 (discrete orthogonality), so the references below hold to
round-off unless stated otherwise.
"""
from __future__ import annotations

import numpy as np
import pytest

from pantotaichi import indices

FS = 1000.0
T = np.arange(2000) / FS               # 2 s: whole periods of 5 Hz and 2 Hz


def test_std_of_a_sinusoid_is_amplitude_over_root_two():
    # η_σ = sqrt(mean (F_Σ − F̄_Σ)²) = A/√2 for F_Σ = F̄ + A sin(2πft) over whole periods.
    total = 110 + 30 * np.sin(2 * np.pi * 5 * T)
    stats = indices.force_statistics(total)
    assert stats["std"] == pytest.approx(30 / np.sqrt(2), rel=1e-12)
    assert stats["mean"] == pytest.approx(110, rel=1e-12)
    assert stats["max"] == pytest.approx(140, rel=1e-12) and stats["min"] == pytest.approx(80, rel=1e-12)


def test_primary_indices():
    # F1 = 55 + a sin, F2 = 55 − a sin: F_Σ = 110 constant (η_σ = 0), F1 − F2 = 2a sin,
    # η_U = (2a/√2)/110 · 100 %; φ4 = 0.01 sin(…) rad → η_φ = max|φ4| in degrees; the
    # 1000 Hz grid hits the 5 Hz crest exactly (t = 0.05 s).
    a = 8.0
    s = np.sin(2 * np.pi * 5 * T)
    f = np.stack([55 + a * s, 55 - a * s], axis=1)
    out = indices.primary(0.01 * s, f)
    assert out["eta_U"] == pytest.approx(np.sqrt(2) * a / 110 * 100, rel=1e-12)
    assert out["eta_sigma"] == pytest.approx(0.0, abs=1e-12)
    assert out["eta_phi"] == pytest.approx(np.degrees(0.01), rel=1e-12)
    single = indices.primary(0.01 * s, f[:, :1])
    assert np.isnan(single["eta_phi"]) and np.isnan(single["eta_U"])


def test_pearson_of_x_and_minus_x():
    x = np.sin(2 * np.pi * 2 * T) + 0.3 * np.cos(2 * np.pi * 7 * T)
    assert indices.pearson(x, -x) == pytest.approx(-1.0, abs=1e-14)
    assert indices.pearson(x, 3 * x + 2) == pytest.approx(1.0, abs=1e-14)
    # orthogonal over whole periods: zero correlation
    assert indices.pearson(np.sin(2 * np.pi * 2 * T), np.cos(2 * np.pi * 2 * T)) == pytest.approx(0, abs=1e-12)
    assert np.isnan(indices.pearson(x, np.ones_like(x)))


def test_cross_correlation_finds_the_lag_of_a_shifted_sine():
    # y(t) = x(t − τ0) ⇒ c(τ) = mean x̂(t) ŷ(t + τ) peaks at τ = +τ0 (period 0.5 s >
    # 2 · max_lag, so the peak is unique). The biased estimator (÷ n) scales the peak by
    # (n − k)/n, k = τ0·fs samples, up to the partial-period mismatch of the overlap
    # (≤ 1 period in 4: a few %).
    tau0 = 0.03
    x = np.sin(2 * np.pi * 2 * T)
    y = np.sin(2 * np.pi * 2 * (T - tau0))
    lags, c, lag, peak = indices.cross_correlation(x, y, FS)
    assert lag == pytest.approx(tau0, abs=0.5 / FS)
    k = round(tau0 * FS)
    assert peak == pytest.approx((len(T) - k) / len(T), rel=0.05)
    assert lags[0] == pytest.approx(-indices.MAX_LAG) and lags[-1] == pytest.approx(indices.MAX_LAG)
    # the anti-phase signal gives the same lag with a negative peak
    assert indices.cross_correlation(x, -y, FS)[3] < -0.9


def test_poor_contact_risk_of_a_ramp():
    # Lower-loaded strip ramping uniformly 0 → 100 N over the window: the share below a
    # threshold th is th % (n samples: ceil(th n/100)/n, exact to 1/n).
    n = 1000
    low = 100 * np.arange(n) / n
    f = np.stack([low, low + 20], axis=1)[::-1]       # order in time does not matter
    th = np.array([0.0, 5.0, 12.5, 50.0, 99.0])
    risk = indices.poor_contact_risk(f, th)
    assert np.allclose(risk, th, atol=100 / n)
    # the *lower-loaded* strip counts: swapping the strips changes nothing
    assert np.allclose(indices.poor_contact_risk(f[:, ::-1], th), risk)


def test_window_and_extended_statistics():
    # compute() uses t ≥ window_start only; extended statistics: mean ± 3σ, contact loss
    # share of samples with F_Σ ≤ 0, 20 Hz zero-phase Butterworth (|H|² = 1/(1 + (f/fc)^8)
    # for filtfilt of order 4: a 5 Hz sine passes with 0.99998, 100 Hz is cut to 3e-6).
    t = np.arange(3000) / FS
    s = np.sin(2 * np.pi * 5 * t)
    total = np.where(t < 1.0, -1000.0, 100 + 20 * s + 5 * np.sin(2 * np.pi * 100 * t))
    f = np.stack([total / 2, total / 2], axis=1)
    out = indices.compute(t, f, 0.01 * s, 1.0, FS, extended=True)
    assert out["min"] > 0                       # the negative first second is outside
    assert out["stat_max"] == pytest.approx(out["mean"] + 3 * out["std"])
    assert out["contact_loss_pct"] == 0.0
    lp = indices.lowpass(total[t >= 1.0], FS)
    inner = slice(200, -200)                    # away from the filter's end transients
    expected = 100 + 20 * np.sin(2 * np.pi * 5 * t[t >= 1.0])
    assert np.max(np.abs(lp[inner] - expected[inner])) < 0.01
    assert out["lp20_std"] == pytest.approx(20 / np.sqrt(2), rel=0.01)
    loss = indices.compute(t, f, 0.01 * s, 0.0, FS, extended=True)
    assert loss["contact_loss_pct"] == pytest.approx(100 / 3, abs=0.1)
    assert out["pearson_pitch_diff"] != out["pearson_pitch_diff"]   # F1 − F2 ≡ 0: NaN
