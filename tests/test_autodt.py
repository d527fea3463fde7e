"""``--dt auto`` (issue 11, item 3): the pilot's Richardson estimate, checked against the
actual error of the indices (order 2, tests/test_taichi_engine.py::test_convergence_order)."""
import pytest

from pantotaichi.config import EngineConfig
from pantotaichi.engines import simulate
from pantotaichi.engines.autodt import choose_time_step, relative_errors
from pantotaichi.model import InstanceSpec, Timeline, build_model
from pantotaichi.params import KMH


@pytest.fixture(scope="module")
def model():
    specs = [InstanceSpec(speed=120 * KMH, scenario="adverse"), InstanceSpec(speed=80 * KMH)]
    return build_model(specs, elements_per_span=2, timeline=Timeline(t_end=3.6, window_start=3.3))


def _worst(a, b):
    return max(max(relative_errors(x.indices, y.indices).values()) for x, y in zip(a, b))


def test_auto_dt_meets_the_tolerance(model):
    tol = 1e-3
    choice = choose_time_step(model, "taichi", tolerance=tol, pilot_time=0.6)
    assert choice.dt <= choice.pilot_dt and choice.estimated_error <= tol
    assert 1e-3 % choice.dt < 1e-12 or abs(1e-3 % choice.dt - choice.dt) < 1e-12    # divides 1 ms
    fine = simulate(model, "taichi", EngineConfig(dt=choice.dt / 8, snapshot_every=0))
    got = simulate(model, "taichi", EngineConfig(dt=choice.dt, snapshot_every=0))
    # the error of dt/8 is 1/64 of dt's (order 2): the comparison measures dt's own error
    assert _worst(got, fine) <= tol
    # and the pilot's estimate at its own h is the right size (Richardson, order 2)
    at_h = simulate(model, "taichi", EngineConfig(dt=choice.pilot_dt, snapshot_every=0))
    actual = _worst(at_h, fine)
    assert actual / 3 <= choice.pilot_error <= 3 * actual, (actual, choice.pilot_error)


def test_tighter_tolerance_gives_a_smaller_step(model):
    loose = choose_time_step(model, "taichi", tolerance=1e-2, pilot_time=0.3)
    tight = choose_time_step(model, "taichi", tolerance=1e-5, pilot_time=0.3)
    assert tight.dt < loose.dt


def test_bad_tolerance_is_refused(model):
    with pytest.raises(ValueError, match="tolerance must be in"):
        choose_time_step(model, tolerance=0.0)
