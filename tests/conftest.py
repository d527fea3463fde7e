import os

import pytest

# Before numpy is imported: multi-threaded BLAS on small dense systems (the reference path's
# 226x226 LU) only contends on a 2-core machine (energy test: 131 s → 3.7 s).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")
os.environ.setdefault("ENABLE_TAICHI_HEADER_PRINT", "False")
# No background compile of the fast lane kernel from the suite's runs (engines/precompile.py):
# a detached 3-minute compile would compete with the tests for the cores.
os.environ.setdefault("PANTOTAICHI_BACKGROUND_COMPILE", "0")
# The suite runs the layout users get: EngineConfig.layout = "auto" (issue 15, item 6). auto takes
# the lanes only for a lane kernel already compiled on this machine (engines/lanecache.py) or a
# run long enough to repay a cold compile, so a short test never compiles an 8-lane kernel cold
# by itself. The lanes layout is tested explicitly (tests/test_lanes.py); results are bitwise the
# same in either layout. PANTOTAICHI_LAYOUT=scalar in the environment still pins the scalar layout.


def pytest_configure(config):
    config.addinivalue_line("markers", "issue15: architecture checks of issue 15 (fail until its refactors land)")


def _unequal_spans_model(specs, variant="multibody", timeline=None, elements_per_span=2, seed=7):
    """The model of ``specs`` on a line of unequal spans (a surveyed line: each span 0.8–1.3
    times the nominal 8 m, drawn with ``seed``), ``elements_per_span`` elements each, as long
    as the run needs."""
    import numpy as np
    from pantotaichi.model import Timeline, build_model
    from pantotaichi.model.build import line_spans
    from pantotaichi.model.line import build_line_from_supports
    from pantotaichi.params import Parameters

    params, timeline = Parameters(), timeline or Timeline()
    resolved = [s.resolved(params) for s in specs]
    needed = line_spans(params, timeline, variant, max(s.speed for s in resolved), max(s.l0 for s in resolved))
    rng = np.random.default_rng(seed)
    spans = params.line.span * rng.uniform(0.8, 1.3, needed + 4)
    mesh = build_line_from_supports(params.line, np.concatenate([[0.0], np.cumsum(spans)]), elements_per_span)
    return build_model(specs, params, variant, elements_per_span, timeline, mesh=mesh)


@pytest.fixture(scope="session")
def unequal_spans():
    """Builder of a model on unequal spans: ``unequal_spans(specs, variant, timeline, ...)``."""
    return _unequal_spans_model
