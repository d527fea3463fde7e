"""Validation against the Guangzhou Metro line test at 80 km/h (SPEC §5, Table 1)."""
from __future__ import annotations

from ..engines import simulate
from ..model import InstanceSpec, Timeline, build_model
from ..params import KMH
from .paper_data import TABLE1

STATS = ("min", "max", "mean", "std")


def validation_table(indices: dict) -> dict:
    """Our min/max/mean/std beside the line test and the paper, with relative errors."""
    out = {}
    for k in STATS:
        ours, test = float(indices[k]), TABLE1["line_test"][k]
        out[k] = {"ours": ours, "line_test": test, "paper": TABLE1["paper"][k],
                  "rel_error": abs(ours - test) / abs(test)}
    return out


def run_validation(engine: str = "reference", config=None, params=None, start: str = "raise",
                   elements_per_span: int = 4):
    """Run the 80 km/h baseline with the paper's protocol; returns (table, result)."""
    model = build_model([InstanceSpec(speed=80.0 * KMH, scenario="baseline")], params=params,
                        elements_per_span=elements_per_span, timeline=Timeline(start=start))
    result = simulate(model, engine, config)[0]
    if result.status != "ok":
        raise RuntimeError(f"validation run diverged: {result.meta.get('divergence')}")
    return validation_table(result.indices), result
