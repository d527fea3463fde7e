"""The stability check's cache is bounded and keyed by what the step map depends on
(issue 15, item 5): the parameter hash and a digest of the instance, not a whole
``Parameters`` object and a few design values."""
from dataclasses import replace

import pytest

from pantotaichi import diskcache
from pantotaichi.engines import stability
from pantotaichi.model import InstanceSpec, Timeline, build_model
from pantotaichi.params import Parameters

SHORT = Timeline(t_end=3.2, window_start=3.1)


def test_bounded_cache_keeps_the_most_recent_entries():
    cache = diskcache.BoundedCache(maxsize=3)
    calls = []

    def value(k):
        calls.append(k)
        return 10 * k

    for k in (1, 2, 3, 1, 4):          # 1 is used again before 4 arrives: 2 is the oldest
        assert cache.get(k, lambda k=k: value(k)) == 10 * k
    assert calls == [1, 2, 3, 4] and len(cache) == 3
    cache.get(1, lambda: value(1))
    cache.get(2, lambda: value(2))     # evicted: computed again
    assert calls == [1, 2, 3, 4, 2]
    assert stability._CACHE.maxsize == stability.CACHE_SIZE


@pytest.fixture(scope="module")
def model():
    specs = [InstanceSpec(), InstanceSpec(friction_seed=7, scenario="adverse"), InstanceSpec(kb=5000.0),
             InstanceSpec()]
    return build_model(specs, elements_per_span=1, timeline=SHORT)


def test_instance_key_follows_the_instance(model):
    """The same instance has the same key in any model that holds it (a subset, another
    position); instances that differ in a seed, a design value or the parameters do not."""
    key = stability.instance_key
    assert key(model, 0) == key(model, 3) == key(model.subset([3, 1]), 0)
    assert key(model, 1) == key(model.subset([2, 1]), 1)
    assert len({key(model, i) for i in range(3)}) == 3
    other = build_model([InstanceSpec()], replace(Parameters(), contact=replace(Parameters().contact,
                                                                                 stiffness=60000.0)),
                        elements_per_span=1, timeline=SHORT)
    assert key(other, 0) != key(model, 0)


def test_cached_radius_is_the_instance_own(model):
    """A cached spectral radius is the one computed from the instance itself, whatever was
    checked before (the old key ignored the seeds: the adverse instance could get the
    baseline's radius)."""
    stability._CACHE.clear()
    dt = 2e-4
    first = stability._radius_cached(model, dt, 1)
    stability._CACHE.clear()
    stability._radius_cached(model, dt, 0)
    again = stability._radius_cached(model, dt, 1)
    assert again == first == stability.spectral_radius(model, dt, 1)
    assert len(stability._CACHE) == 2
