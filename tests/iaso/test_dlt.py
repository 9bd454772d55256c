"""DLT on synthetic rigs with known answers, against OpenCV and a per-point loop; both methods
(SVD and adjugate) give the same points."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from iaso.dlt import SMALL, triangulate
from tests.iaso.dlt_loop import triangulate_loop
from tests.rigs import random_points, ring_rig


def test_recovers_known_points_exactly_without_noise():
    rig = ring_rig(4)
    X = random_points(200)
    x = rig.project(X)  # (C, N, 2), distorted pixels
    np.testing.assert_allclose(rig.triangulate(x), X, atol=1e-6)


def test_within_expected_error_with_noise():
    rig = ring_rig(4)
    X = random_points(2000, seed=1)
    rng = np.random.default_rng(2)
    x = rig.project(X) + rng.normal(0, 0.5, size=(4, 2000, 2))
    err = np.linalg.norm(rig.triangulate(x) - X, axis=1)
    # 0.5 px at ~3 m with f ~ 900 px is ~1.7 mm per view; four views average it down.
    assert np.median(err) < 0.002
    assert np.percentile(err, 99) < 0.006


def test_equals_opencv_triangulate_points_two_views():
    rig = ring_rig(2)
    X = random_points(500, seed=3)
    rng = np.random.default_rng(4)
    und = rig.undistort(rig.project(X) + rng.normal(0, 1.0, size=(2, 500, 2)))
    P = rig.projections()
    ours = triangulate(P, und)
    h = cv2.triangulatePoints(P[0], P[1], und[0].T.copy(), und[1].T.copy())
    ref = (h[:3] / h[3]).T
    np.testing.assert_allclose(ours, ref, atol=1e-6)


@pytest.mark.parametrize("method", ["svd", "adjugate"])
def test_batched_equals_loop_with_weights_and_nans(method):
    rig = ring_rig(3)
    X = random_points(300, seed=5)
    rng = np.random.default_rng(6)
    x = rig.undistort(rig.project(X)) + rng.normal(0, 1.0, size=(3, 300, 2))
    w = rng.uniform(0, 1, size=(3, 300))
    w[0, :50] = 0
    x[1, 40:80] = np.nan
    P = rig.projections()
    np.testing.assert_allclose(triangulate(P, x, w, method=method), triangulate_loop(P, x, w),
                               atol=1e-9, equal_nan=True)


def test_zero_weight_and_nan_views_are_left_out():
    rig = ring_rig(3, distortion=False)
    X = random_points(10, seed=7)
    x = rig.project(X)
    bad = x.copy()
    bad[2] += 80.0  # camera 2 is wrong everywhere
    w = np.ones((3, 10))
    w[2] = 0.0
    np.testing.assert_allclose(triangulate(rig.projections(), bad, w), X, atol=1e-6)
    bad[2] = np.nan
    np.testing.assert_allclose(triangulate(rig.projections(), bad), X, atol=1e-6)


def test_weighting_pulls_towards_the_trusted_views():
    rig = ring_rig(3, distortion=False)
    X = random_points(50, seed=8)
    x = rig.project(X)
    x[2] += 10.0
    P = rig.projections()
    err_equal = np.linalg.norm(triangulate(P, x) - X, axis=1).mean()
    w = np.ones((3, 50))
    w[2] = 0.1
    err_weighted = np.linalg.norm(triangulate(P, x, w) - X, axis=1).mean()
    assert err_weighted < 0.5 * err_equal


@pytest.mark.parametrize("method", ["svd", "adjugate"])
def test_fewer_than_two_views_is_nan(method):
    rig = ring_rig(3)
    x = rig.project(random_points(4))
    x[1:, 0] = np.nan  # point 0 seen once
    w = np.ones((3, 4))
    w[:2, 1] = 0  # point 1 has one weighted view
    out = triangulate(rig.projections(), rig.undistort(x), w, method=method)
    assert np.isnan(out[:2]).all()
    assert np.isfinite(out[2:]).all()


def test_batch_shape_is_kept():
    rig = ring_rig(2)
    X = random_points(12).reshape(3, 4, 3)
    x = rig.project(X)  # (2, 3, 4, 2)
    assert rig.triangulate(x).shape == (3, 4, 3)


@pytest.mark.parametrize(("P", "x", "w"), [
    (np.zeros((2, 3, 3)), np.zeros((2, 5, 2)), None),
    (np.zeros((2, 3, 4)), np.zeros((3, 5, 2)), None),
    (np.zeros((2, 3, 4)), np.zeros((2, 5, 3)), None),
    (np.zeros((2, 3, 4)), np.zeros((2, 5, 2)), np.ones((2, 4))),
])
def test_shape_errors(P, x, w):
    with pytest.raises(ValueError, match="shape"):
        triangulate(P, x, w)


def test_unknown_method_is_refused():
    rig = ring_rig(2)
    with pytest.raises(ValueError, match="method must be 'auto', 'svd' or 'adjugate'"):
        triangulate(rig.projections(), rig.project(random_points(3)), method="lstsq")


def test_adjugate_recovers_known_points_exactly_without_noise():
    rig = ring_rig(4)
    X = random_points(2000)
    x = rig.undistort(rig.project(X))
    np.testing.assert_allclose(triangulate(rig.projections(), x, method="adjugate"), X,
                               atol=1e-9)


@pytest.mark.parametrize("cameras", [[0, 1], [0, 2, 3], [0, 1, 2, 3]])
def test_adjugate_equals_svd_on_noisy_weighted_views_with_gaps(cameras):
    rig = ring_rig(4).subset(cameras)
    rng = np.random.default_rng(len(cameras))
    X = random_points(9000, seed=4).reshape(30, 300, 3)
    x = rig.undistort(rig.project(X)) + rng.normal(0, 3.0, (len(cameras), 30, 300, 2))
    x[..., :2][rng.random(x.shape[:-1]) < 0.05] += 200.0  # outliers: badly conditioned
    w = rng.uniform(0, 1, x.shape[:-1])
    w[rng.random(w.shape) < 0.2] = 0.0
    x[0, 3, :10] = np.nan
    ref = triangulate(rig.projections(), x, w, method="svd")
    got = triangulate(rig.projections(), x, w, method="adjugate")
    assert got.shape == (30, 300, 3)
    np.testing.assert_array_equal(np.isnan(got), np.isnan(ref))
    np.testing.assert_allclose(got, ref, atol=1e-9, rtol=1e-7)  # ~floating-point of the SVD


def test_auto_takes_the_svd_for_small_batches_and_the_adjugate_for_large():
    rig = ring_rig(3)
    rng = np.random.default_rng(11)
    for n, method in ((SMALL - 1, "svd"), (SMALL, "adjugate")):
        x = rig.undistort(rig.project(random_points(n, seed=n))) + rng.normal(0, 2, (3, n, 2))
        np.testing.assert_array_equal(triangulate(rig.projections(), x),
                                      triangulate(rig.projections(), x, method=method))
