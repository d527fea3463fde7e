"""Parameter files and presets (docs/parameters.md "Parameter files").

A parameter file is TOML with one table per group (``[line]``, ``[contact]``,
``[pantograph]``, ``[lumped]``, ``[friction]``, ``[support]``), SI units, and optionally
``preset = "NAME"`` on its first line: it starts from that preset (default ``line-test``)
and overrides the keys it names; missing keys keep their values. Presets are such files
shipped in ``pantotaichi/params/presets/`` and selected by name (``--params line-test``).

:func:`load` returns an :class:`EffectiveParams`: the parameter set, where each value that
differs from the built-in defaults came from, and a short hash that any output records
(:func:`record`) so a result can be re-run from its file.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass, field, fields
from pathlib import Path

from ..inputs import check_name, read_toml
from .groups import GROUPS, Parameters
from .linefiles import LineFile
from .overrides import apply_overrides, check_params

PRESET_DIR = Path(__file__).with_name("presets")
DEFAULT_PRESET = "line-test"


def preset_names() -> list[str]:
    """Names of the presets shipped with the package."""
    return sorted(p.stem for p in PRESET_DIR.glob("*.toml"))


def preset_path(name: str) -> Path:
    check_name(name, preset_names(), "parameter preset")
    return PRESET_DIR / f"{name}.toml"


@dataclass(frozen=True)
class EffectiveParams:
    """A parameter set, its label (preset or file) and the origin of every changed value."""

    params: Parameters = field(default_factory=Parameters)
    label: str = DEFAULT_PRESET
    origins: dict = field(default_factory=dict)   # "group.field" → where the value was set

    @property
    def hash(self) -> str:
        return params_hash(self.params)

    def origin(self, group: str, name: str) -> str:
        """Where ``group.name`` was set (a file or preset), or "default"."""
        return self.origins.get(f"{group}.{name}", "default")

    def with_overrides(self, overrides: dict, where: str, label: str | None = None,
                       base: Path | None = None) -> "EffectiveParams":
        """This set with ``{group: {field: value}}`` applied (checked), origins updated; data-file
        paths relative to ``base`` (the parameter file's folder; None: the current folder)."""
        params = apply_overrides(self.params, overrides, where, base)
        origins = dict(self.origins)
        for group, values in overrides.items():
            for name in values:
                origins[f"{group}.{name}"] = where
        return EffectiveParams(params, label or self.label, origins)


def load(spec=None) -> EffectiveParams:
    """The parameter set of ``spec``: None (the default preset), a preset name, or a TOML path."""
    if spec is None:
        return _load_file(preset_path(DEFAULT_PRESET), f"preset {DEFAULT_PRESET}", DEFAULT_PRESET, ())
    text = str(spec)
    path = Path(text)
    if text in preset_names() and not path.is_file():
        return _load_file(preset_path(text), f"preset {text}", text, ())
    if not path.exists() and path.suffix != ".toml" and "/" not in text:
        check_name(text, preset_names(), "parameter preset (or a .toml file)")   # a bare name
    return _load_file(path, str(path), str(path), ())


def _load_file(path: Path, where: str, label: str, chain: tuple) -> EffectiveParams:
    data = read_toml(path, "parameter file")
    for key in data:
        check_name(key, ("preset",) + GROUPS, f"table in {path.name}")
    base_name = data.get("preset", DEFAULT_PRESET if path != preset_path(DEFAULT_PRESET) else None)
    if base_name is None:
        base = EffectiveParams(Parameters(), label, {})
    else:
        if not isinstance(base_name, str):
            raise ValueError(f"{path.name}: preset must be a name, got {base_name!r}")
        if base_name in chain + (label,):
            raise ValueError(f"{path.name}: preset {base_name!r} refers to itself")
        base = _load_file(preset_path(base_name), f"preset {base_name}", base_name, chain + (label,))
    tables = {k: v for k, v in data.items() if k != "preset"}
    out = base.with_overrides(tables, where, label, path.parent)
    check_params(out.params, where)
    return out


def recorded_values(params: Parameters) -> dict:
    """Every value as plain data (a data file as its path and content hash); the fields marked
    ``recorded_when_set`` (the surveyed line's) only when they differ from their default, so a
    set that does not use them keeps the record and hash it had before they existed."""
    out = {}
    for group in GROUPS:
        obj = getattr(params, group)
        values = dataclasses.asdict(obj)
        for f in fields(obj):
            if f.metadata.get("recorded_when_set") and getattr(obj, f.name) == f.default:
                del values[f.name]
        out[group] = values
    return out


def params_hash(params: Parameters) -> str:
    """12 hex digits of the SHA-256 of the canonical JSON of every value (repr precision;
    :func:`recorded_values`: a data file enters by its content hash)."""
    blob = json.dumps(recorded_values(params), sort_keys=True, default=repr)
    return hashlib.sha256(blob.encode()).hexdigest()[:12]


def record(eff: EffectiveParams) -> dict:
    """What an output records: label, hash and every value (re-run with ``--params``); a data
    file as ``{kind, path, sha256}``."""
    return {"label": eff.label, "hash": eff.hash, "values": recorded_values(eff.params)}


def _fmt(value) -> str:
    if value is None:
        return '""'
    if isinstance(value, LineFile):
        return json.dumps(value.path)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, tuple):
        return "[" + ", ".join(_fmt(v) for v in value) + "]"
    if isinstance(value, int):
        return str(value)
    return repr(float(value))


def to_toml(eff: EffectiveParams) -> str:
    """A complete, ready-to-edit parameter file of ``eff`` (every value, unit and source as a
    comment); loading it gives the same parameter set (same hash)."""
    lines = [f"# pantotaichi parameters: {eff.label} (hash {eff.hash})",
             "# SI units; delete what you do not change: missing keys keep the preset's values.",
             f'preset = "{DEFAULT_PRESET}"', ""]
    for group in GROUPS:
        obj = getattr(eff.params, group)
        lines.append(f"[{group}]")
        for f in fields(obj):
            origin = eff.origin(group, f.name)
            note = f.metadata["source"] if origin == "default" else f"set in {origin}"
            lines.append(f"{f.name} = {_fmt(getattr(obj, f.name))}  # [{f.metadata['unit']}] "
                         f"{_valid(f, getattr(obj, f.name))}; {note}")
        lines.append("")
    return "\n".join(lines)


def _valid(f, value) -> str:
    """The valid-values text of a field: a data file its hash, a word its choices (``one of a |
    b``), a discrete number its choices (``valid {1, -1}``), else its range (``valid [0, 2]``)."""
    meta = f.metadata
    if "file" in meta:
        return f"{meta['file']} file" + (f", sha256 {value.sha256}" if value is not None else "")
    if "choices" in meta:
        if all(isinstance(c, str) for c in meta["choices"]):
            return "one of " + " | ".join(meta["choices"])
        return "valid {" + ", ".join(f"{c:g}" for c in meta["choices"]) + "}"
    return "valid " + meta["range"].describe()


def describe(eff: EffectiveParams) -> list[dict]:
    """One row per parameter: group, name, value, unit, valid range, source, origin."""
    rows = []
    for group in GROUPS:
        obj = getattr(eff.params, group)
        for f in fields(obj):
            rows.append({"group": group, "name": f.name, "value": getattr(obj, f.name),
                         "unit": f.metadata["unit"], "range": _valid(f, getattr(obj, f.name)).removeprefix("valid "),
                         "source": f.metadata["source"], "origin": eff.origin(group, f.name)})
    return rows
