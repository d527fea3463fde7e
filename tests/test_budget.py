"""Fluctuation budget and run-in (issue 12, items 1 and 4b; studies/budget.py)."""
import math
from dataclasses import replace

import pytest

from pantotaichi.model import Timeline
from pantotaichi.params import KMH
from pantotaichi.studies.budget import RUN_IN, run_budget, windowed
from pantotaichi.studies.runner import quick_config, run_specs, spec


@pytest.fixture(scope="module")
def budget():
    cfg = quick_config("taichi").with_(timeline=Timeline(t_end=3.5, window_start=3.2), elements_per_span=2)
    return cfg, run_budget(cfg, speeds_kmh=(120.0,), cases=("baseline", "adverse"), run_in=(0.5, 1.0))


def test_sources_are_variance_differences(budget):
    cfg, b = budget
    base, adv = b["points"]
    assert list(base["sources"]) == ["nominal line", "start transient", "wire irregularity"]
    assert list(adv["sources"])[3:] == ["friction field", "support heights", "support stiffness"]
    # the baseline's sources telescope to its full case exactly (bookkeeping, not physics)
    for k in ("eta_sigma", "imbalance_rms"):
        assert base["quadrature_sum"][k] == pytest.approx(base["full"][k], rel=1e-12)
    # a source's row is the signed RMS of the variance it adds over the nominal line: recompute one
    off = cfg.with_(params=replace(cfg.params, line=replace(cfg.params.line, wire_irregularity_rms=0.0)))
    nominal, friction = run_specs(off, [spec(cfg, speed=120 * KMH, scenario=s) for s in ("baseline", "friction")])
    tl = cfg.timeline
    a, n = (windowed(r, tl.window_start, tl.t_end - tl.window_start, tl.sample_rate) for r in (friction, nominal))
    dv = a["imbalance_rms"] ** 2 - n["imbalance_rms"] ** 2
    assert adv["sources"]["friction field"]["imbalance_rms"] == pytest.approx(math.copysign(abs(dv) ** 0.5, dv),
                                                                              rel=1e-9)
    assert adv["sources"]["friction field"]["imbalance_rms"] > 0     # the friction field drives the imbalance


def test_run_in_table_is_over_one_stretch_of_line(budget):
    cfg, b = budget
    span, v = cfg.params.line.span, 120 * KMH
    for p in b["points"]:
        rows = p["run_in"]
        assert [r["run_in_s"] for r in rows] == pytest.approx([0.2, 0.5, 1.0])   # the study's own run-in first
        for r in rows:   # k more spans of lead, so every window covers the same stretch
            assert abs(r["actual_run_in_s"] - r["run_in_s"]) <= 0.5 * span / v + 1e-9
            assert r["actual_run_in_s"] + r["extra_spans"] * span / v == pytest.approx(1.0)
    assert RUN_IN == (0.2, 1.0, 3.0, 10.0)


def test_second_band_counts_as_the_wire_irregularity():
    """With only band 2 of r(s) on (the paper preset's long-wave band), the budget still
    switches the irregularity off for its nominal line and lists it as a source."""
    cfg = quick_config("taichi").with_(timeline=Timeline(t_end=3.5, window_start=3.2), elements_per_span=2)
    line = replace(cfg.params.line, wire_irregularity_rms=0.0, wire_irregularity2_rms=3e-3,
                   wire_irregularity2_wavelength=12.0, wire_irregularity2_correlation=16.0)
    cfg = cfg.with_(params=replace(cfg.params, line=line))
    b = run_budget(cfg, speeds_kmh=(120.0,), cases=("baseline",), run_in=(0.2,))
    (point,) = b["points"]
    assert list(point["sources"]) == ["nominal line", "start transient", "wire irregularity"]
    assert b["irregularity2_rms"] == 3e-3
    # the nominal line has no irregularity at all: the band's share is most of the variance
    assert point["sources"]["wire irregularity"]["eta_sigma"] > 3 * point["sources"]["nominal line"]["eta_sigma"]
    assert point["quadrature_sum"]["eta_sigma"] == pytest.approx(point["full"]["eta_sigma"], rel=1e-12)
