"""Layouts of the arrays the Taichi kernels share with their driver (``taichi_engine.py``).

The one home of: the per-instance design matrix (its columns come from the pantograph's
design record, ``model/pantograph.DesignColumns``), the slots of the run-protocol vector
(then the pantograph's body constants, ``Pantograph.body_slots``), the columns of an output
row (one recorded sample of one instance), the contact search's cell table, and which
instance runs in which lane of which lane group (:class:`LaneSlots`). Plain Python ints and
numpy, so the kernels take the columns as compile-time constants; no Taichi import here.
"""
from __future__ import annotations

import numpy as np

from ...model.beam import locate_nodes
from ..common import CHANNELS


def design_matrix(model) -> np.ndarray:
    """Per-instance kernel inputs (N, width) in the columns of the pantograph's design record
    (``model.pantograph.design_type.columns()``: speed, then the record's fields)."""
    return model.design.matrix(model.speed)


class Run:
    """Slots of the run vector (shared by the ensemble): the run protocol and the line's
    constants in the first ``WIDTH`` slots, then the pantograph's body constants
    (:func:`body_slots`) — runtime values, not compile-time constants, so another line
    (length, spans, elements per span, supports, joints, wire height, Rayleigh factors),
    contact stiffness or pantograph (masses, kr, drive, lumped chain) reuses a compiled
    kernel. The mesh itself (node count, element lengths, support and joint masses) lives in
    the kernel arrays (``arrays.py``)."""

    (S0, T_RUN, RAISE_TIME, RAISING, ELEMENT_LENGTH, UNIFORM_MESH, CELL_LENGTH, WIRE_HEIGHT, CONTACT_STIFFNESS,
     CONTACT_DAMPING, RAYLEIGH_ALPHA, RAYLEIGH_BETA, SAMPLE_SPACING) = range(13)
    WIDTH = 13


def body_slots(pantograph):
    """The slots of ``pantograph``'s body constants in the run vector, after the :class:`Run`
    slots (``Pantograph.body_slots``; ``.width`` is the run vector's length)."""
    return pantograph.body_slots(Run.WIDTH)


def element_cells(line) -> tuple:
    """The index table of the contact search on a mesh of unequal elements
    (``contact.make_locate``): the cell length h [m] (the shortest element, so a cell meets
    at most two elements) and, for each cell [c h, (c + 1) h) of the line, the element that
    holds its start c h (i32, (n_cells,))."""
    h = float(np.min(line.element_lengths))
    n_cells = int(np.floor(line.length / h)) + 1
    return h, locate_nodes(np.arange(n_cells) * h, line.node_x)[0].astype(np.int32)


def run_vector(model) -> np.ndarray:
    """The slots of :class:`Run`: s0 [m], t_run [s], raise_time [s], 1 if the run starts with
    the raise else 0, the element length L_e [m] (uniform mesh; else the longest), 1 for a
    uniform mesh else 0, the search-cell length [m] (:func:`element_cells`), the wire height
    [m], the contact stiffness K_j [N/m] and damping c_j [N s/m], Rayleigh α [1/s] and β [s],
    the spacing of the μ and roughness samples [m]; then the pantograph's body constants in
    the slots of :func:`body_slots`."""
    tl, line, contact = model.timeline, model.line, model.params.contact
    out = np.zeros(body_slots(model.pantograph).width)
    out[Run.S0], out[Run.T_RUN], out[Run.RAISE_TIME] = model.s0, tl.t_run, tl.raise_time
    out[Run.RAISING] = 1.0 if tl.start == "raise" else 0.0
    out[Run.ELEMENT_LENGTH] = line.element_length
    out[Run.UNIFORM_MESH] = 1.0 if line.uniform else 0.0
    out[Run.CELL_LENGTH] = element_cells(line)[0]
    out[Run.WIRE_HEIGHT] = line.params.wire_height
    out[Run.CONTACT_STIFFNESS], out[Run.CONTACT_DAMPING] = contact.stiffness, contact.damping
    out[Run.RAYLEIGH_ALPHA], out[Run.RAYLEIGH_BETA] = line.params.rayleigh_alpha, line.params.rayleigh_beta
    out[Run.SAMPLE_SPACING] = model.mu_spacing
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
