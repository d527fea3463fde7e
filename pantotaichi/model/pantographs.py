"""The registry of pantographs: variant name → its :class:`~.pantograph.Pantograph` object.

The only place a variant name is looked at (``tests/test_pantograph_interface.py`` checks
that no other module compares one); settings keep the name (``--variant``,
``EnsembleSetup.variant``) and resolve it here. A new pantograph is one module and one
entry below.
"""
from __future__ import annotations

from .lumped import LUMPED
from .multibody_pantograph import MULTIBODY
from .pantograph import Pantograph

PANTOGRAPHS = {p.name: p for p in (MULTIBODY, LUMPED)}
"""Every pantograph by name; the first is the default variant."""
VARIANTS = tuple(PANTOGRAPHS)
"""The variant names, in the order the CLI lists them."""


def pantograph(name: str) -> Pantograph:
    """The pantograph called ``name``; a one-line ``ValueError`` naming the choices otherwise."""
    try:
        return PANTOGRAPHS[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown pantograph variant {name!r}; choose from {VARIANTS}") from None
