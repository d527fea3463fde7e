"""Calibration of the model's unknown parameters against a user's own line test
(``pantotaichi calibrate``, docs/calibration.md).

Rooms: :mod:`.targets` (the measured statistics: the TOML file format), :mod:`.free` (free
parameters and their unit box), :mod:`.objective` (residuals and J), :mod:`.batching`
(candidates sharing launches), :mod:`.evaluate` (candidates → ensembles → statistics),
:mod:`.method` (scan, refinement, profiles), :mod:`.result`, :mod:`.figures`, :mod:`.outputs`.
"""
from .free import FreeParameter, ScaleParameter, parse_free, parse_free_list
from .method import calibrate
from .objective import OBJECTIVES
from .outputs import FILES, check_out_dir, write_outputs
from .result import CalibrationResult
from .setup import CalibrationSetup
from .targets import STATISTICS, Case, CalibrationTargets, Target, default_seeds, load_targets

__all__ = ["FreeParameter", "ScaleParameter", "parse_free", "parse_free_list", "calibrate", "OBJECTIVES", "FILES",
           "check_out_dir", "write_outputs", "CalibrationResult", "CalibrationSetup", "STATISTICS", "Case",
           "CalibrationTargets", "Target", "default_seeds", "load_targets"]
