"""The README's ``## Tour`` runs as written (issue 6, item 5), so it cannot go stale.

Every line of the tour's bash block is executed in a scratch directory: ``pantotaichi``
commands through the Typer app (CliRunner), with a shorter run *appended* (a repeated
option's last value wins) so the test stays quick; ``rerun FILE`` cannot open a viewer
here, so the recording is opened with ``rerun.chunk.RrdReader`` instead. Any other
command fails the test: the tour may only show what this test can check.
"""
from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest
from typer.testing import CliRunner

from pantotaichi_cli.main import app

README = Path(__file__).resolve().parents[1] / "README.md"
# 0.05 s of running at 0.2 ms: 250 steps per instance instead of 3000
SHORTER = {"run": ["--t-end", "3.05", "--window-start", "3.02", "--dt", "2e-4"],
           "sweep": ["--t-end", "3.05", "--window-start", "3.02", "--dt", "2e-4", "--no-progress"],
           # no --seeds: the tour's targets file lists its own seeds (a --seeds would be refused as unused)
           "calibrate": ["--n-scan", "4", "--no-refine", "--profile-points", "3",
                         "--elements-per-span", "2", "--dt", "2e-4", "--no-progress"]}


def tour_commands(text: str, heading: str = "## Tour") -> list:
    """Command lines of the first ```bash block after the ``heading``."""
    section = text.split("\n" + heading, 1)
    assert len(section) == 2, f"README.md has no '{heading}' section"
    block = re.search(r"```bash\n(.*?)```", section[1], re.S)
    assert block, "the Tour section has no ```bash block"
    return [line.strip() for line in block.group(1).splitlines()
            if line.strip() and not line.strip().startswith("#")]


def test_tour_shows_run_sweep_view_replay():
    heads = [shlex.split(c)[:2] for c in tour_commands(README.read_text())]
    assert heads == [["pantotaichi", "run"], ["pantotaichi", "sweep"], ["rerun", heads[2][1]],
                     ["pantotaichi", "replay"]]


def check_recording(path: Path) -> None:
    rrd = pytest.importorskip("rerun.chunk", reason="rerun-sdk not installed")
    assert path.is_file(), f"the tour opens {path}, which the run did not write"
    entities = {chunk.entity_path for chunk in rrd.RrdReader(str(path)).stream()}
    assert any("force" in e for e in entities), sorted(entities)


def test_tour_commands_run(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "recordings").mkdir()
    runner = CliRunner()
    for line in tour_commands(README.read_text()):
        argv = shlex.split(line)
        if argv[0] == "rerun":
            check_recording(tmp_path / argv[1])
            continue
        assert argv[0] == "pantotaichi", f"tour line not covered by this test: {line}"
        args = argv[1:] + SHORTER.get(argv[1], [])
        result = runner.invoke(app, args)
        assert result.exit_code == 0, f"{line}\n{result.output}"
        assert "Traceback" not in result.output
        assert result.stdout.strip(), f"{line} printed no results"
    assert (tmp_path / "recordings" / "tour_sweep.csv").read_text().count("\n") == 1 + 14


def test_own_line_section_runs(tmp_path, monkeypatch):
    """``## Your own line and pantograph``: a parameter file, a run with it, a sweep over a
    line parameter, a calibration against measured statistics, the calibrated set."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "recordings").mkdir()
    (tmp_path / "examples").symlink_to(README.parent / "examples")
    lines = tour_commands(README.read_text(), "## Your own line and pantograph")
    assert [shlex.split(c)[1] for c in lines] == ["params", "run", "sweep", "calibrate", "params"]
    runner = CliRunner()
    for line in lines:
        argv = shlex.split(line)
        result = runner.invoke(app, argv[1:] + SHORTER.get(argv[1], []))
        assert result.exit_code == 0, f"{line}\n{result.output}"
        assert "Traceback" not in result.output
    from pantotaichi.params import load
    assert load("myline.toml").params.line.span == 8.5
    assert (tmp_path / "recordings" / "myline_sweep.csv").read_text().count("\n") == 1 + 6
    calibrated = load("recordings/myline_calibration/calibrated.toml")
    assert calibrated.params.line.span == 8.5            # calibrated on top of myline.toml
    assert (tmp_path / "recordings" / "myline_calibration" / "profile.png").is_file()
