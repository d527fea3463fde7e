"""Human-readable tables for the CLI (rich)."""
from __future__ import annotations

from rich.console import Console
from rich.table import Table

out_console = Console()


def print_validation(table: dict, meta: dict) -> None:
    t = Table(title="80 km/h baseline vs line test (Table 1)")
    for col in ("statistic", "ours [N]", "line test [N]", "paper [N]", "rel. error vs test"):
        t.add_column(col, justify="right")
    for k, row in table.items():
        t.add_row(k, f"{row['ours']:.2f}", f"{row['line_test']:.2f}", f"{row['paper']:.2f}",
                  f"{100 * row['rel_error']:.2f} %")
    out_console.print(t)
    out_console.print(f"engine: {meta.get('engine')}  wall: {meta.get('wall_s', float('nan')):.1f} s")
