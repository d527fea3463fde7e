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


def _decorate(check, level):
    return check(level)        # frames: check (0), _decorate (1), its caller (2), ...


def test_the_class_test_answers_as_taichis():
    """``_inside_class`` (read through linecache) gives Taichi's answer (read through
    ``inspect.getframeinfo``) for a decoration inside a class body and outside one, at
    every depth, and False past the top of the stack."""
    assert taichi_debuginfo.install()
    original = taichi_debuginfo._taichis["_inside_class"]
    ours = taichi_debuginfo._inside_class

    class Probe:
        answers = [(_decorate(original, k), _decorate(ours, k)) for k in (1, 2, 3, 4)]

    outside = [(_decorate(original, k), _decorate(ours, k)) for k in (1, 2, 3, 4, 10_000)]
    assert all(a == b for a, b in Probe.answers + outside)
    # check, _decorate, the list comprehension, the class body, then this function executing
    # its ``class Probe:`` line (depth 4)
    assert Probe.answers[3] == (True, True) and outside[-1] == (False, False)


def test_installed_before_taichi_the_class_test_serves_taichis_own_import(tmp_path):
    """``install()`` in a fresh interpreter, before Taichi is imported: the one-shot hook puts
    the class test in place while ``import taichi`` decorates Taichi's own functions, then
    leaves ``sys.meta_path``; Taichi still works (a kernel runs)."""
    import subprocess
    import sys
    code = """
import sys
from pantotaichi.engines import taichi_debuginfo as d
calls = []
inner = d._inside_class
d._inside_class = lambda level_of_class_stackframe: calls.append(1) or inner(level_of_class_stackframe + 1)
assert "taichi" not in sys.modules
assert d.install()
from taichi.lang import kernel_impl
import taichi as ti
assert kernel_impl._inside_class is d._inside_class
assert d._taichis["_inside_class"].__module__ == "taichi.lang.kernel_impl"
assert not any(isinstance(f, d._ClassTestHook) for f in sys.meta_path)
during_import = len(calls)
ti.init(arch=ti.cpu, offline_cache=False, log_level=ti.WARN)

@ti.kernel
def twice(x: ti.f64) -> ti.f64:
    return 2 * x

assert twice(1.5) == 3.0 and len(calls) > during_import
print(during_import)
"""
    script = tmp_path / "probe.py"             # a file: Taichi reads a kernel's source
    script.write_text(code)
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert int(out.stdout.split()[-1]) > 0        # Taichi's own decorations went through it
