"""Visibility-weighted DLT of MediaPipe arrays on a synthetic rig with known answers."""

from __future__ import annotations

import numpy as np

from tests.rigs import random_points, ring_rig
from triangulation.landmarks import triangulate_landmarks


def test_landmarks_report_error_and_view_count():
    rig = ring_rig(3)
    X = random_points(33, seed=9)[None]  # (1, 33, 3)
    xy = rig.project(X)  # (3, 1, 33, 2)
    vis = np.ones((3, 1, 33, 1))
    vis[0, 0, :5] = 0.2  # below min_visibility in camera 0
    kp = np.concatenate([xy, vis], axis=-1)
    kp[1:, 0, 10] = np.nan  # landmark 10 only in camera 0
    res = triangulate_landmarks(rig, kp)
    np.testing.assert_allclose(res.points[0, 11:], X[0, 11:], atol=1e-6)
    assert (res.ncams[0, :5] == 2).all() and res.ncams[0, 10] == 0
    assert np.isnan(res.points[0, 10]).all() and np.isnan(res.err_px[0, 10])
    assert (res.ncams[0, 11:] == 3).all()
    assert np.nanmax(res.err_px) < 1e-3
    assert not res.used[0, 0, :5].any()
