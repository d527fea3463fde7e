"""Every physical parameter of pantotaichi, in SI units, with its source.

One place for every default (STYLE: "Parameters"). The paper (Fu, Guan, Chen,
Machines 2026, 14, 1064; SPEC.md) gives the spring-box data l0, lk, kb, cb and the
scenario; the rest comes from the public sources listed in SPEC §6 or is a documented
modelling choice (``docs/parameters.md`` explains each choice and the calibration).

Solver settings (time step, tolerances, backend) are *not* here: they belong to the
solvers (``pantotaichi.config``).
"""
from __future__ import annotations

from dataclasses import dataclass, field, fields, replace

G = 9.81  # gravitational acceleration [m/s^2]
KMH = 1.0 / 3.6  # [m/s] per [km/h]: speeds are given in km/h (the paper's unit), kept in m/s


@dataclass(frozen=True)
class LineParams:
    """Rigid overhead contact line (ROCL) as a planar Euler–Bernoulli beam (SPEC §2.2)."""

    span: float = 8.0
    """Support spacing [m]. SPEC §2.2 (20 m wavelength = 2.5 spans)."""
    mass_per_length: float = 7.2
    """Conductor rail 6.1 kg/m + 120 mm^2 Cu wire 1.07 kg/m [kg/m]. SPEC §6."""
    bending_stiffness: float = 2.2e5
    """EI [N m^2]; SPEC §6 range 1.7e5–2.7e5, mid value."""
    support_stiffness: float = 5.0e6
    """Vertical stiffness of one support k_s0 [N/m]. SPEC §6 gives 6e4–6.7e7; the one
    calibration parameter of the line (docs/parameters.md, calibrated on 80 km/h only)."""
    support_mass: float = 7.0
    """Lumped mass at each support (registration clamp) [kg]. SPEC §6."""
    joint_mass: float = 2.8
    """Lumped mass of a rail joint [kg]. SPEC §6."""
    joint_spacing: float = 12.0
    """Distance between rail joints [m]. SPEC §6."""
    joint_offset: float = 6.0
    """Position of the first rail joint from the line start [m] (choice: between supports)."""
    rayleigh_alpha: float = 0.0125
    """Mass-proportional Rayleigh damping alpha_R [1/s]. SPEC §6."""
    rayleigh_beta: float = 1.0e-4
    """Stiffness-proportional Rayleigh damping beta_R [s]. SPEC §6."""
    wire_height: float = 1.45
    """Reference height of the undeflected wire at the supports above the pantograph's
    ground pivot A [m] (choice: mid working range of the frame, docs/parameters.md)."""
    height_irregularity: float = 0.0
    """Bound of a uniform random installation irregularity of every support's reference
    height [m], present in every scenario (seeded by the height seed). Calibration
    parameter, docs/parameters.md."""
    wire_irregularity_rms: float = 2.5e-3
    """RMS of the contact-wire surface irregularity r(s) [m] (a fixed geometric profile
    added to the wire height at the contact, every scenario; seeded by the height seed).
    Calibration parameter (80 km/h line test only), docs/parameters.md."""
    wire_irregularity_correlation: float = 1.0
    """Correlation length of r(s) [m] (a priori: short-wave wear/clamp irregularity)."""
    min_line_speed: float = 160.0 * KMH
    """The line is sized for at least this speed [m/s] (and the run's t_end), so that an
    instance's result does not depend on the fastest instance of its ensemble (reflections
    from the line's far end change indices by ~1 % otherwise). Choice."""
    lead_spans: int = 2
    """Spans of line before the initial contact position s0 (choice)."""
    trail_spans: int = 2
    """Spans of line kept beyond the last contact position (choice)."""


@dataclass(frozen=True)
class ContactParams:
    """Penalty strip–wire contact (SPEC §2.1)."""

    stiffness: float = 82300.0
    """Penalty contact stiffness K_j [N/m]. SPEC §6 (metro rigid lines)."""
    damping: float = 0.0
    """Optional contact damping c_j [N s/m]; 0 = SPEC's pure penalty. When > 0 the
    force is max(K_j δ + c_j δ̇, 0) for δ > 0, using the convective wire velocity."""


@dataclass(frozen=True)
class PantographParams:
    """Multibody single-arm metro pantograph with dual-strip panhead (SPEC §2.1).

    Geometry: ground pivots A = (0, 0) (lower arm) and B (lower rod); knee C at the
    lower-arm tip; the upper arm runs from its lower end D (rod joint, beyond the knee)
    through C to the panhead pivot E. The four-bar A–C–D–B was designed so that E moves
    within ±3.5 mm horizontally over 1.18–1.65 m of head height (``examples/design_fourbar.py``).
    Masses and inertias: sized so the head and frame equivalent masses are close to the
    TSG18F lumped model (SPEC §6); checked in ``tests/test_pantograph.py``.
    """

    lower_arm_length: float = 1.30       # a = |AC| [m], choice
    upper_arm_length: float = 1.55       # b = |CE| [m], choice
    upper_arm_extension: float = 0.22    # d = |CD| [m], choice
    rod_length: float = 1.384            # c = |BD| [m], designed (four-bar)
    rod_pivot_x: float = 0.290           # B_x [m], designed
    rod_pivot_y: float = -0.336          # B_y [m], designed
    lower_arm_mass: float = 14.0         # m1 [kg], choice (steel tube)
    lower_rod_mass: float = 3.0          # m2 [kg], choice
    upper_arm_mass: float = 9.0          # m3 [kg], choice (aluminium)
    panhead_frame_mass: float = 6.5      # m4f [kg]; with two strips head ≈ 10.3 kg (TSG18F 10.31)
    panhead_inertia: float = 0.15        # J4 about the pivot [kg m^2], choice (±0.25 m frame)
    strip_mass: float = 1.9              # m_s per strip [kg], choice
    strip_thickness: float = 0.03        # b_s [m], choice (carbon + holder)
    half_spacing: float = 0.150          # l0 [m], paper Table 4
    spring_box_length: float = 0.1506    # lk [m], paper Table 4
    spring_box_stiffness: float = 3500.0  # kb [N/m], paper Table 4
    spring_box_damping: float = 80.0     # cb [N s/m], paper Table 4
    spring_box_preload: float = 40.0     # F0s [N], choice (≈10 mm static compression)
    pitch_stiffness: float = 500.0       # kr [N m/rad], choice (docs/parameters.md)
    pitch_damping: float = 2.0           # c_phi [N m s/rad], choice (ζ ≈ 0.1)
    pitch_reference: float = 0.0         # φ40 [rad]
    static_uplift: float = 110.0         # static total contact force [N], SPEC §6 (110–120 N)
    drive_stiffness: float = 0.0         # k_T of the uplift drive about φ1_static [N m/rad], docs/parameters.md
    drive_damping: float = 0.0           # c_T of the uplift drive [N m s/rad], docs/parameters.md
    baumgarte_alpha: float = 20.0        # α [1/s], Baumgarte (SPEC §2.1), choice
    baumgarte_beta: float = 20.0         # β [1/s], Baumgarte (SPEC §2.1), choice


@dataclass(frozen=True)
class LumpedPantographParams:
    """Conventional three-mass pantograph, one equivalent contact (SPEC §6, TSG18F).

    Mass 1 is the head, 2 the upper frame, 3 the lower frame; spring/damper i joins mass
    i to the mass below it (3 to the car roof). The static uplift acts through the
    springs, so the model is written about its static equilibrium.
    """

    masses: tuple = (10.31, 6.15, 15.30)            # [kg], SPEC §6
    stiffnesses: tuple = (53415.8, 6754.2, 40687.0)  # [N/m], SPEC §6
    dampings: tuple = (29.60, 0.20, 1.14)            # [N s/m], SPEC §6
    static_uplift: float = 110.0                     # [N], SPEC §6


@dataclass(frozen=True)
class FrictionParams:
    """Strip–wire friction. Baseline constant; adverse random field (SPEC §3)."""

    baseline_mu: float = 0.34
    """Constant μ in the baseline: middle of the normal current-carrying 0.30–0.38."""
    adverse_mu0: float = 0.60
    adverse_amplitude: float = 0.25        # a_μ
    correlation_length: float = 1.5        # [m]
    sample_spacing: float = 0.25           # [m]
    mu_min: float = 0.38
    mu_max: float = 0.78


@dataclass(frozen=True)
class SupportDeviationParams:
    """Adverse support boundary (SPEC §3)."""

    stiffness_factor: float = 1.10      # α_s: k_s,w = α_s k_s,0
    height_amplitude: float = 1.5e-3    # A_h [m]
    height_wavelength: float = 20.0     # λ_h [m]
    random_height: float = 0.5e-3       # bound of the uniform local deviation ε_i [m]


@dataclass(frozen=True)
class Parameters:
    """The whole physical parameter set of one study."""

    line: LineParams = field(default_factory=LineParams)
    contact: ContactParams = field(default_factory=ContactParams)
    pantograph: PantographParams = field(default_factory=PantographParams)
    lumped: LumpedPantographParams = field(default_factory=LumpedPantographParams)
    friction: FrictionParams = field(default_factory=FrictionParams)
    support: SupportDeviationParams = field(default_factory=SupportDeviationParams)


def field_names(cls) -> list[str]:
    """Names of the fields of a parameter dataclass."""
    return [f.name for f in fields(cls)]


def with_updates(obj, **kw):
    """``dataclasses.replace`` with a one-line error for unknown names."""
    known = set(field_names(type(obj)))
    bad = [k for k in kw if k not in known]
    if bad:
        raise ValueError(f"unknown parameter(s) {bad} for {type(obj).__name__}")
    return replace(obj, **kw)


def apply_overrides(params: Parameters, overrides: dict) -> Parameters:
    """``params`` with ``{section: {field: value}}`` applied; names checked, types kept."""
    from .inputs import check_name, parse_number
    sections = field_names(Parameters)
    for section, values in overrides.items():
        check_name(section, sections, "parameter section")
        if not isinstance(values, dict):
            raise ValueError(f"params.{section} must be a table of field = value")
        obj = getattr(params, section)
        names = field_names(type(obj))
        kw = {}
        for fname, value in values.items():
            check_name(fname, names, f"field of params.{section}")
            default = getattr(obj, fname)
            if isinstance(default, tuple):
                raise ValueError(f"params.{section}.{fname} is a tuple; it cannot be overridden here")
            kind = "int" if isinstance(default, int) else "float"
            kw[fname] = parse_number(f"params.{section}.{fname}", value, kind)
        params = replace(params, **{section: with_updates(obj, **kw)})
    return params
