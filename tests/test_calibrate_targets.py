"""Calibration extensions (issue 12 item 2): tolerant, one-sided and zero targets, the
``worst`` objective, and tied (scale) free parameters — each checked against a value
computed by hand here; the one simulation is tiny (2 elements per span, 0.3 s of running)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from pantotaichi import simulate
from pantotaichi.calibration import (CalibrationSetup, CalibrationTargets, Case, ScaleParameter, Target, calibrate,
                                     load_targets, parse_free, parse_free_list)
from pantotaichi.calibration.batching import split_candidate
from pantotaichi.calibration.free import overrides
from pantotaichi.calibration.objective import residual_rows, score
from pantotaichi.config import EngineConfig
from pantotaichi.model import InstanceSpec, Timeline, build_model
from pantotaichi.params import KMH, load

TINY = Timeline(t_end=3.3, window_start=3.1)
CONFIG = EngineConfig(dt=2e-4, snapshot_every=0)
FRAME = "scale:pantograph.lower_arm_mass,pantograph.lower_rod_mass,pantograph.upper_arm_mass"


def test_tolerant_zero_target_by_hand():
    # the paper's adverse minimum: 0 N, met below 5 N, scaled by the adverse mean 112.44 N
    t = Target("min", 0.0, tolerance=5.0, scale=112.44, side="at-most")
    assert t.error(np.array([0.0, 3.0, 5.0, 12.0])).tolist() == pytest.approx([0, 0, 0, 7.0 / 112.44], abs=1e-15)
    # symmetric tolerance: |m − y| − τ beyond the band, signed, relative to |y|
    t = Target("std", 40.0, tolerance=2.0)
    assert t.error(43.0) == pytest.approx(1.0 / 40.0) and t.error(37.0) == pytest.approx(-1.0 / 40.0)
    assert t.error(41.0) == 0.0
    # one-sided lower bound, and the plain target (τ = 0, S = |y|)
    assert Target("mean", 100.0, side="at-least").error(110.0) == 0.0
    assert Target("mean", 100.0, side="at-least").error(90.0) == pytest.approx(-0.1)
    assert Target("mean", -50.0).error(-45.0) == pytest.approx(0.1)
    # the seed *mean* is compared, and the residual row counts the seeds that meet it alone
    case = Case("a120", 120 * KMH, "adverse", targets=(Target("min", 0.0, tolerance=5.0, scale=112.44,
                                                              side="at-most"),))
    stats = np.array([[3.0, 12.0]])                                # seed mean 7.5 N
    assert score([case], [stats])["worst"] == pytest.approx(2.5 / 112.44, rel=1e-12)
    # mean-max: the per-seed errors 0 and 7/112.44, averaged over the seeds
    assert score([case], [stats])["mean-max"] == pytest.approx(3.5 / 112.44, rel=1e-12)
    row = residual_rows([case], [stats])[0]
    assert row["seeds_met"] == 1 and row["rel_error"] == pytest.approx(2.5 / 112.44)
    assert (row["tolerance"], row["scale"], row["side"]) == (5.0, 112.44, "at-most")


def test_worst_objective_by_hand():
    # case 1: mean 100 (w 1) seeds 110, 100 → e +0.05; std 20 (w 2) seeds 17, 19 → e −0.10
    # case 2: max 200 (w 2) seeds 230, 230 → e +0.15; min 0 ± 5 over 100 (w 1) seeds 25, 25 → e 0.20
    c1 = Case("c1", 20.0, targets=(Target("mean", 100.0, 1.0), Target("std", 20.0, 2.0)))
    c2 = Case("c2", 30.0, targets=(Target("max", 200.0, 2.0), Target("min", 0.0, 1.0, 5.0, 100.0, "at-most")))
    stats = [np.array([[110.0, 100.0], [17.0, 19.0]]), np.array([[230.0, 230.0], [25.0, 25.0]])]
    out = score([c1, c2], stats)
    # J_worst = max_k (w_k / max w) |e_k| = max(0.5·0.05, 1·0.10, 1·0.15, 0.5·0.20) = 0.15
    assert out["worst"] == pytest.approx(0.15, rel=1e-12)
    assert out["rms"] == pytest.approx(math.sqrt((0.05**2 + 2 * 0.10**2 + 2 * 0.15**2 + 0.20**2) / 6), rel=1e-12)
    # equal weights: the plain worst |e_k|, here the tolerant zero target's 0.20
    c2u = Case("c2", 30.0, targets=(Target("max", 200.0), Target("min", 0.0, 1.0, 5.0, 100.0, "at-most")))
    assert score([c2u], stats[1:])["worst"] == pytest.approx(0.20, rel=1e-12)


def test_targets_file_tolerant_keys(tmp_path):
    t = load_targets("examples/calibration/paper_tables_1_2.toml")
    assert [c.name for c in t.cases] == ["80 km/h baseline", "120 km/h baseline", "120 km/h adverse"]
    assert t.n_targets == 12
    zero = t.cases[2].targets[1]
    assert (zero.statistic, zero.measured, zero.tolerance, zero.scale_value, zero.side) == \
        ("min", 0.0, 5.0, 112.44, "at-most")
    assert t.cases[2].describe(1)["statistics"]["min"]["scale"] == 112.44
    base = 'name = "x"\n[[case]]\nspeed = 80\n[case.statistics]\n'
    for line, match in (("min = 0.0", "explicit scale"),
                        ("min = { value = 0.0, scale = 0.0 }", "scale = 0 must be a finite number > 0"),
                        ("min = { value = 1.0, tolerance = -1 }", "tolerance = -1 must be"),
                        ('min = { value = 1.0, side = "at-mots" }', "did you mean 'at-most'"),
                        ("min = { value = 1.0, tolerence = 1 }", "did you mean 'tolerance'")):
        path = tmp_path / "t.toml"
        path.write_text(base + line + "\n")
        with pytest.raises(ValueError, match=match):
            load_targets(path)


def test_scale_parameter_by_hand():
    base = load().params
    f = parse_free(f"{FRAME}=1:3.5")
    assert isinstance(f, ScaleParameter) and f.unit == "-" and f.start_value(base) == 1.0
    assert f.value(0.6) == pytest.approx(2.5)
    # frame ×2.5: 14, 3, 9 kg → 35, 7.5, 22.5 kg (the research's heavy frame)
    ov = overrides((f, parse_free("pantograph.pitch_stiffness=100:3000:log")), (2.5, 1000.0), base)
    assert ov == {"pantograph": {"lower_arm_mass": 35.0, "lower_rod_mass": 7.5, "upper_arm_mass": 22.5,
                                 "pitch_stiffness": 1000.0}}
    assert f.field_bounds("pantograph", "upper_arm_mass", base) == (9.0, 31.5)
    assert f.field_bounds("pantograph", "strip_mass", base) is None
    # every scaled value at both bounds is checked against its field's range: 14 kg × 20 > 200 kg
    with pytest.raises(ValueError, match=r"lower_arm_mass = 280 kg is outside the valid range \[0.1, 200\]"):
        parse_free(f"{FRAME}=1:20").check(base)
    with pytest.raises(ValueError, match="given twice: pantograph.upper_arm_mass"):
        parse_free_list([f"{FRAME}=1:3.5", "pantograph.upper_arm_mass=5:20"])
    with pytest.raises(ValueError, match="only real-valued"):
        parse_free("scale:line.lead_spans,line.span=1:2")
    with pytest.raises(ValueError, match="did you mean 'upper_arm_mass'"):
        parse_free("scale:pantograph.uper_arm_mass=1:2")


def test_scale_parameter_in_a_calibration():
    """A tied factor on kb and cb (spec-routed: no new model): the calibrated set has
    kb = f·3500 N/m and cb = f·80 N·s/m, and the optimum's statistics are a direct run's."""
    start = load()
    case = Case("c", 80 * KMH, "baseline", TINY, (Target("std", 15.0), Target("mean", 110.0)))
    free = (parse_free("scale:kb,cb=0.7:1.3"),)
    setup = CalibrationSetup(CalibrationTargets((case,), "scale"), free, start, n_seeds=1, n_scan=2, refine=False,
                             profile_points=0, objective="worst", config=CONFIG, elements_per_span=2)
    out = calibrate(setup)
    f = out.values()["scale:pantograph.spring_box_stiffness,pantograph.spring_box_damping"]
    assert out.params.params.pantograph.spring_box_stiffness == pytest.approx(3500.0 * f, rel=1e-12)
    assert out.params.params.pantograph.spring_box_damping == pytest.approx(80.0 * f, rel=1e-12)
    _, model_params, spec_kw, key = split_candidate(start.params, overrides(free, (f,), start.params), "t")
    assert key == start.params and spec_kw == {"kb": pytest.approx(3500 * f), "cb": pytest.approx(80 * f)}
    direct = simulate(build_model([InstanceSpec(speed=80 * KMH, height_seed=2026, friction_seed=2026,
                                                kb=3500 * f, cb=80 * f)], start.params, elements_per_span=2,
                                  timeline=TINY), "taichi", CONFIG)[0]
    assert out.best.stats[0][0, 0] == pytest.approx(direct.indices["std"], rel=1e-9)
    assert out.J == pytest.approx(max(abs(direct.indices["std"] - 15) / 15, abs(direct.indices["mean"] - 110) / 110),
                                  rel=1e-9)


def test_second_band_is_array_only():
    """The band fields of r(s) only shape the per-instance roughness: candidates share a model."""
    base = load().params
    ov = {"line": {"wire_irregularity2_rms": 3e-3, "wire_irregularity2_wavelength": 12.0,
                   "wire_irregularity2_correlation": 16.0, "wire_irregularity_wavelength": 2.0}}
    full, model_params, spec_kw, key = split_candidate(base, ov, "t")
    assert key == base and spec_kw == {} and full.line.wire_irregularity2_rms == 3e-3


def test_target_checks_itself():
    with pytest.raises(ValueError, match="needs a scale"):
        Target("min", 0.0)
    with pytest.raises(ValueError, match="side of min must be one of"):
        Target("min", 1.0, side="below")
