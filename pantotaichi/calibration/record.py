"""A calibration case on a recorded contact force (issue 19, docs/calibration.md "A recorded force").

A case may name ``record = "force.csv"`` (relative to the targets file) instead of a
``[case.statistics]`` table: a CSV with ``t_s`` and ``force_n`` (the total force), or
``f1_n`` and ``f2_n`` per strip (``params.linefiles``, kind ``record``). ``t_s`` is the
model's clock (running starts at t_r = 3 s). The tool computes the recording's statistics
with the model's own function (:func:`pantotaichi.indices.compute` over the case's window
[window_start, t_end], at the recording's sampling rate) — raw and 20 Hz low-passed — and
makes them the case's targets; optional ``psd_bands = [[lo, hi], ...]`` [Hz] add the RMS of
the total force in each band (:func:`pantotaichi.indices.band_rms`), compared with the
model's over the same window.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import indices as idx
from ..params import linefiles

RECORD_STATISTICS = ("mean", "std", "min", "max", "lp20_mean", "lp20_std", "lp20_min", "lp20_max")
"""What a record case fits unless it names ``record_statistics``: the raw and the 20 Hz
low-passed statistics of the total force (with two strips, ``eta_U`` too)."""
CHOOSABLE = ("min", "max", "mean", "std", "lp20_min", "lp20_max", "lp20_mean", "lp20_std", "stat_max",
             "stat_min", "eta_sigma", "eta_U")
"""The statistics a recording can give (not η_φ: a recording holds no pitch)."""
MIN_RATE = 50.0
"""Lowest sampling rate of a recording [Hz]: the 20 Hz statistics need more than 40 Hz; a
slower recording was most likely given in ms."""
MIN_MEAN_FORCE = 5.0
"""Smallest mean force of a recording [N]: a metro pantograph presses with ≈ 100 N, so a mean
below 5 was given in kN."""


def read_record(path, base: Path | None, label: str) -> tuple:
    """(t [s], strip forces (n, k) [N], the file's :class:`~pantotaichi.params.linefiles.LineFile`)
    of a recording, checked: evenly sampled at ≥ :data:`MIN_RATE`, forces in N."""
    ref = linefiles.load(path, "record", base)
    cols = linefiles.columns(ref)
    t = cols["t_s"]
    force = np.stack([cols["f1_n"], cols["f2_n"]], axis=1) if "f1_n" in cols else cols["force_n"][:, None]
    if len(t) < 3:
        raise ValueError(f"{label}: {ref.name} holds {len(t)} samples; a recording needs many more")
    step = np.diff(t)
    if step.max() > 1.01 * step.min():
        raise ValueError(f"{label}: {ref.name}: t_s must be evenly spaced (steps {step.min():g}–{step.max():g} s); "
                         f"resample the recording first")
    if 1.0 / np.median(step) < MIN_RATE:
        raise ValueError(f"{label}: {ref.name}: sampled every {np.median(step):g} s (below {MIN_RATE:g} Hz): t_s in "
                         f"ms? The column is in s")
    mean = float(np.mean(force.sum(axis=1)))
    if mean < MIN_MEAN_FORCE:
        raise ValueError(f"{label}: {ref.name}: the mean force is {mean:g} N: given in kN? The columns are in N")
    return t, force, ref


def window(t: np.ndarray, force: np.ndarray, timeline, name: str, label: str) -> tuple:
    """The recording on the case's window [window_start, t_end] (it must cover it)."""
    dt = float(np.median(np.diff(t)))
    if t[0] > timeline.window_start + 0.5 * dt or t[-1] < timeline.t_end - 0.5 * dt:
        raise ValueError(f"{label}: {name} covers {t[0]:g}–{t[-1]:g} s; the case's window is "
                         f"{timeline.window_start:g}–{timeline.t_end:g} s (t_s is the model's time: running starts "
                         f"at t_r = {timeline.t_run:g} s)")
    keep = t <= timeline.t_end + 0.5 * dt
    return t[keep], force[keep], sample_rate(t)


def sample_rate(t: np.ndarray) -> float:
    """The recording's rate [Hz]: (n − 1)/(t_end − t_0), rounded to 1 µHz (t written to the
    last bit of a 1 kHz clock gives 1000 Hz exactly, so its filters are the model's)."""
    return round((len(t) - 1) / (t[-1] - t[0]), 6)


def statistics(t, force, timeline, rate: float) -> dict:
    """The recording's indices over the case's window, by :func:`pantotaichi.indices.compute`
    (the model's function; the pitch is unknown and left out)."""
    out = idx.compute(t, force, np.zeros(len(t)), timeline.window_start, rate, extended=True)
    return {k: float(out[k]) for k in CHOOSABLE if k in out and np.isscalar(out[k])}


def check_bands(bands, rate: float, label: str) -> tuple:
    """``psd_bands`` as ((lo, hi), ...) [Hz], each 0 ≤ lo < hi ≤ the recording's Nyquist rate."""
    if not isinstance(bands, list) or not bands:
        raise ValueError(f"{label}: psd_bands must be a list of [lo, hi] pairs in Hz, e.g. [[0.5, 2], [2, 5]]")
    out = []
    for b in bands:
        if not (isinstance(b, list) and len(b) == 2 and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                            for v in b)):
            raise ValueError(f"{label}: psd_bands: {b!r} is not a [lo, hi] pair of numbers (Hz)")
        lo, hi = float(b[0]), float(b[1])
        if not (0.0 <= lo < hi <= rate / 2):
            raise ValueError(f"{label}: psd_bands: [{lo:g}, {hi:g}] Hz must satisfy 0 ≤ lo < hi ≤ {rate / 2:g} Hz "
                             f"(half the recording's rate)")
        out.append((lo, hi))
    return tuple(out)


def band_values(t, force, timeline, rate: float, bands) -> list:
    """RMS of the recording's total force in each band over the case's window [N]."""
    w = idx.window_mask(t, timeline.window_start)
    return idx.band_rms(force[w].sum(axis=1), rate, bands)


def model_value(target, result, timeline) -> float:
    """The model's value of ``target`` for ``result``: its index, or for a PSD band the RMS of
    its total force in the band over the window (from its histories)."""
    if target.band is None:
        return float(result.indices.get(target.statistic, np.nan))
    if result.status != "ok" or len(result.t) < 2:
        return float("nan")
    w = idx.window_mask(result.t, timeline.window_start)
    return idx.band_rms(result.total_force[w], timeline.sample_rate, (target.band,))[0]
