"""The numpy zero-phase Butterworth (pantotaichi/lowpass.py) against scipy.signal.

Tolerance: both run the same recursion in f64; the block form reorders sums over at most
BLOCK samples of an impulse response whose l1 norm is O(1), so the difference is rounding,
O(BLOCK · eps) of the signal's range: 1e-9 of the range leaves four orders of margin and
still fails on any design, padding or initial-condition difference (those are ≥ 1e-4).
"""
import numpy as np
import pytest
from scipy.signal import butter, sosfiltfilt

from pantotaichi import indices
from pantotaichi.lowpass import butter_sections, filtfilt


@pytest.mark.parametrize("fs,n", [(1000.0, 5000), (1000.0, 16), (2000.0, 777), (200.0, 4001), (41.0, 100)])
def test_matches_scipy(fs, n):
    rng = np.random.default_rng(int(fs) + n)
    t = np.arange(n) / fs
    x = 110 + 20 * np.sin(2 * np.pi * 3.0 * t) + 15 * rng.standard_normal(n) + 30 * (t > t[n // 2])
    ref = sosfiltfilt(butter(4, 20.0, fs=fs, output="sos"), x)
    got = filtfilt(x, fs, 20.0)
    assert np.max(np.abs(got - ref)) <= 1e-9 * np.ptp(x)


def test_two_columns_and_dc():
    x = np.column_stack([np.full(300, 7.0), np.linspace(0, 1, 300)])
    got = filtfilt(x, 1000.0, 20.0)
    np.testing.assert_allclose(got[:, 0], 7.0, rtol=1e-12)
    ref = sosfiltfilt(butter(4, 20.0, fs=1000.0, output="sos"), x, axis=0)
    assert np.max(np.abs(got - ref)) <= 1e-9


def test_sections_match_scipy_response():
    from scipy.signal import sosfreqz
    mine = np.array([[b0, b1, b2, 1.0, a1, a2] for b0, b1, b2, a1, a2 in butter_sections(4, 20.0, 1000.0)])
    w, h_mine = sosfreqz(mine, worN=512, fs=1000.0)
    _, h_ref = sosfreqz(butter(4, 20.0, fs=1000.0, output="sos"), worN=512, fs=1000.0)
    assert np.max(np.abs(h_mine - h_ref)) < 1e-12


@pytest.mark.parametrize("fs,n", [(1000.0, 15), (40.0, 1000), (1000.0, 0)])
def test_refuses_what_scipy_refuses(fs, n):
    with pytest.raises(ValueError):
        filtfilt(np.ones(n), fs, 20.0)
    st = indices.acceptance(np.ones(n) * 100.0, fs)
    assert np.isnan(st["lp20_mean"])


def test_run_does_not_import_scipy_signal():
    import subprocess
    import sys
    code = ("import sys, numpy as np; from pantotaichi import indices; "
            "indices.acceptance(np.random.default_rng(0).normal(100, 10, 3000), 1000.0); "
            "print('scipy.signal' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
