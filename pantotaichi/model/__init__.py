"""The model layer: physical parameters → the constant arrays of an ensemble (SPEC §2–3).

Rooms: :mod:`.spec` (what one instance is, the run protocol), :mod:`.build` (the
:class:`Model` of an ensemble), the physics pieces it assembles — :mod:`.beam` and
:mod:`.line` (Hermite ROCL), :mod:`.multibody` and :mod:`.lumped` (pantographs),
:mod:`.scenario` (seeded friction, height and irregularity fields), :mod:`.equilibrium`
(static start) — and the numpy right-hand side the reference path and the numpy engine
evaluate: :mod:`.contact` (moving contacts) and :mod:`.dynamics` (forces and accelerations).
"""
from .build import Model, build_model
from .spec import DESIGN_FIELDS, VARIANTS, InstanceSpec, Timeline

__all__ = ["DESIGN_FIELDS", "VARIANTS", "InstanceSpec", "Model", "Timeline", "build_model"]
