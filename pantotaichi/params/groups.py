"""Every physical parameter of pantotaichi, in SI units, with its source and valid range.

One place for every default (STYLE: "Parameters"). The paper (Fu, Guan, Chen, Machines
2026, 14, 1064; SPEC.md) gives the spring-box data l0, lk, kb, cb and the scenario; the
rest comes from the public sources listed in SPEC §6 or is a documented modelling choice
(``docs/parameters.md`` explains each choice and the calibration). These defaults are the
``line-test`` preset (calibrated on the Guangzhou line test, docs/parameters.md).

Each field carries ``metadata``: ``unit``, ``source`` and ``range`` (a :class:`Range`, the
plausibility limits that every input is checked against before anything runs,
docs/parameters.md "Valid ranges"). Solver settings (time step, tolerances, backend) are
*not* here: they belong to the solvers (``pantotaichi.config``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

G = 9.81  # gravitational acceleration [m/s^2]
KMH = 1.0 / 3.6  # [m/s] per [km/h]: speeds are given in km/h (the paper's unit), kept in m/s


@dataclass(frozen=True)
class Range:
    """Valid interval of a parameter: ``lo``/``hi`` (None: unbounded), each end open or closed."""

    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False

    def contains(self, value: float) -> bool:
        if not math.isfinite(value):
            return False
        if self.lo is not None and (value <= self.lo if self.lo_open else value < self.lo):
            return False
        if self.hi is not None and (value >= self.hi if self.hi_open else value > self.hi):
            return False
        return True

    def describe(self, scale: float = 1.0) -> str:
        """``(0, 400]``-style text; ``scale`` converts to the unit shown (e.g. 1/KMH)."""
        lo = "−∞" if self.lo is None else _shown(self.lo, scale)
        hi = "∞" if self.hi is None else _shown(self.hi, scale)
        return f"{'(' if self.lo_open or self.lo is None else '['}{lo}, {hi}{')' if self.hi_open or self.hi is None else ']'}"


def _shown(value, scale: float) -> str:
    """A bound as text: whole-number bounds in full (seeds: 4294967295), others as %g."""
    if isinstance(value, int) and scale == 1.0:
        return str(value)
    return f"{value * scale:g}"


POSITIVE = Range(0.0, None, lo_open=True)
NON_NEGATIVE = Range(0.0, None)


def p(default, unit: str, source: str, valid: Range = POSITIVE, choices: tuple | None = None, **extra):
    """A parameter field: its default, SI unit, source and valid range; ``choices``: the only
    values allowed within the range (a discrete parameter), None for any (``extra``: more
    metadata, e.g. ``recorded_when_set``)."""
    meta = {"unit": unit, "source": source, "range": valid, **extra}
    if choices is not None:
        meta["choices"] = tuple(choices)
    return field(default=default, metadata=meta)


def data_file(kind: str, source: str):
    """A field naming a data file (``params.linefiles``, kind ``kind``): a path in a parameter
    file (relative to that file), held as a :class:`~pantotaichi.params.linefiles.LineFile`
    (absolute path and content hash); None = no file. Not a number: no valid range."""
    return field(default=None, metadata={"unit": "-", "source": source, "range": None, "file": kind,
                                         "recorded_when_set": True})


def choice(default: str, choices: tuple, source: str):
    """A field holding one of ``choices`` (a word, not a number: no valid range)."""
    return field(default=default, metadata={"unit": "-", "source": source, "range": None, "choices": choices,
                                            "recorded_when_set": True})


@dataclass(frozen=True)
class LineParams:
    """Rigid overhead contact line (ROCL) as a planar Euler–Bernoulli beam (SPEC §2.2)."""

    span: float = p(8.0, "m", "SPEC §2.2 (20 m wavelength = 2.5 spans)", Range(2.0, 20.0))
    mass_per_length: float = p(7.2, "kg/m", "SPEC §6: conductor rail 6.1 + 120 mm² Cu wire 1.07",
                               Range(1.0, 50.0))
    bending_stiffness: float = p(2.2e5, "N m^2", "SPEC §6 range 1.7e5–2.7e5, mid value", Range(1e4, 1e7))
    support_stiffness: float = p(5.0e6, "N/m", "SPEC §6 gives 6e4–6.7e7; statistics insensitive to it "
                                 "(docs/parameters.md)", Range(1e3, 1e9))
    support_mass: float = p(7.0, "kg", "SPEC §6 (registration clamp)", Range(0.0, 100.0))
    joint_mass: float = p(2.8, "kg", "SPEC §6 (rail joint)", Range(0.0, 100.0))
    joint_spacing: float = p(12.0, "m", "SPEC §6", Range(1.0, 1000.0))
    joint_offset: float = p(6.0, "m", "choice: first rail joint between supports", Range(0.0, 1000.0))
    rayleigh_alpha: float = p(0.0125, "1/s", "SPEC §6", Range(0.0, 100.0))
    rayleigh_beta: float = p(1.0e-4, "s", "SPEC §6", Range(0.0, 1e-2))
    wire_height: float = p(1.45, "m", "choice: undeflected wire at the supports above pivot A, mid working "
                           "range of the frame (docs/parameters.md)", Range(0.6, 2.3))
    height_irregularity: float = p(0.0, "m", "bound of a uniform random installation irregularity of every "
                                   "support height, all scenarios (height seed); 0 by default",
                                   Range(0.0, 0.05))
    wire_irregularity_rms: float = p(2.5e-3, "m", "calibrated on the 80 km/h line test only "
                                     "(docs/parameters.md): RMS of the contact-wire surface irregularity r(s)",
                                     Range(0.0, 0.02))
    wire_irregularity_correlation: float = p(1.0, "m", "calibrated with the rms (a priori short-wave "
                                             "wear/clamp irregularity): correlation length of r(s)",
                                             Range(0.05, 100.0))
    wire_irregularity_wavelength: float = p(0.0, "m", "centre wavelength λ_c of band 1 of r(s); 0 = a low-pass "
                                            "band (the line-test calibration)", Range(0.0, 100.0))
    wire_irregularity2_rms: float = p(0.0, "m", "RMS of a second, independent band of r(s) (long-wave "
                                      "installation error beside short-wave wear); 0 = off (line-test)",
                                      Range(0.0, 0.02))
    wire_irregularity2_correlation: float = p(4.0, "m", "envelope (correlation) length ℓ₂ of band 2",
                                              Range(0.05, 100.0))
    wire_irregularity2_wavelength: float = p(0.0, "m", "centre wavelength λ₂ of band 2; 0 = low-pass",
                                             Range(0.0, 100.0))
    min_line_speed: float = p(160.0 * KMH, "m/s", "choice: the line is sized for at least this speed so an "
                              "instance's result does not depend on its ensemble", Range(0.0, 400.0 * KMH))
    lead_spans: int = p(2, "-", "choice: spans of line before the start position s0", Range(1, 100))
    trail_spans: int = p(2, "-", "choice: spans of line beyond the last contact position", Range(0, 100))
    # A surveyed line (issue 19, docs/surveyed-line.md). These fields enter a parameter set's
    # record and hash only when set, so every set without them keeps its hash.
    survey: object = data_file("survey", "support survey CSV (x_m, height_offset_m[, stiffness_n_per_m, "
                               "clamp_mass_kg]); none = the built-in line of equal spans")
    joints: object = data_file("joints", "rail-joint CSV (x_m); none = every joint_spacing from joint_offset")
    wire_profile: object = data_file("wire_profile", "measured contact-wire profile CSV (x_m, dz_m); none = "
                                     "the synthetic irregularity only")
    wire_profile_mode: str = choice("replace", ("replace", "add"), "replace: the profile is r(s); add: the "
                                    "profile plus the synthetic irregularity")
    start_position: float = p(0.0, "m", "position along the surveyed line of the pantograph's reference point "
                              "at t_r (needs a survey)", Range(-1e6, 1e6), recorded_when_set=True)


@dataclass(frozen=True)
class ContactParams:
    """Penalty strip–wire contact (SPEC §2.1)."""

    stiffness: float = p(82300.0, "N/m", "SPEC §6 (metro rigid lines)", Range(1e3, 1e8))
    damping: float = p(0.0, "N s/m", "choice: 0 = SPEC's pure penalty; when > 0 the force is "
                       "max(K δ + c δ̇, 0) for δ > 0", Range(0.0, 1e5))


@dataclass(frozen=True)
class PantographParams:
    """Multibody single-arm metro pantograph with dual-strip panhead (SPEC §2.1).

    Geometry: ground pivots A = (0, 0) (lower arm) and B (lower rod); knee C at the
    lower-arm tip; the upper arm runs from its lower end D (rod joint, beyond the knee)
    through C to the panhead pivot E. The four-bar A–C–D–B was designed so that E moves
    within ±3.5 mm horizontally over 1.18–1.65 m of head height (``examples/design_fourbar.py``).
    ``knee_direction`` = −1 mirrors the frame in x (B_x → −B_x, link angles φ → π − φ): the
    knee then trails the pivot; the panhead, its strips and the friction's direction (−x, the
    running direction is +x) stay (``model/multibody.py``, docs/fidelity.md "Orientation").
    Masses and inertias: sized so the head and frame equivalent masses are close to the
    TSG18F lumped model (SPEC §6); checked in ``tests/test_pantograph_sizing.py``.
    """

    lower_arm_length: float = p(1.30, "m", "choice: a = |AC|", Range(0.3, 3.0))
    upper_arm_length: float = p(1.55, "m", "choice: b = |CE|", Range(0.3, 3.0))
    upper_arm_extension: float = p(0.22, "m", "choice: d = |CD|", Range(0.01, 1.0))
    rod_length: float = p(1.384, "m", "designed: c = |BD| (four-bar, examples/design_fourbar.py)", Range(0.3, 3.0))
    rod_pivot_x: float = p(0.290, "m", "designed: B_x", Range(-1.0, 1.0))
    rod_pivot_y: float = p(-0.336, "m", "designed: B_y", Range(-1.0, 1.0))
    knee_direction: float = p(1.0, "-", "choice: +1 the knee C leads the panhead pivot E in the running "
                              "direction (C at x = +1.10 m, E at −0.33 m in the static working position); −1 the "
                              "frame mirrored in x, the knee trails. The paper's Fig. 2 is unavailable "
                              "(docs/fidelity.md \"Orientation\")", Range(-1.0, 1.0), choices=(1.0, -1.0))
    lower_arm_mass: float = p(14.0, "kg", "choice (steel tube)", Range(0.1, 200.0))
    lower_rod_mass: float = p(3.0, "kg", "choice", Range(0.1, 200.0))
    upper_arm_mass: float = p(9.0, "kg", "choice (aluminium)", Range(0.1, 200.0))
    panhead_frame_mass: float = p(6.5, "kg", "choice: with two strips head ≈ 10.3 kg (TSG18F 10.31, SPEC §6)",
                                  Range(0.1, 100.0))
    panhead_inertia: float = p(0.15, "kg m^2", "choice: J4 about the pivot (±0.25 m frame)", Range(1e-4, 10.0))
    strip_mass: float = p(1.9, "kg", "choice: m_s per strip", Range(0.05, 50.0))
    strip_thickness: float = p(0.03, "m", "choice: b_s (carbon + holder)", Range(0.0, 0.2))
    half_spacing: float = p(0.150, "m", "paper Table 4: l0", Range(0.0, 0.6, lo_open=True))
    spring_box_length: float = p(0.1506, "m", "paper Table 4: lk", Range(0.0, 0.5, lo_open=True))
    spring_box_stiffness: float = p(3500.0, "N/m", "paper Table 4: kb", Range(0.0, 1e6, lo_open=True))
    spring_box_damping: float = p(80.0, "N s/m", "paper Table 4: cb", Range(0.0, 1e4))
    spring_box_preload: float = p(40.0, "N", "choice: F0s, ≈10 mm static compression", Range(0.0, 1000.0))
    pitch_stiffness: float = p(500.0, "N m/rad", "choice: kr (docs/parameters.md)", Range(0.0, 1e6))
    pitch_damping: float = p(2.0, "N m s/rad", "choice: c_φ, ζ ≈ 0.1", Range(0.0, 1e4))
    pitch_reference: float = p(0.0, "rad", "choice: φ40", Range(-0.5, 0.5))
    static_uplift: float = p(110.0, "N", "SPEC §6 (110–120 N for DC 1500 V)", Range(0.0, 500.0, lo_open=True))
    drive_stiffness: float = p(0.0, "N m/rad", "choice: k_T of the uplift drive about φ1_static, 0 = constant "
                               "uplift moment (docs/parameters.md)", Range(0.0, 1e8))
    drive_damping: float = p(0.0, "N m s/rad", "choice: c_T of the uplift drive", Range(0.0, 1e6))
    baumgarte_alpha: float = p(20.0, "1/s", "choice: α, Baumgarte (SPEC §2.1)", Range(0.0, 1e3))
    baumgarte_beta: float = p(20.0, "1/s", "choice: β, Baumgarte (SPEC §2.1)", Range(0.0, 1e3))


@dataclass(frozen=True)
class LumpedPantographParams:
    """Conventional three-mass pantograph, one equivalent contact (SPEC §6, TSG18F).

    Mass 1 is the head, 2 the upper frame, 3 the lower frame; spring/damper i joins mass
    i to the mass below it (3 to the car roof). The static uplift acts through the
    springs, so the model is written about its static equilibrium.
    """

    masses: tuple = p((10.31, 6.15, 15.30), "kg", "SPEC §6 (TSG18F)", Range(0.0, 500.0, lo_open=True))
    stiffnesses: tuple = p((53415.8, 6754.2, 40687.0), "N/m", "SPEC §6 (TSG18F)", Range(0.0, 1e8, lo_open=True))
    dampings: tuple = p((29.60, 0.20, 1.14), "N s/m", "SPEC §6 (TSG18F)", Range(0.0, 1e5))
    static_uplift: float = p(110.0, "N", "SPEC §6", Range(0.0, 500.0, lo_open=True))


@dataclass(frozen=True)
class FrictionParams:
    """Strip–wire friction. Baseline constant; adverse random field (SPEC §3)."""

    baseline_mu: float = p(0.34, "-", "SPEC §3: middle of the normal current-carrying 0.30–0.38",
                           Range(0.0, 2.0))
    adverse_mu0: float = p(0.60, "-", "SPEC §3: μ0", Range(0.0, 2.0))
    adverse_amplitude: float = p(0.25, "-", "SPEC §3: a_μ", Range(0.0, 1.0))
    correlation_length: float = p(1.5, "m", "SPEC §3", Range(0.05, 100.0))
    sample_spacing: float = p(0.25, "m", "SPEC §3 (also the spacing of r(s))", Range(0.01, 5.0))
    mu_min: float = p(0.38, "-", "SPEC §3: μmin", Range(0.0, 2.0))
    mu_max: float = p(0.78, "-", "SPEC §3: μmax", Range(0.0, 2.0))


@dataclass(frozen=True)
class SupportDeviationParams:
    """Adverse support boundary (SPEC §3)."""

    stiffness_factor: float = p(1.10, "-", "SPEC §3: α_s, k_s,w = α_s k_s,0", Range(0.0, 10.0, lo_open=True))
    height_amplitude: float = p(1.5e-3, "m", "SPEC §3: A_h", Range(0.0, 0.05))
    height_wavelength: float = p(20.0, "m", "SPEC §3: λ_h", Range(0.1, 1000.0))
    random_height: float = p(0.5e-3, "m", "SPEC §3: bound of the uniform local deviation ε_i", Range(0.0, 0.05))


@dataclass(frozen=True)
class Parameters:
    """The whole physical parameter set of one study."""

    line: LineParams = field(default_factory=LineParams)
    contact: ContactParams = field(default_factory=ContactParams)
    pantograph: PantographParams = field(default_factory=PantographParams)
    lumped: LumpedPantographParams = field(default_factory=LumpedPantographParams)
    friction: FrictionParams = field(default_factory=FrictionParams)
    support: SupportDeviationParams = field(default_factory=SupportDeviationParams)


GROUPS = tuple(f.name for f in fields(Parameters))
"""The parameter groups: one table each in a parameter file (``[line]``, ``[contact]``, ...)."""


def field_names(cls) -> list[str]:
    """Names of the fields of a parameter dataclass."""
    return [f.name for f in fields(cls)]


def field_info(group: str, name: str) -> dict:
    """``unit``, ``source`` and ``range`` of ``group.name``."""
    cls = type(getattr(Parameters(), group))
    for f in fields(cls):
        if f.name == name:
            return dict(f.metadata)
    raise KeyError(f"{group}.{name}")
