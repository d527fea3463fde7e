"""Where the time of one IMEX step goes: the roofline of the Taichi kernel (docs/benchmarks.md).

    python benchmarks/roofline.py [--n 256] [--lanes 8] [--steps 2000] [--json out.json]

On the bench's model (``pantotaichi bench``: multibody, 2 contacts, 130 beam dofs, dt 0.1 ms)
it measures, in process CPU seconds per instance-step (all threads; this machine is shared):

- ``full``: the whole ``advance`` kernel (``simulate``, layout lanes of width ``--lanes``);
- ``beam``: the beam's part of a step alone (``taichi_kernels/beam.py``: the implicit stage
  with its two banded mat-vecs and the solve of S, the solve of M, the updates), in a kernel
  of the same pieces on the same arrays with the contact loads zero;
- ``solves``: the two banded substitutions alone (forward and back, S and M, on a right-hand
  side reset from q_c0 each step: one more read and write per dof), in the kernel's
  order (the newest unknown x_{j−1} enters the sum first, so each dof waits for a multiply and
  three subtractions after it) and, for comparison only, in the order farthest-first (x_{j−1}
  enters last: one multiply and one subtraction on the chain; **not** the production order,
  it changes the last bits of every result);
- the f64 peak (``bench.peak``: numpy matmul on every core, wall time; and per CPU second),
  the memory bandwidth (numpy copy of 256 MB: read + write, per CPU second) and the clock
  (a chain of dependent multiplies).

Flops come from ``pantotaichi/bench/flops.py``; bytes are counted from the kernel's loops
(module ``bytes_per_instance_step``). No ``from __future__ import annotations``: Taichi reads
the kernels' annotations as objects.
"""

import argparse
import json
import os
import time

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")

import numpy as np  # noqa: E402

from pantotaichi.bench import _model  # noqa: E402
from pantotaichi.bench.flops import BEAM_PER_CONTACT, BEAM_PER_DOF, flops_per_instance_step  # noqa: E402
from pantotaichi.bench.peak import measured_peak  # noqa: E402
from pantotaichi.config import EngineConfig  # noqa: E402
from pantotaichi.engines import simulate  # noqa: E402

ACCESSES_PER_DOF = 48.5
"""Lane-array accesses (reads + writes of one dof of one instance) per step, from
``beam.py``: w (4), the two mat-vecs (14 reads, 1 write), the solve of S (8 reads, 2 writes),
the q, v update (3 + 3), the solve of M (8 + 2), the correction (2 + 1), the divergence test
(½: displacements only)."""
BAND_ACCESSES_PER_DOF = 30
"""Band-matrix reads per dof per step (7 per mat-vec row × 2, 8 per solve × 2), shared by the
W lanes of a group (one support factor)."""


def bytes_per_instance_step(n_dof: int, lanes: int, real_bytes: int = 8) -> dict:
    """Bytes of one instance-step: ``touched`` (every access, L1 traffic), ``unique`` (the
    state and band arrays read once: the traffic if nothing stayed in cache) and the
    ``working_set`` of one thread's lane group [B]."""
    touched = (ACCESSES_PER_DOF + BAND_ACCESSES_PER_DOF / lanes) * n_dof * real_bytes
    unique = (5 + 16 / lanes) * n_dof * real_bytes          # qc, vc, qc0, w, x; 4 bands of 4 rows
    return {"touched": touched, "unique": unique, "working_set": (5 * lanes + 16) * n_dof * real_bytes}


def _full(model, lanes: int, repeat: int = 3) -> float:
    """CPU seconds per instance-step of ``simulate`` in the lanes layout (best of ``repeat``)."""
    cfg = EngineConfig(dt=1e-4, layout="lanes", lanes=lanes, snapshot_every=0, steps_per_launch=5000)
    simulate(model, "taichi", cfg)
    best = min(simulate(model, "taichi", cfg)[0].meta["cpu_s"] for _ in range(repeat))
    steps = round((model.timeline.t_end - model.timeline.t_start) / 1e-4)
    return best / (model.n_instances * steps)


def _solve_far_first():
    """The banded substitution of ``beam.band_solve`` with the sum taken farthest dof first
    (x_{j−3}, x_{j−2}, then x_{j−1}): other rounding, a shorter dependency chain."""
    import taichi as ti

    from pantotaichi.engines.taichi_kernels.beam import BANDWIDTH

    @ti.func
    def solve(fac: ti.template(), grp, x: ti.template(), g):
        nd = x.shape[1]
        for j in range(nd):
            sm = x[g, j]
            for kk in ti.static(range(BANDWIDTH, 0, -1)):
                if j - kk >= 0:
                    sm -= fac[grp, kk, j - kk] * x[g, j - kk]
            x[g, j] = sm * fac[grp, 0, j]
        for jj in range(nd):
            j = nd - 1 - jj
            sm = x[g, j]
            for kk in ti.static(range(BANDWIDTH, 0, -1)):
                if j + kk < nd:
                    sm -= fac[grp, kk, j] * x[g, j + kk]
            x[g, j] = sm * fac[grp, 0, j]

    return solve


def _piece_kernels(kt, pack_t):
    """``beam_only(a, n, dt)``: n steps of the beam's part alone (no contact loads);
    ``solves(a, n, far_first)``: n pairs of banded substitutions (S, then M)."""
    import taichi as ti

    from pantotaichi.engines.taichi_kernels import beam
    from pantotaichi.engines.taichi_kernels.lanes import make_lane_ops

    implicit_stage, load_change, finish, _scatter = beam.make_beam_stages(kt, make_lane_ops(kt))
    solve_far_first = _solve_far_first()
    k, W, real = kt.k, kt.W, kt.real

    @ti.kernel
    def beam_only(a: pack_t, n: ti.i32, dt: real):
        ti.loop_config(block_dim=1)
        for g in range(a.qc.shape[0]):
            live = kt.ilane(1)
            el, nm, F = ti.Matrix.zero(ti.i32, k, W), ti.Matrix.zero(real, 4 * k, W), ti.Matrix.zero(real, k, W)
            for _ in range(n):
                implicit_stage(a, g, a.group[g], live, dt, el, nm, F)
                load_change(a, g, el, nm, F, el, nm, F)
                finish(a, g, live, dt)

    @ti.kernel
    def solves(a: pack_t, n: ti.i32, far_first: ti.i32):
        ti.loop_config(block_dim=1)
        for g in range(a.qc.shape[0]):
            for _ in range(n):
                for i in range(a.x.shape[1]):       # a fixed right-hand side: no drift to denormals
                    a.x[g, i] = a.qc0[g, i]
                if far_first == 1:
                    solve_far_first(a.sfac, a.group[g], a.x, g)
                    solve_far_first(a.mfac, 0, a.x, g)
                else:
                    beam.band_solve(a.sfac, a.group[g], a.x, g)
                    beam.band_solve(a.mfac, 0, a.x, g)

    return beam_only, solves


def _pieces(model, lanes: int, steps: int, repeat: int = 3) -> dict:
    """CPU seconds per instance-step of the beam part and of the banded solves alone."""
    import taichi as ti

    from pantotaichi.engines import taichi_engine as te
    from pantotaichi.engines.taichi_kernels.arrays import ArraySources, allocate, argpack_type
    from pantotaichi.engines.taichi_kernels.typedefs import kernel_types

    backend = te.init_backend("cpu", "f64")
    kt = kernel_types(te._constants(model, EngineConfig(dt=1e-4)), lanes)
    slots = te._slots(model, lanes)
    state = (model.q_start, np.zeros_like(model.q_start), model.qc_start, np.zeros_like(model.qc_start))
    pack_t = argpack_type("advance", kt)
    pack = pack_t(**allocate("advance", ArraySources(model, state, slots, 1e-4), kt.real))
    beam_only, solves = _piece_kernels(kt, pack_t)

    def timed(fn, *args) -> float:
        fn(pack, 1, *args)          # compiles
        ti.sync()
        best = np.inf
        for _ in range(repeat):
            c0 = time.process_time()
            fn(pack, steps, *args)
            ti.sync()
            best = min(best, time.process_time() - c0)
        return best / (len(slots.slots) * steps)

    out = {"beam": timed(beam_only, 1e-4), "solves": timed(solves, 0), "solves_far_first": timed(solves, 1)}
    return dict(out, threads=backend.threads)


def stream_bandwidth(mb: int = 256, repeat: int = 5) -> float:
    """Memory bandwidth per CPU second [GB/s] of a numpy copy of ``mb`` MB (one read and one
    write per byte; one thread; CPU time, so other jobs on a shared machine do not count)."""
    a = np.ones(mb * 2**20 // 8)
    b = np.empty_like(a)
    best = np.inf
    for _ in range(repeat):
        t = time.process_time()
        np.copyto(b, a)
        best = min(best, time.process_time() - t)
    return 2 * a.nbytes / best / 1e9


def matmul_per_core(n: int = 1024, repeat: int = 3) -> float:
    """f64 matmul rate per CPU second [GFlop/s]: 2n³ flops over the process CPU time of all
    BLAS threads, so a per-core figure on a shared machine."""
    a = np.random.default_rng(0).standard_normal((n, n))
    b = a.T.copy()
    a @ b
    best = np.inf
    for _ in range(repeat):
        t = time.process_time()
        a @ b
        best = min(best, time.process_time() - t)
    return 2 * n**3 / best / 1e9


MUL_LATENCY_CYCLES = 3
"""Latency of a dependent f64 multiply on this CPU (AMD Zen 3, family 25: 3 cycles, AMD's
optimisation guide), for :func:`clock_ghz`."""


def clock_ghz(n: int = 20_000_000) -> float:
    """The core clock [GHz] from a chain of ``n`` dependent f64 multiplies in a Taichi kernel
    (one thread, process CPU time): n · MUL_LATENCY_CYCLES cycles."""
    import taichi as ti

    @ti.kernel
    def chain(n: ti.i32, x0: ti.f64) -> ti.f64:
        x = x0
        ti.loop_config(serialize=True)
        for _ in range(n):
            x = x * 0.9999999999
        return x

    chain(10, 1.0)
    best = np.inf
    for _ in range(3):
        t = time.process_time()
        chain(n, 1.0)
        best = min(best, time.process_time() - t)
    return n * MUL_LATENCY_CYCLES / best / 1e9


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=256)
    ap.add_argument("--lanes", type=int, default=8)
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--duration", type=float, default=0.2, help="simulated running time of the full-kernel runs [s]")
    ap.add_argument("--no-full", action="store_true", help="skip the full kernel (and the shares)")
    ap.add_argument("--no-peak", action="store_true", help="skip the peak and bandwidth measurements")
    ap.add_argument("--json", help="write the record to this file")
    args = ap.parse_args()
    model = _model(args.n, args.duration)
    n_dof, flops = model.line.n_dof, flops_per_instance_step(model)
    rec = {"n": args.n, "lanes": args.lanes, "n_dof": n_dof, "flops_per_instance_step": flops,
           "beam_flops_per_instance_step": BEAM_PER_DOF * n_dof + BEAM_PER_CONTACT * model.n_contacts,
           "solve_flops_per_instance_step": 2 * 14 * n_dof,
           "bytes_per_instance_step": bytes_per_instance_step(n_dof, args.lanes)}
    rec.update({f"{k}_cpu_s_per_instance_step" if k != "threads" else k: v
                for k, v in _pieces(model, args.lanes, args.steps).items()})
    if not args.no_peak:
        rec["peak_gflops_wall_all_cores"] = measured_peak()["gflops"]
        rec["matmul_gflops_per_core"] = matmul_per_core()
        rec["stream_gb_per_s_per_core"] = stream_bandwidth()
        rec["clock_ghz"] = clock_ghz()
    if not args.no_full:
        full = rec["full_cpu_s_per_instance_step"] = _full(model, args.lanes)
        rec["full_gflops_per_core"] = flops / full / 1e9
        rec["full_touched_gb_per_s_per_core"] = rec["bytes_per_instance_step"]["touched"] / full / 1e9
        rec["beam_share"] = rec["beam_cpu_s_per_instance_step"] / full
        rec["solves_share"] = rec["solves_cpu_s_per_instance_step"] / full
    if "clock_ghz" in rec:      # one dof update of a substitution (4 sweeps a step) of a lane group, in cycles
        per_update = args.lanes / (4 * n_dof) * 1e9 * rec["clock_ghz"]
        rec["solve_cycles_per_dof_update"] = rec["solves_cpu_s_per_instance_step"] * per_update
        rec["solve_far_first_cycles_per_dof_update"] = rec["solves_far_first_cpu_s_per_instance_step"] * per_update
    print(json.dumps(rec, indent=1))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rec, f, indent=1)


if __name__ == "__main__":
    main()
