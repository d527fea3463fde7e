"""Physical parameters: the groups with units, sources and valid ranges (:mod:`.groups`),
overrides by name (:mod:`.overrides`), parameter files and presets (:mod:`.files`).

``Parameters()`` is the ``line-test`` preset (calibrated on the Guangzhou line test);
``load("NAME" or "file.toml")`` gives an :class:`EffectiveParams` with its origins and hash.
"""
from .files import (DEFAULT_PRESET, EffectiveParams, describe, load, params_hash, preset_names, record,
                    to_toml)
from .groups import (GROUPS, KMH, ContactParams, FrictionParams, G, LineParams, LumpedPantographParams,
                     PantographParams, Parameters, Range, SupportDeviationParams, field_info, field_names)
from .overrides import (apply_overrides, check_params, check_value, flat_overrides, override_tables, split_name,
                        with_updates)

__all__ = ["DEFAULT_PRESET", "EffectiveParams", "describe", "load", "params_hash", "preset_names", "record",
           "to_toml", "GROUPS", "KMH", "ContactParams", "FrictionParams", "G", "LineParams",
           "LumpedPantographParams", "PantographParams", "Parameters", "Range", "SupportDeviationParams",
           "field_info", "field_names", "apply_overrides", "check_params", "check_value", "flat_overrides", "override_tables",
           "split_name", "with_updates"]
