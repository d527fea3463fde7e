"""Every module or file path the docs name exists (issue 15, item 7).

What is checked, in README.md and docs/*.md: each word of a backticked span (commands are
split on spaces, a trailing ``:,;.`` and a call suffix ``(...)`` are dropped), and each relative
Markdown link target (resolved from the Markdown file's folder).

- ``pantotaichi.a.b`` (dotted, no slash): the longest importable prefix is a module, the rest
  an attribute chain of it (``pantotaichi.engines.simulate``, ``pantotaichi.sweep.run``).
- A path whose first folder is ``pantotaichi``, ``cli``, ``benchmarks``, ``examples``,
  ``tests``, ``docs`` or ``.ci``, or a folder of the package (``engines/...``, ``taichi_kernels/...``,
  ``params/presets/*.toml``: relative to ``pantotaichi/`` or to any folder in it): the file,
  folder or glob exists.
- Any word naming a ``.py`` file, with or without a folder (``beam.py``, ``run_cmd.py``):
  a file of that name exists in the repository (for a bare name: anywhere in it).
- Suffixes name something inside the file and are checked in its source (AST, nothing is
  imported): ``file.py:name``, ``file.py:Class.method``, ``module/path.name``
  (``model/spec.InstanceSpec``, ``engines/__init__.simulate``: a def, class, assignment or
  import of that name at the top of the module), ``tests/test_x.py::test_name``.

Convention for names that are not paths of this tree:

- **Example user files and outputs are written without a folder of the tree** (``myline.toml``,
  ``out.mcap``, ``calibrated.toml``, ``DIR/report.md``, ``calib/calibrated.toml``,
  ``recordings/<recording id>.rrd``): a word that neither starts with one of the folders
  above nor ends in ``.py`` is not a path of the tree and is not checked.
- A name that starts with a folder of the tree but is not a path in it is listed in
  :data:`NOT_IN_TREE` with the reason (MCAP schema names, say). Add to it sparingly.
"""
import ast
import glob
import importlib
import re
from functools import lru_cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "pantotaichi"
DOCS = [ROOT / "README.md"] + sorted((ROOT / "docs").glob("*.md"))
TOP_FOLDERS = ("pantotaichi", "cli", "benchmarks", "examples", "tests", "docs", ".ci")
FILE_SUFFIXES = {".py", ".md", ".toml", ".json", ".png", ".svg", ".csv", ".mcap", ".rrd", ".txt", ".html",
                 ".npz", ".yaml", ".yml", ".pdf", ".sh"}
SKIP_DIRS = {".git", ".venv", "__pycache__", ".shim", "node_modules"}

NOT_IN_TREE = {
    "pantotaichi/msg/": "MCAP schema names (docs/recording.md), not files",
}


def _package_dirs() -> list:
    return [PACKAGE] + sorted(p for p in PACKAGE.rglob("*") if p.is_dir() and p.name not in SKIP_DIRS)


PACKAGE_FOLDERS = {p.name for p in _package_dirs()[1:]}


@lru_cache(maxsize=None)
def _py_files_named(name: str) -> tuple:
    out = []
    for p in ROOT.rglob(name):
        if not SKIP_DIRS.intersection(p.relative_to(ROOT).parts):
            out.append(p)
    return tuple(sorted(out))


def _defines(tree_body, chain: list) -> bool:
    """True when ``chain`` (``["Class", "method"]``) is defined in a module or class body."""
    name, rest = chain[0], chain[1:]
    for node in tree_body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) and node.name == name:
            return not rest or (isinstance(node, ast.ClassDef) and _defines(node.body, rest))
        if rest:
            continue
        if isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == name for t in node.targets):
            return True
        if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name) and node.target.id == name:
            return True
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            if any((a.asname or a.name.split(".")[0]) == name for a in node.names):
                return True
        if isinstance(node, (ast.If, ast.Try)) and _defines(node.body, chain):
            return True
    return False


def _file_defines(path: Path, chain: list) -> bool:
    return path.suffix == ".py" and _defines(ast.parse(path.read_text(encoding="utf-8")).body, chain)


def _candidates(rel: str) -> list:
    """Where a path of the tree may lie: from the root, or from any folder of the package."""
    first = rel.split("/", 1)[0]
    if "/" not in rel:
        return list(_py_files_named(rel)) if rel.endswith(".py") else []
    if first in TOP_FOLDERS:
        return [ROOT / rel]
    return [d / rel for d in _package_dirs()]


def _exists(p: Path) -> bool:
    return bool(glob.glob(str(p))) if "*" in str(p) else p.exists()


def check_path(word: str) -> str | None:
    """None when ``word`` (a path with an optional ``:attr``/``::test``/``.attr`` suffix) is in
    the tree, else why not."""
    rel, _, test = word.partition("::")
    rel, _, attr = rel.partition(":")
    chain = [a for a in (test.split("[")[0] or attr).split(".") if a]
    if not re.search(r"\.\w+$", rel.rstrip("/")) or "*" in rel or rel.endswith("/"):
        pass                                             # folder or glob: no attribute form
    elif Path(rel).suffix not in FILE_SUFFIXES:
        rel, _, dotted = rel.partition(".")              # module/path.name → module/path.py + name
        rel, chain = rel + ".py", dotted.split(".") + chain
    found = [p for p in _candidates(rel) if _exists(p)]
    if not found:
        return f"{rel}: no such file or folder"
    if chain and not any(_file_defines(p, chain) for p in found):
        return f"{rel}: defines no {'.'.join(chain)}"
    return None


def check_dotted(word: str) -> str | None:
    """None when ``pantotaichi.a.b...`` names a module or an attribute of one."""
    parts = word.split(".")
    for k in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:k]))
        except ImportError:
            continue
        for a in parts[k:]:
            if not hasattr(obj, a):
                return f"{word}: {'.'.join(parts[:k])} has no {a}"
            obj = getattr(obj, a)
        return None
    return f"{word}: no such module"


def _is_tree_path(word: str) -> bool:
    first = word.split("/", 1)[0]
    return ("/" in word and (first in TOP_FOLDERS or first in PACKAGE_FOLDERS)) or \
        bool(re.search(r"\.py($|:)", word))


def named_paths(text: str) -> list:
    """(kind, word) for every checked name of one Markdown text (see the module docstring)."""
    out = []
    for span in re.findall(r"`([^`\n]+)`", text):
        for word in span.split():
            word = re.sub(r"\(.*\)?$", "", word).rstrip(":,;.)")
            if not word or any(word.startswith(p) for p in NOT_IN_TREE):
                continue
            if re.fullmatch(r"pantotaichi(\.\w+)+", word):
                out.append(("dotted", word))
            elif _is_tree_path(word):
                out.append(("path", word))
    return out


def _link_targets(md: Path) -> list:
    text = md.read_text(encoding="utf-8")
    return [t.split("#")[0] for t in re.findall(r"\]\(([^)\s]+)\)", text)
            if not re.match(r"\w+:|#", t)]


def test_the_checker_tells_a_wrong_path_from_a_right_one():
    """The checker itself: each kind of name passes when right and fails when wrong."""
    good = ["pantotaichi/model/line.py", "engines/taichi_kernels/layout.py", "taichi_kernels/kernels.py",
            "model/spec.InstanceSpec", "engines/reference.py:_System.rhs", "beam.py:shape_functions",
            "tests/test_architecture.py::test_no_import_cycle_in_the_package", "params/presets/*.toml",
            "benchmarks/data/", "engines/__init__.simulate"]
    bad = ["pantotaichi/params.py", "engines/no_such.py", "model/spec.NoSuch", "beam.py:no_such",
           "tests/test_architecture.py::test_no_such", "params/presets/*.nope", "no_such_module.py"]
    assert [w for w in good if check_path(w)] == []
    assert [w for w in bad if check_path(w) is None] == []
    assert check_dotted("pantotaichi.sweep.run") is None
    assert check_dotted("pantotaichi.engines.simulate") is None
    assert check_dotted("pantotaichi.sweep_run") and check_dotted("pantotaichi.sweep.validate_change_ratio")
    found = named_paths("see `myline.toml`, `out.mcap`, `python benchmarks/x.py --n 2`, "
                        "`pantotaichi.a.b(r)`, `DIR/report.md`, `pantotaichi/msg/ContactSample`")
    assert found == [("path", "benchmarks/x.py"), ("dotted", "pantotaichi.a.b")]


@pytest.mark.parametrize("md", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_path_named_in_the_docs_exists(md):
    names = named_paths(md.read_text(encoding="utf-8"))
    wrong = [check_dotted(w) if kind == "dotted" else check_path(w) for kind, w in names]
    wrong += [f"link {t}: missing" for t in _link_targets(md) if t and not (md.parent / t).exists()]
    assert [w for w in wrong if w] == []
