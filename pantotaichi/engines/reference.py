"""Reference path: stiff ``scipy.integrate.solve_ivp`` on the coupled equations (SPEC §2.4).

State of one instance y = [q_p, q̇_p, q_c, q̇_c]. The constrained pantograph is an ODE
through the reduced multiplier solve with Baumgarte stabilisation (SPEC §2.1); the beam
acceleration is M_c⁻¹(Q_c − C_c q̇_c − K_c (q_c − q_c0)) (SPEC §2.2).

Jacobian: the linear beam block is exact and constant; the contact coupling is exact
(∂F/∂y_s = K_j, ∂F/∂q_c = −K_j N); the pantograph block ∂q̈_p/∂(q_p, q̇_p) and the
sensitivity ∂q̈_p/∂F are by forward differences of the same RHS (28 + 2 evaluations).
"""
from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
from scipy.integrate import solve_ivp

from ..model import beam, dynamics
from ..model.state import State
from ..config import ReferenceConfig
from ..result import Result, diverged_result


class _System:
    """Dense per-instance matrices and the RHS/Jacobian of one instance."""

    def __init__(self, model):
        self.m = model
        line = model.line
        self.np_, self.nd = model.n_coords, line.n_dof
        mass = beam.band_to_dense(line.mass_band)
        self.minv = np.linalg.inv(mass)
        f = float(model.support_factor[0])
        self.k = beam.band_to_dense(line.stiffness_band(f))
        self.c = beam.band_to_dense(line.damping_band(f))
        self.qc0 = model.qc0[0]
        self.mk, self.mc = self.minv @ self.k, self.minv @ self.c
        self.nfev = 0

    def split(self, y) -> State:
        """The state (each array (1, ·)) of the vector y = [q_p, q̇_p, q_c, q̇_c]."""
        return State.from_rows(y[None], self.np_)

    def rhs(self, t, y):
        self.nfev += 1
        state = self.split(y)
        c = dynamics.contacts(self.m, state, t)
        ap = dynamics.pantograph_accelerations(self.m, state, c, t)[0]
        qload = dynamics.beam_contact_load(self.m, c)[0]
        ac = self.minv @ qload - self.mc @ state.v_c[0] - self.mk @ (state.q_c[0] - self.qc0)
        return np.concatenate([state.v_p[0], ap, state.v_c[0], ac])

    def _panto_acc(self, t, state: State, force=None):
        """q̈_p (n_p,) at ``state`` and the contacts; with ``force`` (1, k) [N] in place of the
        contact forces (and the friction that follows them), for ∂q̈_p/∂F."""
        c = dynamics.contacts(self.m, state, t)
        if force is not None:
            c = replace(c, F=force, fric=c.mu * force if t >= self.m.timeline.t_run else 0 * force)
        return dynamics.pantograph_accelerations(self.m, state, c, t)[0], c

    def jac(self, t, y):
        a, b = self.np_, self.nd
        n = 2 * a + 2 * b
        state = self.split(y)
        j = np.zeros((n, n))
        j[:a, a:2 * a] = np.eye(a)
        j[2 * a:2 * a + b, 2 * a + b:] = np.eye(b)
        j[2 * a + b:, 2 * a:2 * a + b] = -self.mk
        j[2 * a + b:, 2 * a + b:] = -self.mc
        a0, c = self._panto_acc(t, state)
        for col in range(2 * a):          # pantograph block (contact force follows y_s)
            h = 1e-7 * (1.0 + abs(y[col]))
            yp = y.copy()
            yp[col] += h
            moved = self.split(yp)
            j[a:2 * a, col] = (self._panto_acc(t, state._replace(q_p=moved.q_p, v_p=moved.v_p))[0] - a0) / h
        points = self.m.pantograph.contact_coords
        kj = self.m.params.contact.stiffness
        for i in range(c.F.shape[1]):
            if c.delta[0, i] <= 0:
                continue
            f = c.F.copy()
            h = 1e-6 * (1.0 + abs(f[0, i]))
            f[0, i] += h
            dadf = (self._panto_acc(t, state, force=f)[0] - a0) / h
            nvec = np.zeros(b)
            e = int(c.e[0, i])
            nvec[2 * e:2 * e + 4] = c.nv[0, i]
            dfdq = -kj * nvec                       # ∂F_i/∂q_c
            j[a:2 * a, 2 * a:2 * a + b] += np.outer(dadf, dfdq)
            mn = self.minv @ nvec
            j[2 * a + b:, 2 * a:2 * a + b] += np.outer(mn, dfdq)
            j[2 * a + b:, points[i]] += mn * kj
        return j


def simulate_reference(model, config: ReferenceConfig | None = None, *, extended: bool = False) -> list:
    """Integrate every instance of ``model`` one at a time; returns a list of :class:`Result`."""
    config = config or ReferenceConfig()
    return [_simulate_one(model.subset([i]), config, extended) for i in range(model.n_instances)]


def _simulate_one(model, config, extended):
    tl = model.timeline
    sysm = _System(model)
    y0 = np.concatenate([model.q_start[0], np.zeros(model.n_coords), model.qc_start[0],
                         np.zeros(model.line.n_dof)])
    t_eval = tl.sample_times()
    meta = {"engine": "reference", "backend": "scipy", "method": config.method, "rtol": config.rtol,
            "atol": config.atol, "max_step": config.max_step, "first_step": config.first_step,
            "spec": model.specs[0].as_dict(), "variant": model.variant}
    start = time.perf_counter()
    sol = solve_ivp(sysm.rhs, (tl.t_start, tl.t_end), y0, method=config.method, t_eval=t_eval,
                    rtol=config.rtol, atol=config.atol, max_step=config.max_step,
                    first_step=config.first_step, jac=sysm.jac)
    meta.update(wall_s=time.perf_counter() - start, nfev=int(sol.nfev), njev=int(sol.njev),
                nlu=int(sol.nlu), n_steps=int(len(sol.t)))
    k = model.n_contacts
    if not sol.success or sol.y.shape[1] != len(t_eval) or not np.all(np.isfinite(sol.y)):
        return diverged_result(meta, f"solve_ivp: {sol.message}", k, model.line.n_dof // 2)
    return _result_from_states(model, sol.t, sol.y.T, config.snapshot_every, meta, extended)


def _result_from_states(model, t, ys, snapshot_every, meta, extended):
    outs = [dynamics.outputs(model, State.from_rows(ys[i:i + 1], model.n_coords), ti) for i, ti in enumerate(t)]
    cat = {key: np.concatenate([o[key] for o in outs]) for key in outs[0]}
    snap = slice(0, None, max(int(snapshot_every), 1))
    node_x = model.line.node_x
    qc = State.from_rows(ys, model.n_coords).q_c
    res = Result(t, cat["strip_force"], cat["pitch"], cat["strip_height"], cat["contact_position"],
                 cat["friction"], t[snap], qc[snap, 0::2], node_x, meta=meta)
    res.compute_indices(model.timeline.window_start, model.timeline.sample_rate, extended)
    return res
