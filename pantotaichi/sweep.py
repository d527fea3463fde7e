"""Ensemble sweeps: grammar, TOML sweep files, settings and checks before a run (docs/cli.md).

A sweep is the cartesian product of one or more *axes*, each a list of values of one
per-instance parameter of :class:`~pantotaichi.model.InstanceSpec`:

* ``NAME=a:b:n`` — a grid of ``n`` points from ``a`` to ``b`` inclusive (``numpy.linspace``);
* ``NAME=v1,v2,...`` — a list (a single value is a one-point list).

``speed`` is given in km/h (the paper's unit) and converted to m/s here; every other
parameter is in the SI unit of its :class:`InstanceSpec` field. The first axis varies
slowest, the last fastest (``itertools.product``), so instance ``i`` of a sweep is fixed
by the axes alone and a chunked or sharded run numbers instances identically.

Everything here runs *before* any simulation, so that a bad input fails with one line
and nothing is written (issue 6, item 3); the checks that need a model (line coverage,
stability) are in :mod:`pantotaichi.sweep_checks`, execution in :mod:`pantotaichi.sweep_run`.
"""
from __future__ import annotations

import difflib
import itertools
import math
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Iterator

import numpy as np

from . import params as params_mod
from .config import EngineConfig
from .engines import ENGINES
from .model import VARIANTS, InstanceSpec, Timeline
from .params import Parameters
from .scenario import SCENARIOS

KMH = 1.0 / 3.6  # [m/s] per [km/h]

# name -> (kind, unit shown to users). Kinds decide how a value is parsed.
SWEEP_PARAMETERS = {
    "speed": ("float", "km/h"), "l0": ("float", "m"), "lk": ("float", "m"),
    "kb": ("float", "N/m"), "cb": ("float", "N s/m"), "F0": ("float", "N"),
    "friction_seed": ("int", "-"), "height_seed": ("int", "-"), "scenario": ("str", "-"),
    "support_factor": ("float", "-"), "static_uplift": ("float", "N"),
}
PRECISIONS = ("f64", "f32")
BACKENDS = ("cpu", "gpu", "cuda", "vulkan", "auto")   # as engines.taichi_engine.init_backend
PARAM_SECTIONS = {f.name: f for f in fields(Parameters)}
MAX_CHANGE_RATIO = 0.30  # optimiser bound on a design change ratio r (paper: ±30 %)
DEFAULT_WINDOW_START = 3.2  # [s], Timeline default (SPEC §2.4)


def did_you_mean(name: str, choices) -> str:
    """`` (did you mean 'x'?)`` for the closest of ``choices``, or the list of choices."""
    close = difflib.get_close_matches(name, list(choices), n=1, cutoff=0.6)
    if close:
        return f" (did you mean {close[0]!r}?)"
    return f"; known: {', '.join(choices)}"


def check_name(name: str, choices, what: str = "sweep parameter") -> str:
    """Return ``name`` if known, else raise a one-line ``ValueError`` with a suggestion."""
    if name not in choices:
        raise ValueError(f"unknown {what} {name!r}{did_you_mean(name, choices)}")
    return name


def validate_change_ratio(r: float, limit: float = MAX_CHANGE_RATIO) -> float:
    """Check a design change ratio r (a fraction: 0.1 = +10 %) lies within ±``limit``.

    Shared by the optimiser commands: the paper bounds every design variable to ±30 % of
    its baseline value, beyond which the spring-box model is outside its validated range.
    """
    try:
        r = float(r)
    except (TypeError, ValueError):
        raise ValueError(f"change ratio r must be a number, got {r!r}") from None
    if not math.isfinite(r) or abs(r) > limit + 1e-12:
        raise ValueError(f"change ratio r = {r:g} is outside ±{limit * 100:g} % (±{limit:g})")
    return r


# ---------------------------------------------------------------- axis grammar
def _number(name: str, text, kind: str):
    """Parse one value of an axis (``kind`` from :data:`SWEEP_PARAMETERS`)."""
    if kind == "str":
        return str(text).strip()
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: {text!r} is not a number") from None
    if kind == "int":
        if not value.is_integer():
            raise ValueError(f"{name}: {text!r} is not an integer")
        return int(value)
    return value


def grid(name: str, start, stop, num) -> list:
    """``num`` points from ``start`` to ``stop`` inclusive (linspace), parsed for ``name``."""
    kind = SWEEP_PARAMETERS[name][0]
    if kind == "str":
        raise ValueError(f"{name}: a grid a:b:n needs numbers; give a list instead")
    a, b = _number(name, start, "float"), _number(name, stop, "float")
    n = _number(f"{name} (number of points)", num, "int")
    if n < 1:
        raise ValueError(f"{name}: a grid needs at least 1 point, got {n}")
    return [_number(name, v, kind) for v in np.linspace(a, b, n)]


def parse_axis(name: str, text: str) -> list:
    """Values of one axis from ``a:b:n`` or ``v1,v2,...`` (user units; see module doc)."""
    check_name(name, SWEEP_PARAMETERS)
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
    return [_number(name, t, SWEEP_PARAMETERS[name][0]) for t in items]


def parse_assignment(text: str) -> tuple[str, str]:
    """Split ``NAME=SPEC`` (one ``--set``) into its two parts."""
    name, sep, spec = str(text).partition("=")
    if not sep or not name.strip():
        raise ValueError(f"expected NAME=VALUES, got {text!r}")
    return name.strip(), spec.strip()


def axis_from_toml(name: str, value) -> list:
    """Values of one axis from a TOML entry: array, {start, stop, num}, grammar string or scalar."""
    check_name(name, SWEEP_PARAMETERS)
    if isinstance(value, dict):
        keys = ("start", "stop", "num")
        for k in value:
            check_name(k, keys, what=f"key in the {name} grid")
        missing = [k for k in keys if k not in value]
        if missing:
            raise ValueError(f"{name}: grid table needs {', '.join(keys)}; missing {', '.join(missing)}")
        return grid(name, value["start"], value["stop"], value["num"])
    if isinstance(value, str) and SWEEP_PARAMETERS[name][0] != "str":
        return parse_axis(name, value)
    values = value if isinstance(value, list) else [value]
    if not values:
        raise ValueError(f"{name}: empty list")
    return [_number(name, v, SWEEP_PARAMETERS[name][0]) for v in values]


def spec_kwargs(name: str, value) -> dict:
    """InstanceSpec keyword for one axis value (km/h → m/s for speed)."""
    return {name: value * KMH if name == "speed" else value}


def check_axis(name: str, values: list) -> None:
    """Reject impossible values one by one (InstanceSpec.validate is per field, so checking
    each axis value alone covers the whole cartesian product at the cost of its sum)."""
    for v in values:
        if name == "scenario":
            check_name(v, SCENARIOS, "scenario")
        if name in ("friction_seed", "height_seed") and v < 0:
            raise ValueError(f"{name} must be ≥ 0, got {v}")
        try:
            InstanceSpec(**spec_kwargs(name, v)).validate()
        except ValueError as exc:
            if name == "speed":
                raise ValueError(f"speed must be > 0 km/h, got {v:g}") from None
            raise ValueError(str(exc)) from None


# ---------------------------------------------------------------- run settings
@dataclass(frozen=True)
class RunSettings:
    """Solver and protocol settings of a sweep (CLI options or the TOML ``[run]`` table)."""

    engine: str = "taichi"
    backend: str = "cpu"
    precision: str = "f64"
    dt: float = 1e-4                 # time step [s]
    t_end: float = 5.0               # end of the run [s]
    window_start: float | None = None  # statistics window start [s]; None: min(3.2, mid-run)
    start: str = "static"            # "static" | "raise" (Timeline.start)
    elements_per_span: int = 4
    variant: str = "multibody"
    chunk_size: int = 256            # instances per build_model + simulate call

    def timeline(self) -> Timeline:
        """The run protocol; a default window start that fits short runs (docs/cli.md)."""
        base = Timeline()
        ws = self.window_start
        if ws is None:
            ws = min(DEFAULT_WINDOW_START, 0.5 * (base.t_run + self.t_end))
        return Timeline(t_end=self.t_end, window_start=ws, start=self.start)

    def engine_config(self, archived: bool = False) -> EngineConfig:
        """Engine settings of a sweep: indices only, no beam snapshots (memory per chunk).

        ``archived``: histories and snapshots (every 10 output samples, the engine
        default) are streamed to an MCAP archive, whose done mark checks the sample count
        against the result's histories, so the chunk keeps them until it is marked done.
        """
        return EngineConfig(dt=self.dt, precision=self.precision, backend=self.backend,
                            snapshot_every=EngineConfig.snapshot_every if archived else 0,
                            keep_histories=archived)

    def validate(self) -> None:
        """One-line ``ValueError`` for a bad setting."""
        check_name(self.engine, ENGINES, "engine")
        check_name(self.backend, BACKENDS, "backend")
        check_name(self.precision, PRECISIONS, "precision")
        check_name(self.variant, VARIANTS, "variant")
        if self.precision == "f32" and self.engine != "taichi":
            raise ValueError(f"precision f32 needs the taichi engine; {self.engine} runs in f64")
        if not (self.dt > 0 and math.isfinite(self.dt)):
            raise ValueError(f"dt must be > 0 s, got {self.dt:g}")
        if self.elements_per_span < 1:
            raise ValueError(f"elements_per_span must be ≥ 1, got {self.elements_per_span}")
        if self.chunk_size < 1:
            raise ValueError(f"chunk_size must be ≥ 1, got {self.chunk_size}")
        tl = self.timeline()
        try:
            tl.validate()
        except ValueError as exc:
            raise ValueError(f"{exc} (t_run = {tl.t_run:g} s, window_start = {tl.window_start:g} s, "
                             f"t_end = {tl.t_end:g} s)") from None


_SETTING_TYPES = {f.name: f.type for f in fields(RunSettings)}


def settings_from(mapping: dict, base: RunSettings | None = None) -> RunSettings:
    """``base`` updated by ``mapping`` (``None`` values are ignored; names checked)."""
    base = base or RunSettings()
    kw = {}
    for key, value in mapping.items():
        check_name(key, _SETTING_TYPES, "run setting")
        if value is None:
            continue
        kind = _SETTING_TYPES[key]
        try:
            if "int" in kind:
                kw[key] = _number(key, value, "int")
            elif "float" in kind:
                kw[key] = _number(key, value, "float")
            else:
                kw[key] = str(value).strip().lower() if key != "variant" else str(value).strip()
        except ValueError as exc:
            raise ValueError(f"run setting {exc}") from None
    return replace(base, **kw)


# ---------------------------------------------------------------- physical parameter overrides
def parse_param_override(text: str) -> tuple[str, str, object]:
    """``section.field=value`` (e.g. ``line.lead_spans=3``) → (section, field, value)."""
    name, value = parse_assignment(text)
    section, dot, fname = name.partition(".")
    if not dot:
        raise ValueError(f"a parameter override is SECTION.FIELD=VALUE, got {text!r}")
    return section, fname, value


def apply_param_overrides(params: Parameters, overrides: dict) -> Parameters:
    """``params`` with ``{section: {field: value}}`` applied; names checked, types kept."""
    for section, values in overrides.items():
        check_name(section, PARAM_SECTIONS, "parameter section")
        if not isinstance(values, dict):
            raise ValueError(f"params.{section} must be a table of field = value")
        obj = getattr(params, section)
        names = params_mod.field_names(type(obj))
        kw = {}
        for fname, value in values.items():
            check_name(fname, names, f"field of params.{section}")
            default = getattr(obj, fname)
            if isinstance(default, tuple):
                raise ValueError(f"params.{section}.{fname} is a tuple; it cannot be overridden here")
            kind = "int" if isinstance(default, int) else "float"
            kw[fname] = _number(f"params.{section}.{fname}", value, kind)
        params = replace(params, **{section: params_mod.with_updates(obj, **kw)})
    return params


# ---------------------------------------------------------------- TOML sweep files
def _read_toml(path: Path) -> dict:
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"malformed TOML in {path}: {exc}") from None
    except FileNotFoundError:
        raise OSError(f"sweep file not found: {path}") from None
    except IsADirectoryError:
        raise OSError(f"sweep file is a directory: {path}") from None
    except PermissionError:
        raise OSError(f"cannot read sweep file {path}: permission denied") from None
    except UnicodeDecodeError:
        raise ValueError(f"malformed TOML in {path}: not UTF-8 text") from None


@dataclass(frozen=True)
class SweepFile:
    """Contents of a TOML sweep file: axes, ``[run]`` settings, ``[params.*]`` overrides."""

    axes: dict
    run: dict
    params: dict


def load_sweep_file(path) -> SweepFile:
    """Read and check a TOML sweep file (format: docs/cli.md, examples/sweeps/)."""
    path = Path(path)
    data = _read_toml(path)
    for key in data:
        check_name(key, ("sweep", "run", "params"), f"table in {path.name}")
    sweep = data.get("sweep", {})
    run = data.get("run", {})
    overrides = data.get("params", {})
    for label, table in (("sweep", sweep), ("run", run), ("params", overrides)):
        if not isinstance(table, dict):
            raise ValueError(f"{path.name}: [{label}] must be a table")
    axes = {name: axis_from_toml(name, value) for name, value in sweep.items()}
    settings_from(run)  # names and types checked now, values when merged with the CLI
    return SweepFile(axes, dict(run), overrides)


# ---------------------------------------------------------------- the plan
@dataclass(frozen=True)
class SweepPlan:
    """Everything a sweep needs: axes (name → values, user units), settings, parameters."""

    axes: dict
    settings: RunSettings = field(default_factory=RunSettings)
    params: Parameters = field(default_factory=Parameters)

    @property
    def n_instances(self) -> int:
        return math.prod(len(v) for v in self.axes.values())

    def iter_specs(self, start: int = 0) -> Iterator[InstanceSpec]:
        """Instance specs in sweep order, lazily (a 10⁵-point sweep is never materialised)."""
        names = list(self.axes)
        combos = itertools.product(*(self.axes[n] for n in names))
        for combo in itertools.islice(combos, start, None):
            kw = {}
            for n, v in zip(names, combo):
                kw.update(spec_kwargs(n, v))
            yield InstanceSpec(**kw)

    def describe(self) -> dict:
        """JSON-ready description of the sweep (axes in user units, settings)."""
        units = {n: SWEEP_PARAMETERS[n][1] for n in self.axes}
        return {"axes": {n: list(v) for n, v in self.axes.items()}, "units": units,
                "n_instances": self.n_instances, "settings": _settings_dict(self.settings)}


def _settings_dict(s: RunSettings) -> dict:
    return {f.name: getattr(s, f.name) for f in fields(s)} | {"window_start": s.timeline().window_start}


def make_plan(set_args=(), sweep_file=None, settings: dict | None = None,
              param_args=()) -> SweepPlan:
    """Merge a TOML file, ``--set`` axes, CLI settings and ``--param`` overrides; check all.

    Precedence: defaults < file < command line (a ``--set`` axis replaces the file's axis
    of the same name; a setting given on the command line replaces the file's).
    """
    loaded = load_sweep_file(sweep_file) if sweep_file is not None else SweepFile({}, {}, {})
    axes = dict(loaded.axes)
    seen = set()
    for text in set_args:
        name, spec = parse_assignment(text)
        if name in seen:
            raise ValueError(f"--set {name} given twice; put all values in one list")
        seen.add(name)
        axes[name] = parse_axis(name, spec)
    if not axes:
        axes = {"speed": [InstanceSpec().speed / KMH]}
    for name, values in axes.items():
        check_axis(name, values)
    run = settings_from(settings or {}, settings_from(loaded.run))
    run.validate()
    overrides = {k: dict(v) for k, v in loaded.params.items()} if loaded.params else {}
    for text in param_args:
        section, fname, value = parse_param_override(text)
        overrides.setdefault(section, {})[fname] = value
    params = apply_param_overrides(Parameters(), overrides)
    plan = SweepPlan(axes, run, params)
    from .sweep_checks import check_plan   # imports this module: after the plan is built
    check_plan(plan)
    return plan
