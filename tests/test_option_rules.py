"""Issue 17's cases, one by one: no option silently ignored (``pantotaichi/needs.py``), the
cost guard (``pantotaichi/cost.py``), an unreachable scheduler refused in seconds, and every
override form of a sweep file's ``[params]``.

Each refusal is one ``error:`` line with exit code 2, nothing written and nothing simulated.
"""
from __future__ import annotations

import json
import socket
import time
from pathlib import Path

import pytest
from cli_refusal import invoke, no_simulation, refused  # noqa: F401 (a fixture)

ROOT = Path(__file__).resolve().parents[1]
TARGETS = str(ROOT / "examples" / "calibration" / "line_test.toml")
NUMPY = ["--engine", "numpy"]
RUN = ["run", *NUMPY, "--mcap", "r.mcap"]
SWEEP = ["sweep", *NUMPY, "--csv", "s.csv"]

# the option given → a command that would not use it; the words the refusal must hold
IGNORED = [
    (["run", "--engine", "reference", "--dt", "auto", "--mcap", "r.mcap"], "--dt needs an ensemble engine"),
    (["run", "--engine", "reference", "--dt", "2e-4"], "--dt needs an ensemble engine"),
    ([*RUN, "--tolerance", "1e-2"], "--tolerance needs --dt auto"),
    ([*RUN, "--backend", "gpu"], "--backend needs --engine taichi"),
    ([*RUN, "--precision", "f32"], "precision f32 needs the taichi engine"),
    ([*RUN, "--viewer", "spawn", "--rrd", "x.rrd"], "--rrd needs --viewer save"),
    ([*RUN, "--log-instances", "0"], "--log-instances needs a Rerun viewer"),
    (["run", *NUMPY, "--deflection-every", "2"], "--deflection-every needs --mcap"),
    ([*RUN, "--snapshot-every", "0", "--deflection-every", "2"], "--deflection-every needs --mcap and beam snapshots"),
    ([*SWEEP, "--scheduler", "tcp://127.0.0.1:1"], "--scheduler needs --executor dask"),
    ([*SWEEP, "--workers", "3"], "--workers needs --executor dask"),
    ([*SWEEP, "--executor", "dask", "--scheduler", "tcp://127.0.0.1:1", "--workers", "3"], "--workers needs"),
    ([*SWEEP, "--tolerance", "1e-2"], "--tolerance needs --dt auto"),
    (["sweep", "--engine", "reference", "--dt", "2e-4"], "--dt needs an ensemble engine"),
    ([*SWEEP, "--precision", "f32"], "precision f32 needs the taichi engine"),
    ([*SWEEP, "--json", "--rows", "3"], "--rows needs the table"),
    (["study", "response", "--engine", "reference", "--quick", "--dt", "1e-4"], "--dt needs an ensemble engine"),
    (["calibrate", TARGETS, *NUMPY, "--precision", "f32"], "precision f32 needs the taichi engine"),
    (["calibrate", TARGETS, *NUMPY, "--no-refine", "--refine-steps", "2"], "--refine-steps needs --refine"),
    (["calibrate", TARGETS, *NUMPY, "--seeds", "2"], "--seeds needs a targets case that lists no seeds"),
    (["calibrate", TARGETS, *NUMPY, "--profile-points", "0", "--profile-tolerance", "0.02"],
     "--profile-tolerance needs --profile-points above 0"),
]


@pytest.fixture(autouse=True)
def _no_simulation(no_simulation):
    """Every refusal here comes before anything is simulated."""


@pytest.mark.parametrize("argv, words", IGNORED, ids=[" ".join(a[:1] + a[-2:]) for a, _ in IGNORED])
def test_an_option_the_command_would_not_use_is_refused(argv, words):
    assert words in refused(argv)


def test_a_sweep_file_setting_that_needs_another_names_the_file():
    line = refused(["sweep", "--file", "s.toml"], {"s.toml": '[run]\nengine = "numpy"\nscheduler = "tcp://h:1"\n'})
    assert line == "error: scheduler ([run] of s.toml) needs --executor dask"


def test_a_default_is_never_refused_as_ignored(monkeypatch):
    """``--engine reference`` alone: dt, tolerance and backend keep their defaults, unrefused
    (the run reaches the engine, which the fixture turns into an AssertionError)."""
    with pytest.raises(AssertionError, match="simulated"):
        invoke(["run", "--engine", "reference", "--t-end", "3.21"])


# ---------------------------------------------------------------- the cost guard
def test_non_finite_t_end_in_every_command():
    """The issue's first case: t_end = inf was an OverflowError traceback."""
    assert "t_end" in refused(["run", *NUMPY, "--t-end", "inf"])
    assert "t_end" in refused(["sweep", *NUMPY, "--t-end", "inf"])
    assert "t_end" in refused(["study", "response", *NUMPY, "--t-end", "inf"])
    assert "run.t_end = inf" in refused(["sweep", "--file", "s.toml"], {"s.toml": "[run]\nt_end = inf\n"})
    text = Path(TARGETS).read_text().replace("t_end = 5.0", "t_end = inf")
    assert "case[0].t_end = inf" in refused(["calibrate", "t.toml", *NUMPY], {"t.toml": text})


def test_a_huge_run_is_refused_with_its_estimate_and_runs_with_yes():
    line = refused(["sweep", *NUMPY, "--set", "friction_seed=0:99999:100000", "--csv", "s.csv"])
    assert "estimated cost" in line and "100000 instances" in line and "--yes" in line
    assert "hour" in line or "days" in line
    code, _, _, _ = _yes(["sweep", *NUMPY, "--set", "friction_seed=0:99999:100000", "--yes"])
    assert code == "simulated"


def _yes(argv):
    try:
        return invoke(argv)
    except AssertionError as exc:      # the guard let it through: it reached the engine
        assert "simulated" in str(exc)
        return "simulated", "", "", 0.0


def test_tiny_dt_and_long_runs_are_refused():
    assert "estimated cost" in refused(["run", *NUMPY, "--dt", "1e-9"])
    assert "estimated cost" in refused(["run", *NUMPY, "--t-end", "1e6"])
    assert "estimated cost" in refused(["study", "response", *NUMPY, "--dt", "1e-9"])
    assert "estimated cost" in refused(["study", "scan", *NUMPY, "--n", "100000000", "--r", "0,0,0,0"])
    assert "estimated cost" in refused(["calibrate", TARGETS, *NUMPY, "--dt", "1e-7"])
    assert "estimated cost" in refused(["bench", "--n", "100000000"])


def test_bench_refuses_n_0_before_the_reference_path():
    assert "--n must be in [1, 2147483647], got 0" in refused(["bench", "--n", "0"])


def test_dt_auto_with_a_tiny_tolerance_is_refused_after_the_pilot(monkeypatch):
    """``--dt auto --tolerance 1e-12`` chooses dt = 1e-8 s: a run of hours. The pilot (two short
    runs of the extreme instances) is the only simulation; the run itself never starts."""
    import pantotaichi.ensemble as ensemble
    monkeypatch.undo()                        # the pilot may run (the fixture's engines are put back)
    monkeypatch.setattr(ensemble, "run_model", lambda *a, **k: pytest.fail("the run started"))
    line = refused(["run", *NUMPY, "--dt", "auto", "--tolerance", "1e-12", "--t-end", "3.3"])
    assert line.startswith("error: --dt auto chose 1e-08 s for --tolerance 1e-12: estimated cost"), line


# ---------------------------------------------------------------- Dask
def _closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_an_unreachable_scheduler_is_refused_in_seconds():
    port = _closed_port()
    t0 = time.perf_counter()
    line = refused(["sweep", *NUMPY, "--executor", "dask", "--scheduler", f"tcp://127.0.0.1:{port}", "--csv", "s.csv"])
    assert time.perf_counter() - t0 < 5.0
    assert f"no Dask scheduler answers at 127.0.0.1:{port}" in line


def test_a_peer_that_is_no_scheduler_is_refused_in_seconds():
    """Something answers TCP but is no Dask scheduler (it closes at once): Dask's own connect
    fails within its 5 s timeout, the sinks are removed."""
    import threading
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(8)
    port = server.getsockname()[1]

    def serve():
        while True:
            try:
                conn, _ = server.accept()
            except OSError:
                return
            conn.close()
    threading.Thread(target=serve, daemon=True).start()
    try:
        t0 = time.perf_counter()
        line = refused(["sweep", *NUMPY, "--dt", "2e-4", "--t-end", "3.02", "--executor", "dask",
                        "--scheduler", f"tcp://127.0.0.1:{port}", "--csv", "s.csv", "--no-progress"])
        assert time.perf_counter() - t0 < 12.0     # the 3 s probe passes; Dask gives up within 5 s
        assert "no Dask scheduler answers" in line
    finally:
        server.close()


# ---------------------------------------------------------------- sweep-file [params]
FORMS = {
    "table": "[params.line]\ntrail_spans = 3\n",
    "bare dotted": "[params]\nline.trail_spans = 3\n",
    "quoted dotted": '[params]\n"line.trail_spans" = 3\n',
    "mixed": '[params]\n"line.trail_spans" = 3\n[params.contact]\nstiffness = 9e4\n',
}


@pytest.mark.parametrize("form", list(FORMS))
def test_every_override_form_of_a_sweep_file(form, tmp_path):
    from pantotaichi.sweep.plan import load_sweep_file
    path = tmp_path / "s.toml"
    path.write_text(FORMS[form])
    loaded = load_sweep_file(path)
    assert loaded.params["line"] == {"trail_spans": 3}


def test_a_flat_or_repeated_params_key_is_refused_by_name():
    line = refused(["sweep", "--file", "s.toml"], {"s.toml": "[params]\ntrail_spans = 3\n"})
    assert line == ('error: [params] trail_spans names no parameter group; write "line.trail_spans" = ... '
                    'or put it under [params.line] (s.toml)')
    line = refused(["sweep", "--file", "s.toml"],
                   {"s.toml": '[params]\n"line.trail_spans" = 3\n[params.line]\ntrail_spans = 4\n'})
    assert "line.trail_spans is given twice" in line


def test_the_dotted_key_reaches_the_plan(tmp_path):
    from pantotaichi.sweep import make_plan
    path = tmp_path / "s.toml"
    path.write_text('[run]\nengine = "numpy"\n[params]\n"line.trail_spans" = 3\n')
    plan = make_plan(sweep_file=path)
    assert plan.params.line.trail_spans == 3
    assert json.loads(json.dumps(plan.describe()["params"]["values"]["line"]["trail_spans"])) == 3


def test_the_guard_counts_the_line_a_long_run_needs():
    """20 km of travel at 120 km/h is a 2500-span line: 150× the default protocol's 130 beam dofs
    per step (``cost.dof_scale``). The estimate counts them (35 s of CPU at 130 dofs would pass),
    and a sliding window caps them at its own spans."""
    from pantotaichi.config import EngineConfig
    from pantotaichi.cost import estimate
    from pantotaichi.ensemble import EnsembleSetup
    from pantotaichi.model import InstanceSpec, Timeline
    tl = Timeline(t_end=600.0)
    setup = EnsembleSetup(timeline=tl, engine="taichi", config=EngineConfig(layout="scalar"))
    spans = setup.spans_for([InstanceSpec(speed=120 / 3.6)])
    assert spans > 2400
    short, long = estimate(setup, 1).cpu_s, estimate(setup, 1, spans=spans).cpu_s
    assert long / short == pytest.approx((spans * 4 + 1) / 65, rel=1e-12)
    windowed = estimate(EnsembleSetup(timeline=tl, engine="taichi", config=EngineConfig(layout="scalar", window=True)),
                        1, spans=spans).cpu_s
    assert windowed / short == pytest.approx((98 * 4 + 1) / 65, rel=1e-12)
    line = refused(["run", "--t-end", "600", "--speed", "120"])
    assert "estimated cost" in line and "--yes" in line
