"""The ``paper`` preset (docs/parameters.md "The `paper` preset"): it loads, its hash survives
a TOML round trip, it differs from ``line-test`` only in the calibrated fields (each
commented as such in the file), and every value lies within its valid range."""
from __future__ import annotations

from dataclasses import asdict

import pytest

from pantotaichi.params import GROUPS, check_value, load, preset_names, to_toml
from pantotaichi.params.files import preset_path

CALIBRATED = {
    "line.wire_irregularity_rms", "line.wire_irregularity_correlation",
    "line.wire_irregularity2_rms", "line.wire_irregularity2_wavelength", "line.wire_irregularity2_correlation",
    "pantograph.lower_arm_mass", "pantograph.lower_rod_mass", "pantograph.upper_arm_mass",
}
"""The fields the calibration set (docs/calibration.md#paper): the two bands of the wire
irregularity and the three frame-link masses (one tied factor). The balance-linkage kr was
free in stages 1–5 but not identified, so the final stage keeps line-test's a-priori value."""


def _flat(params) -> dict:
    return {f"{g}.{k}": v for g, vals in asdict(params).items() for k, v in vals.items()}


def test_paper_preset_loads_and_round_trips(tmp_path):
    assert "paper" in preset_names()
    eff = load("paper")
    assert eff.label == "paper"
    path = tmp_path / "paper_again.toml"
    path.write_text(to_toml(eff))
    assert load(str(path)).hash == eff.hash
    assert load(str(preset_path("paper"))).hash == eff.hash      # by path as by name


def test_paper_preset_changes_only_the_calibrated_fields():
    paper, line_test = _flat(load("paper").params), _flat(load("line-test").params)
    changed = {k for k in paper if paper[k] != line_test[k]}
    assert changed == CALIBRATED
    # the three frame masses are one factor × line-test's (a tied parameter)
    f = paper["pantograph.lower_arm_mass"] / line_test["pantograph.lower_arm_mass"]
    for k in ("pantograph.lower_rod_mass", "pantograph.upper_arm_mass"):
        assert paper[k] == pytest.approx(f * line_test[k], rel=1e-12)
    # every override in the file says where it came from
    lines = [ln for ln in preset_path("paper").read_text().splitlines()
             if "=" in ln and not ln.startswith(("#", "preset", "["))]
    assert len(lines) == len(CALIBRATED)
    assert all("calibrated, docs/calibration.md#paper" in ln for ln in lines)


def test_paper_preset_values_within_their_ranges():
    params = load("paper").params
    for group in GROUPS:
        for name, value in asdict(getattr(params, group)).items():
            check_value(group, name, tuple(value) if isinstance(value, list) else value, "paper preset")
