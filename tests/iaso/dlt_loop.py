"""The DLT one point at a time: the reference `iaso.dlt.triangulate` is tested and
benchmarked against (Hartley & Zisserman 12.2, written as plainly as possible)."""

from __future__ import annotations

import numpy as np


def triangulate_loop(projections, points_2d, weights):
    """projections (C, 3, 4), points_2d (C, ..., 2), weights (C, ...) -> (..., 3); NaN where
    fewer than two views have a finite point and a positive weight."""
    P = np.asarray(projections, dtype=np.float64)
    batch = np.shape(points_2d)[1:-1]
    x = np.asarray(points_2d, dtype=np.float64).reshape(P.shape[0], -1, 2)
    w = np.asarray(weights, dtype=np.float64).reshape(P.shape[0], -1)
    out = np.full((x.shape[1], 3), np.nan)
    for j in range(x.shape[1]):
        rows = []
        for c in range(P.shape[0]):
            if np.isfinite(x[c, j]).all() and np.isfinite(w[c, j]) and w[c, j] > 0:
                rows.append(w[c, j] * (x[c, j, 0] * P[c, 2] - P[c, 0]))
                rows.append(w[c, j] * (x[c, j, 1] * P[c, 2] - P[c, 1]))
        if len(rows) >= 4:
            _, _, vt = np.linalg.svd(np.array(rows))
            out[j] = vt[-1, :3] / vt[-1, 3]
    return out.reshape(*batch, 3)
