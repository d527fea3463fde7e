"""Solver settings: they belong to the solvers, not to the physical model (STYLE).

:class:`EngineConfig` is the one settings type of a run, whichever engine runs it: the
time step (a number of seconds, or ``"auto"`` with its tolerance), the precision and which
engine supports it, the Taichi backend and kernel layout, the chunk size of an ensemble,
and the reference path's own settings (:class:`ReferenceConfig`). Sweeps, studies,
calibrations and the CLI hold one; none of them copies its fields.

Every field's unit, meaning and valid range (or choices) is its field metadata, the one
home of those ranges; an :class:`EngineConfig` is checked once, when it is made
(``dataclasses.replace`` makes a new object, checked again), so a bad setting fails with a
one-line ``ValueError`` before any model is built.
"""
from __future__ import annotations

from dataclasses import dataclass, fields

from .inputs import check_field, check_name, setting
from .params import Range

ENGINES = ("taichi", "numpy", "reference")
"""The engines behind ``engines.simulate`` (docs/scheme.md)."""
BACKEND_ARCHS = {"cpu": ("cpu",), "gpu": ("cuda", "vulkan", "cpu"), "cuda": ("cuda", "cpu"),
                 "vulkan": ("vulkan", "cpu"), "auto": ("cuda", "vulkan", "cpu")}
"""Taichi backends → the Taichi archs tried in turn (``ti.init(arch=[...], enable_fallback=True)``)."""
BACKENDS = tuple(BACKEND_ARCHS)
"""Taichi backends; every one but ``cpu`` falls back to the CPU when no device is usable."""
PRECISIONS = ("f64", "f32")
PRECISION_ENGINES = {"f64": ENGINES, "f32": ("taichi",)}
"""Which engines run which precision: the numpy and reference paths compute in f64 only."""
LAYOUTS = ("auto", "scalar", "lanes")
"""Taichi kernel layouts (docs/scheme.md, "Layout and backends"): ``scalar`` one instance per
thread, ``lanes`` a lane group of ``EngineConfig.lanes`` instances per thread in SIMD
lockstep, ``auto`` the kernel tier (scalar, W = 4 cold-compile tier, W = ``lanes``) of least
modelled run time, cold compiles included (``engines/lanetiers.py``), scalar on GPUs. The
layout changes the speed, not the results."""
MAX_LANES = 16
AUTO_DT = "auto"
"""``dt = "auto"``: the largest step whose estimated index error is below ``tolerance``
(:mod:`pantotaichi.engines.autodt`), chosen by ``engines.simulate`` or, for a chunked
ensemble, once by the ensemble runner (:mod:`pantotaichi.ensemble`)."""
DEFAULT_CHUNK_SIZE = 2048
"""Most instances per ``simulate`` call of an ensemble (bounds memory)."""
SWEEP_CHUNK_SIZE = 256
"""A sweep's default chunk size: indices-only chunks small enough to stream rows to the
outputs often and to lose little to an interrupt (``pantotaichi.sweep.plan.SWEEP_ENGINE``)."""


WINDOW_BEHIND = 48
WINDOW_AHEAD = 48
WINDOW_SHIFT = 2
"""Default size of the sliding window (``EngineConfig.window``): spans behind the rear contact
and beyond the front one, and the spans it moves on at a time (each move costs ≈ 25 ms of
host work on the Taichi engine). At this size the indices are within 1e-6 of the whole
line's on the default protocol (2 s of running); longer runs need a longer window for that
(docs/scheme.md "Sliding window", ``tests/test_window.py``)."""


def check_setting(f, value) -> None:
    """One-line ``ValueError`` unless ``value`` is valid for settings field ``f`` (its metadata)."""
    check_field(f.name, value, f.metadata)


@dataclass(frozen=True)
class ReferenceConfig:
    """scipy ``solve_ivp`` settings; defaults are the paper's (SPEC §2.4)."""

    method: str = "BDF"
    rtol: float = 1e-7
    atol: float = 1e-9
    max_step: float = 2e-4      # [s]
    first_step: float = 1e-5    # [s]
    snapshot_every: int = 10    # beam snapshot every n output samples


_POSITIVE = Range(0.0, None, lo_open=True)
INT32_MAX = 2**31 - 1
"""Largest count a setting takes: the Taichi kernels receive counts as 32-bit integers."""


@dataclass(frozen=True)
class EngineConfig:
    """The settings of a run (module docstring); checked when made.

    ``dt`` and ``precision`` apply to the ensemble engines (taichi, numpy), ``backend``,
    ``layout`` and ``lanes`` to the Taichi engine, ``reference`` to the scipy reference path;
    ``snapshot_every``, ``keep_histories`` and ``chunk_size`` to every engine.
    """

    dt: float | str = setting(1e-4, "s", "time step, or 'auto' (AUTO_DT)", _POSITIVE)
    tolerance: float = setting(1e-3, "-", "relative index error allowed by dt = 'auto'",
                               Range(0.0, 1.0, lo_open=True, hi_open=True))
    precision: str = setting("f64", "", "floating-point precision (f32: taichi only)", choices=PRECISIONS)
    backend: str = setting("cpu", "", "Taichi backend", choices=BACKENDS)
    layout: str = setting("auto", "", "Taichi kernel layout (LAYOUTS)", choices=LAYOUTS)
    lanes: int = setting(8, "", "instances per thread of the lanes layout (8: f64 and f32 on AVX2/AVX-512)",
                         Range(1, MAX_LANES), integer=True)
    chunk_size: int = setting(DEFAULT_CHUNK_SIZE, "", "most instances per simulate call of an ensemble "
                              "(bounds memory)", Range(1, INT32_MAX), integer=True)
    snapshot_every: int = setting(10, "", "beam snapshot every n output samples (0: none)", Range(0, INT32_MAX),
                                  integer=True)
    keep_histories: bool = True  # False: a result keeps its indices only (memory per chunk)
    steps_per_launch: int = setting(1000, "", "time steps per kernel launch (one progress tick)",
                                    Range(1, INT32_MAX), integer=True)
    divergence_force: float = setting(1e5, "N", "|F| above this flags an instance as diverged "
                                      "(engines/divergence.py)", _POSITIVE)
    check_stability: bool = True  # refuse a dt above the stability limit before running
    window: bool = False  # integrate a sliding window of spans around the pantograph (docs/scheme.md)
    window_behind: int = setting(WINDOW_BEHIND, "spans", "sliding window: whole spans kept behind the rear contact",
                                 Range(1, 10_000), integer=True)
    window_ahead: int = setting(WINDOW_AHEAD, "spans", "sliding window: whole spans kept beyond the front contact",
                                Range(1, 10_000), integer=True)
    window_shift: int = setting(WINDOW_SHIFT, "spans", "sliding window: spans the window moves on at a time",
                                Range(1, 10_000), integer=True)
    reference: ReferenceConfig = ReferenceConfig()   # the reference path's scipy settings

    def __post_init__(self):
        if isinstance(self.dt, str):
            object.__setattr__(self, "dt", parse_dt(self.dt))
        self.validate()

    def validate(self) -> None:
        """One-line ``ValueError`` for a bad setting (run when the object is made)."""
        for f in fields(self):
            if f.metadata and not (f.name == "dt" and self.dt == AUTO_DT):
                check_setting(f, getattr(self, f.name))
        if not isinstance(self.reference, ReferenceConfig):
            raise ValueError(f"reference must be a ReferenceConfig, got {type(self.reference).__name__}")

    @property
    def auto_dt(self) -> bool:
        """Whether the time step is still to be chosen by accuracy (``dt = "auto"``)."""
        return self.dt == AUTO_DT

    def check_engine(self, engine: str) -> None:
        """One-line ``ValueError`` unless ``engine`` is known and runs this precision."""
        check_name(engine, ENGINES, "engine")
        if engine not in PRECISION_ENGINES[self.precision]:
            raise ValueError(f"precision {self.precision} needs the taichi engine; {engine} runs in f64")

    def indices_only(self) -> "EngineConfig":
        """The same settings keeping only the indices: no histories, no beam snapshots."""
        from dataclasses import replace
        return replace(self, keep_histories=False, snapshot_every=0)

    def reference_settings(self) -> ReferenceConfig:
        """What the reference path runs with: :attr:`reference`, with this run's snapshot interval."""
        from dataclasses import replace
        return replace(self.reference, snapshot_every=self.snapshot_every)


def parse_dt(text, option: str = "dt") -> float | str:
    """A time step [s] from user text: a number, or ``"auto"`` (any case, spaces ignored)."""
    if isinstance(text, str) and text.strip().lower() == AUTO_DT:
        return AUTO_DT
    try:
        return float(text)
    except (TypeError, ValueError):
        raise ValueError(f"{option}: {text!r} is not a number or 'auto'") from None
