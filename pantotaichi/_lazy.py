"""Lazy exports of a package (PEP 562): the one implementation behind ``pantotaichi`` and
``pantotaichi.sweep``, so importing a subpackage (the CLI's ``--help``) loads no model, scipy
or Taichi until a name is used."""
from __future__ import annotations

import importlib


def lazy_exports(package: str, exports: dict, namespace: dict):
    """``(__getattr__, __dir__)`` for ``package`` whose public names map to the relative module
    that defines each (``exports``: name → ".module"); a name, once imported, is kept in the
    package's ``namespace`` (its ``globals()``)."""
    def __getattr__(name: str):
        module = exports.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module, package), name)
        namespace[name] = value
        return value

    def __dir__():
        return sorted(set(namespace) | set(exports))

    return __getattr__, __dir__
