"""Seed-ensemble statistics (studies/bands.py) and the verdicts of the direction statements
(studies/directions.py, studies/claims.py) on constructed numbers, where the band and the
verdict are known by hand."""
import math

import numpy as np
import pytest

from pantotaichi.studies import bands
from pantotaichi.studies.claims import statements
from pantotaichi.studies.directions import directions, evaluate
from pantotaichi.studies.realisations import realisation_configs, seed_pairs
from pantotaichi.studies.runner import StudyConfig


def test_band_is_the_2_5_and_97_5_percentiles():
    v = np.arange(1.0, 17.0)             # 1 … 16: linear interpolation at ranks 0.375 and 14.625
    lo, hi = bands.band(v)
    assert lo == pytest.approx(1.375, abs=1e-12) and hi == pytest.approx(15.625, abs=1e-12)
    assert bands.band([3.0]) == (3.0, 3.0)
    assert bands.band([float("nan"), 2.0, None]) == (2.0, 2.0)      # NaN and None left out
    assert all(math.isnan(x) for x in bands.band([float("nan")]))


@pytest.mark.parametrize("values, sign, expected", [
    ([0.5, 1.0, 2.0, 3.0], +1, "holds"),          # band above zero, paper says +
    ([0.5, 1.0, 2.0, 3.0], -1, "contradicted"),   # band above zero, paper says −
    ([-3.0, -1.0, -0.2], -1, "holds"),
    ([-3.0, -1.0, -0.2], +1, "contradicted"),
    ([-1.0, 0.5, 2.0, 3.0], +1, "unresolved"),    # straddles zero
    ([-1.0, 0.5, 2.0, 3.0], -1, "unresolved"),
    ([0.0, 0.0, 2.0], +1, "unresolved"),          # the band touches zero: not strictly on the paper's side
    ([0.0, 0.0, 0.0], 0, "holds"),                # paper: no change; every realisation 0
    ([0.1, 0.2, 0.3], 0, "contradicted"),         # band excludes zero
    ([0.0, 0.0, 0.3], 0, "unresolved"),
    ([float("nan")] * 3, +1, "unresolved"),
])
def test_verdict_from_the_band(values, sign, expected):
    assert bands.judge(values, sign)["verdict"] == expected


def test_threshold_moves_the_comparison():
    # largest deviation 15–19 % against "below 20 %" (sign −1): holds; 18–25 %: unresolved
    assert bands.judge([15.0, 17.0, 19.0], -1, 20.0)["verdict"] == "holds"
    assert bands.judge([18.0, 21.0, 25.0], -1, 20.0)["verdict"] == "unresolved"
    assert bands.judge([21.0, 22.0, 25.0], -1, 20.0)["verdict"] == "contradicted"


def test_one_value_in_one_outlier_of_sixteen_still_holds_but_two_do_not():
    # S = 16: the 2.5 % point interpolates 0.375 of the way from the smallest to the next
    one = [-0.1] + [1.0] * 15            # lo = −0.1 + 0.375·1.1 = +0.3125 > 0
    two = [-1.0, -1.0] + [1.0] * 14      # lo = −1.0 < 0
    assert bands.judge(one, +1)["verdict"] == "holds"
    assert bands.judge(two, +1)["verdict"] == "unresolved"


def test_percentile_of_the_paper_value_is_a_mid_rank():
    ours = [1.0, 2.0, 3.0, 4.0]
    assert bands.percentile_of(0.0, ours) == 0.0
    assert bands.percentile_of(2.5, ours) == 50.0
    assert bands.percentile_of(3.0, ours) == 62.5      # 2 below + half of the one equal, of 4
    assert bands.percentile_of(9.0, ours) == 100.0
    assert math.isnan(bands.percentile_of(1.0, []))


def test_first_fractions_and_totals():
    orders = [["kb", "lk"], ["kb", "cb"], ["lk", "kb"], []]
    f = bands.first_fractions(orders, ("l0", "lk", "kb", "cb"))
    assert f == {"l0": 0.0, "lk": pytest.approx(1 / 3), "kb": pytest.approx(2 / 3), "cb": 0.0}
    assert bands.totals(["holds", "holds", "unresolved", "contradicted"]) == \
        {"held": 2, "contradicted": 1, "unresolved": 1, "total": 4}


def _by_text(text):
    return next(st for st in statements() if st.text == text)


def test_paired_statement_over_constructed_records():
    """adverse raises the force std: +2 … +6 % in every realisation holds; one realisation
    at −10 % makes the band straddle zero (unresolved), with the reference still holding."""
    st = _by_text("adverse raises the force std")
    recs = [{"response": {"baseline": {"std": 40.0}, "adverse": {"std": 40.0 * (1 + p / 100)}}} for p in (2, 4, 6)]
    out = evaluate(st, recs)
    assert out["verdict"] == "holds" and out["seeds"] == 3 and out["holds"]
    assert out["median"] == pytest.approx(4.0) and out["ours"] == pytest.approx(2.0)
    recs.append({"response": {"baseline": {"std": 40.0}, "adverse": {"std": 36.0}}})
    out = evaluate(st, recs)
    assert out["verdict"] == "unresolved" and out["holds"]
    assert out["band"][0] < 0 < out["band"][1]


def test_ranking_margin_and_first_fraction():
    st = _by_text("kb ranks first for η_σ [N]")
    def rec(kb, cb):
        trend = {p: {"eta_sigma": v} for p, v in (("l0", 0.01), ("lk", 0.02), ("kb", kb), ("cb", cb))}
        order = sorted(trend, key=lambda p: -abs(trend[p]["eta_sigma"]))
        return {"sensitivity": {"trend": trend, "ranking": {"eta_sigma": order}}}
    out = evaluate(st, [rec(0.2, 0.5), rec(0.3, -0.6), rec(0.1, 0.4)])   # cb first in all three
    assert out["verdict"] == "contradicted" and out["ours"] == "cb"
    assert out["first_fraction"]["cb"] == 1.0 and out["first_fraction"]["kb"] == 0.0
    assert out["median"] == pytest.approx(0.2 - 0.5)


def test_missing_quantities_read_nan_and_are_counted_out():
    """A record without Table 4 (every realisation but the reference) leaves r out: seeds = 1."""
    st = _by_text("r_lk has the paper's sign (-0.300)")
    out = evaluate(st, [{"table4": {"r": {"lk": -0.3}}}, {}, {}])
    assert out["seeds"] == 1 and out["verdict"] == "holds" and out["values"][1:] == [None, None]
    d = directions([{}, {}])
    assert d["total"] == len(statements()) and d["unresolved"] == d["total"] and d["seeds"] == 2


def test_realisation_seeds_extend_the_papers_table6_seeds():
    cfgs = realisation_configs(StudyConfig(), 6)
    assert cfgs[0] == StudyConfig()
    assert [f for f, _ in seed_pairs(cfgs)][:5] == [2026, 2117, 2208, 2299, 2390]
    assert len(set(seed_pairs(cfgs))) == 6
    with pytest.raises(ValueError, match="at least one"):
        realisation_configs(StudyConfig(), 0)
