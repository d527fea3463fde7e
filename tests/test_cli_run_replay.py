"""``pantotaichi run`` and ``replay``: outputs, the one-line error contract, damaged archives."""
from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

import pantotaichi.engines as engines
from pantotaichi.io.replay import read_archive
from pantotaichi_cli.main import app

SHORT = ["--engine", "numpy", "--dt", "2e-4", "--t-end", "3.3", "--window-start", "3.1"]


def invoke(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


@pytest.fixture(scope="module")
def archived(tmp_path_factory):
    """One adverse 100 km/h run with an MCAP archive and an .rrd recording."""
    out = tmp_path_factory.mktemp("cli")
    res = invoke("run", *SHORT, "--speed", 100, "--scenario", "adverse", "--kb", 3200,
                 "--mcap", out / "run.mcap", "--rrd", out / "run.rrd", "--json")
    return out, res


def assert_one_line_error(res, match):
    assert res.exit_code == 2, res.output
    lines = [line for line in res.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: ") and match in lines[0], res.stderr
    assert "Traceback" not in res.output


def test_run_writes_both_files_and_prints_indices(archived):
    out, res = archived
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    (inst,) = data["instances"]
    assert inst["status"] == "ok" and inst["spec"]["kb"] == 3200.0
    assert inst["spec"]["speed"] == pytest.approx(100 / 3.6, rel=1e-15)
    assert data["files"]["mcap"] == str(out / "run.mcap") and (out / "run.rrd").stat().st_size > 0
    _, (back,) = read_archive(out / "run.mcap", strict=True)
    assert json.loads(json.dumps(back.indices)) == inst["indices"]


def test_replay_prints_the_same_indices(archived):
    out, run_res = archived
    res = invoke("replay", out / "run.mcap", "--json")
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert data["metadata"]["engine"] == "numpy" and data["metadata"]["archive"]["complete"]
    assert data["instances"][0]["indices"] == json.loads(run_res.stdout)["instances"][0]["indices"]
    assert data["instances"][0]["acceptance"] == json.loads(run_res.stdout)["instances"][0]["acceptance"]
    table = invoke("replay", out / "run.mcap")
    assert table.exit_code == 0 and "engine: numpy" in table.stdout and "adverse" in table.stdout
    assert "acceptance (EN 50367 style)" in table.stdout and "F_m−3σ" in table.stdout


def test_acceptance_of_an_archive_without_it_comes_from_its_histories(archived):
    """An archive written before the acceptance summary existed: replay computes it from the
    histories with the header's window, the same function on the same samples as the run."""
    from pantotaichi.indices import ACCEPTANCE_KEYS
    out, run_res = archived
    meta, (r,) = read_archive(out / "run.mcap", strict=True)
    want = {k: r.indices.pop(k) for k in ACCEPTANCE_KEYS}
    tl = meta["timeline"]
    assert r.acceptance(tl["window_start"], tl["sample_rate"]) == want
    assert json.loads(run_res.stdout)["instances"][0]["acceptance"]["lp20_stat_min"] == want["lp20_stat_min"]


def test_replay_of_a_truncated_archive_warns_and_exits_1(archived, tmp_path):
    out, _ = archived
    data = (out / "run.mcap").read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) - 100])   # the summary section is gone, the data is intact
    res = invoke("replay", cut)
    assert res.exit_code == 1, res.output
    assert res.stderr.strip().startswith("warning: ") and "truncated" in res.stderr
    assert "finished: 1" in res.stdout


@pytest.mark.parametrize("args, match", [
    (["--kb", "-1"], "kb = -1 N/m is outside the valid range (0, 1e+06] N/m (--kb)"),
    (["--speed", "5000"], "speed = 5000 km/h is outside the valid range (0, 400] km/h (--speed)"),
    (["--t-end", "3.0"], "window_start"),
    (["--dt", "3e-4"], "must divide the output interval"),
    (["--log-instances", "4"], "--log-instances"),
    (["--deflection-every", "0"], "--deflection-every"),
])
def test_bad_input_is_one_line_and_writes_nothing(tmp_path, args, match):
    res = invoke("run", *SHORT, *args, "--mcap", tmp_path / "x.mcap", "--rrd", tmp_path / "x.rrd")
    assert_one_line_error(res, match)
    assert list(tmp_path.iterdir()) == []


def test_unwritable_output_fails_before_simulating(tmp_path, monkeypatch):
    monkeypatch.setattr(engines, "simulate", lambda *a, **k: pytest.fail("simulated anyway"))
    assert_one_line_error(invoke("run", *SHORT, "--mcap", tmp_path / "no" / "x.mcap"), "does not exist")
    assert_one_line_error(invoke("run", *SHORT, "--rrd", tmp_path), "is a directory")


def test_replay_errors():
    assert_one_line_error(invoke("replay", "/no/such.mcap"), "no such file")
    res = invoke("run", "--viewer", "sometimes")
    assert res.exit_code == 2


def test_ctrl_c_exits_130_and_keeps_a_valid_archive(tmp_path, monkeypatch):
    real = engines.simulate

    def interrupted(model, **kw):
        def on_chunk(chunk):
            kw["on_chunk"](chunk)          # the chunk is archived and logged first
            raise KeyboardInterrupt
        return real(model, **dict(kw, on_chunk=on_chunk))

    monkeypatch.setattr(engines, "simulate", interrupted)
    res = invoke("run", *SHORT, "--mcap", tmp_path / "x.mcap", "--rrd", tmp_path / "x.rrd")
    assert res.exit_code == 130 and "interrupted" in res.stderr
    meta, results = read_archive(tmp_path / "x.mcap", strict=True)
    assert meta["archive"]["interrupted"] and meta["archive"]["unfinished"] == [0] and results == []
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.mcap", "x.rrd"]


def test_real_sigint_leaves_a_valid_archive(tmp_path):
    """A SIGINT sent to the process mid-run (not a simulated KeyboardInterrupt)."""
    import os
    import signal
    import subprocess
    import sys
    import time
    path = tmp_path / "sig.mcap"
    # the child gets Python's own SIGINT handler even when this process ignores SIGINT (a
    # background job of a non-interactive shell does, and its children inherit SIG_IGN)
    code = ("import signal; signal.signal(signal.SIGINT, signal.default_int_handler); "
            "from pantotaichi_cli.main import app; app()")
    proc = subprocess.Popen([sys.executable, "-c", code, "run", *SHORT[:4], "--t-end", "30", "--mcap", str(path)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=dict(os.environ, COLUMNS="100"))
    deadline = time.monotonic() + 60
    while not any(p.name.startswith(".sig.mcap.partial") for p in tmp_path.iterdir()):
        assert time.monotonic() < deadline and proc.poll() is None, proc.communicate()
        time.sleep(0.1)
    # 27 s of running at dt 0.2 ms, many times this 1 s; the signal ends the run long before
    time.sleep(1.0)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err.decode()
    meta, results = read_archive(path, strict=True)
    assert meta["archive"]["interrupted"] and results == []
    assert [p.name for p in tmp_path.iterdir()] == ["sig.mcap"]
