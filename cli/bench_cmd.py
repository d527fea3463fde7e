"""`pantotaichi bench`: engine throughput, side by side in one run."""
from __future__ import annotations

from typing import List, Optional

import typer

from .common import PARAMS, err_console, guarded, load_params, print_json


@guarded
def bench(
    sizes: Optional[List[int]] = typer.Option(None, "--n", help="ensemble sizes (repeat); default 1 8 64 256 1024"),
    dt: float = typer.Option(1e-4, help="time step \\[s]"),
    duration: float = typer.Option(0.5, help="simulated running time per Taichi measurement \\[s]"),
    backend: str = typer.Option("cpu", help="cpu | gpu | cuda | vulkan | auto"),
    precision: str = typer.Option("f64", help="f64 | f32"),
    numpy_max_n: int = typer.Option(1024, help="largest N also run with the numpy baseline"),
    params_spec: Optional[str] = PARAMS,
    json_out: bool = typer.Option(False, "--json", help="print a list of JSON records"),
):
    """Throughput (instance-seconds per wall-second) vs the reference and numpy paths."""
    from pantotaichi.bench import DEFAULT_SIZES, run_benchmark
    if dt <= 0 or duration <= 0:
        raise ValueError("dt and duration must be > 0")
    recs = run_benchmark(tuple(sizes) if sizes else DEFAULT_SIZES, dt=dt, duration=duration, backend=backend,
                         precision=precision, numpy_max_n=numpy_max_n, params=load_params(params_spec).params,
                         log=lambda m: err_console.print(m, highlight=False))
    if json_out:
        print_json(recs)
        return
    typer.echo(f"{'N':>6} {'inst-s/s':>12} {'x reference':>12} {'x numpy':>9} {'compile s':>10}  backend")
    for r in recs:
        typer.echo(f"{r['n_instances']:>6} {r['instance_seconds_per_second']:>12.2f} "
                   f"{r['speedup_vs_reference']:>12.0f} {r['speedup_vs_numpy']:>9.1f} {r['compile_s']:>10.2f}  {r['backend']}")
