"""Performance indices over the statistics window (SPEC §4).

All statistics use the 1000 Hz resampled series on the window [t1, t2]; integrals
1/T_s ∫ … dt are sample means (rectangle rule on the uniform grid), so η_σ is the
population standard deviation of F_Σ.
"""
from __future__ import annotations

import numpy as np

PRIMARY_KEYS = ("eta_phi", "eta_sigma", "eta_U")
"""The paper's three indices (SPEC §4): η_φ [deg], η_σ [N], η_U [%] (the optimisation's objective)."""
FORCE_KEYS = ("max", "min", "mean", "std")
"""Statistics of the total contact force F_Σ over the window [N] (:func:`force_statistics`)."""
INDEX_KEYS = PRIMARY_KEYS + FORCE_KEYS
"""The headline indices every result carries (NaN for a diverged instance); the one home of
this tuple for sweeps, studies, ``--dt auto`` and the benchmarks."""

ACCEPTANCE_KEYS = ("lp20_mean", "lp20_std", "lp20_stat_max", "lp20_stat_min", "lp20_max", "lp20_min",
                   "contact_loss_pct", "low_force_flag")
"""The acceptance summary of every result (:func:`acceptance`, EN 50367 style): F_m, σ, F_m ± 3σ,
max and min of the 20 Hz low-passed total force [N], the share of the window in contact loss
[%], and 1.0 when F_m − 3σ ≤ 0 (else 0.0)."""
ACCEPTANCE_CUTOFF = 20.0
"""Low-pass cutoff of the acceptance statistics [Hz]: EN 50317's measurement bandwidth, which
EN 50318 asks simulations to match and EN 50367's limits on F_m and σ refer to."""

DEFAULT_THRESHOLDS = np.arange(0.0, 65.0, 5.0)   # poor-contact thresholds [N]
MAX_LAG = 0.1                                      # cross-correlation lag range ±[s]


def window_mask(t: np.ndarray, start: float) -> np.ndarray:
    """Samples with t ≥ start (a half-sample tolerance against round-off)."""
    dt = t[1] - t[0] if len(t) > 1 else 1.0
    return t >= start - 0.5 * dt


def force_statistics(total: np.ndarray) -> dict:
    """max, min, mean, std (population) of the total contact force [N]."""
    return {"max": float(np.max(total)), "min": float(np.min(total)),
            "mean": float(np.mean(total)), "std": float(np.std(total))}


def primary(pitch: np.ndarray, strip_force: np.ndarray) -> dict:
    """η_φ [deg], η_σ [N], η_U [%] (SPEC §4); η_φ, η_U are NaN for a single contact."""
    total = strip_force.sum(axis=1)
    eta_sigma = float(np.std(total))
    if strip_force.shape[1] < 2:
        return {"eta_phi": float("nan"), "eta_sigma": eta_sigma, "eta_U": float("nan")}
    diff = strip_force[:, 0] - strip_force[:, 1]
    return {"eta_phi": float(np.degrees(np.max(np.abs(pitch)))), "eta_sigma": eta_sigma,
            "eta_U": float(np.sqrt(np.mean(diff**2)) / np.mean(total) * 100.0)}


def poor_contact_risk(strip_force: np.ndarray, thresholds=DEFAULT_THRESHOLDS) -> np.ndarray:
    """Share [%] of the window with the lower-loaded strip's force below each threshold."""
    low = np.min(strip_force, axis=1)
    return np.array([np.mean(low < th) * 100.0 for th in np.asarray(thresholds)])


def pearson(x: np.ndarray, y: np.ndarray) -> float:
    """Pearson correlation coefficient (NaN when either series is constant)."""
    xc, yc = x - x.mean(), y - y.mean()
    den = np.sqrt(np.sum(xc**2) * np.sum(yc**2))
    return float(np.sum(xc * yc) / den) if den > 0 else float("nan")


def cross_correlation(x: np.ndarray, y: np.ndarray, fs: float, max_lag: float = MAX_LAG):
    """Normalised cross-correlation c(τ) = mean(x̂(t) ŷ(t+τ)) of centred, RMS-normalised
    series; returns lags [s], c, and the lag and value of max |c|."""
    xc, yc = x - x.mean(), y - y.mean()
    sx, sy = np.sqrt(np.mean(xc**2)), np.sqrt(np.mean(yc**2))
    n = len(x)
    m = min(int(round(max_lag * fs)), n - 1)
    lags = np.arange(-m, m + 1)
    if sx == 0 or sy == 0:
        c = np.full(len(lags), np.nan)
        return lags / fs, c, float("nan"), float("nan")
    c = np.array([np.sum(xc[max(0, -k): n - max(0, k)] * yc[max(0, k): n - max(0, -k)]) / n
                  for k in lags]) / (sx * sy)
    i = int(np.argmax(np.abs(c)))
    return lags / fs, c, float(lags[i] / fs), float(c[i])


def lowpass(x: np.ndarray, fs: float, cutoff: float = 20.0) -> np.ndarray:
    """EN 50317-style low-pass: 4th-order Butterworth, zero phase, ``cutoff`` [Hz], along axis 0
    (:func:`pantotaichi.lowpass.filtfilt`: scipy's ``sosfiltfilt`` in numpy, without the
    1.5 s import of ``scipy.signal``)."""
    from .lowpass import filtfilt
    return filtfilt(x, fs, cutoff, order=4)


def acceptance(total: np.ndarray, sample_rate: float) -> dict:
    """EN 50367-style acceptance summary of the total contact force F_Σ over the window (N,) [N]
    sampled at ``sample_rate`` [Hz] (:data:`ACCEPTANCE_KEYS`).

    F_m, σ (population), max and min of F_Σ low-passed at :data:`ACCEPTANCE_CUTOFF` (4th-order
    Butterworth, zero phase: :func:`lowpass`), the statistical extremes F_m ± 3σ, the share of
    samples with the unfiltered F_Σ ≤ 0 (contact loss) [%], and ``low_force_flag`` = 1.0 when
    F_m − 3σ ≤ 0 (EN 50367 asks the statistical minimum to stay positive). The filtered
    statistics are NaN for a window too short to filter (≤ 15 samples) or sampled at ≤ 40 Hz."""
    total = np.asarray(total, float)
    nan = float("nan")
    try:
        st = force_statistics(lowpass(total, sample_rate, ACCEPTANCE_CUTOFF))
    except ValueError:       # too few samples for the filter's padding, or cutoff ≥ Nyquist
        st = {"max": nan, "min": nan, "mean": nan, "std": nan}
    lo = st["mean"] - 3 * st["std"]
    return {"lp20_mean": st["mean"], "lp20_std": st["std"], "lp20_stat_max": st["mean"] + 3 * st["std"],
            "lp20_stat_min": lo, "lp20_max": st["max"], "lp20_min": st["min"],
            "contact_loss_pct": float(np.mean(total <= 0.0) * 100.0) if len(total) else nan,
            "low_force_flag": float(lo <= 0.0) if lo == lo else nan}


PSD_SEGMENT = 1.0
"""Length of the Welch segments of :func:`band_rms` [s]: 1 Hz resolution, Hann window, 50 % overlap."""


def band_rms(total: np.ndarray, sample_rate: float, bands) -> list:
    """RMS [N] of the fluctuation of F_Σ (N,) [N] in each band (lo, hi) [Hz], lo ≤ f < hi:
    √(Σ S(f) Δf) of the Welch PSD S [N²/Hz] (mean removed; segments of :data:`PSD_SEGMENT`
    or the whole series if shorter). The same segments at any sampling rate, so a recording
    and the model compare band by band."""
    from scipy.signal import welch
    total = np.asarray(total, float)
    n = min(len(total), int(round(PSD_SEGMENT * sample_rate)))
    if n < 4:
        return [float("nan")] * len(bands)
    f, pxx = welch(total, fs=sample_rate, nperseg=n, detrend="constant", window="hann")
    df = f[1] - f[0]
    return [float(np.sqrt(np.sum(pxx[(f >= lo) & (f < hi)]) * df)) for lo, hi in bands]


def compute(t, strip_force, pitch, window_start, sample_rate, *, thresholds=DEFAULT_THRESHOLDS,
            extended: bool = False) -> dict:
    """All indices of one instance as a flat dict of floats (plus the risk curve), with the
    acceptance summary (:func:`acceptance`: the 20 Hz low-pass statistics among it).

    ``extended`` adds the unfiltered statistical max/min (mean ± 3σ) and the strips'
    contact-loss percentages.
    """
    w = window_mask(t, window_start)
    f = strip_force[w]
    ph = pitch[w]
    total = f.sum(axis=1)
    out = dict(primary(ph, f))
    out.update(force_statistics(total))
    out["poor_contact_thresholds"] = [float(v) for v in thresholds]
    if f.shape[1] >= 2:
        out["poor_contact_risk"] = [float(v) for v in poor_contact_risk(f, thresholds)]
        diff = f[:, 0] - f[:, 1]
        out["pearson_pitch_diff"] = pearson(ph, diff)
        _, _, lag, val = cross_correlation(ph, diff, sample_rate)
        out["xcorr_max"], out["xcorr_lag"] = val, lag
    out.update(acceptance(total, sample_rate))
    if extended:
        out["stat_max"] = out["mean"] + 3 * out["std"]
        out["stat_min"] = out["mean"] - 3 * out["std"]
        out["strip_contact_loss_pct"] = [float(np.mean(f[:, i] <= 0.0) * 100.0) for i in range(f.shape[1])]
    return out
