"""Ensemble sweeps (docs/cli.md): the axis grammar (:mod:`.grammar`), the plan from ``--set``
and TOML files (:mod:`.plan`), the checks before anything runs (:mod:`.checks`), chunked
execution through the ensemble runner (:mod:`.run`) and the outputs (:mod:`.sinks`).

Imports go one way: grammar ← checks ← plan; run ← sinks; none of them imports the CLI.
"""
from .grammar import SWEEP_PARAMETERS, parse_axis
from .plan import RunSettings, SweepPlan, load_sweep_file, make_plan
from .run import SweepOutcome, run_sweep

__all__ = ["SWEEP_PARAMETERS", "RunSettings", "SweepOutcome", "SweepPlan", "load_sweep_file", "make_plan",
           "parse_axis", "run_sweep"]
