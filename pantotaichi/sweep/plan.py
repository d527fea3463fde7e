"""The plan of a sweep: its axes, run settings and parameters, from ``--set`` and TOML files.

The first axis varies slowest, the last fastest (``itertools.product``), so instance ``i``
of a sweep is fixed by the axes alone and a chunked or sharded run numbers instances
identically. :func:`make_plan` merges the sources and runs every check of
:mod:`.checks` *before* any simulation, so that a bad input fails with one line and
nothing is written (docs/cli.md).
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Iterator

from ..config import AUTO_DT, SWEEP_CHUNK_SIZE, EngineConfig, parse_dt
from ..inputs import check_field, check_fields, check_name, parse_number, read_toml, setting
from ..model import VARIANTS, InstanceSpec, Timeline
from ..needs import check_needs, option_label
from ..params import KMH, EffectiveParams, Parameters, Range, apply_overrides, flat_overrides, override_tables, record
from ..params import load as load_params
from .checks import check_engine_available, check_plan
from .grammar import (axis_from_toml, axis_kind, check_axis, is_shared, parse_assignment, parse_axis,
                      parse_param_override, shared_field, spec_kwargs)


EXECUTORS = ("local", "dask")
MAX_WORKERS = 256
"""Most worker processes of a LocalCluster (a typo of 10⁶ would fork that many)."""
SWEEP_ENGINE = EngineConfig(chunk_size=SWEEP_CHUNK_SIZE, snapshot_every=0, keep_histories=False)
"""A sweep's engine settings: indices only, no beam snapshots (memory per chunk)."""
ENGINE_SETTINGS = ("dt", "tolerance", "precision", "backend", "chunk_size", "window", "window_behind", "window_ahead")
"""The :class:`~pantotaichi.config.EngineConfig` fields a sweep's options and ``[run]`` table set."""


@dataclass(frozen=True)
class RunSettings:
    """Solver and protocol settings of a sweep (CLI options or the TOML ``[run]`` table).

    The engine's settings are one :class:`~pantotaichi.config.EngineConfig` (``config``: dt or
    ``"auto"``, its tolerance, precision, backend, chunk size, the sliding window and its
    size), checked when it is made; the
    rest is the sweep's protocol, mesh and executor.
    """

    engine: str = "taichi"
    config: EngineConfig = SWEEP_ENGINE
    t_end: float = 5.0               # end of the run [s]
    window_start: float | None = None  # statistics window start [s]; None: min(3.2, mid-run)
    start: str = "static"            # "static" | "raise" (Timeline.start)
    elements_per_span: int = 4
    variant: str = "multibody"
    executor: str = setting("local", "", "run the chunks here or on a Dask cluster (docs/distributed.md)",
                            choices=EXECUTORS)
    scheduler: str | None = None     # Dask scheduler address; None: a LocalCluster here
    workers: int = setting(2, "", "worker processes of a LocalCluster on this machine", Range(1, MAX_WORKERS),
                           integer=True)

    # the engine settings, read through (they live in ``config``)
    dt = property(lambda self: self.config.dt, doc="time step [s] (or 'auto' before the plan chose it)")
    tolerance = property(lambda self: self.config.tolerance, doc="relative index error allowed by dt auto")
    precision = property(lambda self: self.config.precision)
    backend = property(lambda self: self.config.backend)
    chunk_size = property(lambda self: self.config.chunk_size, doc="instances per build_model + simulate call")

    def timeline(self) -> Timeline:
        """The run protocol; a default window start that fits short runs (docs/cli.md)."""
        base = Timeline()
        ws = self.window_start
        if ws is None:
            ws = min(base.window_start, 0.5 * (base.t_run + self.t_end))
        return Timeline(t_end=self.t_end, window_start=ws, start=self.start)

    def engine_config(self, archived: bool = False) -> EngineConfig:
        """Engine settings of a sweep: indices only, no beam snapshots (memory per chunk).

        ``archived``: histories and snapshots (every 10 output samples, the engine
        default) are streamed to an MCAP archive, whose done mark checks the sample count
        against the result's histories, so the chunk keeps them until it is marked done.
        """
        if not archived:
            return self.config
        return replace(self.config, snapshot_every=EngineConfig().snapshot_every, keep_histories=True)

    def validate(self) -> None:
        """One-line ``ValueError`` for a bad setting (the engine settings were checked when made;
        the mesh against its home, :class:`~pantotaichi.ensemble.EnsembleSetup`)."""
        from ..ensemble import EnsembleSetup
        self.config.check_engine(self.engine)
        check_name(self.variant, VARIANTS, "variant")
        check_fields(self)
        check_setup_field(EnsembleSetup, "elements_per_span", self.elements_per_span)
        tl = self.timeline()
        try:
            tl.validate()
        except ValueError as exc:
            raise ValueError(f"{exc} (t_run = {tl.t_run:g} s, window_start = {tl.window_start:g} s, "
                             f"t_end = {tl.t_end:g} s)") from None


def check_setup_field(cls, name: str, value) -> None:
    """``value`` against the range of field ``name`` of dataclass ``cls`` (its one home)."""
    check_field(name, value, next(f for f in fields(cls) if f.name == name).metadata)


_SETTING_TYPES = {"engine": "str", "backend": "str", "precision": "str", "dt": "float", "dt_auto": "bool",
                  "tolerance": "float", "t_end": "float", "window_start": "float | None", "start": "str",
                  "elements_per_span": "int", "variant": "str", "chunk_size": "int", "executor": "str",
                  "scheduler": "str | None", "workers": "int", "window": "bool", "window_behind": "int",
                  "window_ahead": "int"}
"""Every run setting's name and type: :class:`RunSettings`' own fields and :data:`ENGINE_SETTINGS`
(``dt_auto = true`` is the same as ``dt = "auto"``)."""


def _parse_setting(key: str, value):
    """One ``[run]`` / option value, typed by its setting (``dt`` also takes ``"auto"``)."""
    kind = _SETTING_TYPES[key]
    try:
        if key == "dt":
            return parse_dt(value, key)
        if "bool" in kind:
            return str(value).strip().lower() in ("1", "true", "yes")
        if "int" in kind:
            return parse_number(key, value, "int")
        if "float" in kind:
            return parse_number(key, value, "float")
        return str(value).strip() if key in ("variant", "scheduler") else str(value).strip().lower()
    except ValueError as exc:
        raise ValueError(f"run setting {exc}") from None


def parse_settings(mapping: dict) -> dict:
    """Names checked and values typed; ``None`` values dropped (values are checked when merged)."""
    out = {}
    for key, value in mapping.items():
        check_name(key, _SETTING_TYPES, "run setting")
        if value is not None:
            out[key] = _parse_setting(key, value)
    if out.pop("dt_auto", False):
        out["dt"] = AUTO_DT
    return out


def settings_from(mapping: dict, base: RunSettings | None = None) -> RunSettings:
    """``base`` updated by ``mapping`` (``None`` values are ignored; names checked)."""
    base = base or RunSettings()
    kw = parse_settings(mapping)
    engine_kw = {k: kw.pop(k) for k in ENGINE_SETTINGS if k in kw}
    config = replace(base.config, **engine_kw) if engine_kw else base.config
    return replace(base, config=config, **kw)


@dataclass(frozen=True)
class SweepFile:
    """Contents of a TOML sweep file: axes, ``[run]`` settings, ``[params.*]`` overrides."""

    axes: dict
    run: dict
    params: dict


def load_sweep_file(path) -> SweepFile:
    """Read and check a TOML sweep file (format: docs/cli.md, examples/sweeps/)."""
    path = Path(path)
    data = read_toml(path, "sweep file")
    for key in data:
        check_name(key, ("sweep", "run", "params"), f"table in {path.name}")
    sweep = data.get("sweep", {})
    run = data.get("run", {})
    overrides = data.get("params", {})
    for label, table in (("sweep", sweep), ("run", run), ("params", overrides)):
        if not isinstance(table, dict):
            raise ValueError(f"{path.name}: [{label}] must be a table")
    axes = {name: axis_from_toml(name, value) for name, value in sweep.items()}
    parse_settings(run)  # names and types checked now, values when merged with the CLI
    return SweepFile(axes, dict(run), override_tables(overrides, path.name))


# ---------------------------------------------------------------- the plan
@dataclass(frozen=True)
class SweepBlock:
    """The instances of a sweep that share one parameter set: one ensemble."""

    index: int                 # block number (product order of the shared axes)
    first: int                 # sweep index of its first instance
    n_instances: int
    shared: dict               # shared axis name → value
    params: Parameters


@dataclass(frozen=True)
class SweepPlan:
    """Everything a sweep needs: axes (name → values, user units; shared-parameter axes first),
    settings, and the effective parameter set the shared axes start from."""

    axes: dict
    settings: RunSettings = field(default_factory=RunSettings)
    effective: EffectiveParams = field(default_factory=EffectiveParams)
    dt_choice: dict | None = None    # what --dt auto chose and why (engines.autodt.StepChoice)
    steps: object = None             # the step plan every chunk runs (engines.common.StepPlan; None: reference)

    @property
    def params(self) -> Parameters:
        """The base parameter set (before the shared axes)."""
        return self.effective.params

    @property
    def shared_axes(self) -> list:
        return [n for n in self.axes if is_shared(n)]

    @property
    def instance_axes(self) -> list:
        return [n for n in self.axes if not is_shared(n)]

    @property
    def n_instances(self) -> int:
        return math.prod(len(v) for v in self.axes.values())

    @property
    def n_per_block(self) -> int:
        return math.prod(len(self.axes[n]) for n in self.instance_axes)

    def blocks(self) -> Iterator[SweepBlock]:
        """One block per distinct combination of the shared axes, in sweep order."""
        names = self.shared_axes
        for i, combo in enumerate(itertools.product(*(self.axes[n] for n in names))):
            shared = dict(zip(names, combo))
            named = {shared_field(n): v for n, v in shared.items()}
            params = apply_overrides(self.params, flat_overrides(named), "--set") if shared else self.params
            yield SweepBlock(i, i * self.n_per_block, self.n_per_block, shared, params)

    def iter_specs(self, start: int = 0) -> Iterator[InstanceSpec]:
        """Instance specs of one block in sweep order, lazily (a 10⁵-point sweep is never
        materialised); every block has the same specs."""
        names = self.instance_axes
        combos = itertools.product(*(self.axes[n] for n in names))
        for combo in itertools.islice(combos, start, None):
            kw = {}
            for n, v in zip(names, combo):
                kw.update(spec_kwargs(n, v))
            yield InstanceSpec(**kw)

    def describe(self) -> dict:
        """JSON-ready description of the sweep (axes in user units, settings, parameters)."""
        units = {n: axis_kind(n)[1] for n in self.axes}
        return {"axes": {n: list(v) for n, v in self.axes.items()}, "units": units,
                "n_instances": self.n_instances, "settings": self.settings_dict(),
                "params": record(self.effective), "dt_choice": self.dt_choice}

    def settings_dict(self) -> dict:
        """The run settings as the sweep's outputs record them (flat, ``dt`` the step in use)."""
        s = self.settings
        values = {"dt_auto": self.dt_choice is not None or s.config.auto_dt}
        values.update({k: getattr(s.config, k) for k in ENGINE_SETTINGS})
        values.update({f.name: getattr(s, f.name) for f in fields(s) if f.name != "config"})
        values["window_start"] = s.timeline().window_start
        return {k: values[k] for k in _SETTING_TYPES}


def make_plan(set_args=(), sweep_file=None, settings: dict | None = None,
              param_args=(), params=None, *, max_cpu_s: float | None = None) -> SweepPlan:
    """Merge a TOML file, ``--set`` axes, CLI settings, ``--params`` and ``--param``; check all.

    Precedence: defaults < file < command line (a ``--set`` axis replaces the file's axis
    of the same name; a setting given on the command line replaces the file's). ``params``:
    a preset name, a parameter file, or an :class:`EffectiveParams` (default ``line-test``).
    Shared-parameter axes are moved before the per-instance axes: they vary slowest, so each
    distinct parameter set is one contiguous block of instances (one ensemble). A setting given
    that the sweep would not use is refused (:mod:`pantotaichi.needs`); ``max_cpu_s``: refuse a
    sweep whose estimated cost is above it (:mod:`pantotaichi.cost`; None: no guard), before the
    first probe is built and again once ``dt = "auto"`` is chosen.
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
    if not any(not is_shared(n) for n in axes):
        axes["speed"] = [InstanceSpec().speed / KMH]
    for name, values in axes.items():
        check_axis(name, values)
    axes = {n: axes[n] for n in sorted(axes, key=lambda n: not is_shared(n))}
    from_file, from_cli = parse_settings(loaded.run), parse_settings(settings or {})
    run = settings_from(from_file | from_cli)
    run.validate()
    _check_needs(run, from_file, from_cli, sweep_file)
    if run.executor == "dask" and run.scheduler:
        from .dask_run import check_scheduler
        check_scheduler(run.scheduler)          # reachable, in seconds, before anything is built
    eff = params if isinstance(params, EffectiveParams) else load_params(params)
    if loaded.params:
        eff = eff.with_overrides(loaded.params, Path(sweep_file).name,
                                 base=Path(sweep_file).resolve().parent)   # data files beside the sweep file
    cli = {}
    for text in param_args:
        section, fname, value = parse_param_override(text)
        cli.setdefault(section, {})[fname] = value
    if cli:
        eff = eff.with_overrides(cli, "--param")
    plan = SweepPlan(axes, run, eff)
    check_engine_available(run.engine)
    _check_cost(plan, max_cpu_s)             # dt auto: at its largest step, before any probe
    plan = prepare_plan(plan)
    if plan.dt_choice is not None:
        c = plan.dt_choice
        _check_cost(plan, max_cpu_s, f"--dt auto chose {c['dt']:g} s for --tolerance {c['tolerance']:g}: ")
    check_plan(plan)
    return plan


def _check_needs(run: RunSettings, from_file: dict, from_cli: dict, sweep_file) -> None:
    """The settings given (in the file's ``[run]`` or on the command line) against what they need."""
    given = {k: f"{k} ([run] of {Path(sweep_file).name})" for k in from_file}
    given.update({k: option_label(k) for k in from_cli})
    values = {f.name: getattr(run, f.name) for f in fields(run) if f.name != "config"}
    values.update(dt=run.config.dt, tolerance=run.config.tolerance, backend=run.config.backend,
                  window=run.config.window)
    check_needs(given, values)


def _check_cost(plan: SweepPlan, max_cpu_s: float | None, note: str = "") -> None:
    if max_cpu_s is not None:
        from ..cost import check_cost
        from ..ensemble import EnsembleSetup
        from .checks import sweep_line_spans
        s = plan.settings
        setup = EnsembleSetup(plan.params, s.variant, s.elements_per_span, s.timeline(), s.engine, s.config)
        check_cost(setup, plan.n_instances, note=note, limit_s=max_cpu_s, spans=sweep_line_spans(plan))


def prepare_plan(plan) -> SweepPlan:
    """The sweep prepared by the ensemble runner (:func:`pantotaichi.ensemble.prepare`) once for
    all its blocks: ``dt = "auto"`` chosen on the sweep's corner instances (of every corner
    block, so every block runs with one step) and recorded, the step plan built."""
    from ..ensemble import EnsembleSetup, prepare
    from .checks import corner_blocks, probe_model
    s = plan.settings
    probes = [probe_model(plan, b.params) for b in corner_blocks(plan)] if s.config.auto_dt else []
    run = prepare(EnsembleSetup(plan.params, s.variant, s.elements_per_span, s.timeline(), s.engine, s.config), probes)
    choice = run.dt_choice.as_dict() if run.dt_choice is not None else None
    return replace(plan, settings=replace(s, config=run.setup.config), dt_choice=choice, steps=run.plan)
