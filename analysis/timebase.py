"""Putting a recording on a regular time grid, whatever its frame rate and dropped frames.

The TUG analysis runs at one rate, that of its model (30 frames/s for the shipped one).
A recording at 15-120 frames/s, or one whose camera dropped frames (rows missing, time
stamps kept), is resampled onto a regular grid at that rate by its own time stamps: each
joint is interpolated linearly between the two recorded frames around a grid instant when
they are at most ``max_gap_s`` apart (NaN otherwise, left to the gap filling of the
signals); above 1.5 times the grid rate the joints are first averaged over about one grid
period (an odd number of recorded frames, centred), so that nothing aliases. Every
recorded row keeps the grid frame nearest to it, so that results go back to the rows they
came from. Pure numpy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.ndimage import uniform_filter1d

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]

#: Largest interval between two recorded frames that is interpolated across.
MAX_GAP_S = 0.5


@dataclass(frozen=True)
class Timebase:
    """The grid a recording was resampled onto.

    Attributes
    ----------
    fps : grid rate, frames per second.
    t0_s : time of grid frame 0 (the first recorded frame).
    frames : number of grid frames.
    row_frame : ndarray of shape (R,), the grid frame nearest to each recorded row.
    """

    fps: float
    t0_s: float
    frames: int
    row_frame: IntArray

    @property
    def times(self) -> FloatArray:
        """Time of each grid frame, seconds; shape (frames,)."""
        return self.t0_s + np.arange(self.frames) / self.fps

    def time_of(self, frame: float) -> float:
        """Time of a (fractional) grid frame, seconds."""
        return self.t0_s + frame / self.fps


def times_or_rate(time_s: npt.ArrayLike | None, n: int, fps: float | None) -> FloatArray:
    """Time stamps of ``n`` rows: ``time_s`` where they increase strictly, else frames at
    ``fps``. `ValueError` when neither is usable."""
    if time_s is not None:
        t = np.asarray(time_s, dtype=float)
        if t.shape == (n,) and np.isfinite(t).all() and (n < 2 or np.all(np.diff(t) > 0)):
            return t
    if fps is None or not np.isfinite(fps) or fps <= 0:
        raise ValueError("the time stamps do not increase and no frame rate was given")
    return np.arange(n) / fps


def regrid(points: npt.ArrayLike, time_s: npt.ArrayLike, fps: float,
           max_gap_s: float = MAX_GAP_S) -> tuple[FloatArray, Timebase]:
    """Resample a recording onto a regular grid at ``fps``.

    Parameters
    ----------
    points : array of shape (R, J, 3)
        Recorded rows, NaN where missing.
    time_s : array of shape (R,)
        Their time stamps, strictly increasing.
    fps : float
        Grid rate.
    max_gap_s : float
        Recorded frames further apart than this are not interpolated between.

    Returns
    -------
    grid_points : ndarray of shape (F, J, 3)
    timebase : Timebase
    """
    p = np.asarray(points, dtype=float)
    t = np.asarray(time_s, dtype=float)
    if p.ndim != 3 or t.shape != (len(p),) or len(p) == 0:
        raise ValueError(f"points (R, J, 3) and time_s (R,) required, got {p.shape}, {t.shape}")
    if len(t) > 1 and not np.all(np.diff(t) > 0):
        raise ValueError("time_s must increase strictly")
    frames = round((t[-1] - t[0]) * fps) + 1  # the last grid frame within half a period
    # of the last row
    grid = t[0] + np.arange(frames) / fps
    source_fps = 1.0 / float(np.median(np.diff(t))) if len(t) > 1 else fps
    width = round(source_fps / fps) | 1  # odd, so that the window is centred
    if width >= 3 and source_fps > 1.5 * fps:
        p = _nan_box(p, width)
    hi = np.clip(np.searchsorted(t, grid, side="left"), 0, len(t) - 1)
    lo = np.clip(hi - 1, 0, len(t) - 1)
    exact = np.isclose(t[hi], grid, rtol=0.0, atol=1e-9)
    lo = np.where(exact, hi, lo)
    span = t[hi] - t[lo]
    w = np.where(span > 0, (grid - t[lo]) / np.where(span > 0, span, 1.0), 0.0)
    w = np.clip(w, 0.0, 1.0)  # past the last row: held
    out = (1.0 - w)[:, None, None] * p[lo] + w[:, None, None] * p[hi]
    out[span > max_gap_s] = np.nan
    row_frame = np.clip(np.round((t - t[0]) * fps).astype(np.int64), 0, frames - 1)
    return out, Timebase(float(fps), float(t[0]), frames, row_frame)


def _nan_box(p: FloatArray, width: int) -> FloatArray:
    """Mean of the finite values in a centred window of ``width`` rows along axis 0."""
    ok = np.isfinite(p)
    total = uniform_filter1d(np.where(ok, p, 0.0), width, axis=0, mode="nearest")
    count = uniform_filter1d(ok.astype(float), width, axis=0, mode="nearest")
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0.5 / width, total / count, np.nan)


def nearest_rows(time_s: npt.ArrayLike, timebase: Timebase) -> IntArray:
    """Per grid frame, the recorded row nearest in time; shape (frames,)."""
    t = np.asarray(time_s, dtype=float)
    g = timebase.times
    hi = np.clip(np.searchsorted(t, g), 0, len(t) - 1)
    lo = np.clip(hi - 1, 0, len(t) - 1)
    return np.where(np.abs(t[lo] - g) <= np.abs(t[hi] - g), lo, hi).astype(np.int64)


def to_rows(grid_values: npt.ArrayLike, timebase: Timebase) -> npt.NDArray[np.generic]:
    """Per recorded row, the value of its grid frame; (F, ...) -> (R, ...)."""
    return np.asarray(grid_values)[timebase.row_frame]
