"""Every command's numeric options and file fields, driven with bad values (issue 17, item 6).

Property: NaN, ±inf, 0 and negatives where the valid range excludes them, values beyond the
range, huge values (refused by the range or the cost guard, ``pantotaichi/cost.py``) and
wrong types give exit code 2, one ``error:`` line on stderr, no traceback, and no file in
the working directory — before anything is simulated (the engines are replaced by a
function that fails the test). The valid ranges are read from their one home (field
metadata) where there is one, so the test follows a range that moves.

The commands run in-process through the console entry point (``pantotaichi_cli.main:main``,
which turns Typer's own usage errors into the same one line), a few examples per option.
"""
from __future__ import annotations

import math
from dataclasses import fields
from pathlib import Path

import pytest
from cli_refusal import no_simulation, refused  # noqa: F401 (a fixture)
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from pantotaichi.calibration.setup import CalibrationSetup
from pantotaichi.config import EngineConfig
from pantotaichi.ensemble import MESH_RANGE
from pantotaichi.model.spec import SPEC_RANGES
from pantotaichi.params import Range, field_info

ROOT = Path(__file__).resolve().parents[1]
TARGETS = ROOT / "examples" / "calibration" / "paper_tables_1_2.toml"    # its cases list no seeds: --seeds is used
NUMPY = ["--engine", "numpy"]
EXAMPLES = settings(max_examples=3, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])


@pytest.fixture(autouse=True)
def _no_simulation(no_simulation):
    """Every test here: refused before anything is simulated."""


# ---------------------------------------------------------------- bad values from a range
ALWAYS_BAD = ("nan", "inf", "-inf", "-nan", "abc", "1e400", "")


def _text(x) -> str:
    return repr(x) if isinstance(x, float) else str(x)


def outside(valid: Range | None, integer: bool = False, huge: bool = True):
    """Values outside ``valid`` (and the always-bad ones), as command-line text."""
    options = [st.sampled_from(ALWAYS_BAD)]
    if integer:
        options.append(st.sampled_from(["2.5", "1e3x", "0x10"]))
    num = st.integers if integer else (lambda **kw: st.floats(allow_nan=False, allow_infinity=False, **kw))
    if valid is not None and valid.lo is not None:
        lo = valid.lo
        if integer:
            options.append(st.integers(min_value=-10**12, max_value=math.ceil(lo) - 1 if not valid.lo_open else lo))
        else:
            options.append(num(min_value=-1e12, max_value=lo, exclude_max=not valid.lo_open))
    if valid is not None and valid.hi is not None:
        hi = valid.hi
        if integer:
            options.append(st.integers(min_value=math.floor(hi) + 1 if not valid.hi_open else hi, max_value=10**30))
        else:
            options.append(num(min_value=hi, max_value=1e300, exclude_min=not valid.hi_open))
    elif huge:
        options.append(st.sampled_from(["1e300"] if not integer else [str(10**30)]))
    return st.one_of(*options).map(_text)


def meta(cls, name: str) -> tuple:
    f = next(f for f in fields(cls) if f.name == name)
    return f.metadata["range"], f.metadata.get("integer", False)


SPEED = SPEC_RANGES["speed"][0]
SPEED_KMH = Range(SPEED.lo, SPEED.hi * 3.6, lo_open=True)
TIME_BAD = Range(3.2, None, lo_open=True)          # t_end must exceed the default window start 3.2 s
WINDOW_BAD = Range(3.0, 5.0, hi_open=True)         # t_run = 3 s ≤ window_start < t_end = 5 s
STEP = Range(0.0, None, lo_open=True)              # dt: positive; huge: refused (does not divide 1 ms)


def eng(name):
    return meta(EngineConfig, name)


def cal(name):
    return meta(CalibrationSetup, name)


# (command and context, option, valid range, integer?, huge values refused?) — every numeric
# option of every command; "huge" is left out where the range is open above and a huge value is valid
OPTIONS = [
    # run
    (["run", *NUMPY, "--mcap", "r.mcap"], "--speed", SPEED_KMH, False),
    (["run", *NUMPY, "--mcap", "r.mcap"], "--friction-seed", SPEC_RANGES["friction_seed"][0], True),
    (["run", *NUMPY, "--mcap", "r.mcap"], "--height-seed", SPEC_RANGES["height_seed"][0], True),
    *[(["run", *NUMPY, "--mcap", "r.mcap"], f"--{k}", SPEC_RANGES[k][0], False) for k in ("l0", "lk", "kb", "cb")],
    (["run", *NUMPY, "--mcap", "r.mcap"], "--F0", SPEC_RANGES["F0"][0], False),
    (["run", *NUMPY, "--mcap", "r.mcap"], "--dt", STEP, False),
    (["run", *NUMPY, "--dt", "auto", "--mcap", "r.mcap"], "--tolerance", *eng("tolerance")),
    (["run", *NUMPY, "--mcap", "r.mcap"], "--t-end", TIME_BAD, False),
    (["run", *NUMPY, "--mcap", "r.mcap"], "--window-start", WINDOW_BAD, False),
    (["run", *NUMPY, "--mcap", "r.mcap"], "--elements-per-span", MESH_RANGE, True),
    (["run", *NUMPY, "--mcap", "r.mcap"], "--snapshot-every", *eng("snapshot_every")),
    (["run", *NUMPY, "--mcap", "r.mcap"], "--deflection-every", Range(1, None), True, False),
    # sweep
    (["sweep", *NUMPY, "--csv", "s.csv"], "--dt", STEP, False),
    (["sweep", *NUMPY, "--dt", "auto", "--csv", "s.csv"], "--tolerance", *eng("tolerance")),
    (["sweep", *NUMPY, "--csv", "s.csv"], "--t-end", Range(3.0, None, lo_open=True), False),
    (["sweep", *NUMPY, "--csv", "s.csv"], "--window-start", WINDOW_BAD, False),
    (["sweep", *NUMPY, "--csv", "s.csv"], "--elements-per-span", MESH_RANGE, True),
    (["sweep", *NUMPY, "--csv", "s.csv"], "--chunk-size", *eng("chunk_size")),
    (["sweep", *NUMPY, "--executor", "dask", "--csv", "s.csv"], "--workers", Range(1, 256), True),
    (["sweep", *NUMPY, "--csv", "s.csv"], "--rows", Range(0, None), True, False),
    # studies
    (["study", "response", *NUMPY, "--quick"], "--dt", STEP, False),
    (["study", "response", *NUMPY], "--t-end", TIME_BAD, False),
    (["study", "montecarlo", *NUMPY, "--quick", "--r", "0,0,0,0", "--out", "mc.json"], "--n", Range(2, None), True),
    (["study", "montecarlo", *NUMPY, "--quick", "--r", "0,0,0,0", "--out", "mc.json"], "--seed",
     SPEC_RANGES["friction_seed"][0], True),
    (["study", "scan", *NUMPY, "--quick", "--r", "0,0,0,0", "--out", "scan.json"], "--n", Range(2, None), True),
    (["study", "budget", *NUMPY, "--quick"], "--run-in", Range(0.0, None, lo_open=True), False),
    (["study", "budget", *NUMPY, "--quick"], "--speeds", SPEED_KMH, False),
    (["reproduce", *NUMPY, "--quick", "--out", "rep"], "--seeds", Range(1, None), True),
    (["reproduce", *NUMPY, "--out", "rep"], "--t-end", TIME_BAD, False),
    (["reproduce", *NUMPY, "--quick", "--out", "rep"], "--dt", STEP, False),
    # calibrate
    *[(["calibrate", TARGETS, *NUMPY, "--out", "cal"], f"--{n.replace('_', '-')}", *cal(a))
      for n, a in (("seeds", "n_seeds"), ("n_scan", "n_scan"), ("refine_steps", "refine_steps"),
                   ("refine_passes", "refine_passes"), ("profile_points", "profile_points"),
                   ("profile_tolerance", "profile_tolerance"), ("scan_seed", "scan_seed"),
                   ("elements_per_span", "elements_per_span"))],
    (["calibrate", TARGETS, *NUMPY, "--out", "cal"], "--dt", STEP, False),
    (["calibrate", TARGETS, *NUMPY, "--out", "cal"], "--chunk-size", *eng("chunk_size")),
    # bench
    (["bench"], "--n", Range(1, 2**31 - 1), True),
    (["bench"], "--dt", STEP, False),
    (["bench"], "--duration", Range(0.0, None, lo_open=True), False),
    (["bench"], "--reference-window", Range(0.0, None, lo_open=True), False),
    (["bench"], "--numpy-max-n", Range(0, None), True, False),
    (["bench"], "--lanes", *eng("lanes")),
    (["bench"], "--repeat", Range(1, 1000), True),
]
OPTIONS = [tuple(o) + (True,) * (5 - len(o)) for o in OPTIONS]


@pytest.mark.parametrize("command, option, valid, integer, huge", OPTIONS,
                         ids=[f"{c[0]}{'-' + c[1] if c[0] == 'study' else ''}{o}" for c, o, *_ in OPTIONS])
def test_bad_option_value_is_one_line_and_writes_nothing(command, option, valid, integer, huge):
    @EXAMPLES
    @given(value=outside(valid, integer, huge))
    @example(value="nan")
    @example(value="inf")
    def check(value):
        refused([*command, option, value])
    check()


CONTEXTS = sorted({tuple(map(str, c)) for c, *_ in OPTIONS if "dask" not in c})


@pytest.mark.parametrize("command", CONTEXTS, ids=[" ".join(c[:2]) for c in CONTEXTS])
def test_each_command_above_reaches_the_engine_when_its_values_are_valid(command, tmp_path, monkeypatch):
    """The control: without a bad value each command passes every check (and reaches the engine,
    which the fixture turns into an AssertionError), so each refusal above is the bad value's."""
    from cli_refusal import invoke
    monkeypatch.chdir(tmp_path)
    with pytest.raises(AssertionError, match="simulated"):
        invoke(list(command))


# ---------------------------------------------------------------- file fields
TOML_WRONG = st.sampled_from(["nan", "inf", "-inf", '"abc"', '""', "true", "[1.0]", "{ a = 1 }"])
"""TOML values no numeric field takes: non-finite numbers and wrong types."""


def _toml(x: str) -> str:
    """A command-line text as TOML: a number as it is, anything else as a string."""
    try:
        float(x)
    except ValueError:
        return f'"{x}"'
    return x if "x" not in x and x != "1e400" else f'"{x}"'


def file_value(valid, integer: bool = False, huge: bool = False):
    """Bad TOML values of a field with range ``valid``: wrong types, non-finite, outside the range."""
    return st.one_of(TOML_WRONG, outside(valid, integer, huge).filter(lambda x: x != "").map(_toml))


LINE_SPAN = field_info("line", "span")["range"]
SWEEP_FILES = {   # name → (TOML with {v}, the field's range, integer?, huge refused?)
    "run.t_end": ("[run]\nengine = \"numpy\"\nt_end = {v}\n", Range(3.0, None, lo_open=True), False, True),
    "run.dt": ("[run]\nengine = \"numpy\"\ndt = {v}\n", STEP, False, True),
    "run.chunk_size": ("[run]\nengine = \"numpy\"\nchunk_size = {v}\n", eng("chunk_size")[0], True, True),
    "sweep.kb": ("[sweep]\nkb = [{v}]\n[run]\nengine = \"numpy\"\n", SPEC_RANGES["kb"][0], False, True),
    "sweep.speed": ("[sweep]\nspeed = {v}\n[run]\nengine = \"numpy\"\n", SPEED_KMH, False, True),
    "sweep.shared": ("[sweep]\n\"line.span\" = [{v}]\n[run]\nengine = \"numpy\"\n", LINE_SPAN, False, True),
    "params.table": ("[run]\nengine = \"numpy\"\n[params.line]\nspan = {v}\n", LINE_SPAN, False, True),
    "params.dotted": ("[run]\nengine = \"numpy\"\n[params]\n\"line.span\" = {v}\n", LINE_SPAN, False, True),
}


@pytest.mark.parametrize("name", list(SWEEP_FILES))
def test_bad_sweep_file_field(name):
    template, valid, integer, huge = SWEEP_FILES[name]

    @EXAMPLES
    @given(value=file_value(valid, integer, huge))
    @example(value="inf")
    @example(value="nan")
    def check(value):
        refused(["sweep", "--file", "s.toml", "--csv", "s.csv"], {"s.toml": template.format(v=value)})
    check()


PARAM_FIELDS = [("line", "span"), ("line", "trail_spans"), ("contact", "stiffness"), ("pantograph", "strip_mass"),
                ("friction", "mu_max"), ("lumped", "static_uplift")]


@pytest.mark.parametrize("group, name", PARAM_FIELDS)
def test_bad_parameter_file_field(group, name):
    valid = field_info(group, name)["range"]
    integer = name.endswith("_spans")

    @EXAMPLES
    @given(value=file_value(valid, integer, True))
    @example(value="inf")
    @example(value="nan")
    def check(value):
        refused(["run", *NUMPY, "--params", "p.toml", "--mcap", "r.mcap"],
                {"p.toml": f"[{group}]\n{name} = {value}\n"})
    check()


TARGET_CASE = ('[free]\n"line.wire_irregularity_rms" = "0:4e-3"\n'
               '[[case]]\nname = "c"\nspeed = {speed}\nt_end = {t_end}\nwindow_start = {window}\n'
               'seeds = [{seeds}]\n[case.statistics]\nstd = {{ value = {value}, weight = {weight}, '
               'tolerance = {tolerance}, scale = {scale} }}\n')
TARGET_FIELDS = {   # field → (its value in a valid case, its range, integer?, huge refused?)
    "speed": ("80.0", SPEED_KMH, False, True), "t_end": ("3.4", Range(3.2, None, lo_open=True), False, True),
    "window": ("3.2", Range(3.0, 3.4, hi_open=True), False, True),
    "seeds": ("2026", SPEC_RANGES["height_seed"][0], True, True),
    "value": ("21.0", Range(), False, False), "weight": ("1.0", Range(0.0, None), False, False),
    "tolerance": ("0.0", Range(0.0, None), False, False), "scale": ("20.0", Range(0.0, None, lo_open=True), False,
                                                                     False),
}


@pytest.mark.parametrize("name", list(TARGET_FIELDS))
def test_bad_targets_file_field(name):
    _, valid, integer, huge = TARGET_FIELDS[name]
    case = {k: v[0] for k, v in TARGET_FIELDS.items()}

    @EXAMPLES
    @given(value=file_value(valid, integer, huge))
    @example(value="inf")
    @example(value="nan")
    def check(value):
        text = TARGET_CASE.format(**dict(case, **{name: value}))
        refused(["calibrate", "t.toml", *NUMPY, "--out", "cal"], {"t.toml": text})
    check()


VALID_FILES = {   # the files above with valid values: they get through every check to the engine
    "sweep": (["sweep", "--file", "s.toml", "--dt", "2e-4", "--t-end", "3.02", "--no-progress"],
              {"s.toml": SWEEP_FILES["params.dotted"][0].format(v="8.5")}),
    "params": (["run", *NUMPY, "--params", "p.toml", "--t-end", "3.21"], {"p.toml": "[line]\nspan = 8.5\n"}),
    "targets": (["calibrate", "t.toml", *NUMPY, "--no-progress"],
                {"t.toml": TARGET_CASE.format(**{k: v[0] for k, v in TARGET_FIELDS.items()})}),
}


@pytest.mark.parametrize("name", list(VALID_FILES))
def test_the_valid_files_reach_the_engine(name, tmp_path, monkeypatch):
    """The control: with valid values the same commands pass every check (and reach the engine,
    which the fixture turns into an AssertionError), so a refusal above is the bad value's."""
    from cli_refusal import invoke
    argv, files = VALID_FILES[name]
    for fname, text in files.items():
        (tmp_path / fname).write_text(text)
    monkeypatch.chdir(tmp_path)
    with pytest.raises(AssertionError, match="simulated"):
        invoke(argv)


@EXAMPLES
@given(value=outside(field_info("line", "wire_irregularity_rms")["range"], huge=False).filter(lambda x: x != ""))
def test_bad_free_bound(value):
    refused(["calibrate", TARGETS, *NUMPY, "--free", f"line.wire_irregularity_rms={value}:4e-3", "--out", "cal"])


@EXAMPLES
@given(value=outside(SPEC_RANGES["kb"][0]).filter(lambda x: x != ""))
def test_bad_sweep_axis(value):
    refused(["sweep", *NUMPY, "--set", f"kb=3000,{value}", "--csv", "s.csv"])
    refused(["sweep", *NUMPY, "--set", f"kb={value}:4000:3", "--csv", "s.csv"])


@EXAMPLES
@given(value=outside(field_info("contact", "stiffness")["range"]).filter(lambda x: x != ""))
def test_bad_param_override(value):
    refused(["sweep", *NUMPY, "--param", f"contact.stiffness={value}", "--csv", "s.csv"])
