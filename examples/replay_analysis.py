"""Replay an MCAP sweep archive and plot it: F_Σ(t) per instance and η_σ against speed.

    python examples/replay_analysis.py [ARCHIVE.mcap] [--out PNG]

Without an archive, a small speed sweep (numpy engine, 0.3 s of running) is simulated and
archived to ``recordings/speed_sweep.mcap`` first. Everything plotted comes from the
archive alone: the histories replayed bit-exactly and the indices recomputed from them.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")   # files only, no display
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from pantotaichi.io.replay import read_archive  # noqa: E402


def make_sweep(path: Path) -> None:
    """Archive a 4-speed adverse-scenario sweep (60–120 km/h)."""
    from pantotaichi.config import EngineConfig
    from pantotaichi.ensemble import EnsembleSetup, run_archived
    from pantotaichi.model import InstanceSpec, Timeline, build_model
    specs = [InstanceSpec(speed=v / 3.6, scenario="adverse") for v in (60.0, 80.0, 100.0, 120.0)]
    model = build_model(specs, timeline=Timeline(t_end=3.3, window_start=3.1))
    run_archived(EnsembleSetup.for_model(model, "numpy", EngineConfig(dt=2e-4, snapshot_every=10)), model, path)


def plot(meta: dict, results: list, out: Path) -> None:
    tl = meta["timeline"]
    fig, (ax_t, ax_v) = plt.subplots(1, 2, figsize=(11, 4), constrained_layout=True)
    speeds, sigma = [], []
    for r in results:
        v = r.meta["spec"]["speed"] * 3.6
        ax_t.plot(r.t, r.total_force, lw=0.8, label=f"{v:.0f} km/h")
        ind = r.compute_indices(tl["window_start"], tl["sample_rate"])
        speeds.append(v)
        sigma.append(ind["eta_sigma"])
    ax_t.axvline(tl["window_start"], color="k", ls=":", lw=0.8)
    ax_t.set(xlabel="simulated time t [s]", ylabel=r"total contact force $F_\Sigma$ [N]",
             title=f"{meta['variant']} pantograph, engine {meta['engine']}, dt {meta['dt']} s")
    ax_t.legend(fontsize=8)
    order = np.argsort(speeds)
    ax_v.plot(np.array(speeds)[order], np.array(sigma)[order], "o-")
    ax_v.set(xlabel="running speed v [km/h]", ylabel=r"$\eta_\sigma$ = std $F_\Sigma$ [N]", title="replayed from the archive")
    fig.savefig(out, dpi=110)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("archive", nargs="?", type=Path)
    ap.add_argument("--out", type=Path, default=Path("docs/img/replay_analysis.png"))
    args = ap.parse_args()
    path = args.archive
    if path is None:
        path = Path("recordings/speed_sweep.mcap")
        make_sweep(path)
    meta, results = read_archive(path, strict=True)
    ok = [r for r in results if r.status == "ok"]
    plot(meta, ok, args.out)
    print(f"{path}: {len(ok)} instances (pantotaichi {meta['version']}) -> {args.out}")


if __name__ == "__main__":
    main()
