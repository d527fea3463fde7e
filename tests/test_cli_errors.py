"""Bad input to ``pantotaichi sweep``: one line on stderr, exit code 2, nothing written.

Issue 6, item 3: one test per kind of bad input. Each run also asks for a CSV and a JSON
file, so the test sees that nothing (not even a temporary file) is left behind.
"""
from __future__ import annotations

import os

from typer.testing import CliRunner

from pantotaichi_cli.main import app

SHORT = ["--engine", "numpy", "--dt", "2e-4", "--t-end", "3.05", "--no-progress"]


def one_line_error(result, match: str) -> str:
    """Exit code 2, one non-empty stderr line ``error: ...`` containing ``match``, no traceback."""
    assert result.exit_code == 2, result.output
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("error: ")
    assert match in lines[0], lines[0]
    assert "Traceback" not in result.output
    assert result.stdout == ""
    return lines[0]


def run_bad(tmp_path, args, match):
    """Run the sweep with outputs in tmp_path/out; check the one-line error contract."""
    out = tmp_path / "out"
    out.mkdir()
    result = CliRunner().invoke(app, ["sweep", *args, "--csv", str(out / "r.csv"),
                                      "--json-out", str(out / "r.json")])
    line = one_line_error(result, match)
    assert os.listdir(out) == []
    return line


def test_unknown_parameter_did_you_mean(tmp_path):
    run_bad(tmp_path, ["--set", "kbb=3000", *SHORT], "unknown sweep parameter 'kbb' (did you mean 'kb'?)")


def test_unknown_engine_did_you_mean(tmp_path):
    run_bad(tmp_path, ["--set", "kb=3000", "--engine", "nunpy", "--dt", "2e-4"], "did you mean 'numpy'")


def test_negative_stiffness(tmp_path):
    run_bad(tmp_path, ["--set", "kb=3000,-10", *SHORT], "kb = -10 N/m is outside the valid range (0, 1e+06] N/m (--set kb)")


def test_zero_half_spacing(tmp_path):
    run_bad(tmp_path, ["--set", "l0=0:0.2:3", *SHORT], "l0 = 0 m is outside the valid range (0, 0.6] m (--set l0)")


def test_zero_speed(tmp_path):
    run_bad(tmp_path, ["--set", "speed=0,100", *SHORT], "speed = 0 km/h is outside the valid range (0, 400] km/h (--set speed)")


def test_not_a_number(tmp_path):
    run_bad(tmp_path, ["--set", "cb=80,eighty", *SHORT], "cb: 'eighty' is not a number")


def test_malformed_grid(tmp_path):
    run_bad(tmp_path, ["--set", "kb=1000:2000", *SHORT], "a grid is start:stop:num")


def test_contacts_leave_the_line(tmp_path):
    # With no line ahead of s0 the rear strip (at s0 - l0) would start before the line: at
    # least one span of line before s0 is part of the valid range of line.lead_spans.
    run_bad(tmp_path, ["--param", "line.lead_spans=0", *SHORT],
            "line.lead_spans = 0 is outside the valid range [1, 100] (--param)")


def test_unknown_physical_parameter(tmp_path):
    run_bad(tmp_path, ["--param", "line.lead_span=3", *SHORT], "did you mean 'lead_spans'")


def test_dt_not_dividing_output_interval(tmp_path):
    run_bad(tmp_path, ["--engine", "numpy", "--dt", "3e-4", "--t-end", "3.05"], "must divide the output interval")


def test_dt_above_stability_limit(tmp_path):
    # A stiff spring box (kb = 1e6 N/m on a 1.9 kg strip) makes the explicit part of the
    # IMEX step unstable at dt = 1 ms (ρ ≈ 1.04, engines/stability.py) but not at 0.2 ms.
    line = run_bad(tmp_path, ["--set", "kb=3000,1e6", "--engine", "numpy", "--dt", "1e-3",
                              "--t-end", "3.05", "--no-progress"], "above the stability limit")
    assert "kb = 1e+06 N/m" in line


def test_malformed_toml(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[sweep]\nkb = [3000, 4000\n")
    run_bad(tmp_path, ["--file", str(bad), *SHORT], "malformed TOML")


def test_unknown_table_in_toml(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[swep]\nkb = [3000]\n")
    run_bad(tmp_path, ["--file", str(bad), *SHORT], "did you mean 'sweep'")


def test_unknown_run_setting_in_toml(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[sweep]\nkb = [3000]\n[run]\nchunksize = 4\n")
    run_bad(tmp_path, ["--file", str(bad), *SHORT], "did you mean 'chunk_size'")


def test_missing_file(tmp_path):
    run_bad(tmp_path, ["--file", str(tmp_path / "nope.toml"), *SHORT], "sweep file not found")


def test_unreadable_file(tmp_path):
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        # root reads through chmod 000; a directory is unreadable as a file for everyone
        target = tmp_path / "a_dir.toml"
        target.mkdir()
        run_bad(tmp_path, ["--file", str(target), *SHORT], "sweep file is a directory")
    else:
        target = tmp_path / "locked.toml"
        target.write_text("[sweep]\nkb = [3000]\n")
        target.chmod(0)
        run_bad(tmp_path, ["--file", str(target), *SHORT], "permission denied")


def test_not_utf8_file(tmp_path):
    bad = tmp_path / "latin1.toml"
    bad.write_bytes(b"[sweep]\nscenario = ['\xe9']\n")
    run_bad(tmp_path, ["--file", str(bad), *SHORT], "malformed TOML")


def test_unwritable_output_checked_before_running(tmp_path, monkeypatch):
    import pantotaichi.engines as engines

    def must_not_run(*a, **k):
        raise AssertionError("simulated although an output path is bad")

    monkeypatch.setattr(engines, "simulate", must_not_run)
    out = tmp_path / "out"
    out.mkdir()
    result = CliRunner().invoke(app, ["sweep", *SHORT, "--csv", str(out / "r.csv"),
                                      "--json-out", str(tmp_path / "missing" / "r.json")])
    assert result.exit_code == 2
    assert result.stderr.strip().splitlines() == [
        f"error: --json-out {tmp_path / 'missing' / 'r.json'}: directory {tmp_path / 'missing'} does not exist"]
    assert os.listdir(out) == []   # the CSV opened first was removed again


def test_change_ratio_outside_30_percent(tmp_path, monkeypatch):
    # The optimiser's design box is ±30 % (paper §4.2); a study given r = +35 % for kb
    # must stop before simulating anything.
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(app, ["study", "robustness", "--engine", "numpy", "--quick",
                                      "--r", "0.1,0,0.35,0"])
    one_line_error(result, "[-0.30, 0.30]")
    assert os.listdir(tmp_path) == []


def test_usage_errors_are_one_line_through_the_entry_point():
    """Typer's own usage errors (unknown option, bad type) via the console entry point:
    one `error:` line on stderr, exit code 2, no box and no traceback."""
    import subprocess
    import sys
    for args in (["run", "--nope"], ["run", "--speed", "abc"], ["sweep", "--chunk-size", "x"]):
        p = subprocess.run([sys.executable, "-c", "from pantotaichi_cli.main import main; main()", *args],
                           capture_output=True, text=True, timeout=120)
        assert p.returncode == 2, (args, p.stderr)
        lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
        assert len(lines) == 1 and lines[0].startswith("error:"), (args, p.stderr)
        assert "Traceback" not in p.stderr and "╭" not in p.stderr


def test_unknown_executor(tmp_path):
    run_bad(tmp_path, ["--set", "kb=3000", *SHORT, "--executor", "dusk"], "unknown executor 'dusk' (did you mean 'dask'?)")
