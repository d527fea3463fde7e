"""`pantotaichi bench`: engine throughput, side by side in one run."""
from __future__ import annotations

from typing import List, Optional

import typer

from pantotaichi.config import BACKENDS

from .common import PARAMS, YES, err_console, guarded, load_params, print_json


@guarded
def bench(
    *,
    sizes: Optional[List[int]] = typer.Option(None, "--n", help="ensemble sizes (repeat); default 1 8 64 256 1024"),
    dt: float = typer.Option(1e-4, help="time step \\[s]"),
    duration: float = typer.Option(0.5, help="simulated running time per Taichi measurement \\[s]"),
    backend: str = typer.Option("cpu", help=" | ".join(BACKENDS)),
    precision: str = typer.Option("f64", help="f64 | f32"),
    numpy_max_n: int = typer.Option(1024, help="largest N also run with the numpy baseline"),
    reference_window: float = typer.Option(0.2, help="simulated time of the reference-path window \\[s]"),
    reference_full: bool = typer.Option(True, "--reference-full/--no-reference-full",
                                        help="also time the reference path over the full 2 s run (~1 min)"),
    peak: bool = typer.Option(True, "--peak/--no-peak", help="measure the f64 peak (numpy matmul) for the fraction of peak"),
    lanes: int = typer.Option(8, help="instances per thread of the lanes layout (measured beside the scalar one)"),
    repeat: int = typer.Option(1, help="runs of each Taichi layout per N, alternating (medians)"),
    params_spec: Optional[str] = PARAMS,
    json_out: bool = typer.Option(False, "--json", help="print a list of JSON records"),
    yes: bool = YES,
):
    """Throughput (instance-seconds per wall-second) vs the reference and numpy paths."""
    from pantotaichi.bench import DEFAULT_SIZES, run_benchmark
    from pantotaichi.cost import GUARD_CPU_S
    recs = run_benchmark(tuple(sizes) if sizes else DEFAULT_SIZES, dt=dt, duration=duration, backend=backend,
                         precision=precision, numpy_max_n=numpy_max_n, params=load_params(params_spec).params,
                         reference_duration=reference_window, reference_full=reference_full, peak=peak,
                         lanes=lanes, repeat=repeat, log=lambda m: err_console.print(m, highlight=False),
                         max_cpu_s=None if yes else GUARD_CPU_S)
    if json_out:
        print_json(recs)
        return
    typer.echo(f"{'N':>6} {'inst-s/s':>10} {'layout':>7} {'scalar':>8} {'lanes':>8} {'x scalar':>8} {'(CPU)':>6} "
               f"{'x ref':>8} {'x ref full':>10} {'x numpy':>8} {'GFlop/s':>8} {'of peak':>8} {'compile s':>9}  backend")
    for r in recs:
        typer.echo(f"{r['n_instances']:>6} {r['instance_seconds_per_second']:>10.2f} {r['layout']:>7} "
                   f"{r['scalar_instance_seconds_per_second']:>8.2f} {r['lanes_instance_seconds_per_second']:>8.2f} "
                   f"{r['speedup_vs_scalar']:>8.2f} {r['speedup_vs_scalar_cpu']:>6.2f} {r['speedup_vs_reference']:>8.0f} "
                   f"{r.get('speedup_vs_reference_full', float('nan')):>10.0f} {r['speedup_vs_numpy']:>8.1f} "
                   f"{r['gflops']:>8.2f} {100 * r.get('fraction_of_peak', float('nan')):>7.1f}% "
                   f"{r['compile_s']:>9.2f}  {r['backend']}")
    typer.echo(f"layouts: scalar = one instance per thread, lanes = {recs[0]['lanes']} instances per thread "
               f"(x scalar: lanes / scalar, wall and CPU time); compile s of the scalar / lanes kernel at the "
               f"first N: {recs[0]['scalar_compile_s']:.1f} / {recs[0]['lanes_compile_s']:.1f}")
    r = recs[0]
    if "reference_full_instance_seconds_per_second" in r:
        typer.echo(f"reference path: {r['reference_window_s']:g} s window {1 / r['reference_instance_seconds_per_second']:.1f} s "
                   f"per simulated s, full 2 s run {1 / r['reference_full_instance_seconds_per_second']:.1f} s "
                   f"(full / window cost {r['reference_window_over_full_cost']:.2f})")
    if "peak_gflops" in r:
        typer.echo(f"f64 peak (numpy matmul, {r['peak_threads']} threads): {r['peak_gflops']:.1f} GFlop/s; "
                   f"{r['flops_per_instance_step']} flops per instance-step (pantotaichi/bench/flops.py)")
