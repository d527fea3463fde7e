"""Free parameters of a calibration: ``NAME=LO:HI[:log]`` and the unit box they span.

``NAME`` is a shared parameter ``GROUP.FIELD`` of :class:`~pantotaichi.params.Parameters`
(checked with :func:`~pantotaichi.params.split_name`: an unknown name gets a suggestion),
or a design symbol of the paper (``l0``, ``lk``, ``kb``, ``cb``, ``F0``: the pantograph
field it stands for). Both bounds are checked against the field's valid range; ``log``
scales the axis logarithmically (both bounds > 0). The search works in the unit box
u ∈ [0, 1]^d: x = lo + u (hi − lo), or x = lo (hi/lo)^u on a log axis.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..inputs import parse_number
from ..model import DESIGN_FIELDS
from ..params import Parameters, check_value, field_info, split_name


@dataclass(frozen=True)
class FreeParameter:
    """One calibrated parameter: ``group.field`` between ``lo`` and ``hi`` [SI], log or linear axis."""

    group: str
    field: str
    lo: float
    hi: float
    log: bool = False

    @property
    def name(self) -> str:
        return f"{self.group}.{self.field}"

    @property
    def unit(self) -> str:
        return field_info(self.group, self.field)["unit"]

    def value(self, u: float) -> float:
        """Physical value [SI] at unit coordinate ``u`` ∈ [0, 1]."""
        u = min(max(float(u), 0.0), 1.0)
        if u == 1.0:
            return self.hi
        if self.log:
            return self.lo * (self.hi / self.lo) ** u
        return self.lo + u * (self.hi - self.lo)

    def unit_coordinate(self, x: float) -> float:
        """Inverse of :meth:`value` (not clipped: a value outside the bounds lies outside [0, 1])."""
        if self.log:
            return math.log(float(x) / self.lo) / math.log(self.hi / self.lo)
        return (float(x) - self.lo) / (self.hi - self.lo)

    def resolution(self, step: float) -> str:
        """A step in unit coordinates in the parameter's own terms (a length of the axis, or a
        factor on a log axis)."""
        if self.log:
            return f"×{(self.hi / self.lo) ** step:.3g}"
        return f"{step * (self.hi - self.lo):.3g} {self.unit}"

    def describe(self) -> dict:
        return {"name": self.name, "lo": self.lo, "hi": self.hi, "scale": "log" if self.log else "linear",
                "unit": self.unit}


def parse_free(text: str) -> FreeParameter:
    """``"line.support_stiffness=6e4:6.7e7:log"`` → :class:`FreeParameter` (every part checked)."""
    usage = "--free needs NAME=LO:HI or NAME=LO:HI:log (e.g. line.wire_irregularity_rms=0:4e-3)"
    name, eq, rest = str(text).partition("=")
    if not eq or not name.strip():
        raise ValueError(f"{usage}, got {text!r}")
    name = name.strip()
    group, fname = split_name(f"pantograph.{DESIGN_FIELDS[name]}" if name in DESIGN_FIELDS else name)
    parts = [p.strip() for p in rest.split(":")]
    if len(parts) not in (2, 3) or (len(parts) == 3 and parts[2] not in ("log", "lin")):
        raise ValueError(f"{usage}, got {text!r}")
    default = getattr(getattr(Parameters(), group), fname)
    if not isinstance(default, float):
        kind = "a list" if isinstance(default, tuple) else "a whole number"
        raise ValueError(f"{group}.{fname} is {kind}: only real-valued parameters can be calibrated")
    lo, hi = (parse_number(f"{group}.{fname} bound", p, "float") for p in parts[:2])
    log = len(parts) == 3 and parts[2] == "log"
    where = f"--free {group}.{fname}"
    check_value(group, fname, lo, where)
    check_value(group, fname, hi, where)
    if not lo < hi:
        raise ValueError(f"{where}: the lower bound {lo:g} must be below the upper bound {hi:g}")
    if log and lo <= 0:
        raise ValueError(f"{where}: a log axis needs bounds > 0, got {lo:g}")
    return FreeParameter(group, fname, lo, hi, log)


def parse_free_list(texts) -> tuple:
    """Every ``--free``; at least one, no parameter twice."""
    free = tuple(parse_free(t) for t in texts)
    if not free:
        raise ValueError("name at least one free parameter: --free NAME=LO:HI[:log] (or a [free] table "
                         "in the targets file)")
    names = [f.name for f in free]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ValueError(f"free parameter given twice: {', '.join(dup)}")
    return free


def overrides(free, values) -> dict:
    """``{group: {field: value}}`` of the free parameters at physical ``values``."""
    out: dict = {}
    for f, v in zip(free, values):
        out.setdefault(f.group, {})[f.field] = float(v)
    return out
