"""Ensemble sweeps (docs/cli.md): the axis grammar (:mod:`.grammar`), the plan from ``--set``
and TOML files (:mod:`.plan`), the checks before anything runs (:mod:`.checks`), chunked
execution through the ensemble runner (:mod:`.run`) and the outputs (:mod:`.sinks`).

Imports go one way: grammar ← checks ← plan; run ← sinks; none of them imports the CLI.
"""
from .._lazy import lazy_exports as _lazy_exports

# Exported lazily (PEP 562): ``pantotaichi params`` uses :mod:`.sinks` without loading the
# ensemble runner, the model and scipy.
_EXPORTS = {"SWEEP_PARAMETERS": ".grammar", "parse_axis": ".grammar",
            "RunSettings": ".plan", "SweepPlan": ".plan", "load_sweep_file": ".plan", "make_plan": ".plan",
            "SweepOutcome": ".run", "run_sweep": ".run"}
__all__ = sorted(_EXPORTS)


__getattr__, __dir__ = _lazy_exports(__name__, _EXPORTS, globals())
