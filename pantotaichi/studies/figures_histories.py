"""Figures built from time histories: Figs 5–7 (adverse vs baseline) and 11–15 (before vs
after optimisation). Matplotlib with the Agg backend; each function writes one PNG and
returns its path. Inputs are :class:`~pantotaichi.result.Result` objects; only the
statistics window (t ≥ window_start) is drawn, as in the paper.
"""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .. import indices as idx  # noqa: E402

DPI = 120
COLOURS = {"a": "tab:blue", "b": "tab:red"}


def _window(r, window_start: float):
    m = idx.window_mask(r.t, window_start)
    return r.t[m], r.strip_force[m], r.pitch[m]


def _save(fig, path) -> str:
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return str(path)


def total_force(ra, rb, labels, window_start, path, title) -> str:
    """Total contact force F_Σ [N] of two runs (Fig 5, Fig 11)."""
    fig, ax = plt.subplots(figsize=(8, 3.5))
    for r, lab, c in zip((ra, rb), labels, COLOURS.values()):
        t, f, _ = _window(r, window_start)
        ax.plot(t, f.sum(axis=1), color=c, lw=0.8, label=f"{lab} (mean {f.sum(axis=1).mean():.1f} N)")
    ax.set(xlabel="t [s]", ylabel="total contact force F_Σ [N]", title=title)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def strip_forces(runs, labels, window_start, path, title) -> str:
    """Rear (F1) and front (F2) strip forces [N], one panel per run (Fig 6, Fig 12)."""
    fig, axes = plt.subplots(len(runs), 1, figsize=(8, 2.6 * len(runs)), sharex=True, squeeze=False)
    for ax, r, lab in zip(axes[:, 0], runs, labels):
        t, f, _ = _window(r, window_start)
        ax.plot(t, f[:, 0], lw=0.7, label="F1 (rear)")
        ax.plot(t, f[:, 1], lw=0.7, label="F2 (front)")
        ax.set(ylabel="strip force [N]", title=f"{title}: {lab}")
        ax.legend(fontsize=8, loc="upper right")
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("t [s]")
    return _save(fig, path)


def pitch(ra, rb, labels, window_start, path, title) -> str:
    """Panhead pitch φ4 [deg] of two runs (Fig 7)."""
    fig, ax = plt.subplots(figsize=(8, 3.5))
    for r, lab, c in zip((ra, rb), labels, COLOURS.values()):
        t, _, ph = _window(r, window_start)
        ax.plot(t, np.degrees(ph), color=c, lw=0.8, label=f"{lab} (max |φ4| {np.degrees(np.abs(ph)).max():.2f}°)")
    ax.set(xlabel="t [s]", ylabel="panhead pitch φ4 [deg]", title=title)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def poor_contact(ra, rb, labels, path) -> str:
    """Share of the window with min(F1, F2) below each threshold [%] (Fig 13)."""
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    for r, lab, c in zip((ra, rb), labels, COLOURS.values()):
        ax.plot(r.indices["poor_contact_thresholds"], r.indices["poor_contact_risk"], "o-", color=c, label=lab)
    ax.set(xlabel="threshold [N]", ylabel="time below threshold [%]",
           title="Poor-contact risk of the lower-loaded strip")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def phase_portrait(ra, rb, labels, window_start, path) -> str:
    """φ4 [deg] against F1 − F2 [N] (Fig 14)."""
    fig, ax = plt.subplots(figsize=(5.5, 4.5))
    for r, lab, c in zip((ra, rb), labels, COLOURS.values()):
        _, f, ph = _window(r, window_start)
        ax.plot(np.degrees(ph), f[:, 0] - f[:, 1], color=c, lw=0.5, alpha=0.8, label=lab)
    ax.set(xlabel="panhead pitch φ4 [deg]", ylabel="F1 − F2 [N]", title="Pitch – strip-force difference")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def _normalised(x):
    xc = x - x.mean()
    s = np.sqrt(np.mean(xc**2))
    return xc / s if s > 0 else xc


def correlation(ra, rb, labels, window_start, sample_rate, path) -> str:
    """Centred, RMS-normalised φ4 and F1 − F2 histories, and their cross-correlation (Fig 15)."""
    fig, axes = plt.subplots(3, 1, figsize=(8, 8))
    for ax, r, lab in zip(axes[:2], (ra, rb), labels):
        t, f, ph = _window(r, window_start)
        ax.plot(t, _normalised(ph), lw=0.7, label="φ4 (normalised)")
        ax.plot(t, _normalised(f[:, 0] - f[:, 1]), lw=0.7, label="F1 − F2 (normalised)")
        ax.set(xlabel="t [s]", ylabel="[-]",
               title=f"{lab}: Pearson {r.indices['pearson_pitch_diff']:.3f}, "
                     f"max |xcorr| {abs(r.indices['xcorr_max']):.3f} at {r.indices['xcorr_lag'] * 1e3:.0f} ms")
        ax.legend(fontsize=8, loc="upper right")
        ax.grid(alpha=0.3)
    for r, lab, c in zip((ra, rb), labels, COLOURS.values()):
        _, f, ph = _window(r, window_start)
        lags, cc, _, _ = idx.cross_correlation(ph, f[:, 0] - f[:, 1], sample_rate)
        axes[2].plot(lags * 1e3, cc, color=c, label=lab)
    axes[2].set(xlabel="lag τ [ms]", ylabel="c(τ) [-]", title="Normalised cross-correlation of φ4 and F1 − F2")
    axes[2].legend(fontsize=8)
    axes[2].grid(alpha=0.3)
    return _save(fig, path)
