"""When an instance has diverged: one criterion for every ensemble engine (docs/scheme.md).

After each step both ensemble engines test the new state of every instance (the numpy
engine with :func:`diverged`, the Taichi kernel with its twin in
``taichi_kernels/step.py``); a failing instance is flagged with the index of that step,
stops, and comes back with ``status == "diverged"`` while the others finish.

The bounds are modelling choices, not tolerances: each lies orders of magnitude outside
any state a pantograph on a rigid line reaches (typical values measured on the default
adverse run at 120 km/h), so an instance that crosses one has blown up (an unstable dt run
with ``EngineConfig(check_stability=False)``, a design far outside the certified range),
never one that was merely far from nominal. An exponentially growing instability crosses
them all within a few steps of each other; which one trips first does not matter.

Every comparison is written ``not (|x| <= bound)``, so NaN and ±inf fail it too.
"""
from __future__ import annotations

import numpy as np

MAX_PANTOGRAPH_COORDINATE = 100.0
"""|q_p| bound [m for positions and heights, rad for angles]. The frame is about 2 m long
and its coordinates stay within 3 m / 3 rad of pivot A (largest |q_p| in the adverse run:
2.75, the upper-arm angle); 100 m is far off the line, 100 rad sixteen turns."""

MAX_PANTOGRAPH_VELOCITY = 1e3
"""|q̇_p| bound [m/s, rad/s]. Largest in the adverse run: 0.72 rad/s (pitch), 0.12 m/s
(strips); 1 km/s is thirty times the train's speed."""

MAX_WIRE_DISPLACEMENT = 1.0
"""|q_c| bound on the beam's displacement dofs (every node; not the slopes) [m]. The rigid
line sags and deflects by millimetres to a centimetre (largest |q_c| in the adverse run:
9.7 mm); 1 m puts the wire on the roof of the train."""

# The contact-force bound is EngineConfig.divergence_force [N] (default 1e5: a thousand
# times the static 110–120 N; the largest strip force in the paper's studies is ~190 N).


def diverged(qp: np.ndarray, vp: np.ndarray, qc: np.ndarray, force: np.ndarray,
             force_limit: float) -> np.ndarray:
    """(N,) bool: the state after a step has left the bounds above.

    ``qp``, ``vp`` (N, n_p) pantograph coordinates and velocities; ``qc`` (N, n_dof) beam
    coordinates (Hermite: displacement, slope per node); ``force`` (N, k) the step's
    stage-2 contact forces [N]; ``force_limit`` [N] (``EngineConfig.divergence_force``).
    """
    ok = (np.all(np.abs(qp) <= MAX_PANTOGRAPH_COORDINATE, axis=1)
          & np.all(np.abs(vp) <= MAX_PANTOGRAPH_VELOCITY, axis=1)
          & np.all(np.abs(qc[:, 0::2]) <= MAX_WIRE_DISPLACEMENT, axis=1)
          & np.all(np.abs(force) <= force_limit, axis=1))
    return ~ok


def reason(t: float, dt: float) -> str:
    """The ``Result.meta["divergence"]`` text of an instance flagged at time t [s]."""
    return f"diverged at t = {t:.6f} s (dt = {dt:g} s)"
