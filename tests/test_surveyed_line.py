"""A line from a survey, a measured wire profile, a stretch of the line (issue 19, items 1–3, 6, 7).

Reference results: a survey of equal spans from x = 0 with the start at ``lead_spans`` spans is
the built-in line itself, so its model arrays must equal the built-in ones bit for bit and so
must every index of a run (the kernels are bitwise reproducible, tests/test_golden.py); the
same holds for a profile file that holds the synthetic field's own samples. Unequal spans are
checked on the model level against closed forms (rigid-body modes, total weight); the engines
of this branch refuse them with one line (issue 19: the kernels' side lifts that).
"""
from __future__ import annotations

import math
import numpy as np
import pytest
from typer.testing import CliRunner

from pantotaichi import simulate
from pantotaichi.config import EngineConfig
from pantotaichi.indices import acceptance
from pantotaichi.model import InstanceSpec, Timeline, build_model, scenario
from pantotaichi.params import G, apply_overrides, load, params_hash, record, to_toml
from pantotaichi.sweep import make_plan, run_sweep
from pantotaichi_cli.main import app

TINY = Timeline(t_end=3.3, window_start=3.1)
CONFIG = EngineConfig(dt=2e-4, snapshot_every=0)
EPS = 2


def write_csv(path, header, rows) -> str:
    """A CSV file with ``header`` and rows of numbers written to the last bit."""
    lines = [",".join(header)] + [",".join(repr(float(v)) for v in r) for r in rows]
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def uniform_survey(tmp_path, n=40, span=8.0):
    return write_csv(tmp_path / "supports.csv", ["x_m", "height_offset_m"], [(i * span, 0.0) for i in range(n)])


def surveyed(base, **line):
    return apply_overrides(base, {"line": line})


ARRAYS = ("qc0", "q_start", "qc_start", "q_static", "qc_static", "roughness", "mu", "support_heights", "offsets")


def test_uniform_survey_is_the_built_in_line(tmp_path):
    """Equal spans from 0, start at lead_spans·span: the same mesh, fields and static start,
    bit for bit, and the same indices from a run (within 1e-12: here equal)."""
    base = load().params
    params = surveyed(base, survey=uniform_survey(tmp_path), start_position=base.line.lead_spans * base.line.span)
    specs = [InstanceSpec(speed=80 / 3.6, scenario="adverse"), InstanceSpec(speed=120 / 3.6, height_seed=5)]
    a = build_model(specs, base, elements_per_span=EPS, timeline=TINY)
    b = build_model(specs, params, elements_per_span=EPS, timeline=TINY)
    assert b.line.uniform and b.line.origin == 0.0 and a.s0 == b.s0
    for name in ARRAYS:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    for band in ("mass_band", "beam_stiffness_band", "gravity_load"):
        assert np.array_equal(getattr(a.line, band), getattr(b.line, band)), band
    assert np.array_equal(a.line.stiffness_band(1.1), b.line.stiffness_band(1.1))
    ra, rb = simulate(a, "taichi", CONFIG), simulate(b, "taichi", CONFIG)
    for x, y in zip(ra, rb):
        for k in ("eta_sigma", "eta_U", "mean", "max", "min", "lp20_stat_min"):
            assert abs(x.indices[k] - y.indices[k]) <= 1e-12 * abs(x.indices[k]), k


def test_stretch_of_a_survey(tmp_path):
    """A stretch from S: lead spans before the span holding S (added before the survey's
    start), the mesh in line positions origin + x, s0 = S − origin; the survey's heights,
    stiffnesses and clamp masses at its supports, the nominal values on added spans."""
    rows = [(8.0 * i, 1e-3 * (i % 3), 4e6 + 1e5 * i, 6.0 + 0.1 * i) for i in range(30)]
    path = write_csv(tmp_path / "s.csv", ["x_m", "height_offset_m", "stiffness_n_per_m", "clamp_mass_kg"], rows)
    base = load().params
    m = build_model([InstanceSpec()], surveyed(base, survey=path, start_position=4.0), elements_per_span=EPS,
                    timeline=TINY)
    lp = base.line
    assert m.line.origin == -2 * 8.0 and m.s0 == 4.0 + 16.0          # two spans added before x = 0
    assert np.array_equal(m.line.support_stiffnesses[:2], [lp.support_stiffness] * 2)
    assert np.array_equal(m.line.support_stiffnesses[2:5], [4e6, 4.1e6, 4.2e6])
    assert np.array_equal(m.line.clamp_mass[2:4], [6.0, 6.1]) and m.line.clamp_mass[0] == lp.support_mass
    # the surveyed heights add to the scenario's deviations (baseline: none)
    assert np.array_equal(m.support_heights[0][2:6], [0.0, 1e-3, 2e-3, 0.0])
    assert m.meta["stretch"]["start_position_m"] == 4.0 and m.meta["stretch"]["added_spans"] == 2
    k = m.line.stiffness_band(1.0)[0, m.line.support_dof] - m.line.beam_stiffness_band[0, m.line.support_dof]
    assert np.allclose(k, m.line.support_stiffnesses, rtol=1e-12)


def test_unequal_spans_mesh(tmp_path):
    """Spans 8, 7.5, 9, 12.5, 6, ...: each span keeps ≥ 4 elements, more where it is longer than
    the median (8 m: n = ⌈4 L/8⌉), element matrices of each length. Closed forms: rigid
    translation and rotation are null vectors of the bending stiffness, the consistent mass of
    a translation is ρA·length plus the lumped masses, the weight vector sums to their weight."""
    spans = [8.0, 7.5, 9.0, 12.5, 6.0] * 6
    x = np.concatenate([[0.0], np.cumsum(spans)])
    path = write_csv(tmp_path / "u.csv", ["x_m", "height_offset_m"], [(v, 0.0) for v in x])
    base = load().params
    m = build_model([InstanceSpec()], surveyed(base, survey=path, start_position=20.0), elements_per_span=4,
                    timeline=TINY)
    mesh, lp = m.line, base.line
    assert not mesh.uniform
    counts = np.diff(mesh.support_dof) // 2
    stretch_spans = np.diff(mesh.support_x)
    assert np.array_equal(counts, np.maximum(4, np.ceil(stretch_spans * 4 / 8.0 * (1 - 1e-9))))
    assert np.allclose(mesh.node_x[mesh.support_dof // 2], mesh.support_x, rtol=0, atol=1e-12)
    assert np.allclose(np.repeat(stretch_spans / counts, counts), mesh.element_lengths, rtol=1e-12)
    from pantotaichi.model import beam
    k = beam.band_to_dense(mesh.beam_stiffness_band)
    nx = mesh.node_x
    trans = np.zeros(mesh.n_dof)
    trans[0::2] = 1.0
    rot = np.zeros(mesh.n_dof)
    rot[0::2], rot[1::2] = nx, 1.0
    scale = np.abs(k).max() * nx[-1]
    assert np.abs(k @ trans).max() <= 1e-12 * scale and np.abs(k @ rot).max() <= 1e-9 * scale
    mass = beam.band_to_dense(mesh.mass_band)
    assert mesh.origin == 0.0           # S = 20 m lies in the third span: the lead spans are surveyed
    n_joints = len(np.arange(lp.joint_offset, nx[-1], lp.joint_spacing))
    lumped = lp.support_mass * mesh.n_supports + lp.joint_mass * n_joints
    assert trans @ mass @ trans == pytest.approx(lp.mass_per_length * nx[-1] + lumped, rel=1e-12)
    assert -np.sum(mesh.gravity_load[0::2]) == pytest.approx(G * (trans @ mass @ trans), rel=1e-12)
    # N(ξ) is a partition of unity at any point (the y shape functions sum to 1)
    pts = np.linspace(0.1, nx[-1] - 0.1, 37)
    assert np.allclose(mesh.point_vectors(pts) @ trans, 1.0, rtol=0, atol=1e-12)
    # the engines locate a contact by its own element (issue 19, kernel side): a stretch of
    # unequal spans runs, its contact never lost on this smooth survey
    (res,) = simulate(m, "numpy", CONFIG)
    assert res.status == "ok" and np.all(np.isfinite(res.strip_force)) and res.indices["min"] > 0


def test_profile_equal_to_the_synthetic_samples_reproduces_the_synthetic_run(tmp_path):
    """A profile file holding the synthetic field's samples at the grid positions (mode
    replace) gives the same r(s), bit for bit, and the same run."""
    base = load().params
    spec = InstanceSpec(speed=80 / 3.6, height_seed=7)
    a = build_model([spec], base, elements_per_span=EPS, timeline=TINY)
    h = a.mu_spacing
    grid = a.line.origin + np.arange(a.roughness.shape[1]) * h
    path = write_csv(tmp_path / "profile.csv", ["x_m", "dz_m"], zip(grid, a.roughness[0]))
    params = surveyed(base, wire_profile=path, wire_profile_mode="replace")
    b = build_model([spec], params, elements_per_span=EPS, timeline=TINY)
    assert np.array_equal(a.roughness, b.roughness)
    for name in ARRAYS:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    ra, rb = simulate(a, "taichi", CONFIG)[0], simulate(b, "taichi", CONFIG)[0]
    assert ra.indices["eta_sigma"] == rb.indices["eta_sigma"] and ra.indices["max"] == rb.indices["max"]
    # "add": the profile on top of the synthetic field
    c = build_model([spec], surveyed(base, wire_profile=path, wire_profile_mode="add"), elements_per_span=EPS,
                    timeline=TINY)
    assert np.array_equal(c.roughness, 2 * a.roughness)


def test_fine_profile_is_averaged_over_each_grid_cell(tmp_path):
    """A profile finer than the grid is averaged over each cell of width h: a sinusoid of
    wavelength λ comes out scaled by sin(πh/λ)/(πh/λ) (the box filter's response), here
    0.738 at λ = 0.6 m, h = 0.25 m (the piecewise-linear integral of a 1 cm profile is exact
    to (2π·0.01/λ)²/12 ≈ 1e-4)."""
    lam, h = 0.6, 0.25
    x = np.arange(0.0, 200.0, 0.01)
    path = write_csv(tmp_path / "fine.csv", ["x_m", "dz_m"], zip(x, 1e-3 * np.sin(2 * np.pi * x / lam)))
    ref = load().params
    ref = surveyed(ref, wire_profile=path).line.wire_profile
    n = 400
    r = scenario.measured_profile(ref, 50.0, n, h, (0.0, 90.0))
    grid = 50.0 + np.arange(n) * h
    want = 1e-3 * math.sin(math.pi * h / lam) / (math.pi * h / lam) * np.sin(2 * np.pi * grid / lam)
    assert np.allclose(r, want, rtol=0, atol=1e-3 * 1e-3)


def test_data_files_enter_the_record_and_hash(tmp_path):
    """A survey's path and content hash are in the record; a changed file changes the hash; a
    set without the new fields keeps its hash; the written parameter file loads to the same set."""
    path = uniform_survey(tmp_path)
    (tmp_path / "line.toml").write_text('[line]\nsurvey = "supports.csv"\nstart_position = 16.0\n')
    eff = load(str(tmp_path / "line.toml"))
    rec = record(eff)
    assert rec["values"]["line"]["survey"]["path"] == path
    assert rec["values"]["line"]["survey"]["sha256"] == eff.params.line.survey.sha256
    assert "survey" not in record(load())["values"]["line"] and load().hash == params_hash(load().params)
    back = tmp_path / "back.toml"
    back.write_text(to_toml(eff))
    assert load(str(back)).hash == eff.hash
    write_csv(tmp_path / "supports.csv", ["x_m", "height_offset_m"], [(i * 8.0, 1e-4) for i in range(40)])
    assert load(str(tmp_path / "line.toml")).hash != eff.hash
    with pytest.raises(ValueError, match="changed since it was loaded"):
        build_model([InstanceSpec()], eff.params)


def test_start_position_is_a_sweep_axis(tmp_path):
    """--set start_position_m=...: one ensemble per stretch, rows name it, the worst row found;
    a stretch beyond the survey is refused before anything runs."""
    survey = uniform_survey(tmp_path)
    (tmp_path / "line.toml").write_text(f'[line]\nsurvey = "{survey}"\n')
    settings = {"engine": "numpy", "dt": 2e-4, "t_end": 3.05, "elements_per_span": 2}
    plan = make_plan(["start_position_m=16,120"], settings=settings, params=str(tmp_path / "line.toml"))
    assert plan.shared_axes == ["start_position_m"] and [b.params.line.start_position for b in plan.blocks()] == [
        16.0, 120.0]

    class Rows:
        rows: list = []

        def write(self, rows):
            self.rows.extend(rows)
    sink = Rows()
    run_sweep(plan, sink)
    assert [r["start_position_m"] for r in sink.rows] == [16.0, 120.0]
    assert sink.rows[0]["params_hash"] != sink.rows[1]["params_hash"]
    assert all(r["lp20_stat_min"] == r["lp20_mean"] - 3 * r["lp20_std"] for r in sink.rows)
    from pantotaichi_cli.sweep_cmd import worst_row
    assert worst_row(sink.rows)["lp20_stat_min"] == min(r["lp20_stat_min"] for r in sink.rows)
    with pytest.raises(ValueError, match="lies outside the survey"):
        make_plan(["start_position_m=16,320"], settings=settings, params=str(tmp_path / "line.toml"))


def test_acceptance_summary_by_hand():
    """F = 100 + 10 sin(2π·2 t): the 20 Hz filter passes 2 Hz (gain 1 − 2·10⁻⁸ for a 4th-order
    Butterworth applied twice), so F_m = 100, σ = 10/√2 (whole periods), F_m − 3σ = 78.79 N, up
    to the filter's start-up at the window's ends (measured: 1.4·10⁻⁵ relative on F_m; 1e-4)."""
    fs = 1000.0
    t = np.arange(0, 2.0, 1 / fs)
    out = acceptance(100 + 10 * np.sin(2 * np.pi * 2 * t), fs)
    assert out["lp20_mean"] == pytest.approx(100.0, rel=1e-4)
    assert out["lp20_std"] == pytest.approx(10 / math.sqrt(2), rel=1e-4)
    assert out["lp20_stat_min"] == pytest.approx(100 - 30 / math.sqrt(2), rel=1e-4)
    assert out["contact_loss_pct"] == 0.0 and out["low_force_flag"] == 0.0
    lossy = acceptance(np.where(t < 0.5, 0.0, 100.0), fs)      # a quarter of the window at 0 N
    assert lossy["contact_loss_pct"] == 25.0
    assert acceptance(20 + 30 * np.sin(2 * np.pi * 2 * t), fs)["low_force_flag"] == 1.0


BAD_SURVEYS = [
    ("x_m,height_offset_m\n0,0\n8,0\n8,0\n", "x_m must increase strictly: line 4"),
    ("x_m,height_offset_m\n0,0\n8,nan\n16,0\n", "line 3, height_offset_m = nan: every value must be a finite"),
    ("0,0\n8,0\n16,0\n", "missing header row"),
    ("x_m,height_offset_m\n0,0\n8,3\n16,0\n", "height_offset_m = 3 is outside [-0.2, 0.2]: given in mm?"),
    ("x_m,height_offset_m\n0,0\n8000,0\n16000,0\n", "is 8000 m, outside [1, 30] m: positions in mm?"),
    ("x_m,height_mm\n0,0\n8,0\n", "unknown column of a survey file 'height_mm'"),
    ("x_m\n0\n8\n", "missing column(s) height_offset_m"),
]


@pytest.mark.parametrize("text,match", BAD_SURVEYS)
def test_bad_survey_is_refused_with_one_line(tmp_path, text, match):
    (tmp_path / "s.csv").write_text(text)
    (tmp_path / "line.toml").write_text('[line]\nsurvey = "s.csv"\n')
    res = CliRunner().invoke(app, ["params", "--params", str(tmp_path / "line.toml")])
    assert res.exit_code == 2 and res.stdout == ""
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and match in lines[0], res.stderr


def test_bad_profile_joints_and_stretch_are_refused(tmp_path):
    survey = uniform_survey(tmp_path)
    cases = [
        ('[line]\nwire_profile = "p.csv"\n', "p.csv", "x_m,dz_m\n0,0\n1,2.5\n2,0\n", "dz_m = 2.5 is outside"),
        ('[line]\nwire_profile = "p.csv"\n', "p.csv", "x_m,dz_m\n0,0\n0,0\n", "x_m must increase strictly"),
        (f'[line]\nsurvey = "{survey}"\njoints = "j.csv"\n', "j.csv", "x_m\n6000\n18000\n",
         "the rail joint at x_m = 6000 lies outside the survey"),
        (f'[line]\nsurvey = "{survey}"\nstart_position = 400.0\n', None, None,
         "the stretch from 400 m to 433.333 m (start_position + travel of the fastest instance) lies outside the survey"),
        ('[line]\nstart_position = 40.0\n', None, None, "line.start_position = 40 m needs a surveyed line"),
        ('[line]\nwire_profile_mode = "sum"\n', None, None, "line.wire_profile_mode = 'sum': choose from replace, add"),
        ('[line]\nwire_profile = "p.csv"\n', "p.csv", "x_m,dz_m\n0,0\n30,0\n", "the wire profile covers 0–30 m; the run goes from 16 to 49.3333 m"),
    ]
    for toml, name, text, match in cases:
        if name:
            (tmp_path / name).write_text(text)
        (tmp_path / "line.toml").write_text(toml)
        res = CliRunner().invoke(app, ["run", "--params", str(tmp_path / "line.toml"), "--engine", "numpy",
                                       "--t-end", "4"])
        lines = res.stderr.strip().splitlines()
        assert res.exit_code == 2 and len(lines) == 1 and match in lines[0], (match, res.stderr)


def test_run_covers_a_length(tmp_path):
    """--length L: t_end = t_r + L / v (the slowest speed); not together with --t-end."""
    from pantotaichi_cli.run_cmd import run_end
    assert run_end(None, 100.0, [72.0, 144.0]) == pytest.approx(3.0 + 100.0 / 20.0)
    with pytest.raises(ValueError, match="not both"):
        run_end(4.0, 100.0, [72.0])



def test_hermite_bending_waves():
    """docs/surveyed-line.md "The shortest wavelength resolved": the eigenfrequencies of a
    simply supported beam of 2 m Hermite elements against (mπ/L)²√(EI/ρA): a bending
    wavelength of 4 L_e within 0.4 %, 2.5 L_e within 2.35 % (measured 0.395 % and 2.304 %)."""
    from scipy.linalg import eigh
    from pantotaichi.model import beam
    ei, rho_a, le, n = 2.2e5, 7.2, 2.0, 40
    length, nd = n * le, 2 * (n + 1)
    k, m = np.zeros((nd, nd)), np.zeros((nd, nd))
    for e in range(n):
        k[2 * e:2 * e + 4, 2 * e:2 * e + 4] += beam.element_stiffness(ei, le)
        m[2 * e:2 * e + 4, 2 * e:2 * e + 4] += beam.element_mass(rho_a, le)
    keep = [i for i in range(nd) if i not in (0, nd - 2)]         # y = 0 at both ends
    w = np.sqrt(eigh(k[np.ix_(keep, keep)], m[np.ix_(keep, keep)], eigvals_only=True))

    def error(wavelength):
        mode = int(round(2 * length / wavelength))
        return w[mode - 1] / ((mode * np.pi / length) ** 2 * np.sqrt(ei / rho_a)) - 1
    assert 0 < error(4 * le) < 0.004 and 0 < error(2.5 * le) < 0.0235
