"""The model layer: physical parameters → the constant arrays of an ensemble (SPEC §2–3).

Rooms: :mod:`.spec` (what one instance is, the run protocol), :mod:`.build` (the
:class:`Model` of an ensemble), the physics pieces it assembles — :mod:`.beam` and
:mod:`.line` (Hermite ROCL), the pantographs behind one interface (:mod:`.pantograph`, the
registry :mod:`.pantographs`; :mod:`.multibody` with :mod:`.multibody_pantograph` and
:mod:`.multibody_kernel`, :mod:`.lumped`),
:mod:`.scenario` (seeded friction, height and irregularity fields), :mod:`.equilibrium`
(static start) — and the numpy right-hand side the reference path and the numpy engine
evaluate: :mod:`.state` (the named state and contacts), :mod:`.contact` (moving contacts)
and :mod:`.dynamics` (forces and accelerations).
"""
from .build import Model, build_model
from .pantographs import VARIANTS
from .spec import DESIGN_FIELDS, InstanceSpec, Timeline

__all__ = ["DESIGN_FIELDS", "VARIANTS", "InstanceSpec", "Model", "Timeline", "build_model"]
