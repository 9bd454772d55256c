"""Bone lengths as evidence (offline): a bone whose length leaves the take's median by more
than a tolerance says one of its two joints is wrong; the joint that also strays farther
from its own running median is dropped (the gap filler may interpolate it).

Bones are rigid, so this only removes samples that cannot be right; it does not pull
the remaining points towards a model.
"""

from __future__ import annotations

import warnings

import numpy as np
import numpy.typing as npt

from iaso.errors import UsageError
from iaso.skeleton import Landmark

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]

_L = Landmark
#: Limb bones whose lengths are checked (the trunk and face are not rigid enough).
LIMB_BONES: tuple[tuple[Landmark, Landmark], ...] = (
    (_L.LEFT_SHOULDER, _L.LEFT_ELBOW), (_L.LEFT_ELBOW, _L.LEFT_WRIST),
    (_L.RIGHT_SHOULDER, _L.RIGHT_ELBOW), (_L.RIGHT_ELBOW, _L.RIGHT_WRIST),
    (_L.LEFT_HIP, _L.LEFT_KNEE), (_L.LEFT_KNEE, _L.LEFT_ANKLE),
    (_L.RIGHT_HIP, _L.RIGHT_KNEE), (_L.RIGHT_KNEE, _L.RIGHT_ANKLE),
)


#: Frames whose running medians are taken at once: `np.nanmedian` copies every window
#: (window x the frame's values), 50 kB a frame for a 21-frame window of 33 landmarks, so a
#: long take is done a block at a time (the same medians, memory bounded).
MEDIAN_BLOCK = 512


def running_median(points: FloatArray, window: int) -> FloatArray:
    """Centred NaN-ignoring running median along axis 0; points (F, ...) -> same shape."""
    points = np.asarray(points)
    half = window // 2
    pad = [(half, half)] + [(0, 0)] * (points.ndim - 1)
    padded = np.pad(points, pad, constant_values=np.nan)
    out = np.empty(points.shape, dtype=np.result_type(points.dtype, np.float64))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN windows give NaN
        for start in range(0, points.shape[0], MEDIAN_BLOCK):
            stop = min(points.shape[0], start + MEDIAN_BLOCK)
            windows = np.lib.stride_tricks.sliding_window_view(
                padded[start:stop + 2 * half], window, axis=0)
            out[start:stop] = np.nanmedian(windows, axis=-1)
    return out


def bone_lengths(points: FloatArray, bones=LIMB_BONES) -> FloatArray:
    """points (F, 33, 3) -> lengths (F, B) in metres, NaN where a joint is missing."""
    p = np.asarray(points, dtype=np.float64)
    a = [int(x) for x, _ in bones]
    b = [int(y) for _, y in bones]
    return np.linalg.norm(p[:, a] - p[:, b], axis=-1)


def reject_bone_outliers(points: FloatArray, tolerance: float = 0.15, window: int = 9,
                         bones=LIMB_BONES) -> tuple[FloatArray, BoolArray]:
    """Drop the joint to blame where a limb bone is too long or too short.

    Parameters
    ----------
    points : ndarray of shape (F, 33, 3)
    tolerance : float
        Largest relative deviation of a bone from its median length over the take.
    window : int
        Odd running-median length (frames) used to decide which end of the bone strayed.

    Returns
    -------
    points : ndarray of shape (F, 33, 3), blamed joints set to NaN
    rejected : ndarray of shape (F, 33), bool
    """
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 3 or p.shape[1:] != (len(Landmark), 3):
        raise ValueError(f"points must have shape (F, {len(Landmark)}, 3), got {p.shape}")
    if not 0 < tolerance < 1:
        raise UsageError(f"tolerance must be between 0 and 1, got {tolerance}")
    if window < 3 or window % 2 == 0:
        raise UsageError(f"window must be an odd number >= 3, got {window}")
    lengths = bone_lengths(p, bones)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        median = np.nanmedian(lengths, axis=0)
    bad = np.abs(lengths / median - 1.0) > tolerance  # NaN compares False
    stray = np.linalg.norm(p - running_median(p, window), axis=-1)  # (F, 33)
    rejected = np.zeros(p.shape[:2], dtype=bool)
    for k, (a, b) in enumerate(bones):
        blame_a = np.nan_to_num(stray[:, a], nan=0.0) >= np.nan_to_num(stray[:, b], nan=0.0)
        rejected[:, a] |= bad[:, k] & blame_a
        rejected[:, b] |= bad[:, k] & ~blame_a
    out = p.copy()
    out[rejected] = np.nan
    return out, rejected
