"""The one JSON sanitiser: every JSON the package writes (stdout, sweep files, reports,
MCAP metadata) goes through :func:`jsonable`, so all of them are strict JSON."""
from __future__ import annotations

import dataclasses
import math

import numpy as np


def jsonable(obj):
    """Plain JSON data: dataclasses to dicts, numpy scalars/arrays to Python, dict keys to
    str, NaN/inf to null (strict JSON, as Foxglove and ``json.loads`` expect)."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        obj = dataclasses.asdict(obj)
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, np.ndarray)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj
