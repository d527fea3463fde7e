"""Lumped three-mass variant: the static uplift is set at the mean working height over the
line (issue 12 item 4: before, it was set at the start point — a support — so on a line with
soft supports the mean contact force was 112 N for a 110 N uplift)."""
from dataclasses import replace

import numpy as np
import pytest

from pantotaichi.config import EngineConfig
from pantotaichi.engines import simulate
from pantotaichi.model import InstanceSpec, Timeline, build_model
from pantotaichi.model.dynamics import outputs
from pantotaichi.model.state import State
from pantotaichi.params import KMH, load


@pytest.mark.parametrize("preset", ["line-test", "span-8.5"])
def test_mean_force_equals_the_uplift_at_low_speed(preset):
    # Quasi-static (10–20 km/h: the wire's dynamic uplift is negligible) and without the
    # zero-mean irregularity, the spring chain's mean force over the run is the uplift at the
    # mean working height; what remains is F(s)'s curvature in the height and the first 0.2 s
    # of the run left out of the window: both ≪ 0.3 % (measured 0.02–0.1 %).
    p = load(preset).params
    p = replace(p, line=replace(p.line, wire_irregularity_rms=0.0))
    model = build_model([InstanceSpec(speed=v * KMH) for v in (10.0, 20.0)], p, "lumped",
                        timeline=Timeline(t_end=6.0, window_start=3.0), elements_per_span=2)
    for r in simulate(model, "taichi", EngineConfig(dt=2e-4)):
        assert r.indices["mean"] == pytest.approx(p.lumped.static_uplift, rel=3e-3)


def test_start_force_is_not_the_uplift_on_soft_supports():
    # the start point is a support, where the loaded wire stands higher than on average:
    # the chain starts with less than the uplift (that gap was the old 112 N mean on this line)
    p = load("span-8.5").params
    model = build_model([InstanceSpec(speed=80 * KMH)], p, "lumped", elements_per_span=2)
    o = outputs(model, State.at_rest(model.q_start, model.qc_start), model.timeline.t_start)
    assert o["strip_force"][0, 0] < 0.99 * p.lumped.static_uplift
