"""The measured statistics a calibration fits: the targets file (docs/calibration.md).

A TOML file with one ``[[case]]`` table per line-test run (speed in km/h, scenario,
optional seeds and run protocol) and, in each, a ``[case.statistics]`` table of measured
values: ``std = 21.03`` or ``std = { value = 21.03, weight = 2 }``, or a tolerant / one-sided
target ``min = { value = 0.0, tolerance = 5.0, scale = 112.44, side = "at-most" }``
(:meth:`Target.error`). Optional top-level
``name``, ``seeds`` (the seeds of every case that lists none) and ``[free]`` (free
parameters, ``"line.wire_irregularity_rms" = "0:4e-3"``, used when the command line
names none). A case may instead name a recorded force, ``record = "force.csv"`` (path relative
to the targets file; :mod:`.record`): its statistics, computed as the model's, become the
targets (``record_statistics`` picks them; ``psd_bands`` adds band RMS targets). Every
problem is a one-line ``ValueError``/``OSError`` (docs/cli.md).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..inputs import check_name, parse_number, read_toml
from ..model import InstanceSpec, Timeline
from ..model.scenario import SCENARIOS
from ..params import KMH, Range
from ..params.groups import NON_NEGATIVE, POSITIVE

STATISTICS = {
    "min": ("N", "minimum of the total contact force F_Σ"),
    "max": ("N", "maximum of F_Σ"),
    "mean": ("N", "mean of F_Σ"),
    "std": ("N", "standard deviation of F_Σ (= η_σ)"),
    "lp20_min": ("N", "minimum of F_Σ low-passed at 20 Hz (4th-order Butterworth, zero phase)"),
    "lp20_max": ("N", "maximum of the 20 Hz low-passed F_Σ"),
    "lp20_mean": ("N", "mean of the 20 Hz low-passed F_Σ"),
    "lp20_std": ("N", "standard deviation of the 20 Hz low-passed F_Σ"),
    "stat_max": ("N", "statistical maximum mean + 3 std of F_Σ"),
    "stat_min": ("N", "statistical minimum mean − 3 std of F_Σ"),
    "eta_phi": ("deg", "maximum panhead pitch η_φ"),
    "eta_sigma": ("N", "η_σ, the same as std"),
    "eta_U": ("%", "dual-strip load imbalance η_U"),
    "psd_rms": ("N", "RMS of F_Σ in a frequency band (Welch PSD, 1 s Hann segments): a record case's psd_bands"),
}
"""Statistics a case may name: ``Result.indices`` keys (window statistics, SPEC §4; the
``lp20_*`` and ``stat_*`` ones are the engines' extended indices) → (unit, meaning)."""

FIRST_SEED = 2026
"""The paper's seed (SPEC §3); the default seeds are 2026, 1, 2, … (the project's own
calibration used 2026, 1, 2: docs/parameters.md)."""

_TOP_KEYS = ("name", "seeds", "free", "case")
TARGET_NUMBERS = {"value": (Range(), "a finite number"), "weight": (NON_NEGATIVE, "a finite number ≥ 0"),
                  "tolerance": (NON_NEGATIVE, "a finite number ≥ 0"), "scale": (POSITIVE, "a finite number > 0")}
"""The numbers of a target (schema: key → valid range, and the words of its error); a case's speed,
protocol and seeds are checked against their own homes (InstanceSpec, Timeline)."""
_TARGET_KEYS = tuple(TARGET_NUMBERS) + ("side",)
SIDES = ("both", "at-most", "at-least")
"""How a target counts a deviation: both ways, only above (the measured value is an upper
bound) or only below (a lower bound)."""
_CASE_KEYS = ("name", "speed", "scenario", "seeds", "friction_seeds", "start", "t_end", "window_start",
              "statistics", "record", "record_statistics", "psd_bands")


def default_seeds(n: int) -> tuple:
    """The first ``n`` default seeds: 2026, 1, 2, …"""
    return tuple([FIRST_SEED] + list(range(1, n)))[:n]


@dataclass(frozen=True)
class Target:
    """One measured statistic of a case, its measured value y and its weight in the objective.

    The error of a model value m (:meth:`error`) is the deviation beyond ``tolerance`` τ,
    relative to ``scale`` S (default |y|):

    - ``side = "both"``: e = sign(m − y) · max(0, |m − y| − τ) / S;
    - ``"at-most"`` (y is an upper bound): e = max(0, m − y − τ) / S;
    - ``"at-least"`` (y is a lower bound): e = min(0, m − y + τ) / S.

    With τ = 0 and S = |y| this is the plain relative error (m − y)/|y|. A measured value of
    0 (a contact loss: min = 0 N) needs an explicit scale.
    """

    statistic: str
    measured: float
    weight: float = 1.0
    tolerance: float = 0.0
    scale: float | None = None
    side: str = "both"
    band: tuple | None = None          # (lo, hi) [Hz] of a ``psd_rms`` target

    def __post_init__(self):
        if self.side not in SIDES:
            raise ValueError(f"side of {self.statistic} must be one of {', '.join(SIDES)}, got {self.side!r}")
        if not self.scale_value > 0:
            raise ValueError(f"{self.statistic}: a measured value of 0 needs a scale > 0")

    @property
    def unit(self) -> str:
        return STATISTICS[self.statistic][0]

    @property
    def key(self) -> str:
        """The target's name in tables: the statistic, or ``psd_rms[lo-hi Hz]`` of a band."""
        if self.band is None:
            return self.statistic
        return f"psd_rms[{self.band[0]:g}-{self.band[1]:g} Hz]"

    @property
    def scale_value(self) -> float:
        """S: the explicit scale, or |measured|."""
        return abs(self.measured) if self.scale is None else self.scale

    def error(self, model):
        """Signed error of model value(s) ``model`` (float or array; class doc)."""
        d = np.asarray(model, float) - self.measured
        if self.side == "at-most":
            e = np.maximum(d - self.tolerance, 0.0)
        elif self.side == "at-least":
            e = np.minimum(d + self.tolerance, 0.0)
        else:
            e = np.sign(d) * np.maximum(np.abs(d) - self.tolerance, 0.0)
        return e / self.scale_value

    def describe(self) -> dict:
        out = {"value": self.measured, "weight": self.weight}
        if self.tolerance or self.scale is not None or self.side != "both":
            out.update(tolerance=self.tolerance, scale=self.scale_value, side=self.side)
        return out


@dataclass(frozen=True)
class Case:
    """One line-test run: operating point, protocol, seeds, measured statistics.

    ``height_seeds``: seeds of the wire irregularity and support heights; ``friction_seeds``
    of the adverse friction field (same length); None: the calibration's default seeds.
    """

    name: str
    speed: float                       # [m/s]
    scenario: str = "baseline"
    timeline: Timeline = Timeline()
    targets: tuple = ()
    height_seeds: tuple | None = None
    friction_seeds: tuple | None = None
    record: dict | None = None         # a record case: the file's path and sha256 (:mod:`.record`)

    def seed_pairs(self, n_default: int) -> list:
        """(height_seed, friction_seed) of every realisation of this case."""
        heights = self.height_seeds if self.height_seeds is not None else default_seeds(n_default)
        frictions = self.friction_seeds if self.friction_seeds is not None else heights
        return list(zip(heights, frictions))

    def describe(self, n_default: int) -> dict:
        tl = self.timeline
        return {"name": self.name, "speed_kmh": self.speed / KMH, "scenario": self.scenario,
                "start": tl.start, "t_end": tl.t_end, "window_start": tl.window_start,
                "seeds": [list(p) for p in self.seed_pairs(n_default)],
                "statistics": {t.key: t.describe() for t in self.targets},
                **({"record": self.record} if self.record else {})}


@dataclass(frozen=True)
class CalibrationTargets:
    """Contents of a targets file: the cases and the free parameters it may name."""

    cases: tuple
    name: str = ""
    free: tuple = ()                   # "NAME=LO:HI[:log]" texts from the [free] table
    source: str = ""

    @property
    def n_targets(self) -> int:
        return sum(len(c.targets) for c in self.cases)


def load_targets(path) -> CalibrationTargets:
    """Read and check a targets file (module doc); one-line errors name the file and key."""
    path = Path(path)
    data = read_toml(path, "targets file")
    where = path.name
    for key in data:
        _known(key, _TOP_KEYS, "key", where)
    seeds = _seeds(data["seeds"], f"{where}: seeds") if "seeds" in data else None
    cases = data.get("case")
    if not isinstance(cases, list) or not cases or not all(isinstance(c, dict) for c in cases):
        raise ValueError(f"{where}: needs at least one [[case]] table with speed and [case.statistics]")
    parsed = tuple(_case(c, i, where, seeds, path.parent) for i, c in enumerate(cases))
    names = [c.name for c in parsed]
    if len(set(names)) < len(names):
        raise ValueError(f"{where}: case names must differ, got {names}")
    if not any(t.weight > 0 for c in parsed for t in c.targets):
        raise ValueError(f"{where}: every statistic has weight 0; nothing to fit")
    return CalibrationTargets(parsed, str(data.get("name", "")), _free_table(data.get("free", {}), where),
                              str(path))


def _case(table: dict, i: int, where: str, seeds, base: Path) -> Case:
    label = f"{where}: case {table.get('name', i + 1)!s}"
    for key in table:
        _known(key, _CASE_KEYS, "key in [[case]]", label)
    if "speed" not in table:
        raise ValueError(f"{label}: needs speed [km/h]")
    speed = parse_number(f"{label}: speed", table["speed"], "float") * KMH
    scenario = str(table.get("scenario", "baseline"))
    _known(scenario, SCENARIOS, "scenario", label)
    try:
        InstanceSpec(speed=speed, scenario=scenario).validate()
    except ValueError as exc:
        raise ValueError(f"{label}: {exc}") from None
    heights = _seeds(table["seeds"], f"{label}: seeds") if "seeds" in table else seeds
    frictions = _seeds(table["friction_seeds"], f"{label}: friction_seeds") if "friction_seeds" in table else None
    if frictions is not None and (heights is None or len(frictions) != len(heights)):
        raise ValueError(f"{label}: friction_seeds needs seeds of the same length")
    timeline = _timeline(table, label)
    if "record" in table:
        targets, record = _record_targets(table, timeline, base, label)
        return Case(str(table.get("name", f"case {i + 1}")), speed, scenario, timeline, targets, heights, frictions,
                    record)
    for key in ("record_statistics", "psd_bands"):
        if key in table:
            raise ValueError(f"{label}: {key} needs a record = \"force.csv\"")
    stats = table.get("statistics")
    if not isinstance(stats, dict) or not stats:
        raise ValueError(f"{label}: needs a [case.statistics] table of measured values, e.g. std = 21.03, "
                         f"or a record = \"force.csv\"")
    targets = tuple(_target(k, v, label) for k, v in stats.items())
    return Case(str(table.get("name", f"case {i + 1}")), speed, scenario, timeline, targets, heights, frictions)


def _record_targets(table: dict, timeline: Timeline, base: Path, label: str) -> tuple:
    """(targets, record description) of a record case (:mod:`.record`)."""
    from . import record as rec
    if "statistics" in table:
        raise ValueError(f"{label}: give [case.statistics] or record, not both")
    if not isinstance(table["record"], str):
        raise ValueError(f"{label}: record must be a file path (a string), got {table['record']!r}")
    t, force, ref = rec.read_record(table["record"], base, label)
    t, force, rate = rec.window(t, force, timeline, ref.name, label)
    values = rec.statistics(t, force, timeline, rate)
    default = rec.RECORD_STATISTICS + (("eta_U",) if force.shape[1] == 2 else ())
    names = table.get("record_statistics", list(default))
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        raise ValueError(f"{label}: record_statistics must be a list of statistic names, e.g. [\"std\", \"mean\"]")
    for n in names:
        _known(n, rec.CHOOSABLE, "statistic of a recording", label)
    if "eta_U" in names and force.shape[1] < 2:
        raise ValueError(f"{label}: eta_U needs the per-strip columns f1_n, f2_n in {ref.name}")
    scale = abs(values["mean"])            # a statistic recorded as 0 (min in contact loss) is relative to F_m
    targets = [Target(n, values[n], scale=None if values[n] != 0.0 else scale) for n in dict.fromkeys(names)]
    if "psd_bands" in table:
        bands = rec.check_bands(table["psd_bands"], rate, label)
        targets += [Target("psd_rms", v, band=b) for b, v in zip(bands, rec.band_values(t, force, timeline, rate,
                                                                                     bands))]
    if any(not math.isfinite(x.measured) for x in targets):
        raise ValueError(f"{label}: {ref.name}: a statistic of the recording is not finite (window too short?)")
    return tuple(targets), {"path": ref.path, "sha256": ref.sha256, "sample_rate_hz": rate, "n_strips": force.shape[1]}


def _timeline(table: dict, label: str) -> Timeline:
    kw = {}
    if "start" in table:
        kw["start"] = _known(str(table["start"]), ("static", "raise"), "start", label)
    if "t_end" in table:
        kw["t_end"] = parse_number(f"{label}: t_end", table["t_end"], "float")
    t_end = kw.get("t_end", Timeline.t_end)
    default_window = min(Timeline.window_start, (Timeline.t_run + t_end) / 2)
    kw["window_start"] = parse_number(f"{label}: window_start", table.get("window_start", default_window), "float")
    tl = Timeline(**kw)
    try:
        tl.validate()
    except ValueError as exc:
        raise ValueError(f"{label}: {exc} (t_run = {tl.t_run:g} s)") from None
    return tl


def _target(name: str, value, label: str) -> Target:
    _known(name, tuple(STATISTICS), "statistic", label)
    spec = dict(value) if isinstance(value, dict) else {"value": value}
    for key in spec:
        _known(key, _TARGET_KEYS, f"key of {name}", label)
    if "value" not in spec:
        raise ValueError(f"{label}: {name} needs a value")

    def number(key, default):
        v = spec.get(key, default)
        shown = f"{name}{'' if key == 'value' else '.' + key}"
        if isinstance(v, bool):
            raise ValueError(f"{label}: {shown}: {v!r} is not a number")
        x = parse_number(f"{label}: {shown}", v, "float")
        valid, text = TARGET_NUMBERS[key]
        if not valid.contains(x):
            raise ValueError(f"{label}: {shown} = {x:g} must be {text}")
        return x

    measured, weight, tolerance = number("value", None), number("weight", 1.0), number("tolerance", 0.0)
    scale = number("scale", None) if "scale" in spec else None
    side = _known(str(spec.get("side", "both")), SIDES, f"side of {name}", label)
    if scale is None and measured == 0.0:
        raise ValueError(f"{label}: {name} = 0: relative errors need a non-zero measured value or an explicit "
                         f"scale, e.g. {name} = {{ value = 0.0, tolerance = 5.0, scale = 100.0 }}")
    return Target(name, measured, weight, tolerance, scale, side)


def _known(name: str, choices, what: str, label: str) -> str:
    """``check_name`` with the file and case in front of its message."""
    try:
        return check_name(name, choices, what)
    except ValueError as exc:
        raise ValueError(f"{label}: {exc}") from None


def _seeds(value, label: str) -> tuple:
    if not isinstance(value, list) or not value:
        raise ValueError(f"{label} must be a non-empty list of whole numbers, got {value!r}")
    out = []
    for v in value:
        if isinstance(v, bool):
            raise ValueError(f"{label}: {v!r} is not a whole number")
        out.append(parse_number(label, v, "int"))
    if any(s < 0 or s > 2**32 - 1 for s in out):
        raise ValueError(f"{label}: seeds must lie in [0, 4294967295], got {out}")
    return tuple(out)


def _free_table(table, where: str) -> tuple:
    if not isinstance(table, dict):
        raise ValueError(f"{where}: [free] must be a table of NAME = \"LO:HI[:log]\"")
    out = []
    for name, spec in table.items():
        if not isinstance(spec, str):
            raise ValueError(f"{where}: [free] {name} must be a string \"LO:HI[:log]\", got {spec!r}")
        out.append(f"{name}={spec}")
    return tuple(out)
