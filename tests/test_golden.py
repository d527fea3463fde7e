"""The short protocol's headline numbers equal the golden file (issue 15, item 8).

``tests/data/reproduce_quick.json`` holds what ``pantotaichi reproduce --quick --json
--no-figures`` printed when it was made (``python tests/data/make_golden.py``), less timings
and paths, and the environment it was made in. A fresh run must give the same document:
every string, integer, ranking and key exactly, every float as below.

**In the environment the file was made in, exact equality.** The Taichi kernels run with fast
math off, so they are bitwise reproducible: the same bits in either layout (scalar or lanes,
docs/scheme.md "fast_math off"), whatever an instance's lane, neighbours, ensemble or thread
count, and the same bits in every run; the numpy/scipy statistics after them are
deterministic too. A refactor that keeps the arithmetic (issue 15 demands ``reproduce
--json`` bitwise unchanged) gives *equal* numbers, so no tolerance is needed, and any other
change of a bit fails: it changed the arithmetic. The file matches the base commit's
``reproduce --quick --json`` exactly (481 numbers, ``benchmarks/compare_json.py``).

**Elsewhere (another CPU, other numpy/scipy/Taichi/OpenBLAS builds), |a − b| ≤ 1e-8 ·
max(1, |a|)** (:data:`RTOL_ELSEWHERE`). Bits are no longer promised there: the model's LAPACK
factorisations (beam factors, static equilibrium) run other OpenBLAS kernels, and the last bit
of their inputs travels through 3000 steps. Measured here by forcing other OpenBLAS kernels
(``OPENBLAS_CORETYPE=Prescott``): the indices of Tables 2 and 5 move by ≤ 2.2·10⁻¹²
relative, the budget's variance differences by ≤ 2.7·10⁻¹⁰ absolute, and percent changes
between nearly equal numbers (Table 3, the spare-length rows, down to 10⁻⁵ %) by ≤ 5·10⁻¹¹
percentage points; 1e-8 leaves ≥ 37× room over the worst of them. A change in the physics
fails in both regimes: a change of one part in 10⁶ of the spring-box stiffness kb alone moves
η_σ, η_U and the force max/min at the reference point by 1.5–7·10⁻⁷ relative (measured on
the quick protocol: 15–70 times this tolerance); a real change
(a parameter default, a force law, the scheme, the protocol) moves them by far more.
Regenerate the file only for such a change, on purpose.
"""
import importlib.util
import json
import math
from pathlib import Path

DATA = Path(__file__).resolve().parent / "data"
RTOL_ELSEWHERE = 1e-8
"""Tolerance of a float outside the file's environment: |a − b| ≤ RTOL_ELSEWHERE · max(1, |a|, |b|)
(module docstring)."""


def _make_golden():
    spec = importlib.util.spec_from_file_location("make_golden", DATA / "make_golden.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def differences(want, got, rtol: float = 0.0, path: str = "") -> list:
    """Every place where ``got`` differs from ``want`` (floats: beyond rtol · max(1, |a|, |b|))."""
    if isinstance(want, dict) and isinstance(got, dict):
        if set(want) != set(got):
            return [f"{path}: keys {sorted(set(want) ^ set(got))} only on one side"]
        return [d for k in sorted(want) for d in differences(want[k], got[k], rtol, f"{path}/{k}")]
    if isinstance(want, list) and isinstance(got, list):
        if len(want) != len(got):
            return [f"{path}: {len(want)} items in the golden file, {len(got)} now"]
        return [d for i, (a, b) in enumerate(zip(want, got)) for d in differences(a, b, rtol, f"{path}[{i}]")]
    if isinstance(want, float) and isinstance(got, (int, float)) and not isinstance(got, bool):
        if math.isnan(want) and math.isnan(got):
            return []
        if abs(got - want) <= rtol * max(1.0, abs(want), abs(got)):
            return []
    elif (type(want), want) == (type(got), got):
        return []
    return [f"{path}: {want!r} in the golden file, {got!r} now"]


def test_comparison_tells_a_change_from_noise():
    """The comparison itself: exact mode fails on one ulp; the tolerant mode passes the noise
    measured under other BLAS kernels and fails a 1e-7 change; a flipped ranking, another
    integer or a missing key fail in both."""
    want = {"table5": {"eta_phi": 0.9595960428172534, "improvement_pct": [35.39711693711642]},
            "ranking": ["lk", "l0"], "held": 21}
    ulp = {"table5": {"eta_phi": math.nextafter(0.9595960428172534, 1.0), "improvement_pct": [35.39711693711642]},
           "ranking": ["lk", "l0"], "held": 21}
    assert differences(want, want) == [] and len(differences(want, ulp)) == 1
    noise = {**want, "table5": {"eta_phi": 0.9595960428172534 + 2.7e-10, "improvement_pct": [35.39711693711642
                                                                                              * (1 + 2.2e-12)]}}
    assert differences(want, noise, RTOL_ELSEWHERE) == []
    moved = {**want, "table5": {**want["table5"], "eta_phi": 0.9595960428172534 * (1 + 1e-7)}}
    assert len(differences(want, moved, RTOL_ELSEWHERE)) == 1
    for wrong in ({**want, "ranking": ["l0", "lk"]}, {**want, "held": 20}, {k: want[k] for k in ("table5", "held")}):
        assert differences(want, wrong, RTOL_ELSEWHERE) != []


def test_reproduce_quick_equals_the_golden_file():
    mg = _make_golden()
    golden = json.loads(mg.GOLDEN.read_text(encoding="utf-8"))
    same_environment = golden["environment"] == json.loads(json.dumps(mg.environment()))
    got = mg.golden_document()
    wrong = differences(golden["results"], got, 0.0 if same_environment else RTOL_ELSEWHERE)
    where = "this environment: exact" if same_environment else f"another environment: {RTOL_ELSEWHERE:g}"
    assert wrong == [], f"{len(wrong)} numbers moved ({where}):\n" + "\n".join(wrong[:40])
