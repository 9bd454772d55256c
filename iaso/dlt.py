"""N-view linear triangulation (DLT), weighted, batched over any number of points.

Method: Hartley & Zisserman, *Multiple View Geometry*, 2nd ed., section 12.2. Each view
contributes the two rows ``w * (x p3 - p1)`` and ``w * (y p3 - p2)``; the point is the
right singular vector of the stacked rows with the smallest singular value. With all
weights 1 and two views this is exactly what OpenCV's ``triangulatePoints`` solves.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]


def _check(projections: FloatArray, points_2d: FloatArray, weights: FloatArray | None):
    P = np.asarray(projections, dtype=np.float64)
    x = np.asarray(points_2d, dtype=np.float64)
    if P.ndim != 3 or P.shape[1:] != (3, 4):
        raise ValueError(f"projections must have shape (C, 3, 4), got {P.shape}")
    if x.ndim < 2 or x.shape[0] != P.shape[0] or x.shape[-1] != 2:
        raise ValueError(
            f"points_2d must have shape (C, ..., 2) with C={P.shape[0]}, got {x.shape}"
        )
    if weights is None:
        w = np.ones(x.shape[:-1])
    else:
        w = np.asarray(weights, dtype=np.float64)
        if w.shape != x.shape[:-1]:
            raise ValueError(f"weights must have shape {x.shape[:-1]}, got {w.shape}")
    return P, x, w


def triangulate(
    projections: FloatArray, points_2d: FloatArray, weights: FloatArray | None = None,
) -> FloatArray:
    """Triangulate points seen by C cameras.

    Parameters
    ----------
    projections : ndarray of shape (C, 3, 4)
        Projection matrices mapping homogeneous world points to the image coordinates
        in which ``points_2d`` are given (undistorted pixels with ``K [R|t]``).
    points_2d : ndarray of shape (C, ..., 2)
        Image points; NaN where a camera did not see the point.
    weights : ndarray of shape (C, ...), optional
        Non-negative weight of each view (e.g. landmark visibility); 0 leaves a view out.
        Default 1 for every finite point.

    Returns
    -------
    points_3d : ndarray of shape (..., 3)
        NaN where fewer than two views have a finite point and a positive weight.
    """
    P, x, w = _check(projections, points_2d, weights)
    C = P.shape[0]
    batch = x.shape[1:-1]
    x = x.reshape(C, -1, 2)
    w = w.reshape(C, -1)
    usable = np.isfinite(x).all(axis=-1) & np.isfinite(w) & (w > 0)
    w = np.where(usable, w, 0.0)
    x = np.where(usable[..., None], x, 0.0)
    # rows: (C, M, 2, 4) = x * p3 - p1, y * p3 - p2
    rows = x[..., None] * P[:, None, 2:3, :] - P[:, None, 0:2, :]
    rows *= w[..., None, None]
    A = np.moveaxis(rows, 0, 1).reshape(-1, 2 * C, 4)
    ok = usable.sum(axis=0) >= 2
    out = np.full((A.shape[0], 3), np.nan)
    if ok.any():
        _, _, vt = np.linalg.svd(A[ok])
        X = vt[:, -1, :]
        with np.errstate(divide="ignore", invalid="ignore"):
            out[ok] = X[:, :3] / X[:, 3:4]
    return out.reshape(*batch, 3)


def triangulate_loop(
    projections: FloatArray, points_2d: FloatArray, weights: FloatArray | None = None,
) -> FloatArray:
    """The same as `triangulate`, one point at a time (reference for tests and benchmarks)."""
    P, x, w = _check(projections, points_2d, weights)
    C = P.shape[0]
    batch = x.shape[1:-1]
    x = x.reshape(C, -1, 2)
    w = w.reshape(C, -1)
    out = np.full((x.shape[1], 3), np.nan)
    for j in range(x.shape[1]):
        rows = []
        for c in range(C):
            if np.isfinite(x[c, j]).all() and np.isfinite(w[c, j]) and w[c, j] > 0:
                rows.append(w[c, j] * (x[c, j, 0] * P[c, 2] - P[c, 0]))
                rows.append(w[c, j] * (x[c, j, 1] * P[c, 2] - P[c, 1]))
        if len(rows) >= 4:
            _, _, vt = np.linalg.svd(np.array(rows))
            out[j] = vt[-1, :3] / vt[-1, 3]
    return out.reshape(*batch, 3)
