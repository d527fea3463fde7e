import os

# Before numpy is imported: multi-threaded BLAS on small dense systems (the reference path's
# 226x226 LU) only contends on a 2-core machine (energy test: 131 s → 3.7 s).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")
os.environ.setdefault("ENABLE_TAICHI_HEADER_PRINT", "False")
# The suite runs the scalar Taichi layout wherever a config says layout="auto" (an ensemble of
# ≥ 8 × cores instances would otherwise compile an 8-lane kernel, ~2 min cold, for each set of
# kernel constants). The lanes layout is tested explicitly (tests/test_lanes.py); results are
# bitwise the same in either layout.
os.environ.setdefault("PANTOTAICHI_LAYOUT", "scalar")


def pytest_configure(config):
    config.addinivalue_line("markers", "issue15: architecture checks of issue 15 (fail until its refactors land)")
