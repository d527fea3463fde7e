"""Free parameters of a calibration: ``NAME=LO:HI[:log]`` and the unit box they span.

``NAME`` is a shared parameter ``GROUP.FIELD`` of :class:`~pantotaichi.params.Parameters`
(checked with :func:`~pantotaichi.params.split_name`: an unknown name gets a suggestion),
or a design symbol of the paper (``l0``, ``lk``, ``kb``, ``cb``, ``F0``: the pantograph
field it stands for). Both bounds are checked against the field's valid range; ``log``
scales the axis logarithmically (both bounds > 0). The search works in the unit box
u ∈ [0, 1]^d: x = lo + u (hi − lo), or x = lo (hi/lo)^u on a log axis.

A *tied* parameter ``scale:NAME1,NAME2,...=LO:HI[:log]`` is one factor f that multiplies
several fields at once (each field = f × its starting value; e.g. the three frame-link
masses): f = 1 is the start. Every scaled value f·x₀ at both bounds is checked against its
field's valid range (:meth:`ScaleParameter.check`, once the starting parameters are known).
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

    @property
    def fields(self) -> tuple:
        """The (group, field) pairs this parameter sets."""
        return ((self.group, self.field),)

    def start_value(self, base) -> float:
        """The parameter's value in the parameter set ``base`` (not clipped)."""
        return getattr(getattr(base, self.group), self.field)

    def assign(self, value: float, base) -> dict:
        """``{group: {field: value}}`` of this parameter at ``value``."""
        return {self.group: {self.field: float(value)}}

    def field_bounds(self, group: str, fname: str, base):
        """(lowest, highest) value this parameter gives ``group.fname`` [SI], or None if it does not set it."""
        return (self.lo, self.hi) if (group, fname) == (self.group, self.field) else None

    def check(self, base) -> None:
        """The bounds were checked when parsed; nothing depends on ``base``."""

    def describe(self) -> dict:
        return {"name": self.name, "lo": self.lo, "hi": self.hi, "scale": "log" if self.log else "linear",
                "unit": self.unit}


@dataclass(frozen=True)
class ScaleParameter:
    """A tied parameter: one factor f ∈ [lo, hi] multiplying every field of ``targets``
    (each ``group.field`` becomes f × its value in the starting parameters)."""

    targets: tuple                    # ((group, field), ...)
    lo: float
    hi: float
    log: bool = False

    value = FreeParameter.value
    unit_coordinate = FreeParameter.unit_coordinate

    @property
    def name(self) -> str:
        return "scale:" + ",".join(f"{g}.{f}" for g, f in self.targets)

    @property
    def unit(self) -> str:
        return "-"

    @property
    def fields(self) -> tuple:
        return self.targets

    def resolution(self, step: float) -> str:
        if self.log:
            return f"×{(self.hi / self.lo) ** step:.3g}"
        return f"{step * (self.hi - self.lo):.3g} (factor)"

    def start_value(self, base) -> float:
        return 1.0

    def assign(self, value: float, base) -> dict:
        out: dict = {}
        for g, f in self.targets:
            out.setdefault(g, {})[f] = float(value) * getattr(getattr(base, g), f)
        return out

    def field_bounds(self, group: str, fname: str, base):
        if (group, fname) not in self.targets:
            return None
        x0 = getattr(getattr(base, group), fname)
        return tuple(sorted((self.lo * x0, self.hi * x0)))

    def check(self, base) -> None:
        """One-line ``ValueError`` when a scaled value at either bound leaves its field's valid range."""
        for g, f in self.targets:
            x0 = getattr(getattr(base, g), f)
            for factor in (self.lo, self.hi):
                check_value(g, f, factor * x0, f"--free {self.name}: factor {factor:g} × starting value {x0:g}")

    def describe(self) -> dict:
        return {"name": self.name, "lo": self.lo, "hi": self.hi, "scale": "log" if self.log else "linear",
                "unit": self.unit, "fields": [f"{g}.{f}" for g, f in self.targets]}


SCALE_PREFIX = "scale:"


def _real_field(name: str) -> tuple:
    """(group, field) of a shared parameter or design symbol; only real-valued fields."""
    group, fname = split_name(f"pantograph.{DESIGN_FIELDS[name]}" if name in DESIGN_FIELDS else name)
    default = getattr(getattr(Parameters(), group), fname)
    if not isinstance(default, float):
        kind = "a list" if isinstance(default, tuple) else "a whole number"
        raise ValueError(f"{group}.{fname} is {kind}: only real-valued parameters can be calibrated")
    return group, fname


def _bounds(parts, label: str, text: str, usage: str) -> tuple:
    if len(parts) not in (2, 3) or (len(parts) == 3 and parts[2] not in ("log", "lin")):
        raise ValueError(f"{usage}, got {text!r}")
    lo, hi = (parse_number(f"{label} bound", p, "float") for p in parts[:2])
    return lo, hi, len(parts) == 3 and parts[2] == "log"


def parse_free(text: str):
    """``"line.support_stiffness=6e4:6.7e7:log"`` → :class:`FreeParameter`, or
    ``"scale:A,B,...=LO:HI[:log]"`` → :class:`ScaleParameter` (every part checked)."""
    usage = "--free needs NAME=LO:HI or NAME=LO:HI:log (e.g. line.wire_irregularity_rms=0:4e-3)"
    name, eq, rest = str(text).partition("=")
    if not eq or not name.strip():
        raise ValueError(f"{usage}, got {text!r}")
    name = name.strip()
    parts = [p.strip() for p in rest.split(":")]
    if name.startswith(SCALE_PREFIX):
        return _parse_scale(name, parts, text, usage)
    group, fname = _real_field(name)
    lo, hi, log = _bounds(parts, f"{group}.{fname}", text, usage)
    where = f"--free {group}.{fname}"
    check_value(group, fname, lo, where)
    check_value(group, fname, hi, where)
    _check_axis(where, lo, hi, log)
    return FreeParameter(group, fname, lo, hi, log)


def _parse_scale(name: str, parts, text: str, usage: str) -> ScaleParameter:
    items = [n.strip() for n in name[len(SCALE_PREFIX):].split(",")]
    if not items or not all(items):
        raise ValueError(f"a tied parameter is scale:GROUP.FIELD,GROUP.FIELD,...=LO:HI[:log], got {text!r}")
    targets = tuple(_real_field(n) for n in items)
    if len(set(targets)) < len(targets):
        raise ValueError(f"--free {name}: a field is named twice")
    lo, hi, log = _bounds(parts, name, text, usage)
    where = f"--free {name}"
    for v in (lo, hi):
        if not math.isfinite(v):
            raise ValueError(f"{where}: bounds must be finite, got {v:g}")
    _check_axis(where, lo, hi, log)
    return ScaleParameter(targets, lo, hi, log)


def _check_axis(where: str, lo: float, hi: float, log: bool) -> None:
    if not lo < hi:
        raise ValueError(f"{where}: the lower bound {lo:g} must be below the upper bound {hi:g}")
    if log and lo <= 0:
        raise ValueError(f"{where}: a log axis needs bounds > 0, got {lo:g}")


def parse_free_list(texts) -> tuple:
    """Every ``--free``; at least one, no parameter twice."""
    free = tuple(parse_free(t) for t in texts)
    if not free:
        raise ValueError("name at least one free parameter: --free NAME=LO:HI[:log] (or a [free] table "
                         "in the targets file)")
    names = [f"{g}.{n}" for f in free for g, n in f.fields]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ValueError(f"free parameter given twice: {', '.join(dup)}")
    return free


def overrides(free, values, base) -> dict:
    """``{group: {field: value}}`` of the free parameters at physical ``values``; ``base``:
    the starting :class:`~pantotaichi.params.Parameters` (a tied factor scales its values)."""
    out: dict = {}
    for f, v in zip(free, values):
        for group, vals in f.assign(v, base).items():
            out.setdefault(group, {}).update(vals)
    return out
