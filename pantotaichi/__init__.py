"""pantotaichi: dual-strip metro pantograph – rigid overhead contact line simulation.

Public surface: :func:`build_model`, :class:`InstanceSpec`, :class:`Timeline`,
:class:`Parameters`, :func:`simulate`, :class:`Result`, the configs.

The names are exported lazily (PEP 562 ``__getattr__``): importing a subpackage (the CLI's
``--help``, ``pantotaichi.params``) does not load the model, scipy or Taichi.
"""
import os as _os

from ._lazy import lazy_exports as _lazy_exports

# Taichi prints banners on stdout and looks for updates online: stdout carries results.
_os.environ.setdefault("ENABLE_TAICHI_HEADER_PRINT", "False")
_os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")
_os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")   # effective only if numpy is not loaded yet

__version__ = "0.1.0"

# public name -> the module that defines it
_EXPORTS = {
    "EngineConfig": ".config", "ReferenceConfig": ".config",
    "ENGINES": ".engines", "simulate": ".engines",
    "InstanceSpec": ".model", "Model": ".model", "Timeline": ".model", "build_model": ".model",
    "Parameters": ".params", "Result": ".result",
}
__all__ = [*_EXPORTS, "__version__"]


__getattr__, __dir__ = _lazy_exports(__name__, _EXPORTS, globals())
