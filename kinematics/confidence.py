"""Per-landmark confidence in [0, 1], from what saw each landmark: the number of camera views
a calibrated take triangulated it from, or MediaPipe's visibility in a one-camera take.
`kinematics.angles.angle_confidence` turns it into a confidence per angle."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]

#: Views at which a triangulated landmark counts as fully measured.
FULL_VIEWS = 2


def views_confidence(ncams: npt.ArrayLike) -> FloatArray:
    """1 for a landmark triangulated from two or more views, 0.5 for one view (its depth
    from that camera's MediaPipe world landmarks, not measured), 0 for none (interpolated
    over a gap, or missing).

    ncams : array of shape (N, 33), the ``{name}_ncams`` columns of ``pose3d.csv``.
    Returns an array of the same shape.
    """
    n = np.nan_to_num(np.asarray(ncams, dtype=np.float64), nan=0.0)
    return np.clip(n, 0, FULL_VIEWS) / FULL_VIEWS


def visibility_confidence(visibility: npt.ArrayLike) -> FloatArray:
    """MediaPipe's visibility (the ``{name}_v`` columns of ``pose2d_cam0.csv``), clipped to
    [0, 1]; 0 where the landmark was not detected (NaN).

    visibility : array of shape (N, 33). Returns an array of the same shape.
    """
    v = np.nan_to_num(np.asarray(visibility, dtype=np.float64), nan=0.0)
    return np.clip(v, 0.0, 1.0)
