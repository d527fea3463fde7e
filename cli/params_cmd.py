"""``pantotaichi params``: the effective physical parameter set, its units and sources."""
from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer
from rich.console import Console
from rich.table import Table
from rich.text import Text

from .common import PARAMS, err_console, guarded, load_params, print_json


@guarded
def params(
    params_spec: Optional[str] = PARAMS,
    toml: bool = typer.Option(False, "--toml", help="print a complete, ready-to-edit parameter file"),
    json_out: bool = typer.Option(False, "--json", help="print a JSON object"),
    out: Optional[Path] = typer.Option(None, "--out", help="write the parameter file (TOML) here"),
):
    """Print the effective parameters (preset or file) with units, valid ranges and sources."""
    from pantotaichi.io.paths import Output, check_outputs
    from pantotaichi.params import describe, preset_names, record, to_toml
    from pantotaichi.sweep.sinks import AtomicFile
    check_outputs([Output("--out", out)])    # rewriting the --params file itself is allowed: it was read first
    eff = load_params(params_spec)
    if out is not None:
        f = AtomicFile(out)
        try:
            f.fh.write(to_toml(eff) + "\n")
            f.commit()
        except BaseException:
            f.abort()
            raise
        err_console.print(f"wrote {out}", markup=False, highlight=False, soft_wrap=True)
    if json_out:
        print_json(dict(record(eff), rows=describe(eff), presets=preset_names()))
    elif toml:
        typer.echo(to_toml(eff))
    elif out is None:
        _table(eff, describe(eff), preset_names())


def _table(eff, rows, presets) -> None:
    t = Table(title=f"parameters: {eff.label} (hash {eff.hash}); presets: {', '.join(presets)}")
    for col in ("parameter", "value", "unit", "valid", "source"):
        t.add_column(Text(col))
    for r in rows:
        value = r["value"]
        if isinstance(value, tuple):
            shown = ", ".join(f"{v:g}" for v in value)
        elif isinstance(value, (int, float)):
            shown = f"{value:g}"
        else:
            shown = "-" if value is None else str(value)
        source = r["source"] if r["origin"] == "default" else f"{r['origin']} (default: {r['source']})"
        t.add_row(Text(f"{r['group']}.{r['name']}"), Text(shown), Text(r["unit"]), Text(r["range"]), Text(source))
    Console(width=max(Console().width, 160)).print(t)
