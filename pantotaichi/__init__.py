"""pantotaichi: dual-strip metro pantograph – rigid overhead contact line simulation.

Public surface: :func:`build_model`, :class:`InstanceSpec`, :class:`Timeline`,
:class:`Parameters`, :func:`simulate`, :class:`Result`, the configs.
"""
import os as _os

# Taichi prints banners on stdout and looks for updates online: stdout carries results.
_os.environ.setdefault("ENABLE_TAICHI_HEADER_PRINT", "False")
_os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")
_os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")   # effective only if numpy is not loaded yet

from .config import EngineConfig, ReferenceConfig  # noqa: E402
from .engines import ENGINES, simulate  # noqa: E402
from .model import InstanceSpec, Model, Timeline, build_model  # noqa: E402
from .params import Parameters  # noqa: E402
from .result import Result  # noqa: E402

__version__ = "0.1.0"
__all__ = ["EngineConfig", "ReferenceConfig", "ENGINES", "simulate", "InstanceSpec", "Model", "Timeline",
           "build_model", "Parameters", "Result", "__version__"]
