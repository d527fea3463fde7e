"""The stability check's on-disk store (issue 16, item 4): keyed like the memory cache plus
the code, exact, bounded, and never the source of a number in a result."""
import os

import pytest

from pantotaichi.engines import stability
from pantotaichi.model import InstanceSpec, Timeline, build_model

SHORT = Timeline(t_end=3.2, window_start=3.1)


@pytest.fixture()
def store(tmp_path, monkeypatch):
    monkeypatch.setenv(stability.CACHE_DIR_ENV, str(tmp_path))
    stability._CACHE.clear()
    yield tmp_path
    stability._CACHE.clear()


@pytest.fixture(scope="module")
def model():
    return build_model([InstanceSpec(), InstanceSpec(friction_seed=7, scenario="adverse")], elements_per_span=1,
                       timeline=SHORT)


def test_a_later_process_reads_the_exact_radius(store, model, monkeypatch):
    """A radius computed once is read back bit for bit after the memory is gone (a new
    process), without computing it again."""
    dt = 2e-4
    first = stability._radius_cached(model, dt, 1)
    files = list(store.glob("stability-*/*"))
    assert len(files) == 1 and files[0].read_text().strip() == first.hex()
    stability._CACHE.clear()
    monkeypatch.setattr(stability, "spectral_radius", lambda *a: pytest.fail("computed again"))
    assert stability._radius_cached(model, dt, 1) == first


def test_the_store_keys_follow_the_instance_and_the_step(store, model):
    """Another instance or another dt is another file (the memory cache's key, in a file name)."""
    stability._radius_cached(model, 2e-4, 0)
    stability._radius_cached(model, 2e-4, 1)
    stability._radius_cached(model, 1e-4, 1)
    assert len(list(store.glob("stability-*/*"))) == 3


def test_the_store_is_bounded(store):
    disk = stability._DiskStore(maxsize=3)
    for k in range(6):
        disk.put(("k", k), float(k) / 7)
        os.utime(next(p for p in store.glob("stability-*/*") if p.read_text().strip() == (float(k) / 7).hex()),
                 (k, k))           # distinct ages on a coarse filesystem clock
    assert len(list(store.glob("stability-*/*"))) == 3
    assert [disk.get(("k", k)) for k in range(6)] == [None, None, None, 3 / 7, 4 / 7, 5 / 7]


def test_off_and_unwritable_stores_only_skip_the_store(tmp_path, monkeypatch, model):
    monkeypatch.setenv(stability.CACHE_DIR_ENV, "off")
    assert stability.cache_folder() is None
    disk = stability._DiskStore(maxsize=3)
    disk.put(("k",), 1.0)
    assert disk.get(("k",)) is None
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    monkeypatch.setenv(stability.CACHE_DIR_ENV, str(blocker))
    disk.put(("k",), 1.0)          # mkdir fails: no error, no value
    assert disk.get(("k",)) is None
