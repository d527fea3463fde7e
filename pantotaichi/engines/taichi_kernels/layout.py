"""Layouts of the arrays the Taichi kernels share with their driver (``taichi_engine.py``).

The one home of: the columns of the per-instance design matrix (one set per pantograph
variant), the slots of the run-protocol vector, the columns of an output row (one
recorded sample of one instance), and which instance runs in which lane of which lane
group (:class:`LaneSlots`). Plain Python ints and numpy, so the kernels take the columns as
compile-time constants; no Taichi import here.
"""
from __future__ import annotations

import numpy as np

from ..common import CHANNELS


class MultibodyDesign:
    """Columns of the multibody design matrix (N, WIDTH): speed [m/s] and ``model.design``."""

    FIELDS = ("speed", "l0", "lk", "kb", "cb", "F0s", "T0", "T0_touch", "phi1_ref")
    SPEED, L0, LK, KB, CB, F0S, T0, T0_TOUCH, PHI1_REF = range(len(FIELDS))
    WIDTH = len(FIELDS)


class LumpedDesign:
    """Columns of the lumped design matrix: speed, natural lengths e1–e3 [m], uplift forces
    F_up (full) and F_touch (start of the raise) [N]."""

    FIELDS = ("speed", "e1", "e2", "e3", "F_up", "F_touch")
    SPEED, E1, E2, E3, F_UP, F_TOUCH = range(len(FIELDS))
    WIDTH = len(FIELDS)


DESIGN = {"multibody": MultibodyDesign, "lumped": LumpedDesign}


def design_matrix(model) -> np.ndarray:
    """Per-instance kernel inputs (N, WIDTH) in the columns of ``DESIGN[model.variant]``."""
    cols = DESIGN[model.variant]
    out = np.zeros((model.n_instances, cols.WIDTH))
    for j, name in enumerate(cols.FIELDS):
        out[:, j] = model.speed if name == "speed" else model.design[name]
    return out


class Run:
    """Slots of the run vector (shared by the ensemble): the run protocol in the first
    ``WIDTH`` slots, then the pantograph's body constants (:class:`BodySlots`) — runtime
    values, not compile-time constants, so another pantograph (masses, kr, drive, lumped
    chain) reuses a compiled kernel."""

    S0, T_RUN, RAISE_TIME, RAISING, ELEMENT_LENGTH = range(5)
    WIDTH = 5


class BodySlots:
    """Slots of the body constants in the run vector, after the :class:`Run` slots.

    multibody (``model.body``, SPEC §2.1): ``inv_mass + j`` 1/M_jj [1/kg or 1/(kg m²)] and
    ``weight + j`` the gravity load Q_g,j [N or N m] for each of the n_p coordinates, then the
    strip thickness b_s [m], balance-linkage kr [N m/rad], pitch damping c_φ [N m s/rad],
    reference pitch φ40 [rad], drive stiffness [N m/rad] and damping [N m s/rad].
    lumped (``model/lumped.py``): masses [kg], stiffnesses [N/m], dampings [N s/m] of the three
    stages."""

    def __init__(self, variant: str, n_p: int):
        base = Run.WIDTH
        if variant == "multibody":
            self.inv_mass, self.weight = base, base + n_p
            (self.bs, self.kr, self.cphi, self.phi40, self.drive_k,
             self.drive_c) = range(base + 2 * n_p, base + 2 * n_p + 6)
            self.width = base + 2 * n_p + 6
        else:
            self.mass, self.stiffness, self.damping = base, base + 3, base + 6
            self.width = base + 9


def run_vector(model) -> np.ndarray:
    """[s0 [m], t_run [s], raise_time [s], 1 if the run starts with the raise else 0,
    element length [m]] in the slots of :class:`Run`, then the body constants in those of
    :class:`BodySlots`."""
    tl = model.timeline
    b = model.body
    slots = BodySlots(model.variant, model.n_coords)
    out = np.zeros(slots.width)
    out[Run.S0], out[Run.T_RUN], out[Run.RAISE_TIME] = model.s0, tl.t_run, tl.raise_time
    out[Run.RAISING] = 1.0 if tl.start == "raise" else 0.0
    out[Run.ELEMENT_LENGTH] = model.line.element_length
    if model.variant == "multibody":
        pp, n_p = b.params, model.n_coords
        # 1/m in double precision, as the kernel's constants were (bitwise the same products)
        out[slots.inv_mass:slots.inv_mass + n_p] = [1.0 / float(m) for m in b.mass]
        out[slots.weight:slots.weight + n_p] = [float(w) for w in b.weight]
        out[[slots.bs, slots.kr, slots.cphi, slots.phi40, slots.drive_k, slots.drive_c]] = (
            pp.strip_thickness, pp.pitch_stiffness, pp.pitch_damping, pp.pitch_reference,
            pp.drive_stiffness, pp.drive_damping)
    else:
        out[slots.mass:slots.mass + 3] = b.mass
        out[slots.stiffness:slots.stiffness + 3] = b.stiffness
        out[slots.damping:slots.damping + 3] = b.damping
    return out


class OutputRow:
    """Columns of one output row of the ``advance`` kernel: the channels of
    :data:`~pantotaichi.engines.common.CHANNELS` in that order, for ``k`` contacts:
    strip force F_i [N] at ``strip_force + i``, pitch φ4 [rad] (0 for the lumped variant)
    at ``pitch``, strip height y_s,i [m] at ``strip_height + i``, contact position s_i [m]
    at ``contact_position + i``, friction coefficient μ_i at ``friction + i``."""

    def __init__(self, n_contacts: int):
        k = n_contacts
        self.n_contacts = k
        self.strip_force = 0
        self.pitch = k
        self.strip_height = k + 1
        self.contact_position = 2 * k + 1
        self.friction = 3 * k + 1
        self.width = 4 * k + 1

    def columns(self, channel: str):
        """Column (pitch) or slice of columns (per-contact channels) of ``channel``."""
        start = getattr(self, channel)
        return start if channel == "pitch" else slice(start, start + self.n_contacts)

    def append_rows(self, out: np.ndarray, rec: dict) -> None:
        """Append each row of ``out`` (N, n_rows, width) to the per-sample lists ``rec[channel]``."""
        for r in range(out.shape[1]):
            for name in CHANNELS:
                rec[name].append(out[:, r, self.columns(name)])


class LaneSlots:
    """Instances in lane groups of W (``lanes.py``): slot ``g W + l`` is lane l of group g.

    Instances are sorted (stably) by support-factor group and every group is padded up to a
    multiple of W with copies of its last instance, so all lanes of a lane group share the
    beam factors; padding lanes run and their outputs are dropped. W = 1 is one instance per
    slot (no padding). ``order`` (a permutation of the instances, applied before grouping)
    puts instances into chosen lanes (the lane-position tests).

    ``slots`` (n_slots,): the instance of each slot; ``group`` (n_groups,) i32: the support
    group of each lane group; ``first`` (N,): the slot whose results an instance returns.
    """

    def __init__(self, support_group: np.ndarray, lanes: int, order=None):
        support_group = np.asarray(support_group)
        n, self.lanes = len(support_group), int(lanes)
        order = np.arange(n) if order is None else np.asarray(order)
        slots, group = [], []
        for gi in np.unique(support_group):
            idx = order[support_group[order] == gi]
            idx = np.concatenate([idx, np.repeat(idx[-1], (-len(idx)) % self.lanes)])
            slots.append(idx)
            group += [gi] * (len(idx) // self.lanes)
        self.slots = np.concatenate(slots)
        self.group = np.asarray(group, np.int32)
        self.first = np.unique(self.slots, return_index=True)[1]    # every instance has a slot

    @property
    def n_groups(self) -> int:
        return len(self.group)

    def to_lanes(self, a: np.ndarray) -> np.ndarray:
        """Per-instance rows (N, m) → lane-group array (n_groups, m, W): ``[g, j, l]`` is
        column j of the instance in slot g W + l."""
        a = np.asarray(a)[self.slots]
        return np.ascontiguousarray(a.reshape(self.n_groups, self.lanes, -1).transpose(0, 2, 1))

    def from_lanes(self, arr: np.ndarray) -> np.ndarray:
        """Inverse of :meth:`to_lanes`: (n_groups, m, W) → per-instance rows (N, m)."""
        return np.asarray(arr).transpose(0, 2, 1).reshape(len(self.slots), -1)[self.first]
