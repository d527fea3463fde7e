"""The installed script's prompt exit (``pantotaichi_cli.main:console``): the command's exit
code, the exit handlers run, the streams flushed, and Taichi's offline cache still written."""
import os
import subprocess
import sys
import textwrap


def _python(code: str, tmp_path, *args):
    env = dict(os.environ, TI_OFFLINE_CACHE_FILE_PATH=str(tmp_path / "tic"), TI_SKIP_VERSION_CHECK="ON")
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code), *args], capture_output=True, text=True,
                          env=env, timeout=120)


CONSOLE = """
    import atexit, sys
    atexit.register(lambda: print("exit handler ran", flush=True))
    sys.argv = ["pantotaichi", *sys.argv[1:]]
    from pantotaichi_cli.main import console
    console()
    print("not reached")
"""


def test_the_exit_code_and_the_handlers(tmp_path):
    ok = _python(CONSOLE, tmp_path, "params", "--help")
    assert ok.returncode == 0 and "exit handler ran" in ok.stdout and "not reached" not in ok.stdout
    assert "Usage" in ok.stdout                     # what the command printed was flushed
    bad = _python(CONSOLE, tmp_path, "run", "--t-end", "0.5")
    assert bad.returncode == 2 and "exit handler ran" in bad.stdout
    assert bad.stderr.strip().splitlines()[-1].startswith("error: ")


def test_taichi_still_writes_its_offline_cache(tmp_path):
    code = """
        import taichi as ti
        ti.init(arch=ti.cpu, offline_cache=True)
        @ti.kernel
        def inc(x: ti.types.ndarray()):
            for i in range(x.shape[0]):
                x[i] += 1.0
        a = ti.ndarray(ti.f64, shape=4)
        inc(a)
        from pantotaichi_cli.main import _finish
        _finish(3)
    """
    (tmp_path / "k.py").write_text(textwrap.dedent(code))
    env = dict(os.environ, TI_OFFLINE_CACHE_FILE_PATH=str(tmp_path / "tic"), TI_SKIP_VERSION_CHECK="ON")
    done = subprocess.run([sys.executable, str(tmp_path / "k.py")], capture_output=True, text=True, env=env,
                          timeout=120)
    assert done.returncode == 3, done.stderr
    assert any(p.is_file() for p in (tmp_path / "tic").rglob("*"))
