import os

# Before numpy is imported: multi-threaded BLAS on small dense systems (the reference path's
# 226x226 LU) only contends on a 2-core machine (energy test: 131 s → 3.7 s).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")
os.environ.setdefault("ENABLE_TAICHI_HEADER_PRINT", "False")
# The suite runs the layout users get: EngineConfig.layout = "auto" (issue 15, item 6). auto takes
# the lanes only for a lane kernel already compiled on this machine (engines/lanecache.py) or a
# run long enough to repay a cold compile, so a short test never compiles an 8-lane kernel cold
# by itself. The lanes layout is tested explicitly (tests/test_lanes.py); results are bitwise the
# same in either layout. PANTOTAICHI_LAYOUT=scalar in the environment still pins the scalar layout.


def pytest_configure(config):
    config.addinivalue_line("markers", "issue15: architecture checks of issue 15 (fail until its refactors land)")
