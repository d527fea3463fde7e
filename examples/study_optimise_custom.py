"""Run the paper's coordinate search with your own weights and penalty (library use).

    python examples/study_optimise_custom.py --engine taichi            # paper protocol
    python examples/study_optimise_custom.py --engine numpy --quick     # short protocol

Shows the three layers a study is made of: a StudyConfig (operating point, protocol,
engine), a DesignEvaluator (r vectors → one ensemble launch → J), and the engine-agnostic
coordinate search (SPEC §5, paper §4.2).
"""
from __future__ import annotations

import argparse

from pantotaichi.studies.objective import Penalty, Weights
from pantotaichi.studies.optimisation import DesignEvaluator
from pantotaichi.studies.runner import StudyConfig, quick_config
from pantotaichi.studies.search import coordinate_search


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--engine", default="taichi")
    ap.add_argument("--quick", action="store_true", help="0.6 s of running, dt 0.2 ms")
    ap.add_argument("--w", type=float, nargs=3, default=(0.6, 0.2, 0.2), help="weights of η_φ, η_σ, η_U")
    args = ap.parse_args()
    cfg = quick_config(args.engine) if args.quick else StudyConfig(engine=args.engine)
    # a stricter mean-force band than the paper's ±10 %
    ev = DesignEvaluator(cfg, Weights(tuple(args.w)), Penalty(mean_tolerance=0.05))
    res = coordinate_search(ev, n_dim=4)
    print(f"r (l0, lk, kb, cb) = {res.r}; J {res.J0:.4f} → {res.J:.4f}; "
          f"{len(res.history)} passes, {ev.launches} launches, {len(ev.results)} designs")
    for p in res.history:
        print(f"  step {p.step:5.3f}  J {p.J_start:.4f} → {min(p.J):.4f}  {'accepted' if p.accepted else 'rejected'}")


if __name__ == "__main__":
    main()
