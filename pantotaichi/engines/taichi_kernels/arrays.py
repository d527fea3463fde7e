"""The kernel-array bundle: every ndarray the Taichi kernels take, declared once.

:data:`KERNEL_ARRAYS` is the one declaration. Each :class:`KernelArray` names an array, its
kind (lanes of W reals, plain reals, i32), its number of dimensions, the kernels that take it
and how it is filled from the run's inputs (:class:`ArraySources`). From it come

- the kernel parameters: :func:`argpack_type` is the ``ti.types.argpack`` of a kernel's
  arrays, in declaration order (``kernels.py``: ``advance(a: …, launch: …)``); the kernel
  pieces read ``a.qc``, ``a.out``, … by name and pass the bundle on as one ``ti.template()``;
- the allocation: :func:`allocate` fills and converts every array of a kernel
  (``taichi_engine.py``); nothing else lists the arrays or their order.

The scalar parameters of a launch are named too (:class:`Launch`, passed as a
``ti.types.argpack`` of scalars: the pieces read ``launch.dt``, ``launch.record``; a
``ti.types.struct`` kernel argument would be copied into kernel-scope variables that Taichi
hands to the parallel loop through its global temporaries, reloaded after every ndarray store). No value
stands in for a meaning: ``record`` says whether samples are written, and an instance's
divergence is ``alive[slot] == 0`` with the step it failed at in ``failed_step[slot]``.

Taichi-free at import (as ``layout.py``): the Taichi types are built inside the functions.
"""
from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ...model import banded
from .layout import LaneSlots, OutputRow, design_matrix, element_cells, run_vector

LANES, REAL, INT = "lanes", "real", "int"
"""Kinds of kernel arrays: ``LANES`` an ndarray (n_groups, m) of lane vectors (W reals, the W
instances of lane group g, ``lanes.py``), filled from per-instance rows (N, m) by
:meth:`LaneSlots.to_lanes`; ``REAL`` an ndarray of reals (f64 | f32) and ``INT`` of i32,
filled as given (per slot, per lane group, or shared)."""


def support_groups(model):
    """The distinct support factors and each instance's group index into them (the one
    numbering of the beam factors and of the lane slots)."""
    return np.unique(model.support_factor, return_inverse=True)


def beam_factors(model, dt: float) -> dict:
    """Banded K and the Cholesky factors of S = M + h/2 C + h²/4 K per support-factor group
    (h = ``dt`` [s]) and of M, in scipy's lower band form (``beam.py``) with 1/L_jj on the
    diagonal row (the kernels multiply): ``kband``, ``sfac`` (n_factors, 4, n_dof), ``mband``,
    ``mfac`` (1, 4, n_dof)."""
    line = model.line
    factors, _group = support_groups(model)
    kband = np.stack([line.stiffness_band(f) for f in factors])
    sfac = np.stack([banded.cholesky(line.mass_band + dt / 2 * line.damping_band(f) + dt**2 / 4 * line.stiffness_band(f))
                     for f in factors])
    mfac = banded.cholesky(line.mass_band)[None]
    sfac[:, 0], mfac[:, 0] = 1.0 / sfac[:, 0], 1.0 / mfac[:, 0]
    return {"kband": kband, "sfac": sfac, "mband": line.mass_band[None], "mfac": mfac}


@dataclass(frozen=True)
class ArraySources:
    """What the kernel arrays are filled from: the ``model``, the start ``state`` (q_p, q̇_p,
    q_c, q̇_c) per instance ((N, n_p) and (N, n_dof)), the instances' lane ``slots``, the time
    step ``dt`` [s] (beam factors) and the room for ``n_rec`` output rows and ``n_snap`` beam
    snapshots per slot of one launch."""

    model: object
    state: tuple
    slots: LaneSlots
    dt: float
    n_rec: int = 1
    n_snap: int = 1

    @functools.cached_property
    def beam(self) -> dict:
        return beam_factors(self.model, self.dt)

    @property
    def n_slots(self) -> int:
        """Lane slots (instances, plus the padding of partly filled lane groups)."""
        return len(self.slots.slots)

    def per_slot(self, a) -> np.ndarray:
        """Per-instance rows in slot order (one row per lane slot)."""
        return np.asarray(a)[self.slots.slots]


@dataclass(frozen=True)
class KernelArray:
    """One ndarray parameter of the kernels: ``name`` (the member the pieces read, ``a.name``),
    ``kind`` (:data:`LANES` | :data:`REAL` | :data:`INT`), ``ndim`` (of the kernel ndarray),
    the ``kernels`` that take it, ``fill`` (its contents from :class:`ArraySources`:
    per-instance rows for ``LANES``) and ``doc`` (meaning, units, shape)."""

    name: str
    kind: str
    ndim: int
    kernels: tuple
    fill: Callable
    doc: str


_BOTH, _ADV, _EVAL = ("advance", "evaluate"), ("advance",), ("evaluate",)

KERNEL_ARRAYS = (
    KernelArray("qp", LANES, 2, _BOTH, lambda s: s.state[0], "pantograph coordinates q_p (n_groups, n_p)"),
    KernelArray("vp", LANES, 2, _BOTH, lambda s: s.state[1], "pantograph velocities q̇_p (n_groups, n_p)"),
    KernelArray("qc", LANES, 2, _BOTH, lambda s: s.state[2], "beam dofs q_c [m, rad] (n_groups, n_dof)"),
    KernelArray("vc", LANES, 2, _BOTH, lambda s: s.state[3], "beam dof rates q̇_c (n_groups, n_dof)"),
    KernelArray("qc0", LANES, 2, _ADV, lambda s: s.model.qc0, "beam rest state q_c0 (sag reference)"),
    KernelArray("w", LANES, 2, _ADV, lambda s: np.zeros_like(s.model.qc0),
                "scratch: the argument of K in the implicit beam stage"),
    KernelArray("x", LANES, 2, _ADV, lambda s: np.zeros_like(s.model.qc0),
                "scratch: right-hand side and solution of the banded solves"),
    KernelArray("des", LANES, 2, _BOTH, lambda s: design_matrix(s.model),
                "design matrix (n_groups, width), columns of layout.DESIGN"),
    KernelArray("mu", REAL, 2, _BOTH, lambda s: s.per_slot(s.model.mu),
                "friction coefficient μ(s) sampled at model.mu_spacing, per slot"),
    KernelArray("rough", REAL, 2, _BOTH, lambda s: s.per_slot(s.model.roughness),
                "height irregularity r(s) [m], per slot"),
    KernelArray("group", INT, 1, _ADV, lambda s: s.slots.group, "support-factor group of each lane group"),
    KernelArray("sfac", REAL, 3, _ADV, lambda s: s.beam["sfac"], "factor of S per support group (beam_factors)"),
    KernelArray("kband", REAL, 3, _ADV, lambda s: s.beam["kband"], "banded K per support group"),
    KernelArray("mband", REAL, 3, _ADV, lambda s: s.beam["mband"], "banded M"),
    KernelArray("mfac", REAL, 3, _ADV, lambda s: s.beam["mfac"], "factor of M"),
    KernelArray("alive", INT, 1, _ADV, lambda s: np.ones(s.n_slots, np.int32),
                "1 while the instance of a slot steps, 0 once it failed the divergence test"),
    KernelArray("failed_step", INT, 1, _ADV, lambda s: np.zeros(s.n_slots, np.int32),
                "index k of the step whose result failed the test (where alive == 0): the "
                "failure time is t_start + (k + 1) dt"),
    KernelArray("out", REAL, 3, _ADV, lambda s: np.zeros((s.n_slots, s.n_rec, OutputRow(s.model.n_contacts).width)),
                "sample rows of one launch (n_slots, n_rec, width), layout.OutputRow"),
    KernelArray("snap", REAL, 3, _ADV, lambda s: np.zeros((s.n_slots, s.n_snap, s.model.line.n_dof // 2)),
                "beam snapshots of one launch: wire displacement per node [m] (n_slots, n_snap, n_nodes)"),
    KernelArray("node_x", REAL, 1, _BOTH, lambda s: s.model.line.node_x, "node positions x_n [m] (n_nodes,)"),
    KernelArray("elem_len", REAL, 1, _BOTH, lambda s: s.model.line.element_lengths,
                "element lengths L_e [m] (n_elements,)"),
    KernelArray("cell_element", INT, 1, _BOTH, lambda s: element_cells(s.model.line)[1],
                "element at the start of each search cell (n_cells,), layout.element_cells"),
    KernelArray("run", REAL, 1, _BOTH, lambda s: run_vector(s.model), "run vector, slots of layout.Run / BodySlots"),
    KernelArray("acc", LANES, 2, _EVAL, lambda s: np.zeros_like(s.state[0]), "out: q̈_p (n_groups, n_p)"),
    KernelArray("force", LANES, 2, _EVAL, lambda s: np.zeros((len(s.state[0]), s.model.n_contacts)),
                "out: contact forces F [N] (n_groups, k)"),
    KernelArray("load", LANES, 2, _EVAL, lambda s: np.zeros_like(s.state[2]), "out: beam loads Q_c (n_groups, n_dof)"),
)


def arrays_of(kernel: str) -> tuple:
    """The :class:`KernelArray` s of ``kernel`` ("advance" | "evaluate"), in declaration order."""
    return tuple(a for a in KERNEL_ARRAYS if kernel in a.kernels)


def argpack_type(kernel: str, kt):
    """``ti.types.argpack`` of ``kernel``'s arrays for the kernel types ``kt``
    (``typedefs.kernel_types``: precision, lane width)."""
    import taichi as ti
    dtype = {LANES: kt.lane, REAL: kt.real, INT: ti.i32}
    return ti.types.argpack(**{a.name: ti.types.ndarray(dtype=dtype[a.kind], ndim=a.ndim)
                               for a in arrays_of(kernel)})


def allocate(kernel: str, sources: ArraySources, real) -> dict:
    """Every ndarray of ``kernel`` filled from ``sources``: {name: ti.ndarray}, in declaration
    order, reals in the precision ``real`` (ti.f64 | ti.f32)."""
    import taichi as ti
    np_real = np.float64 if real == ti.f64 else np.float32
    out = {}
    for a in arrays_of(kernel):
        data = np.asarray(a.fill(sources))
        if data.ndim != a.ndim:
            raise ValueError(f"kernel array {a.name!r}: filled with shape {data.shape}, declared ndim {a.ndim}")
        if a.kind == LANES:
            data = sources.slots.to_lanes(data)      # (n_groups, m, W)
            nd = ti.Vector.ndarray(data.shape[2], real, shape=data.shape[:2])
        else:
            nd = ti.ndarray(dtype=real if a.kind == REAL else ti.i32, shape=data.shape)
        nd.from_numpy(data.astype(np.int32 if a.kind == INT else np_real))
        out[a.name] = nd
    return out


@dataclass(frozen=True, kw_only=True)
class Launch:
    """The scalar parameters of one ``advance`` launch (a ``ti.types.argpack``, :func:`launch_type`)."""

    n_steps: int
    """Steps of this launch."""
    step0: int
    """Index of its first step, counted from the run's start."""
    t_start: float
    """Start time of the run [s]; step k starts at t_start + k dt."""
    dt: float
    """Time step h [s]."""
    stride: int
    """Iterations of the parallel loop per lane group (``kernels.advance``; 1 on a GPU)."""
    record: bool = False
    """Write a sample row every ``rec_every`` steps (False: advance only)."""
    rec_every: int = 1
    """Steps per output sample."""
    sample0: int = 0
    """Index of the sample in row 0 of ``out`` (samples counted from the run's start)."""
    snapshot: bool = False
    """Write a beam snapshot every ``snap_every`` samples."""
    snap_every: int = 1
    """Samples per beam snapshot."""
    snap0: int = 0
    """Index of the snapshot in row 0 of ``snap``."""

    def values(self) -> dict:
        """Field values as the launch argpack takes them (flags as 0 | 1)."""
        return {k: int(v) if isinstance(v, bool) else v for k, v in dataclasses.asdict(self).items()}


def launch_type(kt):
    """``ti.types.argpack`` of :class:`Launch` (ints and flags i32, times ``kt.real``). An
    argpack's scalars are read inside the kernel's parallel loop like positional scalar
    arguments (Taichi 1.7.4: a struct argument goes through global temporaries, which LLVM
    reloads after every store to an ndarray: docs/benchmarks.md, issue 15 wave 3)."""
    import taichi as ti
    kinds = {"int": ti.i32, "bool": ti.i32, "float": kt.real}
    return ti.types.argpack(**{f.name: kinds[f.type] for f in dataclasses.fields(Launch)})
