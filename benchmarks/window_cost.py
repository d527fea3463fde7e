"""Cost per simulated second on lines of 200 m, 2 km and 20 km, the whole line against the
sliding window (docs/benchmarks.md "Sliding window", docs/scheme.md "Sliding window").

One instance (120 km/h, adverse, the default mesh of 4 elements per span, dt 0.1 ms, the
Taichi engine: the scalar layout, as ``auto`` picks for one instance). The pantograph starts
in the middle of each line (``lead_spans`` = half the line, at most 100 spans) so the window
is at its full size; the kernel is compiled (or loaded) by a warm-up run first. Each round
runs every case once, alternating, and the table takes each case's median over the rounds of
the process CPU seconds of ``simulate`` (the stability check off: on a 20 km line its
linearisation, one perturbed copy per state component, is out of reach) divided by the
simulated seconds. Windows: the default size (``config.WINDOW_BEHIND`` / ``WINDOW_AHEAD``) and
a small one that fits in 200 m (``--small``).

    nice python benchmarks/window_cost.py [--rounds 3] [--full-duration 0.3] [--window-duration 2.0]
"""
from __future__ import annotations

import argparse
import json
import os
import time
from dataclasses import replace

import numpy as np

from pantotaichi.config import WINDOW_AHEAD, WINDOW_BEHIND, EngineConfig
from pantotaichi.engines import simulate
from pantotaichi.model import InstanceSpec, Timeline, build_model
from pantotaichi.params import Parameters

LINES_M = (200.0, 2000.0, 20000.0)


def model_of(length_m: float, duration: float):
    """The model of a line of ``length_m`` [m] with the pantograph in its middle, for
    ``duration`` [s] of running from t_r = 3 s."""
    p = Parameters()
    n_spans = int(round(length_m / p.line.span))
    lead = int(min(100, max(2, n_spans // 2 - 8)))
    p = replace(p, line=replace(p.line, lead_spans=lead))
    tl = Timeline(t_end=3.0 + duration, window_start=3.0 + min(0.2, duration / 2))
    return build_model([InstanceSpec(scenario="adverse")], p, elements_per_span=4, timeline=tl, n_spans=n_spans)


def cpu_per_sim_s(model, config) -> tuple:
    """(process CPU seconds of ``simulate`` per simulated second, the result's meta)."""
    t0 = time.process_time()
    r = simulate(model, "taichi", config)[0]
    return (time.process_time() - t0) / (model.timeline.t_end - model.timeline.t_run), r.meta


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--full-duration", type=float, default=0.3, help="simulated seconds of the whole-line runs")
    ap.add_argument("--window-duration", type=float, default=2.0, help="simulated seconds of the windowed runs")
    ap.add_argument("--small", type=int, nargs=2, default=(6, 12), metavar=("BEHIND", "AHEAD"))
    ap.add_argument("--json", default=None, help="also write the measurements here")
    args = ap.parse_args()
    base = EngineConfig(snapshot_every=0, check_stability=False)
    configs = {"whole line": (base, args.full_duration),
               f"window {WINDOW_BEHIND}+{WINDOW_AHEAD}": (replace(base, window=True), args.window_duration),
               f"window {args.small[0]}+{args.small[1]}": (replace(base, window=True, window_behind=args.small[0],
                                                                   window_ahead=args.small[1]), args.window_duration)}
    models = {(L, d): model_of(L, d) for L in LINES_M for d in {args.full_duration, args.window_duration}}
    simulate(models[(LINES_M[0], args.full_duration)], "taichi", base)        # compile / load the kernel
    load0 = os.getloadavg()
    cpu = {(L, name): [] for L in LINES_M for name in configs}
    meta = {}
    for _ in range(args.rounds):
        for L in LINES_M:
            for name, (cfg, dur) in configs.items():
                c, m = cpu_per_sim_s(models[(L, dur)], cfg)
                cpu[(L, name)].append(c)
                meta[(L, name)] = m.get("window", {"max_dofs": models[(L, dur)].line.n_dof})
    load1 = os.getloadavg()
    print(f"load average before {load0[0]:.2f} / after {load1[0]:.2f} (1 min), {os.cpu_count()} CPUs; "
          f"{args.rounds} rounds; CPU s per simulated s, median (min–max)")
    print("| line | " + " | ".join(configs) + " |")
    print("|---|" + "---|" * len(configs))
    rows = []
    for L in LINES_M:
        cells = []
        for name in configs:
            v = np.array(cpu[(L, name)])
            dofs = meta[(L, name)]["max_dofs"]
            cells.append(f"{np.median(v):.3f} ({v.min():.3f}–{v.max():.3f}), {dofs} dofs")
            rows.append({"line_m": L, "case": name, "cpu_per_sim_s": v.tolist(), "dofs": dofs,
                         "segments": meta[(L, name)].get("segments")})
        print(f"| {L / 1000:g} km | " + " | ".join(cells) + " |")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"load_before": load0, "load_after": load1, "rows": rows}, f, indent=1)


if __name__ == "__main__":
    main()
