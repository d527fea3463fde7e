"""The one interface every pantograph implements (SPEC §2.1 multibody, §6 lumped).

A pantograph is one object (:class:`Pantograph`) that says, with one signature for every
variant: its coordinates and which of them carry the contact points, its per-instance
design values (:class:`DesignRecord`) and their kernel columns (:class:`DesignColumns`), its
body constants and their run-vector slots, its accelerations, its static equilibrium, and
the pieces it adds to the Taichi kernels (compile-time constants, the acceleration and
contact-offset ``ti.func`` factories; Taichi is imported inside those factories only, so the
model layer never imports it). ``model/pantographs.py`` maps a variant name to its object
and is the only place a name is compared; everything else asks the object.

Adding a pantograph: one module with a :class:`DesignRecord`, its body data and a
:class:`Pantograph` subclass (``model/lumped.py`` is a whole one), and one registry entry.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, fields
from functools import cached_property
from typing import Any, Protocol

import numpy as np

from ..params import Parameters


class DesignColumns:
    """Columns of the per-instance design matrix (N, ``width``) the kernels read as
    ``des[g, column]``: ``speed`` [m/s] in column 0, then the fields of a design record in
    their declared order (one attribute per name, e.g. ``cols.kb``)."""

    def __init__(self, names):
        self.names = ("speed",) + tuple(names)
        for j, name in enumerate(self.names):
            setattr(self, name, j)
        self.width = len(self.names)


class DesignRecord:
    """Base of a pantograph's per-instance design values: a frozen dataclass of (N,) arrays
    (units in each subclass's field docstrings). Its field order is the order of the kernel
    design columns after ``speed`` (:meth:`columns`)."""

    @classmethod
    def field_names(cls) -> tuple:
        return tuple(f.name for f in fields(cls))

    @classmethod
    def columns(cls) -> DesignColumns:
        """The kernel columns of this record (:class:`DesignColumns`)."""
        return DesignColumns(cls.field_names())

    def subset(self, idx) -> "DesignRecord":
        """The record of the instances ``idx`` (an index array)."""
        return type(self)(**{n: getattr(self, n)[idx] for n in self.field_names()})

    @classmethod
    def concatenate(cls, records) -> "DesignRecord":
        """One record of the instances of ``records``, in order."""
        return cls(**{n: np.concatenate([getattr(r, n) for r in records]) for n in cls.field_names()})

    def values_at(self, i: int) -> tuple:
        """Instance i's values in field order (floats)."""
        return tuple(float(getattr(self, n)[i]) for n in self.field_names())

    def matrix(self, speed: np.ndarray) -> np.ndarray:
        """The design matrix (N, width) in the columns of :meth:`columns`: ``speed`` (N,) [m/s] first."""
        names = self.field_names()
        out = np.zeros((len(speed), 1 + len(names)))
        out[:, 0] = speed
        for j, name in enumerate(names, start=1):
            out[:, j] = getattr(self, name)
        return out


class PantographBody(Protocol):
    """Constant data of one pantograph shared by the ensemble (``Pantograph.build_body``)."""

    params: Any
    """The parameter group it was built from (``PantographParams`` | ``LumpedPantographParams``)."""
    mass: np.ndarray
    """Diagonal of the mass matrix, shape (n_p,) [kg, kg m²]."""


@dataclass(frozen=True)
class StaticProblem:
    """What a pantograph's static solve sees of the run and the line (SPEC §2.4), N instances
    with k contacts. The line is linear, so it enters through its static response at the
    initial contact points: y_c = y_c0 + G F."""

    params: Parameters
    specs: tuple
    """Resolved ``InstanceSpec`` (N,)."""
    timeline: Any
    """The run protocol (``Timeline``): the touch force and the running stretch."""
    mesh: Any
    """The line (``LineMesh``)."""
    s0: float
    """Initial contact reference position [m]."""
    support_factor: np.ndarray
    """α_s per instance, shape (N,)."""
    qc0: np.ndarray
    """Beam gravity equilibrium q_c0 [m, rad], shape (N, n_dof)."""
    wire0: np.ndarray
    """Unloaded wire height at the contacts, with the irregularity r(s) [m], shape (N, k)."""
    compliance: np.ndarray
    """Static compliance G of the line between the contacts [m/N], shape (N, k, k)."""

    def uplift(self) -> np.ndarray:
        """Static total contact force at full uplift, per instance [N], shape (N,)."""
        return np.array([s.static_uplift for s in self.specs])

    def touch(self) -> np.ndarray:
        """Total contact force when the raise starts [N], shape (N,)."""
        return np.full(len(self.specs), self.timeline.touch_force)


@dataclass(frozen=True)
class PantographStatics:
    """A pantograph's static start (SPEC §2.4): equilibria at full uplift and at touch."""

    q: np.ndarray
    """Coordinates at full uplift (t_r), shape (N, n_p)."""
    force: np.ndarray
    """Contact forces there [N], shape (N, k)."""
    q_touch: np.ndarray
    """Coordinates at the touch force (the raise starts here; = q when it does not), (N, n_p)."""
    force_touch: np.ndarray
    """Contact forces at touch [N], shape (N, k)."""
    design: DesignRecord
    """The per-instance design values, with the ones the solve sets (uplift, natural lengths)."""


class Pantograph(ABC):
    """One pantograph variant behind one interface (module docstring). Subclasses set the
    class attributes and implement every abstract method with the same signature."""

    name: str
    """The variant's name in settings and outputs (``--variant``)."""
    coordinates: tuple
    """Names of the coordinates q_p, in order (the module's index constants follow it)."""
    contact_coords: tuple
    """Coordinate index of contact i's point (its height), one per contact."""
    pitch_coord: int | None
    """Coordinate index of the panhead pitch φ4, or None (no pitch: recorded as 0)."""
    design_type: type
    """The :class:`DesignRecord` subclass of ``Model.design``."""
    uplift_fields: tuple
    """(full, touch): the design fields of the working uplift and of the uplift at touch
    (T0, T0_touch [N m] or F_up, F_touch [N]); :meth:`uplift` ramps between them."""
    stability_fields: tuple
    """Design fields the stability limit depends on most (``stability.extreme_instances``)."""
    acc_flops: int
    """Counted flops of one evaluation of the kernel acceleration piece (``bench/flops.py``)."""

    @property
    def n_coords(self) -> int:
        return len(self.coordinates)

    @property
    def n_contacts(self) -> int:
        return len(self.contact_coords)

    @cached_property
    def contact_index(self):
        """``q[:, contact_index]`` are the contact-point coordinates (N, k): a slice (a view)
        when they are consecutive, else an index array."""
        c = tuple(self.contact_coords)
        if c == tuple(range(c[0], c[0] + len(c))):
            return slice(c[0], c[0] + len(c))
        return np.asarray(c)

    def uplift(self, design: DesignRecord, ramp) -> np.ndarray:
        """Uplift (T0 [N m] or F_up [N]) at share ``ramp`` of the raise: touch + ramp (full − touch), (N,)."""
        full, touch = (getattr(design, n) for n in self.uplift_fields)
        return touch + ramp * (full - touch)

    @abstractmethod
    def build_body(self, params: Parameters) -> PantographBody:
        """The constant data shared by every instance (masses, joints, springs)."""

    @abstractmethod
    def contact_offsets(self, specs) -> np.ndarray:
        """Contact positions relative to the reference point [m], (N, k), of resolved specs."""

    @abstractmethod
    def contact_reach(self, l0: float) -> float:
        """Largest distance [m] of a contact from the reference point at strip half-spacing l0."""

    @abstractmethod
    def equilibrium(self, body: PantographBody, problem: StaticProblem) -> PantographStatics:
        """The static start (SPEC §2.4) and the design record."""

    @abstractmethod
    def accelerations(self, body: PantographBody, design: DesignRecord, q: np.ndarray, v: np.ndarray,
                      force: np.ndarray, friction: np.ndarray, uplift: np.ndarray) -> np.ndarray:
        """q̈_p (N, n_p) for coordinates q, velocities v (N, n_p), contact forces F and
        friction forces μF (N, k) [N] and the uplift (N,) [N m or N] of :meth:`uplift`
        (a pantograph without friction moments ignores ``friction``)."""

    @abstractmethod
    def body_slots(self, base: int):
        """Slots of the body constants in the kernels' run vector, from ``base`` on; ``.width``
        is the run vector's length."""

    @abstractmethod
    def body_constants(self, body: PantographBody) -> np.ndarray:
        """The body constants in the order of :meth:`body_slots` (length ``width − base``)."""

    @abstractmethod
    def kernel_constants(self, body: PantographBody) -> dict:
        """Compile-time constants the pantograph adds to the kernels (plain ints, floats, lists)."""

    @abstractmethod
    def make_acc_piece(self, c: dict, kt, uplift):
        """``acc(g, t, q, v, F, fr, des, run)``: the ``ti.func`` of q̈_p ((n_p, W)) for the
        compile-time constants ``c``, kernel types ``kt`` and the kernels' ``uplift`` piece."""

    @abstractmethod
    def make_offset_piece(self, kt):
        """``offset(i, des, g)``: the ``ti.func`` of contact i's offset from the reference [m]
        (the kernel twin of :meth:`contact_offsets`)."""

    @abstractmethod
    def describe(self, design: DesignRecord, i: int) -> str:
        """What the stability message names of instance i's design ("kb = … N/m, " or "")."""
