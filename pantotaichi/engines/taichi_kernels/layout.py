"""Layouts of the arrays the Taichi kernels share with their driver (``taichi_engine.py``).

The one home of: the per-instance design matrix (its columns come from the pantograph's
design record, ``model/pantograph.DesignColumns``), the slots of the run-protocol vector
(then the pantograph's body constants, ``Pantograph.body_slots``), the columns of an output
row (one recorded sample of one instance), and which instance runs in which lane of which
lane group (:class:`LaneSlots`). Plain Python ints and numpy, so the kernels take the
columns as compile-time constants; no Taichi import here.
"""
from __future__ import annotations

import numpy as np

from ..common import CHANNELS


def design_matrix(model) -> np.ndarray:
    """Per-instance kernel inputs (N, width) in the columns of the pantograph's design record
    (``model.pantograph.design_type.columns()``: speed, then the record's fields)."""
    return model.design.matrix(model.speed)


class Run:
    """Slots of the run vector (shared by the ensemble): the run protocol in the first
    ``WIDTH`` slots, then the pantograph's body constants (:func:`body_slots`) — runtime
    values, not compile-time constants, so another pantograph (masses, kr, drive, lumped
    chain) reuses a compiled kernel."""

    S0, T_RUN, RAISE_TIME, RAISING, ELEMENT_LENGTH = range(5)
    WIDTH = 5


def body_slots(pantograph):
    """The slots of ``pantograph``'s body constants in the run vector, after the :class:`Run`
    slots (``Pantograph.body_slots``; ``.width`` is the run vector's length)."""
    return pantograph.body_slots(Run.WIDTH)


def run_vector(model) -> np.ndarray:
    """[s0 [m], t_run [s], raise_time [s], 1 if the run starts with the raise else 0,
    element length [m]] in the slots of :class:`Run`, then the pantograph's body constants
    in those of :func:`body_slots`."""
    tl = model.timeline
    out = np.zeros(body_slots(model.pantograph).width)
    out[Run.S0], out[Run.T_RUN], out[Run.RAISE_TIME] = model.s0, tl.t_run, tl.raise_time
    out[Run.RAISING] = 1.0 if tl.start == "raise" else 0.0
    out[Run.ELEMENT_LENGTH] = model.line.element_length
    out[Run.WIDTH:] = model.pantograph.body_constants(model.body)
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
