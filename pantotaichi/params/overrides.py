"""Changing a parameter set: overrides by ``group.field`` name, with names, types and ranges checked.

Every way a user changes a physical parameter — a parameter file, ``--param``, a sweep or
calibration axis over a shared parameter — goes through :func:`apply_overrides`, so all of
them give the same one-line errors (docs/parameters.md "Valid ranges").
"""
from __future__ import annotations

from dataclasses import fields, replace

from ..inputs import check_name, parse_number
from . import linefiles
from .groups import GROUPS, Parameters, field_names
from .linefiles import LineFile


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


def _field(group: str, fname: str):
    return next(f for f in fields(type(getattr(Parameters(), group))) if f.name == fname)


def parse_special(group: str, fname: str, value, where: str = "", base=None):
    """The value of a data-file or choice field (``groups.data_file``, ``groups.choice``):
    a path read and checked (relative to ``base``; "" = none) or a word among the choices."""
    meta = _field(group, fname).metadata
    label = f"{group}.{fname}"
    if "file" in meta:
        if value is None or isinstance(value, LineFile):
            return value
        if not isinstance(value, str):
            raise ValueError(f"{label} needs a file path (a string), got {value!r}")
        return linefiles.load(value, meta["file"], base) if value.strip() else None
    text = str(value).strip().lower()
    if text not in meta["choices"]:
        raise ValueError(f"{label} = {value!r}: choose from {', '.join(meta['choices'])}"
                         f"{f' ({where})' if where else ''}")
    return text


def is_special(group: str, fname: str) -> bool:
    """A field that holds a file or a word, not a number (no valid range)."""
    return _field(group, fname).metadata["range"] is None


def check_value(group: str, fname: str, value, where: str = "") -> None:
    """One-line ``ValueError`` when ``value`` is outside the valid range of ``group.fname``."""
    f = _field(group, fname)
    rng, unit = f.metadata["range"], f.metadata["unit"]
    if rng is None:     # a data file or a word: checked when parsed (parse_special)
        return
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
    if params.line.start_position != 0.0 and params.line.survey is None:
        raise ValueError(f"line.start_position = {params.line.start_position:g} m needs a surveyed line "
                         f"(line.survey){f' ({where})' if where else ''}")


def apply_overrides(params: Parameters, overrides: dict, where: str = "", base=None) -> Parameters:
    """``params`` with ``{group: {field: value}}`` applied; names, types and ranges checked.

    ``where`` names the source in error messages (a file, ``--param``, ``--set``); ``base``:
    the folder relative data-file paths start from (the parameter file's; None: the current one).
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
            if is_special(group, fname):
                kw[fname] = parse_special(group, fname, value, where, base)
                continue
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


def override_tables(mapping: dict, where: str = "") -> dict:
    """``{group: {field: value}}`` from a TOML ``[params]`` table in any of the forms the docs
    show: nested tables (``[params.line] trail_spans = 3``, or ``line.trail_spans = 3``) and
    quoted dotted keys (``"line.trail_spans" = 3``, the form of ``--set`` and sweep axes), mixed
    freely. A bare field name (``trail_spans = 3``) or a field given twice is a one-line error
    that names it (and the group that has such a field)."""
    at = f" ({where})" if where else ""
    out: dict = {}
    for key, value in mapping.items():
        if "." in key:
            group, fname = split_name(key)
            pairs = [(group, fname, value)]
        elif key in GROUPS:
            if not isinstance(value, dict):
                raise ValueError(f"[params.{key}] must be a table of name = value{at}")
            pairs = [(key, fname, v) for fname, v in value.items()]
        else:
            owners = [g for g in GROUPS if key in field_names(type(getattr(Parameters(), g)))]
            hint = (f"; write \"{owners[0]}.{key}\" = ... or put it under [params.{owners[0]}]" if owners
                    else f"; a [params] key is GROUP.FIELD or a table [params.GROUP] (groups: {', '.join(GROUPS)})")
            raise ValueError(f"[params] {key} names no parameter group{hint}{at}")
        for group, fname, v in pairs:
            if fname in out.setdefault(group, {}):
                raise ValueError(f"[params] {group}.{fname} is given twice{at}")
            out[group][fname] = v
    return out
