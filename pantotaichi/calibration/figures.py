"""The profile figure: how well each free parameter is identified (docs/calibration.md).

One panel per free parameter, J [%] against its value: the scan points projected on the
axis (grey; the others free), the refinement's points (orange), the lower envelope of every
evaluated point per bin (black: J with the others free), the 1-D line scan through the
optimum (blue: the others held at the optimum), the optimum (red star), the start (black
cross), and where J stays within the tolerance of J* (dashed line): along the line scan
(green band) and along the envelope (grey band). Matplotlib, Agg backend.
"""
from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter  # noqa: E402

from ..studies.figures_histories import DPI  # noqa: E402

MAX_COLUMNS = 3
"""Panels per row (more free parameters wrap onto further rows)."""


def profile_figure(result, path) -> str:
    """Write the profile PNG of a :class:`~.result.CalibrationResult` to ``path``."""
    s, obj = result.setup, result.setup.objective
    d = len(s.free)
    ncols = min(d, MAX_COLUMNS)
    nrows = math.ceil(d / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(max(5.2 * ncols, 8.0), 4.0 * nrows + 0.6), squeeze=False)
    ident = result.identified() if result.profiles else {}
    env = result.envelopes()
    j_best = result.J
    flat = axes.ravel()
    for j, (f, ax) in enumerate(zip(s.free, flat)):
        _panel(ax, result, j, f, env[f.name], ident.get(f.name), j_best, obj)
    for ax in flat[d:]:
        ax.set_visible(False)
    fig.suptitle(f"calibration profile ({obj} objective): {s.targets.name or s.targets.source}", fontsize=10)
    handles, labels = flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=7, frameon=False)
    fig.tight_layout(rect=(0, 0.6 / (4.0 * nrows + 0.6), 1, 1))
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return str(path)


def _finite(xs, js):
    xs, js = np.asarray(xs, float), 100 * np.asarray(js, float)
    ok = np.isfinite(js)
    return xs[ok], js[ok]


def _panel(ax, result, j, f, env, ident, j_best, obj) -> None:
    x, y = _finite([c.values[j] for c in result.scan], [c.J(obj) for c in result.scan])
    ax.plot(x, y, "o", color="0.65", ms=3, label="scan (others free)")
    ey = 100 * np.asarray(env["J"], float)
    ax.hlines(ey, env["lo"], env["hi"], color="k", lw=1.2, label="lower envelope of all (per bin)")
    ref = [c for c in result.candidates if c.phase.startswith("refine")]
    rx, ry = _finite([c.values[j] for c in ref], [c.J(obj) for c in ref])
    ax.plot(rx, ry, ".", color="tab:orange", ms=4, label="refinement")
    if result.profiles:
        prof = result.profiles[j]["candidates"]
        px, py = _finite([c.values[j] for c in prof], [c.J(obj) for c in prof])
        ax.plot(px, py, "-", color="tab:blue", marker="s", ms=3, lw=1.2, label="line scan through optimum")
    if ident is not None:
        env_r = ident["envelope"]
        if math.isfinite(env_r["lo"]):
            ax.axvspan(env_r["lo"], env_r["hi"], color="0.5", alpha=0.12,
                       label=f"J ≤ J* + {100 * ident['tolerance']:g} %, others free (envelope)")
        ax.axvspan(ident["lo"], ident["hi"], color="tab:green", alpha=0.25,
                   label=f"J ≤ J* + {100 * ident['tolerance']:g} %, others held (line scan)")
        ax.axhline(100 * (j_best + ident["tolerance"]), color="tab:green", ls="--", lw=0.8)
    if math.isfinite(result.start.J(obj)):
        ax.plot([result.start.values[j]], [100 * result.start.J(obj)], "x", color="k", ms=8, label="start")
    ax.plot([result.best.values[j]], [100 * j_best], "*", color="tab:red", ms=14, label="optimum", zorder=5)
    if f.log:
        ax.set_xscale("log")
        ax.xaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
        ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        ax.xaxis.set_minor_formatter(NullFormatter())
    else:
        ax.ticklabel_format(axis="x", style="sci", scilimits=(-2, 3))
    shown = np.concatenate([y, ey] + ([py] if result.profiles else []))
    if len(shown) and math.isfinite(j_best):
        top = min(float(np.max(shown)), max(3 * 100 * j_best, 100 * j_best + 30.0))
        ax.set_ylim(0, 1.05 * max(top, 100 * j_best + 1.0))
    label = f.name if not f.name.startswith("scale:") else "factor on " + ", ".join(n for _, n in f.fields)
    ax.set(xlabel=f"{label} [{f.unit}]", ylabel=f"J ({obj}) [%]")
    ax.set_title(_title(f, ident), fontsize=9)
    ax.grid(alpha=0.3)


def _title(f, ident) -> str:
    if ident is None:
        return f.name
    env = ident["envelope"]
    text = (f"optimum {ident['best']:.4g} {f.unit}\nothers held {ident['lo']:.3g} – {ident['hi']:.3g}; "
            f"others free {env['lo']:.3g} – {env['hi']:.3g} {f.unit}")
    edge = [side for side in ("lower", "upper") if ident[f"at_{side}_bound"] or env[f"at_{side}_bound"]]
    return text + (f"\nflat to the {' and '.join(edge)} bound" if edge else "")
