"""The setup's banded factors and solves (model/banded.py): the bits of scipy's LAPACK calls,
read back from memory or disk without importing scipy.linalg, bounded, keyed by every input."""
import subprocess
import sys

import numpy as np
import pytest
from scipy.linalg import cho_solve_banded, cholesky_banded

from pantotaichi import diskcache
from pantotaichi.model import banded
from pantotaichi.model.line import build_line
from pantotaichi.params import LineParams


@pytest.fixture()
def store(tmp_path, monkeypatch):
    monkeypatch.setenv(diskcache.CACHE_DIR_ENV, str(tmp_path))
    banded.clear_memory()
    yield tmp_path
    banded.clear_memory()


@pytest.fixture(scope="module")
def line():
    return build_line(LineParams(), n_spans=6, elements_per_span=2)


def test_the_bits_of_scipy_from_memory_and_from_disk(store, line):
    k = line.stiffness_band(1.0)
    rhs = np.random.default_rng(1).standard_normal((line.n_dof, 3))
    expect_c = cholesky_banded(k, lower=True)
    expect_x = cho_solve_banded((expect_c, True), rhs)
    for _ in range(2):                      # computed, then from memory
        c = banded.cholesky(k)
        assert c.tobytes() == expect_c.tobytes()
        assert banded.solve(c, rhs).tobytes() == expect_x.tobytes()
    banded.clear_memory()                   # a later process: from disk
    assert banded.cholesky(k).tobytes() == expect_c.tobytes()
    assert banded.solve(expect_c, rhs).tobytes() == expect_x.tobytes()
    assert len(list(store.glob("banded-*/*"))) == 2


def test_a_result_is_a_copy(store, line):
    c = banded.cholesky(line.mass_band)
    c[0] = 0.0
    assert np.all(banded.cholesky(line.mass_band)[0] > 0)


def test_every_input_byte_is_in_the_key(store, line):
    k = line.stiffness_band(1.0)
    k2 = k.copy()
    k2[0, 3] = np.nextafter(k2[0, 3], np.inf)            # one ulp: another key
    assert banded._key("pbtrf", k) != banded._key("pbtrf", k2)
    assert banded._key("pbtrf", k) != banded._key("pbtrf", k.astype(np.float32))
    assert banded._key("pbtrf", k) != banded._key("pbtrf", k.reshape(2, -1))
    k2[0, 3] *= 1.5
    banded.cholesky(k)
    assert banded.cholesky(k2).tobytes() == cholesky_banded(k2, lower=True).tobytes()
    assert banded.cholesky(k2).tobytes() != cholesky_banded(k, lower=True).tobytes()


def test_the_store_is_bounded(store, line, monkeypatch):
    monkeypatch.setattr(banded._STORE, "maxsize", 3)
    for f in (1.0, 1.1, 1.2, 1.3, 1.4):
        banded.cholesky(line.stiffness_band(f))
    assert len(list(store.glob("banded-*/*"))) == 3
    banded.clear_memory()
    monkeypatch.setattr(banded._CACHE, "maxsize", 4)
    for f in np.linspace(1.0, 2.0, 9):
        banded.cholesky(line.stiffness_band(f))
    assert len(banded._CACHE) == 4


def test_old_store_folders_are_pruned(tmp_path, monkeypatch):
    monkeypatch.setenv(diskcache.CACHE_DIR_ENV, str(tmp_path))
    for i in range(diskcache.SIBLINGS + 3):
        diskcache.DiskStore(lambda i=i: f"thing-{i:04d}", 10).put_bytes(("k",), b"x")
    kept = sorted(p.name for p in tmp_path.glob("thing-*"))
    assert len(kept) == diskcache.SIBLINGS and kept[-1] == f"thing-{diskcache.SIBLINGS + 2:04d}"


def test_a_warm_build_does_not_import_scipy_linalg(store):
    code = ("import sys; from pantotaichi.model import InstanceSpec, Timeline, build_model; "
            "build_model([InstanceSpec()], elements_per_span=1, timeline=Timeline(t_end=3.2, window_start=3.1)); "
            "print('scipy.linalg' in sys.modules)")
    env = {"PANTOTAICHI_CACHE_DIR": str(store), "PATH": "/usr/bin:/bin"}
    first = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    second = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    assert first.stdout.strip() == "True" and second.stdout.strip() == "False"


def test_a_damaged_store_file_is_computed_again(store, line):
    """A truncated or foreign file in the store is not read as a result: the factor is computed
    again (and stored anew)."""
    k = line.stiffness_band(1.0)
    banded.cholesky(k)
    (path,) = store.glob("banded-*/*")
    for damage in (path.read_bytes()[:40], b"not an array"):
        path.write_bytes(damage)
        banded.clear_memory()
        assert banded.cholesky(k).tobytes() == cholesky_banded(k, lower=True).tobytes()
