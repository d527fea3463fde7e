"""One pantograph interface (issue 15, item 2): the variants sit behind
``model/pantograph.Pantograph`` with one signature per method, and only the registry
(``model/pantographs.py``) compares a variant name."""
import ast
import inspect
import subprocess
import sys
from dataclasses import is_dataclass
from pathlib import Path

import numpy as np
import pytest

from pantotaichi.config import EngineConfig
from pantotaichi.engines import simulate
from pantotaichi.model import InstanceSpec, Timeline, build_model, pantographs
from pantotaichi.model.lumped import Lumped
from pantotaichi.model.pantograph import DesignRecord, Pantograph
from pantotaichi.model.pantographs import PANTOGRAPHS, pantograph

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "pantotaichi"
REGISTRY = PACKAGE / "model" / "pantographs.py"
NAMES = {"multibody", "lumped"}
SHORT = Timeline(t_end=3.2, window_start=3.1)


def _names_in(node) -> set:
    """The variant names a comparison operand spells out (a string, or strings in a literal
    tuple, list or set)."""
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        return {node.value} & NAMES
    if isinstance(node, (ast.Tuple, ast.List, ast.Set)):
        return set().union(*(_names_in(e) for e in node.elts)) if node.elts else set()
    return set()


def name_comparisons(source: str) -> list:
    """(line, name) of every ==, !=, in, not in (and ``match`` case) against a variant name."""
    out = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Compare) and any(isinstance(op, (ast.Eq, ast.NotEq, ast.In, ast.NotIn))
                                                 for op in node.ops):
            for operand in [node.left, *node.comparators]:
                out += [(node.lineno, n) for n in sorted(_names_in(operand))]
        elif isinstance(node, ast.MatchValue):
            out += [(node.lineno, n) for n in sorted(_names_in(node.value))]
    return out


def test_checker_finds_name_comparisons():
    """The checker itself: each form of comparison is found, other uses of the name are not."""
    planted = ('if variant == "multibody": pass\nx = "lumped" != v\ny = v in ("lumped", "other")\n'
               'match v:\n    case "multibody": pass\n')
    assert [n for _, n in name_comparisons(planted)] == ["multibody", "lumped", "lumped", "multibody"]
    assert name_comparisons('variant: str = "multibody"\nd = {"lumped": 1}\nf(variant="lumped")\n') == []


def test_only_the_registry_compares_variant_names():
    """No module but ``model/pantographs.py`` compares against "multibody" or "lumped" (each
    asks its pantograph object instead; before issue 15 there were 19 such comparisons)."""
    found = [f"{p.relative_to(ROOT)}:{line} {name!r}" for p in sorted(PACKAGE.rglob("*.py")) if p != REGISTRY
             for line, name in name_comparisons(p.read_text(encoding="utf-8"))]
    assert found == []


def _abstract_methods():
    return sorted(Pantograph.__abstractmethods__)


@pytest.mark.parametrize("name", sorted(PANTOGRAPHS))
def test_every_pantograph_has_the_interface_signatures(name):
    """Each pantograph implements every method of the interface with the interface's own
    signature (parameter names, kinds and defaults), and declares its attributes consistently."""
    panto = PANTOGRAPHS[name]
    assert isinstance(panto, Pantograph) and panto.name == name
    assert not getattr(type(panto), "__abstractmethods__", set())
    for method in _abstract_methods() + ["uplift"]:
        want = inspect.signature(getattr(Pantograph, method))
        got = inspect.signature(getattr(type(panto), method))
        strip = [(p.name, p.kind, p.default) for p in want.parameters.values()]
        assert [(p.name, p.kind, p.default) for p in got.parameters.values()] == strip, method
    assert issubclass(panto.design_type, DesignRecord) and is_dataclass(panto.design_type)
    fields = panto.design_type.field_names()
    assert set(panto.uplift_fields) <= set(fields) and set(panto.stability_fields) <= set(fields)
    assert len(panto.coordinates) == panto.n_coords and all(0 <= j < panto.n_coords for j in panto.contact_coords)
    assert panto.pitch_coord is None or 0 <= panto.pitch_coord < panto.n_coords
    assert isinstance(panto.acc_flops, int) and panto.acc_flops > 0


@pytest.mark.parametrize("name", sorted(PANTOGRAPHS))
def test_a_model_takes_its_shapes_from_its_pantograph(name):
    """The built model's coordinates, contacts, design record and run-vector width are the
    pantograph's."""
    from pantotaichi.engines.taichi_kernels.layout import body_slots, run_vector
    panto = pantograph(name)
    m = build_model([InstanceSpec(), InstanceSpec(speed=20.0)], variant=name, elements_per_span=1, timeline=SHORT)
    assert m.pantograph is panto
    assert (m.n_coords, m.n_contacts) == (panto.n_coords, panto.n_contacts)
    assert isinstance(m.design, panto.design_type)
    assert all(getattr(m.design, f).shape == (2,) for f in m.design.field_names())
    assert len(run_vector(m)) == body_slots(panto).width


def test_unknown_variant_is_one_line_naming_the_choices():
    one_line = r"^unknown pantograph variant 'tripod'; choose from \('multibody', 'lumped'\)$"
    with pytest.raises(ValueError, match=one_line):
        pantograph("tripod")
    with pytest.raises(ValueError, match="choose from"):
        build_model([InstanceSpec()], variant="tripod")


def test_a_new_pantograph_is_one_registry_entry(monkeypatch):
    """A pantograph registered under a new name runs through build_model and the numpy
    engine with nothing else changed (here a copy of the lumped one: the same numbers)."""
    class Copy(Lumped):
        name = "copy"

    monkeypatch.setitem(PANTOGRAPHS, "copy", Copy())
    cfg = EngineConfig(dt=2e-4)
    runs = {v: simulate(build_model([InstanceSpec()], variant=v, elements_per_span=1, timeline=SHORT), "numpy", cfg)
            for v in ("lumped", "copy")}
    assert runs["copy"][0].status == "ok"
    assert np.array_equal(runs["copy"][0].strip_force, runs["lumped"][0].strip_force)


def test_the_model_layer_does_not_import_taichi():
    """Building models of either pantograph leaves Taichi unimported (the kernel pieces import
    it inside their factories)."""
    code = ("import sys\nfrom pantotaichi.model import InstanceSpec, Timeline, build_model, VARIANTS\n"
            "for v in VARIANTS:\n"
            "    build_model([InstanceSpec()], variant=v, elements_per_span=1, timeline=Timeline(t_end=3.2, "
            "window_start=3.1))\n"
            "print('taichi' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
    assert pantographs.VARIANTS == tuple(PANTOGRAPHS)
