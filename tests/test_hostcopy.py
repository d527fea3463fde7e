"""Host copies of the kernels' ndarrays (engines/hostcopy.py): the same bits as Taichi's own
copies, the kernels' layout, and no Taichi launch on the CPU."""
import numpy as np
import pytest

ti = pytest.importorskip("taichi")

from pantotaichi.engines import hostcopy  # noqa: E402
from pantotaichi.engines.taichi_engine import init_backend  # noqa: E402


@pytest.fixture(scope="module", autouse=True)
def cpu():
    init_backend("cpu", "f64")


@pytest.mark.parametrize("make, shape, dtype", [
    (lambda: ti.ndarray(ti.f64, shape=(3, 5)), (3, 5), np.float64),
    (lambda: ti.ndarray(ti.i32, shape=(7,)), (7,), np.int32),
    (lambda: ti.ndarray(ti.f32, shape=(2, 3, 4)), (2, 3, 4), np.float32),
    (lambda: ti.Vector.ndarray(8, ti.f64, shape=(4, 6)), (4, 6, 8), np.float64),
])
def test_the_same_bits_both_ways_as_taichis_copies(make, shape, dtype):
    rng = np.random.default_rng(3)
    data = (rng.standard_normal(shape) * 1e3).astype(dtype)
    a, b = make(), make()
    hostcopy.write(a, data)
    b.from_numpy(data)
    assert a.to_numpy().tobytes() == data.tobytes()            # Taichi reads what we wrote
    assert hostcopy.read(b).tobytes() == data.tobytes()       # we read what Taichi wrote
    part = np.s_[1:, 2] if data.ndim > 1 else np.s_[1:4]
    assert hostcopy.read(a, part).tobytes() == data[part].tobytes()


def test_a_kernel_sees_the_written_values_and_its_writes_are_read():
    @ti.kernel
    def twice(x: ti.types.ndarray(dtype=ti.types.vector(4, ti.f64), ndim=1)):
        for i in range(x.shape[0]):
            x[i] = 2.0 * x[i] + ti.Vector([0.0, 1.0, 2.0, 3.0])

    a = ti.Vector.ndarray(4, ti.f64, shape=(5,))
    data = np.arange(20.0).reshape(5, 4)
    hostcopy.write(a, data)
    twice(a)
    assert np.array_equal(hostcopy.read(a), 2.0 * data + np.arange(4.0))


def test_a_mismatched_array_is_refused():
    a = ti.ndarray(ti.f64, shape=(3,))
    with pytest.raises(ValueError, match="shape"):
        hostcopy.write(a, np.zeros(4))
    with pytest.raises(ValueError, match="dtype"):
        hostcopy.write(a, np.zeros(3, np.float32))


def test_no_taichi_copy_kernel_runs_on_the_cpu(monkeypatch):
    a = ti.ndarray(ti.f64, shape=(3,))
    monkeypatch.setattr(type(a), "from_numpy", lambda *args: pytest.fail("Taichi copy kernel"))
    monkeypatch.setattr(type(a), "to_numpy", lambda *args: pytest.fail("Taichi copy kernel"))
    hostcopy.write(a, np.ones(3))
    assert hostcopy.read(a).tolist() == [1.0, 1.0, 1.0]


def test_off_the_host_it_falls_back_to_taichis_copies(monkeypatch):
    """Where the memory is not the host's (a GPU), write and read are Taichi's own copies."""
    monkeypatch.setattr(hostcopy, "_host_view", lambda nd: None)
    a = ti.ndarray(ti.f64, shape=(2, 3))
    data = np.arange(6.0).reshape(2, 3)
    hostcopy.write(a, data)
    assert np.array_equal(hostcopy.read(a), data) and np.array_equal(hostcopy.read(a, np.s_[1]), data[1])
