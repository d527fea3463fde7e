"""Shared by the refusal tests (test_input_properties.py, test_outputs_first.py): run the CLI
in-process through its console entry point and check the one-line refusal (issue 17)."""
from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from pantotaichi_cli.main import main


@pytest.fixture
def no_simulation(monkeypatch):
    """Any simulation fails the test: every refusal must come before one."""
    import pantotaichi.bench as bench
    import pantotaichi.engines as engines
    import pantotaichi.engines.numpy_engine as numpy_engine
    import pantotaichi.engines.reference as reference
    import pantotaichi.engines.taichi_engine as taichi_engine

    def simulated(*a, **k):
        raise AssertionError("simulated although the command should have been refused")

    for module, name in ((engines, "simulate"), (bench, "simulate"), (numpy_engine, "simulate_numpy"),
                         (reference, "simulate_reference"), (taichi_engine, "simulate_taichi")):
        monkeypatch.setattr(module, name, simulated)


def invoke(argv) -> tuple:
    """``pantotaichi *argv`` in this process, as the console entry point runs it:
    (exit code, stdout, stderr, wall seconds)."""
    t0 = time.perf_counter()
    with CliRunner().isolation() as (out, err, _):
        try:
            main([str(a) for a in argv])
            code = 0
        except SystemExit as exc:
            code = exc.code
        sys.stdout.flush()
        sys.stderr.flush()
        stdout, stderr = out.getvalue().decode(), err.getvalue().decode()
    return code, stdout, stderr, time.perf_counter() - t0


def assert_refused(code, stdout, stderr, argv) -> str:
    """Exit code 2, one ``error:`` line on stderr, no traceback; the line."""
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    assert code == 2, (argv, code, stderr, stdout)
    assert len(lines) == 1 and lines[0].startswith("error: "), (argv, stderr)
    assert "Traceback" not in stderr and "╭" not in stderr, (argv, stderr)
    return lines[0]


def refused(argv, files: dict | None = None, folders=()) -> str:
    """Run ``pantotaichi *argv`` in a fresh folder holding ``files`` (name → text) and ``folders``;
    assert the one-line refusal and that the folder holds nothing new afterwards."""
    with tempfile.TemporaryDirectory() as tmp:
        for name in folders:
            Path(tmp, name).mkdir(parents=True)
        for name, text in (files or {}).items():
            Path(tmp, name).write_text(text)
        before = sorted(str(p.relative_to(tmp)) for p in Path(tmp).rglob("*"))
        cwd = os.getcwd()
        os.chdir(tmp)
        try:
            code, stdout, stderr, _ = invoke(argv)
        finally:
            os.chdir(cwd)
        after = sorted(str(p.relative_to(tmp)) for p in Path(tmp).rglob("*"))
    line = assert_refused(code, stdout, stderr, argv)
    assert after == before, (argv, "wrote", sorted(set(after) - set(before)))
    return line
