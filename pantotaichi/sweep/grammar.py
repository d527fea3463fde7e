"""The axis grammar of a sweep (docs/cli.md): ``NAME=a:b:n`` grids and ``NAME=v1,v2`` lists.

A sweep is the cartesian product of one or more *axes*, each a list of values of one
per-instance parameter of :class:`~pantotaichi.model.InstanceSpec` (``speed``, ``kb``, ...)
or of one *shared* physical parameter named ``group.field`` (``line.support_stiffness``,
``contact.stiffness``, ...: every instance of an ensemble shares it, so each distinct value
is its own ensemble):

* ``NAME=a:b:n`` — a grid of ``n`` points from ``a`` to ``b`` inclusive (``numpy.linspace``);
* ``NAME=v1,v2,...`` — a list (a single value is a one-point list).

``speed`` is given in km/h (the paper's unit) and converted to m/s here; every other
parameter is in the SI unit of its :class:`InstanceSpec` field.
"""
from __future__ import annotations

import numpy as np

from ..inputs import check_name, parse_number
from ..model import InstanceSpec
from ..params import KMH, Parameters, check_value, field_info, split_name
from ..params.overrides import is_special

# name -> (kind, unit shown to users). Kinds decide how a value is parsed.
SWEEP_PARAMETERS = {
    "speed": ("float", "km/h"), "l0": ("float", "m"), "lk": ("float", "m"),
    "kb": ("float", "N/m"), "cb": ("float", "N s/m"), "F0": ("float", "N"),
    "friction_seed": ("int", "-"), "height_seed": ("int", "-"), "scenario": ("str", "-"),
    "support_factor": ("float", "-"), "static_uplift": ("float", "N"),
}

SHARED_ALIASES = {"start_position_m": "line.start_position"}
"""Sweep names of shared parameters: ``start_position_m`` [m] is the start of the stretch of a
surveyed line (``line.start_position``, docs/surveyed-line.md); each value is its own ensemble
on its own stretch, and the output rows name it in a column of that name."""


MAX_AXIS_POINTS = 10**7
"""Most points of one axis: its values are held in memory (the product of the axes is not)."""


def is_shared(name: str) -> bool:
    """A shared-parameter axis (``group.field`` or a :data:`SHARED_ALIASES` name) rather than a
    per-instance one."""
    return "." in name or name in SHARED_ALIASES


def shared_field(name: str) -> str:
    """The ``group.field`` of a shared axis (an alias resolved)."""
    return SHARED_ALIASES.get(name, name)


def axis_kind(name: str) -> tuple[str, str]:
    """(kind, unit shown) of an axis: "float" | "int" | "str" and the user's unit."""
    if is_shared(name):
        group, fname = split_name(shared_field(name))
        default = getattr(getattr(Parameters(), group), fname)
        if isinstance(default, tuple):
            raise ValueError(f"{name} holds {len(default)} values and cannot be a sweep axis")
        if is_special(group, fname):
            raise ValueError(f"{name} names a file or a choice, not a number: it cannot be a sweep axis")
        return ("int" if isinstance(default, int) else "float"), field_info(group, fname)["unit"]
    check_name(name, {**SWEEP_PARAMETERS, **SHARED_ALIASES}, "sweep parameter")
    return SWEEP_PARAMETERS[name]


def grid(name: str, start, stop, num) -> list:
    """``num`` points from ``start`` to ``stop`` inclusive (linspace), parsed for ``name``."""
    kind = axis_kind(name)[0]
    if kind == "str":
        raise ValueError(f"{name}: a grid a:b:n needs numbers; give a list instead")
    a, b = parse_number(name, start, "float"), parse_number(name, stop, "float")
    n = parse_number(f"{name} (number of points)", num, "int")
    if not 1 <= n <= MAX_AXIS_POINTS:
        raise ValueError(f"{name}: a grid has 1 to {MAX_AXIS_POINTS:.0e} points, got {n}")
    return [parse_number(name, v, kind) for v in np.linspace(a, b, n)]


def parse_axis(name: str, text: str) -> list:
    """Values of one axis from ``a:b:n`` or ``v1,v2,...`` (user units; see module doc)."""
    kind = axis_kind(name)[0]
    text = str(text).strip()
    if not text:
        raise ValueError(f"{name}: no values given")
    if ":" in text:
        parts = text.split(":")
        if len(parts) != 3:
            raise ValueError(f"{name}: a grid is start:stop:num, got {text!r}")
        return grid(name, *parts)
    items = [t for t in (s.strip() for s in text.split(",")) if t]
    if not items:
        raise ValueError(f"{name}: no values given")
    return [parse_number(name, t, kind) for t in items]


def parse_assignment(text: str) -> tuple[str, str]:
    """Split ``NAME=SPEC`` (one ``--set``) into its two parts."""
    name, sep, spec = str(text).partition("=")
    if not sep or not name.strip():
        raise ValueError(f"expected NAME=VALUES, got {text!r}")
    return name.strip(), spec.strip()


def axis_from_toml(name: str, value) -> list:
    """Values of one axis from a TOML entry: array, {start, stop, num}, grammar string or scalar."""
    kind = axis_kind(name)[0]
    if isinstance(value, dict):
        keys = ("start", "stop", "num")
        for k in value:
            check_name(k, keys, what=f"key in the {name} grid")
        missing = [k for k in keys if k not in value]
        if missing:
            raise ValueError(f"{name}: grid table needs {', '.join(keys)}; missing {', '.join(missing)}")
        return grid(name, value["start"], value["stop"], value["num"])
    if isinstance(value, str) and kind != "str":
        return parse_axis(name, value)
    values = value if isinstance(value, list) else [value]
    if not values:
        raise ValueError(f"{name}: empty list")
    return [parse_number(name, v, kind) for v in values]


def spec_kwargs(name: str, value) -> dict:
    """InstanceSpec keyword for one axis value (km/h → m/s for speed)."""
    return {name: value * KMH if name == "speed" else value}


def check_axis(name: str, values: list) -> None:
    """Reject impossible values one by one (InstanceSpec.validate is per field, so checking
    each axis value alone covers the whole cartesian product at the cost of its sum)."""
    if is_shared(name):
        group, fname = split_name(shared_field(name))
        for v in values:
            check_value(group, fname, v, f"--set {name}")
        return
    for v in values:
        try:
            InstanceSpec(**spec_kwargs(name, v)).validate()
        except ValueError as exc:
            raise ValueError(f"{exc} (--set {name})") from None


def parse_param_override(text: str) -> tuple[str, str, object]:
    """``section.field=value`` (e.g. ``line.lead_spans=3``) → (section, field, value)."""
    name, value = parse_assignment(text)
    section, dot, fname = name.partition(".")
    if not dot:
        raise ValueError(f"a parameter override is SECTION.FIELD=VALUE, got {text!r}")
    return section, fname, value
