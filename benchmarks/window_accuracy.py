"""Convergence of the sliding window to the whole line (docs/scheme.md "Sliding window").

One instance (120 km/h, adverse, 2 elements per span, dt 0.1 ms, Taichi) on a line with
``--lead`` spans behind the start and ~90 spans beyond the end, so both cuts of the window act;
for each running time and window size (spans behind + ahead), the worst relative change of the
indices of ``indices.INDEX_KEYS`` against the whole line, and the window's dofs.

    nice python benchmarks/window_accuracy.py [--running 2 3.5] [--sizes 8,8 16,16 32,32 48,48 64,64]
"""
from __future__ import annotations

import argparse
from dataclasses import replace

from pantotaichi.config import EngineConfig
from pantotaichi.engines import simulate
from pantotaichi.indices import INDEX_KEYS
from pantotaichi.model import InstanceSpec, Timeline, build_model
from pantotaichi.params import Parameters


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--running", type=float, nargs="+", default=[2.0, 3.5], help="seconds of running from t_r = 3 s")
    ap.add_argument("--sizes", nargs="+", default=["8,8", "16,16", "32,32", "48,48", "64,64", "96,96"])
    ap.add_argument("--lead", type=int, default=100)
    args = ap.parse_args()
    p = Parameters()
    p = replace(p, line=replace(p.line, lead_spans=args.lead))
    cfg = EngineConfig(snapshot_every=0, check_stability=False)
    print("| running | " + " | ".join(f"{s.replace(',', ' + ')} spans" for s in args.sizes) + " |")
    print("|---|" + "---|" * len(args.sizes))
    for run in args.running:
        tl = Timeline(t_end=3.0 + run, window_start=3.2)
        travel = int(run * 120 / 3.6 / p.line.span) + 1
        m = build_model([InstanceSpec(scenario="adverse")], p, elements_per_span=2, timeline=tl,
                        n_spans=args.lead + travel + 100)
        full = simulate(m, "taichi", cfg)[0]
        cells = []
        for s in args.sizes:
            b, a = map(int, s.split(","))
            w = simulate(m, "taichi", replace(cfg, window=True, window_behind=b, window_ahead=a))[0]
            rel = {k: abs(w.indices[k] - full.indices[k]) / abs(full.indices[k]) for k in INDEX_KEYS}
            worst = max(rel, key=rel.get)
            cells.append(f"{rel[worst]:.1e} ({worst}; {w.meta['window']['max_dofs']} dofs)")
        print(f"| {run:g} s ({m.line.n_dof} dofs) | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
