"""Filters on signals with known spectra."""

from __future__ import annotations

import numpy as np
import pytest

from iaso.errors import UsageError
from triangulation.filters import OneEuroFilter, butterworth_zero_phase, finite_runs

FPS = 60.0
T = np.arange(600) / FPS


def _sine(hz: float) -> np.ndarray:
    return np.sin(2 * np.pi * hz * T)


def _gain(x, y):
    core = slice(120, -120)  # away from the ends
    return np.std(y[core]) / np.std(x[core])


def test_butterworth_passes_1hz_and_attenuates_20hz():
    for hz, lo, hi in ((1.0, 0.99, 1.01), (6.0, 0.68, 0.74), (20.0, 0.0, 0.01)):
        x = _sine(hz)
        y = butterworth_zero_phase(x[:, None, None] * np.ones((1, 2, 3)), FPS, 6.0)
        assert lo <= _gain(x, y[:, 0, 0]) <= hi, hz  # 6 Hz is the -3 dB point (0.707)


def test_butterworth_has_no_phase_lag():
    x = _sine(1.0)
    y = butterworth_zero_phase(x[:, None], FPS, 6.0)[:, 0]
    np.testing.assert_allclose(y[60:-60], x[60:-60], atol=0.01)


def test_butterworth_filters_each_finite_run_and_keeps_gaps():
    rng = np.random.default_rng(0)
    x = _sine(1.0)[:, None] + rng.normal(0, 0.05, (600, 1))
    x[200:230] = np.nan
    y = butterworth_zero_phase(x, FPS, 6.0)
    assert np.isnan(y[200:230]).all() and np.isfinite(y[:200]).all() and np.isfinite(y[230:]).all()
    clean = _sine(1.0)
    assert np.std(y[20:180, 0] - clean[20:180]) < 0.5 * np.std(x[20:180, 0] - clean[20:180])
    assert finite_runs(np.isfinite(x[:, 0])) == [(0, 200), (230, 600)]


def test_butterworth_refuses_bad_settings():
    with pytest.raises(UsageError, match="cutoff_hz must be between 0 and fps/2"):
        butterworth_zero_phase(np.zeros((10, 3)), 10.0, 6.0)
    with pytest.raises(UsageError, match="fps must be positive"):
        butterworth_zero_phase(np.zeros((10, 3)), 0.0)
    with pytest.raises(ValueError, match="F > 0"):
        butterworth_zero_phase(np.zeros((0, 3)), 60.0)


def _run(filt, x):
    return np.array([filt(t, np.array([v]))[0] for t, v in zip(T, x, strict=True)])


def _lag_frames(x, y, max_lag=20):
    lags = np.arange(-max_lag, max_lag + 1)
    core = slice(max_lag + 60, len(x) - max_lag)
    scores = [np.dot(x[core], np.roll(y, -k)[core]) for k in lags]
    return lags[int(np.argmax(scores))]


def test_one_euro_lag_is_bounded_for_human_movement():
    x = 0.2 * _sine(1.0)  # 0.2 m at 1 Hz, a brisk limb movement
    y = _run(OneEuroFilter(), x)
    assert 0 <= _lag_frames(x, y) <= 1
    assert np.max(np.abs(y[60:] - x[60:])) < 0.03  # 15 % of the amplitude at worst


def test_one_euro_smooths_a_still_noisy_point():
    rng = np.random.default_rng(1)
    x = 1.0 + rng.normal(0, 0.005, len(T))
    y = _run(OneEuroFilter(), x)
    assert np.std(y[60:]) < 0.5 * np.std(x[60:])
    assert abs(np.mean(y[60:]) - 1.0) < 0.002


def test_one_euro_is_nan_aware_and_resets_after_a_gap():
    f = OneEuroFilter(max_gap_s=0.1)
    assert f(0.0, np.array([1.0, 2.0]))[0] == 1.0
    out = f(1 / 60, np.array([np.nan, 2.0]))
    assert np.isnan(out[0]) and out[1] == 2.0
    assert f(2 / 60, np.array([1.1, 2.0]))[0] < 1.1  # short gap: still filtered
    assert f(1.0, np.array([5.0, 2.0]))[0] == 5.0  # after a long gap it restarts


def test_one_euro_refuses_bad_input():
    f = OneEuroFilter()
    f(1.0, np.zeros((33, 3)))
    with pytest.raises(ValueError, match="time stamps must increase"):
        f(1.0, np.zeros((33, 3)))
    with pytest.raises(ValueError, match="must keep shape"):
        f(2.0, np.zeros((3,)))
    with pytest.raises(UsageError, match="min_cutoff_hz must be positive"):
        OneEuroFilter(min_cutoff_hz=0)
