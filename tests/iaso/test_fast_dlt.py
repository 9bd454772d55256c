"""The component-wise DLT equals the SVD DLT on synthetic rigs with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from iaso.dlt import triangulate
from iaso.fast_dlt import triangulate_fast
from tests.rigs import random_points, ring_rig


def test_recovers_known_points_exactly_without_noise():
    rig = ring_rig(4)
    X = random_points(2000)
    x = rig.undistort(rig.project(X))
    np.testing.assert_allclose(triangulate_fast(rig.projections(), x), X, atol=1e-9)


@pytest.mark.parametrize("cameras", [[0, 1], [0, 2, 3], [0, 1, 2, 3]])
def test_equals_the_svd_dlt_on_noisy_weighted_views_with_gaps(cameras):
    rig = ring_rig(4).subset(cameras)
    rng = np.random.default_rng(len(cameras))
    X = random_points(9000, seed=4).reshape(30, 300, 3)
    x = rig.undistort(rig.project(X)) + rng.normal(0, 3.0, (len(cameras), 30, 300, 2))
    x[..., :2][rng.random(x.shape[:-1]) < 0.05] += 200.0  # outliers: badly conditioned
    w = rng.uniform(0, 1, x.shape[:-1])
    w[rng.random(w.shape) < 0.2] = 0.0
    x[0, 3, :10] = np.nan
    ref = triangulate(rig.projections(), x, w)
    got = triangulate_fast(rig.projections(), x, w)
    assert got.shape == (30, 300, 3)
    np.testing.assert_array_equal(np.isnan(got), np.isnan(ref))
    np.testing.assert_allclose(got, ref, atol=1e-9, rtol=1e-7)  # ~floating-point of the SVD


def test_refuses_bad_shapes():
    rig = ring_rig(2)
    with pytest.raises(ValueError, match=r"points_2d must have shape \(C, ..., 2\)"):
        triangulate_fast(rig.projections(), np.zeros((3, 5, 2)))
