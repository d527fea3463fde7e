"""The calibration method: a space-filling scan, a local refinement, profiles (docs/calibration.md).

1. *Scan*: the starting point (clipped to the bounds) alone first — a start that cannot be
   run fails before the scan — then ``n_scan`` points of a scrambled Sobol sequence
   (``scipy.stats.qmc``) in the unit box of the free parameters (log axes where asked) as
   one batch (as few launches as :mod:`.batching` allows).
2. *Refinement*: the batched coordinate search of :mod:`pantotaichi.studies.search` in the
   unit box (r = u − 0.5, bound 0.5) from the best scanned point, steps from half the scan's
   spacing n_scan^(−1/d), halved ``refine_steps − 1`` times; each pass (± one step along
   every axis, and along both axes of every pair unless ``diagonals`` is off:
   :func:`axis_and_diagonal_moves`) is one batch; a pass is accepted when J drops by more
   than 1e-4.
3. *Profiles*: for each free parameter a 1-D line scan through the optimum (the others held),
   ``profile_points`` points across its bounds, all in one batch; the *identified range* is
   the run of that line scan around the optimum where J stays within ``profile_tolerance``
   of J* (the others held); the lower envelope of every evaluated point projected on the
   axis gives the same with the others free (:meth:`.CalibrationResult.identified`).
"""
from __future__ import annotations

import math
import time

import numpy as np
from scipy.stats import qmc

from ..studies.search import candidates, coordinate_search
from .evaluate import Evaluator, point_key
from .result import CalibrationResult

SEARCH_THRESHOLD = 1e-4


def sobol_points(n: int, d: int, seed: int) -> np.ndarray:
    """(n, d) points of a scrambled Sobol sequence in [0, 1)^d (the first n of 2^m)."""
    m = int(math.ceil(math.log2(max(n, 1))))
    return qmc.Sobol(d, scramble=True, seed=seed).random_base2(m)[:n]


def axis_and_diagonal_moves(x, step: float, bound: float) -> list:
    """The coordinate search's ± step along each axis, then ± step along both axes of every
    pair (x_i ± h, x_j ± h): a pass can follow a diagonal valley, where two parameters trade
    against each other, which axis moves alone cannot (they step out of the valley)."""
    out = candidates(x, step, bound)
    x = np.asarray(x, float)
    here = point_key(x)
    for i in range(len(x)):
        for j in range(i + 1, len(x)):
            for si, sj in ((1, 1), (-1, -1), (1, -1), (-1, 1)):
                c = x.copy()
                c[i], c[j] = np.clip(c[i] + si * step, -bound, bound), np.clip(c[j] + sj * step, -bound, bound)
                c = point_key(c)
                if c != here and c not in out:
                    out.append(c)
    return out


def calibrate(setup, progress=None, log=None) -> CalibrationResult:
    """Run the calibration of ``setup`` (a :class:`~.setup.CalibrationSetup`); see the module doc.

    ``progress(phase, done, total)`` per block of engine steps; ``log(message)`` once per phase.
    """
    setup.validate()
    say = log or (lambda msg: None)
    t0 = time.perf_counter()
    ev = Evaluator(setup, progress)
    free, obj = setup.free, setup.objective
    start_x = tuple(min(max(f.start_value(setup.start.params), f.lo), f.hi) for f in free)
    start = ev.evaluate([tuple(f.unit_coordinate(x) for f, x in zip(free, start_x))], "start", [start_x])[0]
    if start.status.startswith("invalid") or start.status.startswith("unstable"):
        raise ValueError(f"the starting parameters cannot be run: {start.status}")
    scan = ev.evaluate([tuple(u) for u in sobol_points(setup.n_scan, len(free), setup.scan_seed)], "scan")
    best = min([start] + scan, key=lambda c: c.J(obj))
    say(f"scan: {len(scan)} candidates, best {obj} J = {_pct(best.J(obj))} at {_values(free, best.values)}")
    search = None
    if setup.refine and setup.refine_steps > 0 and math.isfinite(best.J(obj)):
        search = _refine(setup, ev, best)
        best = ev.evaluate([tuple(r + 0.5 for r in search.r)], "refine")[0]
        say(f"refinement: {search.n_evaluations} evaluations, J = {_pct(best.J(obj))} at {_values(free, best.values)}")
    profiles = _profiles(setup, ev, best) if setup.profile_points else []
    overall = min(ev.order, key=lambda c: c.J(obj))
    if overall.J(obj) < best.J(obj) - SEARCH_THRESHOLD:
        say(f"a {overall.phase} point has a lower J ({_pct(overall.J(obj))}): reported as the optimum")
        best = overall
    for f, u in zip(free, best.u):
        if u <= 1e-9 or u >= 1 - 1e-9:
            say(f"{f.name}: the optimum lies on the {'lower' if u <= 1e-9 else 'upper'} bound; widen the bounds")
    return CalibrationResult.assemble(setup, ev, start, scan, search, best, profiles, wall_s=time.perf_counter() - t0)


def _refine(setup, ev: Evaluator, best):
    passes = {"n": 0}

    def evaluate_batch(rs):
        passes["n"] += 1
        cands = ev.evaluate([tuple(float(v) + 0.5 for v in r) for r in rs], f"refine pass {passes['n']}")
        return [c.J(setup.objective) for c in cands]

    x0 = point_key([min(max(v - 0.5, -0.5), 0.5) for v in best.u])
    ev.remember([v + 0.5 for v in x0], best)      # x0 is the best point, whatever the round-off
    moves = axis_and_diagonal_moves if setup.diagonals else candidates
    return coordinate_search(evaluate_batch, n_dim=len(setup.free), x0=x0, steps=setup.refine_step_sizes(),
                             bound=0.5, max_passes=setup.refine_passes, threshold=SEARCH_THRESHOLD, moves=moves)


def _profiles(setup, ev: Evaluator, best) -> list:
    """One line scan per free parameter through ``best`` (the optimum's own coordinate on the
    grid too), all in one batch."""
    grids, points = [], []
    for j in range(len(setup.free)):
        grid = sorted(set(np.round(np.linspace(0.0, 1.0, setup.profile_points), 12).tolist()) | {best.u[j]})
        grids.append(grid)
        for g in grid:
            u = list(best.u)
            u[j] = float(g)
            points.append(tuple(u))
    cands = ev.evaluate(points, "profile")
    out, i = [], 0
    for grid in grids:
        out.append({"u": grid, "candidates": cands[i:i + len(grid)]})
        i += len(grid)
    return out


def _pct(j: float) -> str:
    return f"{100 * j:.2f} %" if math.isfinite(j) else "inf"


def _values(free, values) -> str:
    return ", ".join(f"{f.name} = {v:.4g} {f.unit}" for f, v in zip(free, values))
