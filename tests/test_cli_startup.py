"""The CLI starts at once (issue 16, item 4): ``pantotaichi --help`` and the commands that do
not simulate import neither Taichi nor scipy (scipy.signal alone takes ~1 s to import, Taichi
~0.3 s, rerun ~0.5 s); the library is imported inside the command functions and
``pantotaichi/__init__.py`` exports its names lazily."""
import json
import subprocess
import sys

import pytest

HEAVY = ("taichi", "scipy", "scipy.signal", "rerun", "numpy", "pantotaichi.model", "pantotaichi.engines")
"""Modules that --help must not load: each costs 0.1–1 s of CPU at startup (python -X importtime)."""

PROBE = """
import json, sys
from pantotaichi_cli.main import main
try:
    main(sys.argv[1:])
except SystemExit:
    pass
sys.stderr.write("\\nMODULES " + json.dumps(sorted(m for m in {heavy} if m in sys.modules)) + "\\n")
"""


def loaded_after(*args) -> list:
    """The modules of :data:`HEAVY` loaded by ``pantotaichi *args`` in a fresh interpreter."""
    p = subprocess.run([sys.executable, "-c", PROBE.format(heavy=repr(HEAVY)), *args],
                       capture_output=True, text=True, timeout=120)
    line = [ln for ln in p.stderr.splitlines() if ln.startswith("MODULES ")]
    assert line, p.stderr
    return json.loads(line[-1][len("MODULES "):])


@pytest.mark.parametrize("args", [("--help",), ("run", "--help"), ("sweep", "--help"), ("study", "--help")])
def test_help_imports_nothing_heavy(args):
    assert loaded_after(*args) == []


def test_params_command_does_not_start_taichi():
    """Listing the presets reads TOML files: no Taichi, no scipy."""
    loaded = loaded_after("params")
    assert "taichi" not in loaded and "scipy" not in loaded, loaded


def test_package_exports_lazily():
    """``import pantotaichi`` loads no model and no engine; a public name still resolves."""
    code = ("import sys, pantotaichi; before = 'pantotaichi.model' in sys.modules; "
            "from pantotaichi import build_model, simulate, Result; "
            "print(before, 'taichi' in sys.modules, build_model.__module__, simulate.__module__)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120).stdout.split()
    assert out == ["False", "False", "pantotaichi.model.build", "pantotaichi.engines"]
    import pantotaichi
    assert set(pantotaichi.__all__) <= set(dir(pantotaichi))
    with pytest.raises(AttributeError):
        pantotaichi.no_such_name
