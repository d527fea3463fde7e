"""Outputs first (issue 17, item 3): every command that writes checks all its outputs before
the first simulation, so a long study never loses its work to a bad ``--out``.

For each writing command: an output of the wrong kind (an existing file where a folder is
meant, or a folder where a file is), an unwritable place (a path under a regular file — root
writes through permissions, so that is the portable "unwritable folder" — and a missing
parent), and two outputs on one path (or an output on an input). Each must be refused with
one line, exit code 2, in under 5 s, with nothing simulated and nothing written.
"""
from __future__ import annotations

import os
from pathlib import Path

import pytest
from cli_refusal import invoke, no_simulation, refused  # noqa: F401 (a fixture)

ROOT = Path(__file__).resolve().parents[1]
TARGETS = str(ROOT / "examples" / "calibration" / "line_test.toml")
NUMPY = ["--engine", "numpy"]
FILE = "afile.txt"            # a regular file in the working folder of every case
PARAMS = "p.toml"             # a parameter file in it too (an input no output may replace)

# command → (the command and its inputs, {option: "file" | "folder"} of its outputs)
WRITERS = {
    "run": (["run", *NUMPY], {"--mcap": "file", "--rrd": "file"}),
    "sweep": (["sweep", *NUMPY], {"--csv": "file", "--json-out": "file", "--mcap": "file"}),
    "montecarlo": (["study", "montecarlo", *NUMPY, "--quick", "--n", "2", "--r", "0,0,0,0"], {"--out": "file"}),
    "scan": (["study", "scan", *NUMPY, "--quick", "--n", "2", "--r", "0,0,0,0"], {"--out": "file"}),
    "reproduce": (["reproduce", *NUMPY, "--quick", "--seeds", "1"], {"--out": "folder"}),
    "calibrate": (["calibrate", TARGETS, *NUMPY, "--n-scan", "2"], {"--out": "folder"}),
    "params": (["params"], {"--out": "file"}),
}
CASES = [(cmd, opt) for cmd, (_, outs) in WRITERS.items() for opt in outs]


def case(argv, *, timed: bool = True) -> str:
    """Refused (one line, exit 2, nothing written) with ``afile.txt``, ``p.toml`` and an empty
    folder ``adir`` in the working folder; in under 5 s."""
    files = {FILE: "not a folder\n", PARAMS: "[line]\nspan = 8.0\n"}
    import time
    t0 = time.perf_counter()
    line = refused(argv, files, folders=["adir"])
    if timed:
        assert time.perf_counter() - t0 < 5.0, (argv, "took", time.perf_counter() - t0)
    return line


@pytest.fixture(autouse=True)
def _no_simulation(no_simulation):
    """Every test here: refused before anything is simulated."""


@pytest.mark.parametrize("command, option", CASES, ids=[f"{c}{o}" for c, o in CASES])
def test_output_of_the_wrong_kind(command, option):
    argv, outs = WRITERS[command]
    wrong = FILE if outs[option] == "folder" else "adir"
    line = case([*argv, option, wrong])
    assert option in line and ("is a file" in line or "is a directory" in line), line


@pytest.mark.parametrize("command, option", CASES, ids=[f"{c}{o}" for c, o in CASES])
def test_output_in_an_unwritable_place(command, option):
    argv, _ = WRITERS[command]
    line = case([*argv, option, f"{FILE}/out"])          # under a regular file: nobody can write there
    assert option in line and f"{FILE} is a file, not a directory" in line, line
    line = case([*argv, option, "missing/out"])          # a parent that does not exist
    assert option in line and "directory missing does not exist" in line, line


TWO_ON_ONE = {
    "run": ["--mcap", "rec", "--rrd", "rec"],
    "sweep": ["--csv", "rows.csv", "--json-out", "rows.csv"],
    "sweep-params-toml": ["--csv", "rows.csv", "--mcap", "rows.params.toml"],   # the CSV's parameter file
    "sweep-input": ["--params", PARAMS, "--csv", PARAMS],
    "montecarlo": ["--params", PARAMS, "--out", PARAMS],
    "scan": ["--params", PARAMS, "--out", PARAMS],
    "reproduce": ["--params", "adir/summary.json", "--out", "adir"],
    "calibrate": ["--params", "adir/calibrated.toml", "--out", "adir"],
}


@pytest.mark.parametrize("name", list(TWO_ON_ONE))
def test_two_outputs_on_one_path(name, tmp_path):
    argv, _ = WRITERS[name.split("-")[0]]
    extra = TWO_ON_ONE[name]
    if name in ("reproduce", "calibrate"):       # the input lies where the output folder writes a file
        line = _with_input_in_folder(argv, extra)
    else:
        line = case([*argv, *extra])
    assert "would overwrite" in line, line


def _with_input_in_folder(argv, extra) -> str:
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        Path(tmp, "adir").mkdir()
        Path(tmp, extra[1]).write_text("[line]\nspan = 8.0\n")
        cwd = os.getcwd()
        os.chdir(tmp)
        try:
            code, stdout, stderr, wall = invoke([*argv, *extra])
            left = sorted(os.listdir(Path(tmp, "adir")))
        finally:
            os.chdir(cwd)
    assert code == 2 and wall < 5.0, (code, stderr, wall)
    assert left == [Path(extra[1]).name], left
    return stderr.strip()


def test_run_default_recording_folder_is_checked_first():
    """``--viewer save`` without ``--rrd`` writes recordings/<id>.rrd: the folder must be there."""
    line = case(["run", *NUMPY, "--viewer", "save"])
    assert "recordings" in line and "does not exist" in line, line


def test_overwrite_rules_of_check_outputs(tmp_path):
    """An existing file is replaced (atomically, when the command ends); an existing folder
    output is filled; a folder output's own files must not be folders."""
    from pantotaichi.io.paths import Output, check_outputs
    (tmp_path / "old.csv").write_text("x\n")
    assert check_outputs([Output("--csv", tmp_path / "old.csv")]) == [(tmp_path / "old.csv").resolve()]
    (tmp_path / "rep").mkdir()
    assert check_outputs([Output("--out", tmp_path / "rep", True, ("report.md",))])
    (tmp_path / "rep" / "report.md").mkdir()
    with pytest.raises(OSError, match="report.md is a directory where a file is written"):
        check_outputs([Output("--out", tmp_path / "rep", True, ("report.md",))])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old.csv", "rep"]   # the probes left nothing
