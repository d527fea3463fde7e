"""``pantotaichi replay FILE``: metadata and indices of an MCAP archive."""
from __future__ import annotations

from pathlib import Path

import typer

from .common import err_console, guarded, print_json
from .run_cmd import print_acceptance, print_indices, result_json

_SHOWN = ("version", "created", "engine", "backend", "backends_used", "dt", "precision", "variant", "elements_per_span",
          "n_planned", "deflection_every")


@guarded
def replay(
    file: Path = typer.Argument(..., help="MCAP archive written by `run --mcap` or a sweep"),
    partial: bool = typer.Option(False, help="also show unfinished instances (status partial)"),
    json_out: bool = typer.Option(False, "--json", help="print a JSON object"),
):
    """Print an archive's metadata and each instance's indices.

    A damaged archive prints what could be recovered, a warning on stderr, and exits 1.
    """
    from pantotaichi.io.replay import read_archive
    meta, results = read_archive(file, include_partial=partial)
    info = meta["archive"]
    if json_out:
        head = {k: v for k, v in meta.items() if k not in ("instances",)}
        tl = meta.get("timeline", {})
        print_json({"metadata": head, "instances": [result_json(r, tl) for r in results]})
    else:
        for key in _SHOWN:
            typer.echo(f"{key}: {meta.get(key)}")
        tl = meta.get("timeline", {})
        typer.echo(f"timeline: t_end {tl.get('t_end')} s, window from {tl.get('window_start')} s, "
                   f"{tl.get('sample_rate')} Hz, start {tl.get('start')}")
        typer.echo(f"finished: {len(info['finished'])}, unfinished: {len(info['unfinished'])}, "
                   f"interrupted: {info['interrupted']}")
        print_indices(results, f"replay {file.name}")
        print_acceptance(results, f"acceptance (EN 50367 style), {file.name}")
    if not info["complete"]:
        err_console.print(f"warning: {info['problem']}; recovered {len(info['finished'])} finished "
                          f"instance(s)", markup=False, highlight=False)
        raise typer.Exit(code=1)
