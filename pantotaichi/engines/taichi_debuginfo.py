"""Cheaper source positions for Taichi's kernel IR (startup, issue 16 item 4).

Every process turns the kernels' Python AST into Taichi IR before it can look the compiled
kernel up in the offline cache (the cache key is a hash of that IR). Taichi 1.7 attaches a
source position to every IR node (``ASTTransformerContext.get_pos_info``): the file, the
line, and the line's code re-wrapped with ``textwrap`` together with a ``^^^`` marker under
the node's columns. That wrapping is most of the transform: for the scalar ``advance`` kernel
0.96 s of CPU out of 1.6 s of the first launch of a warm ``pantotaichi run`` (0.35 s without
any position; measured with Taichi 1.7.4, docs/benchmarks.md "Startup").

:func:`install` replaces it by the file, the line number and the line's code, without the
marker: a kernel error still names the place, and the text only enters error messages
(the IR and so the cache key and the compiled code do not contain it: a warm cache still
hits, every result is bitwise the same). Set ``PANTOTAICHI_TAICHI_POSITIONS=full`` to keep
Taichi's own positions (a kernel developer reading a compile error).

It also remembers each function's source lines (:func:`_by_code`): Taichi reads a ``ti.func``'s
source anew at every call site it inlines (``inspect.getsourcelines``, which scans every loaded
module to find the file and tokenizes the file to find the block), ~130 times for ``advance``;
the source of one code object does not change within a process, so it is read once (the same
lines, so the same AST and IR).

And it asks whether a ``ti.func`` or ``ti.kernel`` is defined inside a class the cheap way
(:func:`_inside_class`): Taichi's own test reads the line of the frame that defines it with
``inspect.getframeinfo``, which resolves the frame's module by scanning every loaded module
(``inspect.getmodule``): 0.6–1.2 ms a decoration. A warm ``run`` has 93 of them inside
``import taichi`` (Taichi's own functions: 0.09–0.12 s) and 68 in its kernel build (0.04 s).
The line is the same one from ``linecache``, so the answer is the same. When :func:`install`
runs before Taichi is imported, a one-shot import hook (:class:`_ClassTestHook`) puts it in
place right after ``taichi.lang.kernel_impl`` is executed, before Taichi's own modules
decorate their functions.
"""
from __future__ import annotations

import importlib.abc
import importlib.machinery
import linecache
import os
import sys

POSITIONS_ENV = "PANTOTAICHI_TAICHI_POSITIONS"
"""Environment variable: ``full`` keeps Taichi's own source positions (with the ``^`` marker)."""
PATCHED_VERSIONS = ((1, 7),)
"""Taichi versions whose ``get_pos_info``, source readers and class test this module knows
(major, minor)."""

_installed = False
_taichis = {}      # Taichi's own functions that install() replaced, by name (for the tests)


def _short_pos_info(self, node) -> str:
    """``File "...", line N, in kernel:`` and the line's code (Taichi's message without the marker)."""
    line = self.src[node.lineno - 1] if 0 < node.lineno <= len(self.src) else ""
    return f'File "{self.file}", line {node.lineno + self.lineno_offset}, in {self.func.func.__name__}:\n{line}\n'


SOURCE_CACHE_SIZE = 1024
"""Functions whose source lines are remembered (one entry per code object)."""


def _by_code(read):
    """``read(func)`` (Taichi's ``getsourcefile`` / ``getsourcelines``) remembered per code
    object, at most :data:`SOURCE_CACHE_SIZE` of them (then forgotten all at once); lists
    are handed out as copies."""
    memo = {}      # id(code) → (code, value): the code object by identity (equal code objects
                   # of two files would compare equal), kept alive so its id stays its own

    def cached(obj):
        code = getattr(obj, "__code__", None)
        if code is None:
            return read(obj)
        hit = memo.get(id(code))
        if hit is None or hit[0] is not code:
            if len(memo) >= SOURCE_CACHE_SIZE:
                memo.clear()
            hit = memo[id(code)] = (code, read(obj))
        value = hit[1]
        return (list(value[0]), value[1]) if isinstance(value, tuple) else value
    return cached


_KERNEL_IMPL = "taichi.lang.kernel_impl"
_class_lines = ()      # Taichi's patterns of a class statement line (kernel_impl), once patched


def _inside_class(level_of_class_stackframe):
    """Taichi 1.7's ``kernel_impl._inside_class``: whether the frame ``level_of_class_stackframe``
    above this call is executing a ``class`` statement (or an ``@data_oriented`` line), read
    from the frame's current line through ``linecache`` (the line ``inspect.getframeinfo``
    gives, without its module search); False where there is no such frame or line."""
    try:
        frame = sys._getframe(level_of_class_stackframe)
    except ValueError:
        return False
    line = linecache.getline(frame.f_code.co_filename, frame.f_lineno, frame.f_globals).strip()
    return any(p.match(line) for p in _class_lines)


def _patch_class_test(kernel_impl) -> bool:
    """Put :func:`_inside_class` in Taichi's ``kernel_impl`` (once; a Taichi of
    :data:`PATCHED_VERSIONS` with the names it replaces); returns whether it is in place."""
    global _class_lines
    if "_inside_class" in _taichis:
        return True
    core = getattr(kernel_impl, "_ti_core", None)
    try:
        version = (core.get_version_major(), core.get_version_minor())
    except AttributeError:
        return False
    original = getattr(kernel_impl, "_inside_class", None)
    lines = getattr(kernel_impl, "_KERNEL_CLASS_STACKFRAME_STMT_RES", None)
    if version not in PATCHED_VERSIONS or original is None or lines is None:
        return False
    _class_lines = tuple(lines)
    _taichis["_inside_class"] = original
    kernel_impl._inside_class = _inside_class
    return True


class _ClassTestHook(importlib.abc.MetaPathFinder):
    """One-shot import hook: finds ``taichi.lang.kernel_impl`` as Python would and patches its
    class test (:func:`_patch_class_test`) as soon as its module body has run; removes itself
    at that first lookup, whatever it finds."""

    def find_spec(self, name, path, target=None):
        if name != _KERNEL_IMPL:
            return None
        _remove_hook()
        spec = importlib.machinery.PathFinder.find_spec(name, path, target)
        loader = getattr(spec, "loader", None)
        if loader is None or not hasattr(loader, "exec_module"):
            return spec
        run = loader.exec_module

        def exec_module(module):
            run(module)
            _patch_class_test(module)
        loader.exec_module = exec_module
        return spec


def _remove_hook() -> None:
    sys.meta_path[:] = [f for f in sys.meta_path if not isinstance(f, _ClassTestHook)]


def install() -> bool:
    """Use the short positions, the remembered sources and the cheap class test in this process
    (once; before the first kernel is built, and best before Taichi is imported, so that the
    class test also serves Taichi's own import). Returns whether they are in use (False for
    another Taichi version or with ``PANTOTAICHI_TAICHI_POSITIONS=full``)."""
    global _installed
    if _installed:
        return True
    if os.environ.get(POSITIONS_ENV, "").strip().lower() == "full":
        return False
    if _KERNEL_IMPL not in sys.modules:
        sys.meta_path.insert(0, _ClassTestHook())
    try:
        import taichi as ti
    finally:
        _remove_hook()
    from taichi.lang.ast import ast_transformer_utils as utils
    context = getattr(utils, "ASTTransformerContext", None)
    if tuple(ti.__version__[:2]) not in PATCHED_VERSIONS or not hasattr(context, "get_pos_info"):
        return False
    context.get_pos_info = _short_pos_info
    from taichi.lang import kernel_impl
    kernel_impl.getsourcefile = _by_code(kernel_impl.getsourcefile)
    kernel_impl.getsourcelines = _by_code(kernel_impl.getsourcelines)
    _patch_class_test(kernel_impl)         # done at import already where install() came first
    _installed = True
    return True
