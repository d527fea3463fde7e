"""The layout keeps its promises (docs/architecture.md): no import cycle inside the package,
no function longer than ~80 lines outside the tests, no function with more than 8 positional
parameters, every public module in the map."""
import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "pantotaichi"
MAX_FUNCTION_LINES = 80     # docs/architecture.md, STYLE "Size" (~60, with room for kernels)
MAX_POSITIONAL = 8          # STYLE "Name what flows": more inputs travel as a named bundle


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _modules() -> dict:
    return {_module_name(p): p for p in PACKAGE.rglob("*.py")}


def _resolve(importer: str, is_package: bool, node: ast.ImportFrom) -> str:
    """Absolute name of the module a ``from ... import`` names."""
    if node.level == 0:
        return node.module or ""
    base = importer.split(".")
    if not is_package:
        base = base[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def import_graph() -> dict:
    """module → set of package modules it imports (at any depth of its code: a lazy import
    inside a function is a dependency too). Importing ``a.b.c`` also runs ``a`` and ``a.b``
    first, unless the importer lives inside them (a package's modules import siblings)."""
    mods = _modules()
    graph = {}
    for name, path in mods.items():
        is_pkg = path.name == "__init__.py"
        targets = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = _resolve(name, is_pkg, node)
                names = [base] + [f"{base}.{a.name}" for a in node.names]
            for n in names:
                if n in mods:
                    targets.add(n)
        own = {".".join(name.split(".")[:k]) for k in range(1, name.count(".") + 2)}
        for t in list(targets):
            parts = t.split(".")
            for k in range(1, len(parts)):
                parent = ".".join(parts[:k])
                if parent in mods and parent not in own:
                    targets.add(parent)
        graph[name] = targets - own
    return graph


def find_cycle(graph: dict):
    """One import cycle as a list of modules, or None (depth-first search)."""
    state, stack = {}, []

    def visit(n):
        state[n] = 1
        stack.append(n)
        for m in sorted(graph.get(n, ())):
            if state.get(m) == 1:
                return stack[stack.index(m):] + [m]
            if m not in state:
                found = visit(m)
                if found:
                    return found
        stack.pop()
        state[n] = 2
        return None

    for n in sorted(graph):
        if n not in state:
            found = visit(n)
            if found:
                return found
    return None


def test_cycle_finder_finds_a_cycle():
    """The checker itself: a planted a → b → c → a cycle is found, a DAG passes."""
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b", "c"}, "b": {"c"}, "c": set()}) is None


def test_no_import_cycle_in_the_package():
    graph = import_graph()
    assert "pantotaichi.sweep.plan" in graph and "pantotaichi.model.build" in graph
    cycle = find_cycle(graph)
    assert cycle is None, " → ".join(cycle)


def _long_functions(paths, limit):
    out = []
    for path in paths:
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = node.end_lineno - node.lineno + 1
                if n > limit:
                    out.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name} ({n} lines)")
    return out


@pytest.mark.parametrize("folder", ["pantotaichi", "cli", "benchmarks", "examples"])
def test_no_function_over_the_size_limit(folder):
    assert _long_functions((ROOT / folder).rglob("*.py"), MAX_FUNCTION_LINES) == []


def positional_params(node) -> list:
    """Names of a ``def``'s positional parameters (positional-only and ordinary ones), without
    a leading ``self``/``cls``; keyword-only parameters and ``*args``/``**kwargs`` do not count."""
    names = [a.arg for a in node.args.posonlyargs + node.args.args]
    return names[1:] if names and names[0] in ("self", "cls") else names


def _wide_functions(paths, limit):
    """``file:line name (n positional)`` for every def (nested ones, methods and ``@ti.func``/
    ``@ti.kernel`` included) with more than ``limit`` positional parameters."""
    out = []
    for path in sorted(paths):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = len(positional_params(node))
                if n > limit:
                    out.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name} ({n} positional)")
    return out


def test_positional_counter_counts_what_it_should():
    """The checker itself: self/cls, keyword-only and star parameters do not count; nested
    defs and methods are found."""
    src = ("def f(a, b, /, c, *args, d, e=1, **kw):\n"
           "    def g(p1, p2, p3, p4, p5, p6, p7, p8, p9): pass\n"
           "class K:\n"
           "    def m(self, a1, a2, a3, a4, a5, a6, a7, a8): pass\n"
           "    @classmethod\n"
           "    def c(cls, *, k1, k2, k3, k4, k5, k6, k7, k8, k9): pass\n")
    defs = {n.name: n for n in ast.walk(ast.parse(src)) if isinstance(n, ast.FunctionDef)}
    assert positional_params(defs["f"]) == ["a", "b", "c"]
    assert len(positional_params(defs["g"])) == 9
    assert len(positional_params(defs["m"])) == 8
    assert positional_params(defs["c"]) == []


@pytest.mark.issue15
def test_no_function_takes_more_than_8_positional_parameters():
    """Issue 15, item 1: no function in ``pantotaichi/`` or ``cli/`` (nested defs and Taichi
    kernels/funcs included) takes more than :data:`MAX_POSITIONAL` positional parameters; more
    inputs travel as a named bundle, a dataclass or keyword-only arguments. Every offender is
    listed with file:line (select it alone with ``-m issue15``)."""
    paths = [p for folder in ("pantotaichi", "cli") for p in (ROOT / folder).rglob("*.py")]
    offenders = _wide_functions(paths, MAX_POSITIONAL)
    assert offenders == [], "\n" + "\n".join(offenders)


def test_architecture_map_names_every_module():
    """docs/architecture.md names every module of the package (it matches the tree)."""
    text = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    missing = [str(p.relative_to(PACKAGE)) for p in PACKAGE.rglob("*.py")
               if p.name != "__init__.py" and str(p.relative_to(PACKAGE)) not in text]
    assert missing == []


def test_every_subpackage_is_installed():
    """pyproject lists packages explicitly (cli/ is installed as pantotaichi_cli): a new
    subpackage missing there would be missing from a fresh install (CI)."""
    import re
    text = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    listed = set(re.findall(r'"(pantotaichi[\w.]*)"', text.split("packages =", 1)[1].split("]", 1)[0]))
    found = {_module_name(p.parent) for p in PACKAGE.rglob("__init__.py")}
    assert found <= listed, sorted(found - listed)
