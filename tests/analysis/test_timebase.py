"""A recording on a regular grid: any frame rate, dropped frames, rows back to the grid."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.timebase import nearest_rows, regrid, times_or_rate, to_rows


def _moving(t: np.ndarray) -> np.ndarray:
    """(R, 2, 3): one point moving linearly, one on a slow sine."""
    p = np.zeros((len(t), 2, 3))
    p[:, 0, 0] = 1.5 * t
    p[:, 1, 2] = np.sin(0.5 * t)
    return p


@pytest.mark.parametrize("rate", [15.0, 30.0, 60.0, 120.0])
def test_any_frame_rate_lands_on_the_grid(rate):
    t = np.arange(0, 4, 1 / rate) + 2.0
    grid, tb = regrid(_moving(t), t, 30.0)
    assert tb.fps == 30.0 and tb.t0_s == 2.0
    assert tb.frames == round((t[-1] - t[0]) * 30) + 1
    # linear motion exactly (the box average above 45 fps is exact on a line, away from
    # the first and last frame, whose window is padded) and a slow sine within 1e-3
    np.testing.assert_allclose(grid[1:-1, 0, 0], 1.5 * tb.times[1:-1], atol=1e-9)
    np.testing.assert_allclose(grid[1:-1, 1, 2], np.sin(0.5 * tb.times[1:-1]),
                               atol=1e-3)
    # every row goes back to the grid frame at its own time
    np.testing.assert_allclose(tb.times[tb.row_frame], t, atol=0.5 / 30 + 1e-9)


def test_dropped_rows_are_interpolated_and_long_gaps_left_missing():
    t = np.arange(0, 3, 1 / 30)
    keep = np.ones(len(t), bool)
    keep[10:13] = False  # 0.1 s dropped
    keep[40:61] = False  # 0.7 s: longer than MAX_GAP_S
    grid, tb = regrid(_moving(t)[keep], t[keep], 30.0)
    assert tb.frames == len(t)
    np.testing.assert_allclose(grid[10:13, 0, 0], 1.5 * t[10:13], atol=1e-9)
    assert np.isnan(grid[40:61]).all() and np.isfinite(grid[39]).all()


def test_rows_and_grid_frames_map_both_ways():
    t = np.array([0.0, 0.034, 0.07, 0.2])
    _grid, tb = regrid(np.zeros((4, 1, 3)), t, 30.0)
    assert tb.row_frame.tolist() == [0, 1, 2, 6]
    assert nearest_rows(t, tb).tolist() == [0, 1, 2, 2, 2, 3, 3]
    assert to_rows(np.arange(tb.frames) * 10, tb).tolist() == [0, 10, 20, 60]


def test_times_or_rate_and_bad_input():
    assert times_or_rate([0.0, 0.5, 1.0], 3, None).tolist() == [0.0, 0.5, 1.0]
    assert times_or_rate([0.0, 0.0, 1.0], 3, 10.0).tolist() == [0.0, 0.1, 0.2]
    assert times_or_rate(None, 2, 4.0).tolist() == [0.0, 0.25]
    with pytest.raises(ValueError, match="do not increase and no frame rate"):
        times_or_rate([0.0, np.nan], 2, None)
    with pytest.raises(ValueError, match="increase strictly"):
        regrid(np.zeros((2, 1, 3)), [1.0, 1.0], 30.0)
