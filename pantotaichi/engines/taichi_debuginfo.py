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
(``inspect.getmodule``): ≈ 0.6 ms a decoration, 68 of them (≈ 0.04 s) in a warm ``run``'s
kernel build. The line is the same one from ``linecache``, so the answer is the same.
"""
from __future__ import annotations

import linecache
import os
import sys

POSITIONS_ENV = "PANTOTAICHI_TAICHI_POSITIONS"
"""Environment variable: ``full`` keeps Taichi's own source positions (with the ``^`` marker)."""
PATCHED_VERSIONS = ((1, 7),)
"""Taichi versions whose ``get_pos_info`` this module knows (major, minor)."""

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


def _inside_class(level_of_class_stackframe):
    """Taichi 1.7's ``kernel_impl._inside_class``: whether the frame ``level_of_class_stackframe``
    above this call is executing a ``class`` statement (or an ``@data_oriented`` line), read
    from the frame's current line through ``linecache`` (the line ``inspect.getframeinfo``
    gives, without its module search); False where there is no such frame or line."""
    from taichi.lang import kernel_impl
    try:
        frame = sys._getframe(level_of_class_stackframe)
    except ValueError:
        return False
    line = linecache.getline(frame.f_code.co_filename, frame.f_lineno, frame.f_globals).strip()
    return any(p.match(line) for p in kernel_impl._KERNEL_CLASS_STACKFRAME_STMT_RES)


def install() -> bool:
    """Use the short positions in this process (once; before the first kernel is built).
    Returns whether they are in use (False for another Taichi version or with
    ``PANTOTAICHI_TAICHI_POSITIONS=full``)."""
    global _installed
    if _installed:
        return True
    if os.environ.get(POSITIONS_ENV, "").strip().lower() == "full":
        return False
    import taichi as ti
    from taichi.lang.ast import ast_transformer_utils as utils
    context = getattr(utils, "ASTTransformerContext", None)
    if tuple(ti.__version__[:2]) not in PATCHED_VERSIONS or not hasattr(context, "get_pos_info"):
        return False
    context.get_pos_info = _short_pos_info
    from taichi.lang import kernel_impl
    kernel_impl.getsourcefile = _by_code(kernel_impl.getsourcefile)
    kernel_impl.getsourcelines = _by_code(kernel_impl.getsourcelines)
    if hasattr(kernel_impl, "_inside_class") and hasattr(kernel_impl, "_KERNEL_CLASS_STACKFRAME_STMT_RES"):
        _taichis["_inside_class"] = kernel_impl._inside_class
        kernel_impl._inside_class = _inside_class
    _installed = True
    return True
