"""A live take's quality accumulated instant by instant equals the whole-take figures."""

from __future__ import annotations

import numpy as np
import pytest

from capture.quality import TakeQuality, world_landmarks_result
from capture.streaming import LogHistogram, RunningMoments
from tests.rigs import random_points, ring_rig
from triangulation.quality import quality_summary
from triangulation.robust import triangulate_robust


def test_histogram_quantiles_are_within_a_quarter_percent_of_numpy():
    rng = np.random.default_rng(3)
    values = rng.lognormal(1.0, 1.2, 20_000)
    h = LogHistogram(1e-4, 1e4)
    for chunk in np.array_split(values, 7):
        h.add(chunk)
    h.add([np.nan, np.nan])
    assert h.n == 20_000 and h.max == values.max()
    for q in (0.5, 0.9, 0.95, 0.99):
        exact = np.quantile(values, q, method="nearest")
        assert h.quantile(q) == pytest.approx(exact, rel=0.0026)
    one = LogHistogram(0.01, 1e6)
    for v in (5.0, 7.0, 9.0):
        one.add_one(v)
    assert one.quantile(0.5) == pytest.approx(7.0, rel=0.0026) and one.max == 9.0
    assert np.isnan(LogHistogram(1, 10).quantile(0.5))


def test_running_moments_equal_the_batch_ones():
    rng = np.random.default_rng(4)
    x = rng.normal(0.4, 0.02, (500, 4))
    x[rng.random(x.shape) < 0.1] = np.nan
    m = RunningMoments(4)
    for chunk in np.array_split(x, 13):
        m.add(chunk)
    np.testing.assert_allclose(m.mean, np.nanmean(x, axis=0), rtol=1e-12)
    np.testing.assert_allclose(m.std, np.nanstd(x, axis=0), rtol=1e-9)
    assert list(m.n) == list(np.isfinite(x).sum(axis=0))


def _noisy_take(frames: int = 60):
    rig = ring_rig(3)
    rng = np.random.default_rng(5)
    kp = np.zeros((3, frames, 33, 3))
    for f in range(frames):
        truth = random_points(33, seed=f % 7) + np.array([0.005 * f, 0, 0])
        for c, cam in enumerate(rig.cameras):
            kp[c, f, :, :2] = cam.project(truth) + rng.normal(0, 2.0, (33, 2))
            kp[c, f, :, 2] = rng.uniform(0.2, 1.0, 33)
    kp[1, 10:20, 5:9, :2] = np.nan  # views lost
    return rig, kp


def test_take_quality_matches_the_whole_take_summary():
    rig, kp = _noisy_take()
    whole = triangulate_robust(rig, kp)
    final = whole.points + 0.001  # stands for the smoothed points
    acc = TakeQuality(tuple(rig.names))
    for f in range(kp.shape[1]):  # one instant at a time, as a live take
        r = triangulate_robust(rig, kp[:, f:f + 1])
        acc.add(r, r.points, final[f:f + 1])
    got = acc.summary()
    want = quality_summary(whole, final)
    assert got["mode"] == "multi" and got["frames"] == want["frames"] == 60
    assert got["share"] == want["share"]
    assert got["swaps_corrected"] == want["swaps_corrected"]
    for stage in ("raw", "final"):
        for bone, v in want["bone_length_cv_percent"][stage].items():
            assert got["bone_length_cv_percent"][stage][bone] == pytest.approx(v, abs=2e-4)
    for part in ("limb", "all"):
        g, w = got["reprojection_px"][part], want["reprojection_px"][part]
        assert g["n"] == w["n"]
        assert g["median"] == pytest.approx(w["median"], rel=0.01)
        assert g["p90"] == pytest.approx(w["p90"], rel=0.01)


def test_single_camera_quality_has_no_reprojection():
    points = np.tile(random_points(33, seed=2), (40, 1, 1))
    points[5:8, 3] = np.nan
    acc = TakeQuality(None)
    for chunk in np.array_split(points, 3):
        acc.add(None, chunk, chunk)
    got = acc.summary()
    want = quality_summary(world_landmarks_result(points), points)
    assert got["mode"] == "single" and "reprojection_px" not in got
    assert got["share"] == want["share"] and got["swaps_corrected"] == {}
    assert got["bone_length_cv_percent"]["raw"]["thigh"] == pytest.approx(0.0, abs=1e-6)
    assert TakeQuality(None).summary() == {}
