"""``pantotaichi sweep`` end to end with CliRunner: table, CSV, JSON, Ctrl-C (issue 6)."""
from __future__ import annotations

import csv
import json
import math
import os

from typer.testing import CliRunner

import pantotaichi.engines as engines
from pantotaichi.io.replay import read_archive
from pantotaichi_cli.main import app

SHORT = ["--engine", "numpy", "--dt", "2e-4", "--t-end", "3.05", "--no-progress"]


def test_sweep_writes_csv_json_and_table(tmp_path):
    csv_path, json_path = tmp_path / "r.csv", tmp_path / "r.json"
    result = CliRunner().invoke(app, ["sweep", "--set", "kb=3000,4000", "--set", "speed=100",
                                      *SHORT, "--chunk-size", "1", "--csv", str(csv_path),
                                      "--json-out", str(json_path)])
    assert result.exit_code == 0, result.output
    assert "sweep: 2 of 2 instances (0 diverged)" in result.stdout
    rows = list(csv.DictReader(csv_path.open()))
    assert [(r["instance"], float(r["kb"]), float(r["speed_kmh"])) for r in rows] == [
        ("0", 3000.0, 100.0), ("1", 4000.0, 100.0)]
    doc = json.loads(json_path.read_text())
    assert doc["summary"] == dict(doc["summary"], n_total=2, n_done=2, n_chunks=2, interrupted=False)
    assert doc["sweep"]["axes"] == {"kb": [3000.0, 4000.0], "speed": [100.0]}
    assert doc["sweep"]["units"]["speed"] == "km/h"
    # CSV and JSON carry the same numbers
    for r, j in zip(rows, doc["instances"]):
        assert math.isclose(float(r["eta_sigma"]), j["eta_sigma"], rel_tol=1e-12)
        assert j["status"] == "ok" and j["eta_sigma"] > 0
    # the effective parameter set is recorded: its hash in every row and in the JSON, its
    # values beside the CSV as a ready-to-use --params file that loads to the same hash
    from pantotaichi.params import load
    assert {r["params_hash"] for r in rows} == {doc["sweep"]["params"]["hash"]}
    assert load(str(tmp_path / "r.params.toml")).hash == doc["sweep"]["params"]["hash"]
    assert sorted(os.listdir(tmp_path)) == ["r.csv", "r.json", "r.params.toml"]   # no temporary files left


def test_json_on_stdout_is_one_document(tmp_path):
    result = CliRunner().invoke(app, ["sweep", "--set", "scenario=baseline,adverse", *SHORT, "--json"])
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    assert [r["scenario"] for r in doc["instances"]] == ["baseline", "adverse"]
    # the adverse scenario stiffens the supports by α_s = 1.10 (SPEC §3)
    assert [r["support_factor"] for r in doc["instances"]] == [1.0, 1.1]


def test_progress_bar_goes_to_stderr(tmp_path):
    result = CliRunner().invoke(app, ["sweep", *SHORT[:-1], "--progress", "--json"])
    assert result.exit_code == 0, result.output
    assert "ETA" in result.stderr and "100.0 %" in result.stderr
    json.loads(result.stdout)   # progress did not leak into the results


def test_ctrl_c_exits_130_and_keeps_finished_chunks(tmp_path, monkeypatch):
    real = engines.simulate
    calls = []

    def interrupt_second_chunk(model, **kw):
        calls.append(1)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(model, **kw)

    monkeypatch.setattr(engines, "simulate", interrupt_second_chunk)
    csv_path = tmp_path / "r.csv"
    result = CliRunner().invoke(app, ["sweep", "--set", "kb=3000:4000:3", *SHORT, "--chunk-size", "1",
                                      "--csv", str(csv_path)])
    assert result.exit_code == 130, result.output
    assert "interrupted: kept 1 of 3 instances (1 finished chunks)" in result.stderr
    assert "Traceback" not in result.output
    rows = list(csv.DictReader(csv_path.open()))
    assert [(r["instance"], float(r["kb"])) for r in rows] == [("0", 3000.0)]


def test_mcap_archive_holds_every_chunk(tmp_path):
    csv_path, mcap_path = tmp_path / "r.csv", tmp_path / "r.mcap"
    result = CliRunner().invoke(app, ["sweep", "--set", "kb=3000,4000", *SHORT, "--chunk-size", "1",
                                      "--csv", str(csv_path), "--mcap", str(mcap_path)])
    assert result.exit_code == 0, result.output
    meta, results = read_archive(mcap_path, strict=True)
    assert meta["archive"]["finished"] == [0, 1] and not meta["archive"]["interrupted"]
    assert meta["sweep"]["axes"] == {"kb": [3000.0, 4000.0]}
    rows = list(csv.DictReader(csv_path.open()))
    n_samples = round((3.05 - 3.0) * 1000) + 1   # static start at t_r = 3 s, 1 kHz
    for row, r in zip(rows, results):
        assert r.strip_force.shape == (n_samples, 2)
        assert math.isclose(r.indices["eta_sigma"], float(row["eta_sigma"]), rel_tol=1e-12)
        assert r.meta["spec"]["kb"] == float(row["kb"])


def test_error_in_a_later_chunk_removes_partial_files(tmp_path, monkeypatch):
    import pantotaichi.engines.stability as stability
    calls = []

    def unstable_second_chunk(model, dt, instances=None):
        calls.append(1)
        if len(calls) == 2:
            raise ValueError(f"dt = {dt:g} s is above the stability limit (test)")

    monkeypatch.setattr(stability, "check_time_step", unstable_second_chunk)
    out = tmp_path / "out"
    out.mkdir()
    result = CliRunner().invoke(app, ["sweep", "--set", "kb=3000:4000:3", *SHORT, "--chunk-size", "1",
                                      "--csv", str(out / "r.csv"), "--mcap", str(out / "r.mcap")])
    assert result.exit_code == 2, result.output
    assert result.stderr.strip().splitlines() == ["error: dt = 0.0002 s is above the stability limit (test)"]
    assert os.listdir(out) == []


def test_sigterm_keeps_finished_chunks_and_leaves_no_temporary_file(tmp_path):
    """SIGTERM (batch schedulers, containers, `timeout`) is handled like Ctrl-C: the chunks
    finished before it are written, the archive is closed and valid, exit code 143, and no
    temporary file is left behind."""
    import signal
    import subprocess
    import sys
    import time
    code = "from pantotaichi_cli.main import main; main()"
    args = ["sweep", "--set", "kb=3000:4000:40", "--engine", "numpy", "--dt", "2e-4", "--t-end", "3.1",
            "--chunk-size", "1", "--no-progress", "--csv", "r.csv", "--mcap", "r.mcap"]
    proc = subprocess.Popen([sys.executable, "-c", code, *args], cwd=tmp_path, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while True:   # wait until the temporary CSV holds the header and at least one finished row
        parts = [p for p in tmp_path.iterdir() if p.name.startswith(".r.csv.")]
        if parts and len(parts[0].read_text().splitlines()) >= 2:
            break
        assert time.monotonic() < deadline and proc.poll() is None, proc.communicate()
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143, err.decode()
    assert "interrupted: kept" in err.decode()
    rows = list(csv.DictReader((tmp_path / "r.csv").open()))
    assert 1 <= len(rows) < 40 and [int(r["instance"]) for r in rows] == list(range(len(rows)))
    meta, results = read_archive(tmp_path / "r.mcap", strict=True)
    assert meta["archive"]["interrupted"] and meta["archive"]["finished"] == list(range(len(rows)))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.csv", "r.mcap", "r.params.toml"]
