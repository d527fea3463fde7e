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


ACCEPTANCE_COLUMNS = (("lp20_mean", "F_m\n[N]", "{:.1f}"), ("lp20_std", "σ\n[N]", "{:.2f}"),
                      ("lp20_stat_max", "F_m+3σ\n[N]", "{:.1f}"), ("lp20_stat_min", "F_m−3σ\n[N]", "{:.1f}"),
                      ("lp20_max", "max\n[N]", "{:.1f}"), ("lp20_min", "min\n[N]", "{:.1f}"),
                      ("contact_loss_pct", "loss\n[%]", "{:.2f}"))
"""The acceptance summary's columns (``indices.ACCEPTANCE_KEYS`` but the flag)."""


def acceptance_cells(summary: dict) -> list:
    """The table cells of one acceptance summary: the values, then the flag's text."""
    cells = [fmt.format(summary[k]) if summary.get(k) == summary.get(k) else "nan"
             for k, _, fmt in ACCEPTANCE_COLUMNS]
    flag = summary.get("low_force_flag")
    cells.append("nan" if flag != flag or flag is None else ("F_m−3σ ≤ 0" if flag else "ok"))
    return cells


def print_acceptance(rows: list, title: str) -> None:
    """One row per (label, acceptance summary): EN 50367-style, F_Σ low-passed at 20 Hz."""
    from rich.text import Text
    t = Table(title=title, caption="F_Σ low-passed at 20 Hz (EN 50317 bandwidth); loss: F_Σ ≤ 0 unfiltered")
    t.add_column("key", justify="right")
    for _, head, _ in ACCEPTANCE_COLUMNS:
        t.add_column(Text(head), justify="right")
    t.add_column("check")
    for label, summary in rows:
        t.add_row(str(label), *acceptance_cells(summary))
    out_console.print(t)
