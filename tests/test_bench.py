"""The benchmark's records (issue 11 item 1): current keys kept, the honest reference
figure, counted flops and the fraction of the measured peak."""

import pytest

from pantotaichi.bench import _model, run_benchmark
from pantotaichi.bench.flops import BEAM_PER_DOF, flops_per_instance_step
from pantotaichi.bench.peak import measured_peak

OLD_KEYS = {"n_instances", "instance_seconds_per_second", "numpy_instance_seconds_per_second",
            "reference_instance_seconds_per_second", "speedup_vs_reference", "speedup_vs_numpy", "compile_s",
            "backend", "precision", "dt", "n_dof"}


def test_flop_count_of_the_benchmark_model():
    m = _model(1, 0.05)
    assert m.line.n_dof == 130 and flops_per_instance_step(m) == 11822     # the documented count
    coarse = _model(1, 0.05, elements_per_span=2)     # the beam's share is linear in the dofs
    assert flops_per_instance_step(m) - flops_per_instance_step(coarse) == BEAM_PER_DOF * (130 - coarse.line.n_dof)


LAYOUT_KEYS = {"layout", "lanes", "scalar_instance_seconds_per_second", "lanes_instance_seconds_per_second",
               "speedup_vs_scalar", "cpu_instance_seconds_per_second", "scalar_cpu_instance_seconds_per_second",
               "lanes_cpu_instance_seconds_per_second", "speedup_vs_scalar_cpu", "scalar_compile_s", "lanes_compile_s"}


def test_records_keep_their_keys_and_gain_the_new_ones():
    recs = run_benchmark(sizes=(2,), duration=0.02, numpy_duration=0.01, reference_duration=0.01,
                         reference_full=False, peak=False, lanes=2)
    r = recs[0]
    assert OLD_KEYS | LAYOUT_KEYS <= set(r)
    assert r["lanes"] == 2 and r["layout"] in ("scalar", "lanes")
    assert (r["auto_lanes"] > 1) == (r["layout"] == "lanes")      # the label follows auto's choice
    assert r["instance_seconds_per_second"] == r[f"{r['layout']}_instance_seconds_per_second"]
    assert r["speedup_vs_scalar"] == pytest.approx(r["lanes_instance_seconds_per_second"]
                                                   / r["scalar_instance_seconds_per_second"], rel=1e-12)
    assert r["reference_window_s"] == 0.01 and r["flops_per_instance_step"] == 11822
    assert r["gflops"] == pytest.approx(11822 * r["instance_seconds_per_second"] / r["dt"] / 1e9, rel=1e-12)
    assert r["speedup_vs_reference"] == pytest.approx(r["instance_seconds_per_second"]
                                                      / r["reference_instance_seconds_per_second"], rel=1e-12)
    assert "fraction_of_peak" not in r


def test_measured_peak_is_a_matmul_rate():
    """The rate is the closed form 2n³ flops / the best matmul's time, and that time is one
    matmul of the subprocess: shorter than the whole call (so the rate is at least 2n³ over
    the call's wall time, which a time in the wrong unit or a wrong flop count would break)."""
    import time
    t0 = time.perf_counter()
    p = measured_peak(threads=1, n=256, repeats=2)
    wall = time.perf_counter() - t0
    assert p["threads"] == 1 and p["n"] == 256
    assert p["gflops"] == pytest.approx(2 * 256**3 / p["seconds"] / 1e9, rel=1e-12)
    assert 0 < p["seconds"] < wall / 2          # two timed matmuls + one warm-up inside the call
    assert p["gflops"] > 2 * 256**3 / wall / 1e9
