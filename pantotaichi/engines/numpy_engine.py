"""Plain numpy-vectorised implementation of the semi-implicit scheme (docs/scheme.md).

The baseline a user would write by hand: the whole ensemble advances together, one time
step per Python iteration, banded beam solves with scipy. Same scheme, same model
arrays and same RHS functions (``pantotaichi.model.dynamics``) as the reference path.

Scheme (IMEX Heun / trapezoidal, order 2), per step of size h from t_n:
  stage 1: explicit forces at (y_n, t_n): contact F¹, pantograph q̈_p¹, beam load Q¹
  beam:    S v² = M v_n − h/2 C v_n − h K (q_n − q_c0) − h²/4 K v_n + h Q¹,
           S = M + h/2 C + h²/4 K;   q_c,n+1 = q_n + h/2 (v_n + v²)
  panto:   q_p² = q_p,n + h v_p,n,  v_p² = v_p,n + h q̈_p¹
  stage 2: explicit forces at (y², t_n+1): F², q̈_p², Q²
  final:   q_p,n+1 = q_p,n + h/2 (v_p,n + v_p²),  v_p,n+1 = v_p,n + h/2 (q̈_p¹ + q̈_p²)
           v_c,n+1 = v² + h/2 M⁻¹ (Q² − Q¹)
"""
from __future__ import annotations

import time

import numpy as np
from ..model import banded, beam, dynamics
from ..model.state import Contacts, State
from ..config import EngineConfig
from .common import CHANNELS, ChunkEmitter, build_results, step_plan
from .divergence import diverged, reason


class BeamSolver:
    """Banded factors of S (per support-factor group) and of M (shared)."""

    def __init__(self, model, dt):
        line = model.line
        self.m_band = line.mass_band
        self.m_chol = banded.cholesky(line.mass_band)
        self.groups = []
        for f in np.unique(model.support_factor):
            idx = np.nonzero(model.support_factor == f)[0]
            k = line.stiffness_band(f)
            c = line.damping_band(f)
            s = line.mass_band + dt / 2 * c + dt**2 / 4 * k
            self.groups.append((idx, k, c, banded.cholesky(s)))

    def stage_velocity(self, qc, vc, qc0, load, dt):
        out = np.empty_like(vc)
        for idx, k, c, s_chol in self.groups:
            v, q = vc[idx], qc[idx] - qc0[idx]
            rhs = (beam.band_matvec(self.m_band, v) - dt / 2 * beam.band_matvec(c, v)
                   - dt * beam.band_matvec(k, q) - dt**2 / 4 * beam.band_matvec(k, v) + dt * load[idx])
            out[idx] = banded.solve_each(s_chol, rhs.T).T
        return out

    def mass_solve(self, load):
        return banded.solve_each(self.m_chol, load.T).T


def imex_step(model, solver, state: State, t: float, dt: float) -> tuple[State, Contacts]:
    """One IMEX Heun/trapezoidal step of every instance from ``state`` at t [s] by dt [s]
    (scheme in the module docstring).

    Returns the new :class:`State` and the stage-2 :class:`Contacts` (at the new beam state
    and the predicted pantograph state, t + dt).
    """
    qp, vp, qc, vc = state
    c1 = dynamics.contacts(model, state, t)
    a1 = dynamics.pantograph_accelerations(model, state, c1, t)
    l1 = dynamics.beam_contact_load(model, c1)
    v2 = solver.stage_velocity(qc, vc, model.qc0, l1, dt)
    qc_new = qc + dt / 2 * (vc + v2)
    stage2 = State(qp + dt * vp, vp + dt * a1, qc_new, v2)
    c2 = dynamics.contacts(model, stage2, t + dt)
    a2 = dynamics.pantograph_accelerations(model, stage2, c2, t + dt)
    l2 = dynamics.beam_contact_load(model, c2)
    qp_new, vp_new = qp + dt / 2 * (vp + stage2.v_p), vp + dt / 2 * (a1 + a2)
    vc_new = v2 + dt / 2 * solver.mass_solve(l2 - l1)
    return State(qp_new, vp_new, qc_new, vc_new), c2


def simulate_numpy(model, config: EngineConfig | None = None, *, extended: bool = False,
                   progress=None, on_chunk=None, plan=None) -> list:
    """Advance all instances of ``model`` together; returns a list of :class:`Result`.

    ``progress(done_steps, total_steps)`` and ``on_chunk(chunk)`` are called after every
    ``config.steps_per_launch`` steps (see :func:`pantotaichi.engines.common.ChunkEmitter`).
    """
    config = config or EngineConfig()
    plan = plan or step_plan(model.timeline, config.dt)   # engines.simulate builds it once
    dt, n = plan.dt, model.n_instances
    solver = BeamSolver(model, dt)
    state = State.at_rest(model.q_start, model.qc_start)
    rec = {}
    snaps = [] if config.snapshot_every > 0 else None
    dead = np.zeros(n, bool)
    reasons = [""] * n

    def record(t):
        o = dynamics.outputs(model, state, t)
        for key in CHANNELS:
            rec.setdefault(key, []).append(o[key])

    emitter = ChunkEmitter(model, on_chunk)
    start = time.perf_counter()
    record(plan.time(0))
    if snaps is not None:
        snaps.append(state.q_c[:, 0::2].copy())
    for step in range(plan.n_steps):
        t = plan.time(step)
        state, c2 = imex_step(model, solver, state, t, dt)
        bad = ~dead & diverged(state.q_p, state.v_p, state.q_c, c2.F, config.divergence_force)
        for i in np.nonzero(bad)[0]:
            reasons[i] = reason(plan.time(step + 1), dt)
        dead |= bad
        if np.any(dead):    # stopped instances restart from their start state every step: they stay finite
            # (in place: the step's new arrays belong to this loop alone)
            state.q_p[dead], state.v_p[dead] = model.q_start[dead], 0.0
            state.q_c[dead], state.v_c[dead] = model.qc_start[dead], 0.0
        if (step + 1) % plan.rec_every == 0:
            record(t + dt)
            sample = (step + 1) // plan.rec_every
            if snaps is not None and sample % config.snapshot_every == 0:
                snaps.append(state.q_c[:, 0::2].copy())
        if (step + 1) % config.steps_per_launch == 0 or step + 1 == plan.n_steps:
            emitter.emit(rec, snaps, dead, emitter.t[::max(config.snapshot_every, 1)])
            if progress is not None:
                progress(step + 1, plan.n_steps)
    wall = time.perf_counter() - start
    arrays = {k: np.stack(v, axis=1) for k, v in rec.items()}
    snap_arr = np.stack(snaps, axis=1) if snaps is not None else None
    meta = {"engine": "numpy", "backend": "numpy", "dt": dt, "precision": "f64", "wall_s": wall,
            "compile_s": 0.0, "n_instances": n, "scheme": "imex-heun-trapezoidal", "order": 2}
    return build_results(model, plan, arrays, snap_arr, config.snapshot_every, dead, reasons, meta,
                         extended=extended, keep_histories=config.keep_histories)
