"""The line's spare length beyond the last contact is an accuracy setting (issue 12 item 4a):
waves reflected from the far end reach the contacts, and the indices converge as it grows,
like the mesh and dt (docs/scheme.md "Spare length")."""
import pytest

from pantotaichi.model import Timeline
from pantotaichi.params import load
from pantotaichi.studies.response import run_spare_length
from pantotaichi.studies.runner import StudyConfig


@pytest.fixture(scope="module")
def table():
    # the soft 8.5 m-span line reflects most (6e5 N/m supports), 0.4 s window at 120 km/h
    cfg = StudyConfig(params=load("span-8.5").params, scenario="baseline", elements_per_span=2,
                      timeline=Timeline(t_end=3.6, window_start=3.2))
    return run_spare_length(cfg, spans=(2, 8, 16, 24))


def test_indices_converge_with_the_spare_length(table):
    rows = {r["trail_spans"]: r["change_vs_longest_pct"] for r in table["rows"]}
    worst = {n: max(abs(rows[n][k]) for k in ("eta_sigma", "eta_U", "max", "mean", "min")) for n in rows}
    # the far-end reflection decays along the line: the change vs 24 spans falls with every
    # step (measured on this coarse mesh: 1.4 % at 2 spans — in the max —, 0.16 % at 8,
    # 0.001 % at 16), so the spare length converges like the mesh and dt
    assert worst[2] > worst[8] > worst[16] and worst[16] <= 0.01
    assert table["trail_spans"] == 2 and table["max_abs_change_pct_at_setting"] == max(
        abs(v) for v in rows[2].values())


def test_long_lines_see_the_same_random_fields():
    """Fields are normalised over their first 256 m and extend the same stream beyond, so a
    line longer than that (32 spare spans here) sees the same field where it overlaps."""
    import numpy as np
    from pantotaichi.model import scenario
    short = scenario.wire_irregularity(200.0, 0.25, 2.5e-3, 1.0, 7)
    long = scenario.wire_irregularity(500.0, 0.25, 2.5e-3, 1.0, 7)
    assert np.array_equal(long[:len(short)], short)
