"""The Taichi frontend patches of engines/taichi_debuginfo.py: short source positions and each
function's source read once; the kernels they build are the same (the warm cache still hits,
tests/test_golden.py pins the numbers)."""
import inspect

import pytest

pytest.importorskip("taichi")

from pantotaichi.engines import taichi_debuginfo  # noqa: E402


def _probe(x):
    return x + 1


def test_source_lines_are_read_once_per_code_object_and_unchanged():
    calls = []

    def read(obj):
        calls.append(obj)
        return inspect.getsourcelines(obj)

    cached = taichi_debuginfo._by_code(read)
    first = cached(_probe)
    assert first == inspect.getsourcelines(_probe)
    first[0].append("mutated by a caller")
    assert cached(_probe) == inspect.getsourcelines(_probe) and len(calls) == 1

    def make():
        def inner(y):
            return y * 2
        return inner
    a, b = make(), make()                       # two closures, one code object
    assert cached(a) == cached(b) == inspect.getsourcelines(a) and len(calls) == 2


def test_the_memory_is_bounded(monkeypatch):
    monkeypatch.setattr(taichi_debuginfo, "SOURCE_CACHE_SIZE", 2)
    calls = []
    cached = taichi_debuginfo._by_code(lambda obj: calls.append(obj) or ([], 0))
    fns = [eval("lambda: 0") for _ in range(5)]      # five code objects (equal, not the same)
    for f in fns + fns[:1]:
        cached(f)
    assert len(calls) == 6                      # the first was forgotten when the memory filled


def test_install_patches_taichis_source_readers():
    from taichi.lang import kernel_impl
    assert taichi_debuginfo.install()
    assert kernel_impl.getsourcelines(_probe) == inspect.getsourcelines(_probe)
    assert kernel_impl.getsourcefile(_probe) == inspect.getsourcefile(_probe)
