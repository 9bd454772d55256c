"""Pose graphs loaded ahead of a take and kept between takes (`capture.pose.WarmEstimators`)."""

from __future__ import annotations

import numpy as np
import pytest

from capture.pipeline import Pipeline, PipelineSettings
from capture.pose import PoseEstimator, PoseSettings, WarmEstimators
from iaso.errors import InputFileError

pytestmark = pytest.mark.slow


def _landmarks(pipe_samples):
    return np.stack([s.keypoints for s in pipe_samples])


def test_a_recycled_estimator_forgets_the_last_take(demo):
    """Two takes of the same video through the same warm estimators, recycled between them
    (as the app does), give exactly the landmarks of fresh ones: nothing of the first take
    (tracking, smoothing) carries over."""
    video = str(demo / "videos" / "cam01.mp4")
    settings = PipelineSettings(max_frames=12, classify=False, write_video=False)
    warm = WarmEstimators(settings.pose, 1)
    takes = []
    try:
        for _ in range(2):
            got: list = []
            Pipeline([video], settings=settings, estimators=warm,
                     listeners=[lambda i, got=got: got.append(i.samples[0])]).run()
            takes.append(_landmarks(got))
            warm.recycle()
    finally:
        warm.close()
    fresh: list = []
    Pipeline([video], settings=settings, listeners=[lambda i: fresh.append(i.samples[0])]).run()
    np.testing.assert_array_equal(takes[0], _landmarks(fresh))
    np.testing.assert_array_equal(takes[1], _landmarks(fresh))


def test_an_estimator_that_cannot_open_says_why(tmp_path):
    bad = tmp_path / "not_a_model.task"
    bad.write_bytes(b"not a model")
    warm = WarmEstimators(PoseSettings(task_model=bad), 1)
    with pytest.raises(InputFileError, match=r"not_a_model\.task: not a MediaPipe pose \.task"):
        warm.get(0)
    warm.close()
    assert warm.fits(PoseSettings(task_model=bad), 1)
    assert not warm.fits(PoseSettings(), 1) and not warm.fits(PoseSettings(task_model=bad), 2)


def test_warm_up_initialises_the_graph():
    est = PoseEstimator()
    est.warm_up()
    assert not est.estimate(np.zeros((64, 64, 3), np.uint8)).found
    est.close()
