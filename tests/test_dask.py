"""Sweeps on a two-worker Dask LocalCluster (issue 11, item 4): the same outputs as a local
sweep, in instance order, and a worker killed mid-sweep loses no finished chunk."""
import math
import os
import signal

import pytest

pytest.importorskip("distributed")

from pantotaichi.io.mcap_io import ArchiveWriter  # noqa: E402
from pantotaichi.io.replay import read_archive  # noqa: E402
from pantotaichi.sweep import make_plan, run_sweep  # noqa: E402
from pantotaichi.sweep.dask_run import DaskExecutor  # noqa: E402

SETTINGS = {"engine": "numpy", "dt": 2e-4, "t_end": 3.05, "chunk_size": 1}
AXES = ["kb=3000:4000:4", "line.support_stiffness=6e5,5e6"]
KEYS = ("eta_phi", "eta_sigma", "eta_U", "max", "min", "mean", "std")


class ListSink:
    def __init__(self):
        self.rows = []

    def write(self, rows):
        self.rows.extend(rows)


@pytest.fixture(scope="module")
def executor():
    with DaskExecutor(n_workers=2) as ex:
        yield ex


@pytest.fixture(scope="module")
def local():
    sink = ListSink()
    run_sweep(make_plan(AXES, settings=SETTINGS), sink)
    return sink.rows


def _same(rows, ref):
    assert [r["instance"] for r in rows] == list(range(len(ref)))
    for a, b in zip(rows, ref):
        assert a["status"] == b["status"] == "ok" and a["params_hash"] == b["params_hash"]
        for k in KEYS:   # numpy engine: the same arithmetic on every process
            assert math.isclose(a[k], b[k], rel_tol=1e-12), (a["instance"], k)


def test_dask_sweep_equals_local_sweep(executor, local, tmp_path):
    plan = make_plan(AXES, settings=SETTINGS)
    sink = ListSink()
    archive = ArchiveWriter(tmp_path / "d.mcap", params=plan.params, variant="multibody", timeline=plan.settings.timeline(),
                            engine="numpy", config=None, n_planned=plan.n_instances)
    out = run_sweep(plan, sink, archive=archive, executor=executor)
    archive.close(interrupted=out.interrupted)
    assert out.n_done == 8 and not out.interrupted
    _same(sink.rows, local)
    meta, results = read_archive(tmp_path / "d.mcap", strict=True)
    assert meta["archive"]["finished"] == list(range(8))
    for r, row in zip(results, local):
        assert math.isclose(r.indices["eta_sigma"], row["eta_sigma"], rel_tol=1e-12)
        assert r.strip_force.shape == (51, 2)          # histories archived: 0.05 s at 1 kHz


def test_killed_worker_loses_no_finished_chunk(executor, local):
    """SIGKILL one worker process after the first finished chunk: its task is rerun on
    another worker and the outputs are complete, in order, and equal to the local sweep."""
    pids = list(executor.client.run(os.getpid).values())
    killed = []

    def progress(done, total):
        if done and not killed:
            os.kill(pids[0], signal.SIGKILL)
            killed.append(pids[0])

    sink = ListSink()
    out = run_sweep(make_plan(AXES, settings=SETTINGS), sink, progress=progress, executor=executor)
    assert killed and out.n_done == 8 and not out.interrupted
    _same(sink.rows, local)
