"""Filling short gaps in landmark trajectories, and rejecting spikes before (offline).

A gap is a run of NaN frames with finite values on both sides; gaps up to ``max_gap_s`` are
filled by linear interpolation between their two neighbours, longer ones and the runs at the
start and end of the recording stay NaN (nothing is invented where the data say nothing).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from iaso.errors import UsageError
from triangulation.bones import running_median

FloatArray = npt.NDArray[np.float64]


def gap_fill_mask(finite: npt.NDArray[np.bool_], max_gap_frames: int) -> npt.NDArray[np.bool_]:
    """Which missing samples lie in a fillable gap.

    finite : ndarray of shape (F, ...), bool. Returns ndarray of the same shape.
    """
    f = np.asarray(finite, dtype=bool)
    n = f.shape[0]
    idx = np.arange(n).reshape((n,) + (1,) * (f.ndim - 1))
    prev = np.maximum.accumulate(np.where(f, idx, -1), axis=0)
    nxt = np.flip(np.minimum.accumulate(np.flip(np.where(f, idx, n), axis=0), axis=0), axis=0)
    length = nxt - prev - 1
    return ~f & (prev >= 0) & (nxt < n) & (length <= max_gap_frames)


def fill_gaps(points: FloatArray, fps: float, max_gap_s: float = 0.2) -> FloatArray:
    """Linearly interpolate gaps of at most ``max_gap_s`` seconds.

    Parameters
    ----------
    points : ndarray of shape (F, L, 3) (or (F, ...))
        NaN where missing; each element's series along axis 0 is filled on its own.
    fps : float
        Frame rate.
    max_gap_s : float
        Longest gap to fill; ``round(max_gap_s * fps)`` frames.

    Returns
    -------
    ndarray of the same shape (a copy).
    """
    x = np.asarray(points, dtype=np.float64)
    if x.ndim < 1:
        raise ValueError(f"points must have shape (F, ...), got {x.shape}")
    if not fps > 0:
        raise UsageError(f"fps must be positive, got {fps}")
    if not max_gap_s >= 0:
        raise UsageError(f"max_gap_s must be >= 0, got {max_gap_s}")
    n = x.shape[0]
    finite = np.isfinite(x)
    fill = gap_fill_mask(finite, round(max_gap_s * fps))
    if not fill.any():
        return x.copy()
    idx = np.arange(n).reshape((n,) + (1,) * (x.ndim - 1))
    prev = np.maximum.accumulate(np.where(finite, idx, -1), axis=0)
    nxt = np.flip(np.minimum.accumulate(np.flip(np.where(finite, idx, n), axis=0), axis=0),
                  axis=0)
    p = np.clip(prev, 0, n - 1)
    q = np.clip(nxt, 0, n - 1)
    xp = np.take_along_axis(x, p, axis=0)
    xq = np.take_along_axis(x, q, axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        frac = (idx - prev) / (nxt - prev)
    out = x.copy()
    out[fill] = (xp + frac * (xq - xp))[fill]
    return out


def reject_spikes(points: FloatArray, window: int = 9, max_deviation_m: float = 0.05,
                  ) -> tuple[FloatArray, npt.NDArray[np.bool_]]:
    """Blank points that jump away from their running median.

    A landmark triangulated from a wrong but self-consistent pair of views (two cameras
    agreeing on an occluded ankle, say) passes the reprojection test yet leaves its
    trajectory for a few frames; such samples lie far from the trajectory's running median.

    Parameters
    ----------
    points : ndarray of shape (F, L, 3)
    window : int
        Odd length (frames) of the centred running median; ignores NaN.
    max_deviation_m : float
        Distance from the running median above which a point is blanked.

    Returns
    -------
    points : ndarray of shape (F, L, 3), spikes set to NaN
    rejected : ndarray of shape (F, L), bool
    """
    x = np.asarray(points, dtype=np.float64)
    if x.ndim != 3 or x.shape[-1] != 3:
        raise ValueError(f"points must have shape (F, L, 3), got {x.shape}")
    if window < 3 or window % 2 == 0:
        raise UsageError(f"window must be an odd number >= 3, got {window}")
    if not max_deviation_m > 0:
        raise UsageError(f"max_deviation_m must be positive, got {max_deviation_m}")
    median = running_median(x, window)  # a block of frames at a time: memory bounded
    deviation = np.linalg.norm(x - median, axis=-1)
    rejected = np.isfinite(deviation) & (deviation > max_deviation_m)
    out = x.copy()
    out[rejected] = np.nan
    return out, rejected
