"""Ensemble sweeps (docs/cli.md): the axis grammar (:mod:`.grammar`), the plan from ``--set``
and TOML files (:mod:`.plan`), the checks before anything runs (:mod:`.checks`), chunked
execution through the ensemble runner (:mod:`.run`) and the outputs (:mod:`.sinks`).

Imports go one way: grammar ← checks ← plan; run ← sinks; none of them imports the CLI.
"""
import importlib as _importlib

# Exported lazily (PEP 562): ``pantotaichi params`` uses :mod:`.sinks` without loading the
# ensemble runner, the model and scipy.
_EXPORTS = {"SWEEP_PARAMETERS": ".grammar", "parse_axis": ".grammar",
            "RunSettings": ".plan", "SweepPlan": ".plan", "load_sweep_file": ".plan", "make_plan": ".plan",
            "SweepOutcome": ".run", "run_sweep": ".run"}
__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    """Import the module of a public name on first use."""
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(_importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value
