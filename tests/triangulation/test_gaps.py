"""Gap filling and spike rejection with known gaps."""

from __future__ import annotations

import numpy as np
import pytest

from iaso.errors import UsageError
from triangulation.gaps import fill_gaps, reject_spikes


def _ramp(n=100):
    t = np.arange(n, dtype=float)
    return np.stack([t, 2 * t, -t], axis=-1)[:, None, :] * np.ones((1, 2, 1))  # (F, 2, 3)


def test_short_gaps_are_interpolated_long_and_edge_gaps_stay_empty():
    truth = _ramp()
    x = truth.copy()
    x[10:15, 0] = np.nan  # 5 frames: filled
    x[40:70, 0] = np.nan  # 30 frames = 0.5 s: left empty
    x[:3, 1] = np.nan  # at the start: left empty
    out = fill_gaps(x, fps=60.0, max_gap_s=0.2)
    np.testing.assert_allclose(out[10:15, 0], truth[10:15, 0])
    assert np.isnan(out[40:70, 0]).all() and np.isnan(out[:3, 1]).all()
    np.testing.assert_array_equal(out[~np.isnan(x)], x[~np.isnan(x)])


def test_gap_of_exactly_the_limit_is_filled():
    x = _ramp(50)
    x[20:32, 0] = np.nan  # 12 frames = 0.2 s at 60 fps
    assert np.isfinite(fill_gaps(x, 60.0, 0.2)).all()
    x[20:33, 0] = np.nan
    assert np.isnan(fill_gaps(x, 60.0, 0.2)[20:33, 0]).all()


def test_fill_gaps_refuses_bad_settings():
    with pytest.raises(UsageError, match="fps must be positive"):
        fill_gaps(np.zeros((5, 3)), 0.0)
    with pytest.raises(UsageError, match="max_gap_s"):
        fill_gaps(np.zeros((5, 3)), 60.0, -1.0)


def test_spikes_are_rejected_and_smooth_motion_kept():
    x = _ramp() * 0.01  # 1-2 cm per frame
    x[30, 1] += (0.0, 0.0, 0.3)
    out, rejected = reject_spikes(x, window=9, max_deviation_m=0.05)
    assert rejected.sum() == 1 and rejected[30, 1]
    assert np.isnan(out[30, 1]).all()
    with pytest.raises(UsageError, match="odd"):
        reject_spikes(x, window=4)
