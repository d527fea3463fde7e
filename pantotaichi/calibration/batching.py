"""Batching candidates: many parameter sets in one ensemble launch (docs/calibration.md "Cost").

A :class:`~pantotaichi.model.Model` holds one parameter set, but most of a calibration's
free parameters only change arrays the model already keeps per instance, so candidates
that differ only in those can share a launch:

- *spec-routed*: the spring-box values and the static uplift are :class:`InstanceSpec`
  fields (``l0 lk kb cb F0 static_uplift``); a candidate sets them per instance, as a sweep does;
- *array-only*: the wire irregularity (both bands, ``line.wire_irregularity*``), the support height
  irregularity, every ``support.*`` and ``friction.*`` value (but the sample spacing) only
  shape the per-instance fields (roughness, support heights and factor, μ samples), and
  the support stiffness only ever enters as α_s·k_s,0 — so a candidate's k_s,0 becomes a
  per-instance support factor α_s·k_s,0 / k_ref on one line of stiffness k_ref.

Every other parameter (the beam, the pantograph's bodies, the contact stiffness, ...)
changes the shared line or the kernels' constants: such candidates get a launch each.
:func:`merge_models` concatenates the per-instance arrays of models whose shared parts are
equal (checked, so a change of the model layout fails loudly instead of silently mixing).
"""
from __future__ import annotations

from dataclasses import fields, replace

import numpy as np

from ..model import DESIGN_FIELDS
from ..params import GROUPS, Parameters, apply_overrides, field_names, linefiles

SPEC_ROUTED = {**{("pantograph", f): k for k, f in DESIGN_FIELDS.items()},
               ("pantograph", "static_uplift"): "static_uplift"}
"""(group, field) → the :class:`InstanceSpec` field that carries it per instance."""

ARRAY_ONLY = {"line": ("wire_irregularity_rms", "wire_irregularity_correlation", "wire_irregularity_wavelength",
                       "wire_irregularity2_rms", "wire_irregularity2_correlation", "wire_irregularity2_wavelength",
                       "height_irregularity", "support_stiffness"),
              "support": tuple(field_names(type(Parameters().support))),
              "friction": tuple(n for n in field_names(type(Parameters().friction)) if n != "sample_spacing")}
"""Fields whose only effect is on per-instance arrays of the model (module doc)."""


def split_candidate(base: Parameters, overrides: dict, where: str) -> tuple:
    """(full parameters, parameters to build the model with, InstanceSpec keywords, batch key).

    ``full``: ``base`` with every override (checked: one-line error for a bad value); the
    model is built with the spec-routed values left at ``base`` and carried by the specs
    instead; the batch key is the model's parameters with the array-only fields reset to
    ``base`` — candidates with equal keys (and timelines) can share a launch.
    """
    full = apply_overrides(base, overrides, where)
    spec_kw, model_ov = {}, {}
    for group, values in overrides.items():
        for name, value in values.items():
            if (group, name) in SPEC_ROUTED:
                spec_kw[SPEC_ROUTED[(group, name)]] = value
            else:
                model_ov.setdefault(group, {})[name] = value
    model_params = apply_overrides(base, model_ov, where)
    key = model_params
    for group in GROUPS:
        reset = {n: getattr(getattr(base, group), n) for n in _array_only(base, group)}
        if reset:
            key = replace(key, **{group: replace(getattr(key, group), **reset)})
    return full, model_params, spec_kw, key


def _array_only(base: Parameters, group: str) -> tuple:
    """:data:`ARRAY_ONLY` of ``group``; not the support stiffness when a survey gives each
    support's own (``stiffness_n_per_m``): k_s,0 then sits only on the spans added around it,
    which a factor cannot carry."""
    names = ARRAY_ONLY.get(group, ())
    survey = base.line.survey
    if group == "line" and survey is not None and "stiffness_n_per_m" in linefiles.columns(survey):
        names = tuple(n for n in names if n != "support_stiffness")
    return names


def _same(a, b) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.array_equal(a, b)
    return a == b


def _check_shared(ref, m) -> None:
    """The parts of ``m`` that every instance of a launch shares must equal ``ref``'s."""
    line_a, line_b = ref.line, m.line
    pairs = [("variant", ref.variant, m.variant), ("timeline", ref.timeline, m.timeline), ("s0", ref.s0, m.s0),
             ("mu_spacing", ref.mu_spacing, m.mu_spacing), ("contact", ref.params.contact, m.params.contact)]
    for f in fields(line_a):
        if f.name != "params":
            pairs.append((f"line.{f.name}", getattr(line_a, f.name), getattr(line_b, f.name)))
    for name in ("wire_height", "rayleigh_alpha", "rayleigh_beta"):
        pairs.append((f"line.{name}", getattr(line_a.params, name), getattr(line_b.params, name)))
    for f in fields(ref.body):
        pairs.append((f"body.{f.name}", getattr(ref.body, f.name), getattr(m.body, f.name)))
    for name, a, b in pairs:
        if not _same(a, b):
            raise RuntimeError(f"internal: cannot batch models that differ in {name}")


def merge_models(models: list):
    """One model of the instances of every model in ``models`` (shared parts checked equal);
    instance order is the order of ``models``; support stiffness carried as factors."""
    ref = models[0]
    if len(models) == 1:
        return ref
    k_ref = ref.line.params.support_stiffness
    for m in models[1:]:
        _check_shared(ref, m)
    kw = {}
    for f in fields(ref):
        v = getattr(ref, f.name)
        if f.name == "support_factor":
            kw[f.name] = np.concatenate([m.support_factor * (m.line.params.support_stiffness / k_ref)
                                         for m in models])
        elif isinstance(v, np.ndarray):
            if any(getattr(m, f.name).shape[:1] != (m.n_instances,) for m in models):
                raise RuntimeError(f"internal: Model.{f.name} is not per instance; cannot batch")
            kw[f.name] = np.concatenate([getattr(m, f.name) for m in models])
        elif f.name == "design":
            kw[f.name] = type(v).concatenate([m.design for m in models])
        elif f.name == "specs":
            kw[f.name] = tuple(s for m in models for s in m.specs)
    return replace(ref, **kw, meta=dict(ref.meta, merged_models=len(models)))
