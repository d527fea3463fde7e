"""Changing a parameter set: overrides by ``group.field`` name, with names, types and ranges checked.

Every way a user changes a physical parameter — a parameter file, ``--param``, a sweep or
calibration axis over a shared parameter — goes through :func:`apply_overrides`, so all of
them give the same one-line errors (docs/parameters.md "Valid ranges").
"""
from __future__ import annotations

from dataclasses import fields, replace

from ..inputs import check_name, parse_number
from .groups import GROUPS, Parameters, field_names


def with_updates(obj, **kw):
    """``dataclasses.replace`` with a one-line error for unknown names."""
    known = set(field_names(type(obj)))
    bad = [k for k in kw if k not in known]
    if bad:
        raise ValueError(f"unknown parameter(s) {bad} for {type(obj).__name__}")
    return replace(obj, **kw)


def split_name(name: str) -> tuple[str, str]:
    """``"line.support_stiffness"`` → ("line", "support_stiffness"), both checked."""
    group, dot, fname = str(name).strip().partition(".")
    if not dot:
        raise ValueError(f"a shared parameter is GROUP.FIELD (e.g. line.support_stiffness), got {name!r}")
    check_name(group, GROUPS, "parameter group")
    check_name(fname, field_names(type(getattr(Parameters(), group))), f"parameter of [{group}]")
    return group, fname


def parse_value(group: str, fname: str, value, default):
    """A value of ``group.fname`` of the default's type (float, int, or a tuple of floats)."""
    label = f"{group}.{fname}"
    if isinstance(default, tuple):
        items = value if isinstance(value, (list, tuple)) else None
        if items is None or len(items) != len(default):
            raise ValueError(f"{label} needs a list of {len(default)} numbers, got {value!r}")
        return tuple(parse_number(label, v, "float") for v in items)
    if isinstance(value, bool):
        raise ValueError(f"{label}: {value!r} is not a number")
    return parse_number(label, value, "int" if isinstance(default, int) else "float")


def check_value(group: str, fname: str, value, where: str = "") -> None:
    """One-line ``ValueError`` when ``value`` is outside the valid range of ``group.fname``."""
    f = next(f for f in fields(type(getattr(Parameters(), group))) if f.name == fname)
    rng, unit = f.metadata["range"], f.metadata["unit"]
    items = value if isinstance(value, tuple) else (value,)
    choices = f.metadata.get("choices")
    for v in items:
        if choices is not None and float(v) not in choices:
            raise ValueError(f"{group}.{fname} = {v:g} must be one of {', '.join(f'{c:g}' for c in choices)}"
                             f"{f' ({where})' if where else ''}")
        if not rng.contains(float(v)):
            shown = f"{value!r}" if isinstance(value, tuple) else f"{v:g}"
            unit_s = "" if unit == "-" else f" {unit}"
            raise ValueError(f"{group}.{fname} = {shown}{unit_s} is outside the valid range "
                             f"{rng.describe()}{unit_s}{f' ({where})' if where else ''}")


def check_params(params: Parameters, where: str = "") -> None:
    """Every field of ``params`` within its valid range, and the few relations between
    fields (μmin ≤ μmax); one-line ``ValueError`` naming the first that is not."""
    for group in GROUPS:
        obj = getattr(params, group)
        for f in fields(obj):
            check_value(group, f.name, getattr(obj, f.name), where)
    fr = params.friction
    if fr.mu_min > fr.mu_max:
        raise ValueError(f"friction.mu_min = {fr.mu_min:g} is above friction.mu_max = {fr.mu_max:g}"
                         f"{f' ({where})' if where else ''}")


def apply_overrides(params: Parameters, overrides: dict, where: str = "") -> Parameters:
    """``params`` with ``{group: {field: value}}`` applied; names, types and ranges checked.

    ``where`` names the source in error messages (a file, ``--param``, ``--set``).
    """
    for group, values in overrides.items():
        check_name(group, GROUPS, "parameter group")
        if not isinstance(values, dict):
            raise ValueError(f"[{group}] must be a table of name = value{f' ({where})' if where else ''}")
        obj = getattr(params, group)
        names = field_names(type(obj))
        kw = {}
        for fname, value in values.items():
            check_name(fname, names, f"parameter of [{group}]")
            kw[fname] = parse_value(group, fname, value, getattr(obj, fname))
            check_value(group, fname, kw[fname], where)
        params = replace(params, **{group: with_updates(obj, **kw)})
    return params


def flat_overrides(assignments: dict) -> dict:
    """``{"line.span": 8.5, ...}`` → ``{"line": {"span": 8.5}, ...}`` (names checked)."""
    out: dict = {}
    for name, value in assignments.items():
        group, fname = split_name(name)
        out.setdefault(group, {})[fname] = value
    return out
