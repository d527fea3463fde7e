"""Figures built from study summaries: Figs 8–10 (sensitivity), 16 (radar), 17–20
(robustness, ranking, weights, cross-condition) and the beyond-the-paper plots.
Matplotlib, Agg backend; each function writes one PNG and returns its path.
"""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .figures_histories import DPI, _save  # noqa: E402
from ..indices import PRIMARY_KEYS  # noqa: E402

LABELS = {"eta_phi": "η_φ (max pitch)", "eta_sigma": "η_σ (force std)", "eta_U": "η_U (imbalance)"}


def heat_map(sens: dict, path) -> str:
    """Mean trends [% per %] of each index (columns) for each parameter (rows) (Fig 8)."""
    params = sens["params"]
    m = np.array([[sens["trend"][p][k] for k in PRIMARY_KEYS] for p in params])
    lim = np.nanmax(np.abs(m)) if np.any(np.isfinite(m)) else 1.0
    fig, ax = plt.subplots(figsize=(5.5, 4))
    im = ax.imshow(m, cmap="RdBu_r", vmin=-lim, vmax=lim)
    ax.set_xticks(range(len(PRIMARY_KEYS)), [LABELS[k].replace(" (", "\n(") for k in PRIMARY_KEYS], fontsize=8)
    ax.set_yticks(range(len(params)), params)
    for i in range(m.shape[0]):
        for j in range(m.shape[1]):
            ax.text(j, i, f"{m[i, j]:+.3f}", ha="center", va="center", fontsize=9)
    fig.colorbar(im, ax=ax, label="mean trend [% per %]")
    ax.set_title("Sensitivity heat map (least-squares slope)")
    return _save(fig, path)


def curves(sens: dict, path) -> str:
    """Change of each index [%] against the perturbation [%], per parameter (Fig 9)."""
    lev = [0.0] + list(sens["levels_pct"])
    order = np.argsort(lev)
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.8))
    for ax, k in zip(axes, PRIMARY_KEYS):
        for p in sens["params"]:
            y = [0.0] + list(sens["change_pct"][p][k])
            ax.plot(np.array(lev)[order], np.array(y)[order], "o-", ms=3, label=p)
        ax.axhline(0, color="k", lw=0.5)
        ax.set(xlabel="parameter change [%]", ylabel="index change [%]", title=LABELS[k])
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    return _save(fig, path)


def coupled(sens: dict, path) -> str:
    """Trajectories in (Δη_φ, Δη_U), colour Δη_σ, from −30 % to +30 % (Fig 10)."""
    lev = np.array([0.0] + list(sens["levels_pct"]))
    order = np.argsort(lev)
    fig, ax = plt.subplots(figsize=(6.5, 5))
    allc = [v for p in sens["params"] for v in sens["change_pct"][p]["eta_sigma"]] + [0.0]
    vmax = np.nanmax(np.abs(allc)) or 1.0
    sc = None
    for p in sens["params"]:
        ch = sens["change_pct"][p]
        x, y, c = (np.array([0.0] + list(ch[k]))[order] for k in ("eta_phi", "eta_U", "eta_sigma"))
        ax.plot(x, y, "-", lw=1, label=p)
        sc = ax.scatter(x, y, c=c, cmap="coolwarm", vmin=-vmax, vmax=vmax, s=25, edgecolors="k", linewidths=0.3)
        ax.annotate(f"{p} +30%", (x[-1], y[-1]), fontsize=7)
    fig.colorbar(sc, ax=ax, label="Δη_σ [%]")
    ax.set(xlabel="Δη_φ [%]", ylabel="Δη_U [%]", title="Coupled three-index response")
    ax.axhline(0, color="k", lw=0.4)
    ax.axvline(0, color="k", lw=0.4)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, path)


RADAR_AXES = ("η_φ", "η_σ", "η_U", "F_max", "risk", "J")


def radar(before: dict, after: dict, risk_threshold: float, j_after: float, path) -> str:
    """Indices of the optimised design normalised by the baseline's (baseline = 1) (Fig 16).

    "risk" is the poor-contact risk at ``risk_threshold`` [N]; J is the composite objective
    (J0 = 1). A zero baseline risk is drawn as 1 to avoid dividing by zero.
    """
    th = before["poor_contact_thresholds"]
    i = int(np.argmin(np.abs(np.asarray(th) - risk_threshold)))
    rb, ra = before["poor_contact_risk"][i], after["poor_contact_risk"][i]
    vals = [after[k] / before[k] for k in PRIMARY_KEYS] + [after["max"] / before["max"],
                                                         ra / rb if rb > 0 else 1.0, j_after]
    ang = np.linspace(0, 2 * np.pi, len(vals), endpoint=False).tolist()
    fig = plt.figure(figsize=(5, 5))
    ax = fig.add_subplot(polar=True)
    for v, lab, c in ((np.ones(len(vals)), "baseline", "tab:blue"), (np.array(vals), "optimised", "tab:red")):
        ax.plot(ang + ang[:1], list(v) + [v[0]], color=c, label=lab)
        ax.fill(ang + ang[:1], list(v) + [v[0]], color=c, alpha=0.15)
    ax.set_xticks(ang, [f"{a}" if a != "risk" else f"risk<{th[i]:g} N" for a in RADAR_AXES])
    ax.set_title("Normalised comparison (baseline = 1)")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(-0.15, 1.12))
    return _save(fig, path)


def _grouped_bars(ax, groups, series: dict, ylabel):
    w = 0.8 / max(len(series), 1)
    x = np.arange(len(groups))
    for i, (lab, vals) in enumerate(series.items()):
        ax.bar(x + (i - (len(series) - 1) / 2) * w, vals, w, label=lab)
    ax.set_xticks(x, groups)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize=8)


def robustness(rob: dict, path) -> str:
    """Improvement [%] of each index under each friction seed (Fig 17)."""
    fig, ax = plt.subplots(figsize=(7, 3.8))
    series = {LABELS[k]: [p["improvement_pct"][k] for p in rob["per_seed"]] for k in PRIMARY_KEYS}
    _grouped_bars(ax, [str(s) for s in rob["seeds"]], series, "improvement [%]")
    ax.set(xlabel="friction seed", title="Optimised design across friction realisations")
    return _save(fig, path)


def ranking_counts(rob: dict, path) -> str:
    """Number of seeds ranking each parameter first per index at +10 % (Fig 18)."""
    fig, ax = plt.subplots(figsize=(7, 3.8))
    cnt = rob["first_ranked_counts"]
    params = list(next(iter(cnt.values()))["first"])
    series = {p: [cnt[k]["first"][p] for k in PRIMARY_KEYS] for p in params}
    _grouped_bars(ax, [LABELS[k] for k in PRIMARY_KEYS], series, "seeds ranking it first")
    ax.set_title("+10 % one-at-a-time ranking")
    return _save(fig, path)


def weights(tab7: dict, path) -> str:
    """Composite objective of baseline and optimised design under W1–W3 (Fig 19)."""
    fig, ax = plt.subplots(figsize=(6, 3.8))
    names = list(tab7)
    _grouped_bars(ax, names, {"baseline J0": [tab7[n]["J0"] for n in names],
                              "optimised J": [tab7[n]["J_opt"] for n in names]}, "J [-]")
    ax.set_title("Composite objective under the weight sets")
    return _save(fig, path)


def cross_condition(tab8: dict, path) -> str:
    """Change [%] of each index in the verification conditions (Fig 20)."""
    fig, ax = plt.subplots(figsize=(7, 3.8))
    series = {c: [tab8[c][k]["change_pct"] for k in PRIMARY_KEYS] for c in tab8}
    _grouped_bars(ax, [LABELS[k] for k in PRIMARY_KEYS], series, "change [%]")
    ax.axhline(0, color="k", lw=0.5)
    ax.set_title("Optimised design, not re-tuned")
    return _save(fig, path)


def mc_histograms(mc: dict, path) -> str:
    """Distributions of the improvements over the Monte Carlo realisations."""
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.5))
    for ax, k in zip(axes, PRIMARY_KEYS):
        v = np.asarray(mc["improvements_pct"][k], float)
        s = mc["improvement"][k]
        ax.hist(v[np.isfinite(v)], bins=30, color="tab:blue", alpha=0.8)
        if s.get("n"):
            for x in (s["p2_5"], s["mean"], s["p97_5"]):
                ax.axvline(x, color="k", ls="--" if x != s["mean"] else "-", lw=0.8)
        ax.set(xlabel="improvement [%]", title=f"{LABELS[k]}: P(better) {s.get('p_better', float('nan')):.3f}")
    fig.suptitle(f"Monte Carlo robustness, n = {mc['n']}")
    return _save(fig, path)


def scan_pareto(scan: dict, path) -> str:
    """Feasible scanned designs and the Pareto front in (η_φ, η_U), colour η_σ."""
    eta = np.asarray(scan["eta"], float)
    feas = np.asarray(scan["feasible"], bool)
    fig, ax = plt.subplots(figsize=(6.5, 5))
    if np.any(feas):
        sc = ax.scatter(eta[feas, 0], eta[feas, 2], c=eta[feas, 1], s=4, cmap="viridis", alpha=0.6)
        fig.colorbar(sc, ax=ax, label="η_σ [N]")
    pf = np.array([[p["eta_phi"], p["eta_U"]] for p in scan["pareto"]]).reshape(-1, 2)
    ax.scatter(pf[:, 0], pf[:, 1], s=14, facecolors="none", edgecolors="r", label="Pareto front")
    ax.set(xlabel="η_φ [deg]", ylabel="η_U [%]", title=f"Design-box scan ({scan['n_designs']} designs)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.set_dpi(DPI)
    return _save(fig, path)
