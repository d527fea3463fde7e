"""No option silently ignored: what each option needs, in one table for every command.

An option that the chosen engine, executor or mode would not use is refused with one line
naming the option and what it needs (docs/cli.md "Exit codes"), instead of running without
it. :data:`NEEDS` is the table; :func:`check_needs` applies it to the options a user *gave*
(on the command line or in a sweep file's ``[run]`` table; a default is never refused) and
the effective values of the command. Options are named by their setting names (``dt``,
``scheduler``, ``deflection_every``), which the CLI spells ``--dt``, ``--scheduler``,
``--deflection-every``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable


@dataclass(frozen=True)
class Need:
    """Option ``option`` is only used when ``holds(values)``; ``needs`` says so in words."""

    option: str
    needs: str
    holds: Callable[[dict], bool]


def _ensemble_engine(v: dict) -> bool:
    return v.get("engine") in (None, "taichi", "numpy")


NEEDS = (
    Need("dt", "an ensemble engine (--engine taichi or numpy): the reference path chooses its own steps "
         "(BDF, ReferenceConfig)", _ensemble_engine),
    Need("tolerance", "--dt auto (it is the index error that dt = auto allows)", lambda v: v.get("dt") == "auto"),
    Need("backend", "--engine taichi (the numpy and reference paths run on the CPU)",
         lambda v: v.get("engine") in (None, "taichi")),
    Need("scheduler", "--executor dask", lambda v: v.get("executor") == "dask"),
    Need("workers", "--executor dask without --scheduler (the processes of a LocalCluster)",
         lambda v: v.get("executor") == "dask" and not v.get("scheduler")),
    Need("rrd", "--viewer save (or no --viewer): the .rrd is what the save viewer writes",
         lambda v: v.get("viewer") in (None, "none", "save")),
    Need("log_instances", "a Rerun viewer (--viewer save|serve|spawn or --rrd)",
         lambda v: v.get("viewer") not in (None, "none") or v.get("rrd") is not None),
    Need("deflection_every", "--mcap and beam snapshots, --snapshot-every above 0 (it thins the archive's "
         "snapshots)",
         lambda v: v.get("mcap") is not None and v.get("snapshot_every", 1) != 0),
    Need("window", "an ensemble engine (--engine taichi or numpy): the reference path runs the whole line",
         _ensemble_engine),
    Need("window_behind", "--window (the sliding window's size)", lambda v: bool(v.get("window"))),
    Need("window_ahead", "--window (the sliding window's size)", lambda v: bool(v.get("window"))),
    Need("rows", "the table (not --json, which prints every row as JSON)", lambda v: not v.get("json_stdout")),
    Need("seeds", "a targets case that lists no seeds of its own (every case of this file does)",
         lambda v: v.get("cases_without_seeds", 1) > 0),
    Need("refine_steps", "--refine (the coordinate search)", lambda v: v.get("refine", True)),
    Need("refine_passes", "--refine (the coordinate search)", lambda v: v.get("refine", True)),
    Need("diagonals", "--refine (the coordinate search)", lambda v: v.get("refine", True)),
    Need("profile_tolerance", "--profile-points above 0 (the profiles it reads)",
         lambda v: v.get("profile_points", 1) != 0),
)
"""option → what it needs: every command checks the options it was given against this table."""


def option_label(name: str) -> str:
    """The command-line spelling of setting ``name``: ``deflection_every`` → ``--deflection-every``."""
    return "--" + name.replace("_", "-")


def check_needs(given, values: dict) -> None:
    """One-line ``ValueError`` for the first given option whose need does not hold.

    ``given``: the options the user gave, as names or as {name: label} (the label names the
    option in the message, e.g. ``scheduler ([run] of sweep.toml)``); ``values``: the
    command's effective values by setting name (enums as their values)."""
    labels = given if isinstance(given, dict) else {name: option_label(name) for name in given}
    for need in NEEDS:
        if need.option in labels and not need.holds(values):
            raise ValueError(f"{labels[need.option]} needs {need.needs}")
