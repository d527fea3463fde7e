"""The background compile launcher (engines/precompile.py), with a short fake command in
place of the compile: detached, niced, one at a time by its lock, no zombie, off by the
environment variable (which tests/conftest.py sets for the whole suite)."""
import os
import pickle
import sys
import time

import pytest

from pantotaichi.engines import precompile

SLEEP = [sys.executable, "-c", "import time; time.sleep(1.5)"]


def _children() -> set:
    """Pids of this process's children (every thread's)."""
    pids = set()
    for task in os.listdir("/proc/self/task"):
        with open(f"/proc/self/task/{task}/children") as fh:
            pids.update(int(p) for p in fh.read().split())
    return pids


def _wait_gone(pid: int, timeout: float = 20.0) -> None:
    end = time.monotonic() + timeout
    while precompile._alive(pid) and time.monotonic() < end:
        time.sleep(0.05)


@pytest.mark.skipif(not os.path.exists("/proc/self/task"), reason="needs Linux /proc")
def test_one_detached_niced_worker_at_a_time(tmp_path):
    pid = precompile.start(SLEEP, tmp_path)
    assert pid is not None and pid != os.getpid()
    lock = tmp_path / precompile.LOCK_NAME
    assert lock.read_text().strip() == str(pid)
    assert precompile.busy(tmp_path)
    assert precompile.start(SLEEP, tmp_path) is None            # one at a time
    assert pid not in _children()                               # not ours to reap: no zombie here
    assert os.getsid(pid) == pid                                # a session of its own
    assert os.getpriority(os.PRIO_PROCESS, pid) == 19
    _wait_gone(pid)
    assert not precompile._alive(pid)
    assert not precompile.busy(tmp_path) and not lock.exists()  # a dead worker's lock is stale
    second = precompile.start(SLEEP, tmp_path)
    assert second is not None and second != pid
    _wait_gone(second)


def test_stale_and_fresh_locks(tmp_path):
    lock = tmp_path / precompile.LOCK_NAME
    lock.write_text("")                                         # a launcher writing it now
    assert precompile.busy(tmp_path)
    old = time.time() - 120
    os.utime(lock, (old, old))
    assert not precompile.busy(tmp_path) and not lock.exists()  # an empty lock left 2 min ago
    lock.write_text(str(os.getpid()))
    assert precompile.busy(tmp_path)                            # a live process holds it
    old = time.time() - precompile.STALE_S - 1
    os.utime(lock, (old, old))
    assert not precompile.busy(tmp_path)                        # but not for ever


def test_failed_command_releases_the_lock(tmp_path):
    assert precompile.start(["/nonexistent/compiler"], tmp_path) is None
    assert not (tmp_path / precompile.LOCK_NAME).exists()


def test_switch(monkeypatch):
    for off in ("0", "off", "No", "false"):
        monkeypatch.setenv(precompile.BACKGROUND_ENV, off)
        assert not precompile.enabled()
    monkeypatch.setenv(precompile.BACKGROUND_ENV, "1")
    assert precompile.enabled()
    monkeypatch.delenv(precompile.BACKGROUND_ENV)
    assert precompile.enabled()


def test_fast_compile_job(monkeypatch, tmp_path):
    """What the foreground hands the worker: a one-instance model, the engine settings, the
    lanecache key; the worker's environment pins Taichi's thread count and cache folder."""
    from pantotaichi.bench import _model
    from pantotaichi.config import EngineConfig
    from pantotaichi.engines import taichi_engine as te
    backend = te.init_backend("cpu", "f64")
    seen = {}

    def fake_start(command, folder, *, env=None):
        seen.update(command=command, folder=folder, env=env)
        return 12345

    monkeypatch.setattr(precompile, "start", fake_start)
    monkeypatch.setenv(precompile.BACKGROUND_ENV, "1")
    model = _model(3, 0.01)
    assert precompile.start_fast_compile(model, EngineConfig(), backend, "k" * 24, tmp_path) == 12345
    assert seen["command"][1:3] == ["-m", "pantotaichi.engines.precompile_worker"]
    job = pickle.loads((tmp_path / ("k" * 24 + ".job")).read_bytes())
    assert job["model"].n_instances == 1 and job["key"] == "k" * 24 and job["config"] == EngineConfig()
    assert seen["env"]["TI_CPU_MAX_NUM_THREADS"] == str(backend.threads)
    assert seen["env"]["TI_OFFLINE_CACHE_FILE_PATH"]
    monkeypatch.setenv(precompile.BACKGROUND_ENV, "0")
    assert precompile.start_fast_compile(model, EngineConfig(), backend, "k" * 24, tmp_path) is None


KEY_PROBE = """
import sys, taichi as ti
ti.init(arch=ti.cpu, offline_cache=True, log_level=ti.WARN)
cfg = ti.lang.impl.current_cfg()
@ti.kernel
def k(x: ti.types.ndarray()):
    for i in range(x.shape[0]):
        x[i] += 1.0
a = ti.ndarray(ti.f64, 4)
if sys.argv[1] == "toggle":          # as taichi_engine.compile_options does
    cfg.cfg_optimization = False
    k(a)
    cfg.cfg_optimization = True
k(a)
k(a)
ti.sync()
"""


def test_taichi_keeps_a_kernels_first_compile_options(tmp_path):
    """The premise of taichi_engine.compile_options (Taichi 1.7.4): a kernel compiles with the
    config of its first launch and keeps that cache key, so later launches with the option
    restored do not recompile it; the offline cache holds each option's variant apart."""
    import subprocess
    cache, probe = tmp_path / "cache", tmp_path / "probe.py"
    probe.write_text(KEY_PROBE)                        # Taichi reads a kernel's source from its file
    env = dict(os.environ, TI_OFFLINE_CACHE_FILE_PATH=str(cache), TI_SKIP_VERSION_CHECK="ON")

    def entries(mode):
        subprocess.run([sys.executable, str(probe), mode], env=env, check=True, capture_output=True)
        return {p.name for p in cache.rglob("*.tic")}

    first = entries("toggle")
    assert entries("toggle") == first                  # the CFG-off variant, loaded: nothing new
    plain = entries("plain")
    assert len(plain - first) == 1                     # the default variant was never compiled before
