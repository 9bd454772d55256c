"""MediaPipe pose wrapper: arrays out, NaN without a person, clear errors."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from capture.pose import PoseEstimator, PoseSettings, estimate_video
from iaso import csvio
from iaso.cli import main
from iaso.errors import InputFileError, UsageError
from iaso.session import pose2d_name
from iaso.skeleton import Landmark


def test_person_in_a_real_frame(demo):
    cap = cv2.VideoCapture(str(demo / "videos" / "cam03.mp4"))
    ok, img = cap.read()
    assert ok
    with PoseEstimator() as est:
        res = est.estimate(img)
    assert res.found and res.keypoints.shape == (33, 3) and res.keypoints.dtype == np.float64
    h, w = img.shape[:2]
    kp = res.keypoints
    assert (kp[:, 0] > 0).all() and (kp[:, 0] < w).all() and (kp[:, 1] < h).all()
    assert not np.allclose(kp[:, :2], np.round(kp[:, :2]))  # sub-pixel, never rounded
    assert ((kp[:, 2] >= 0) & (kp[:, 2] <= 1)).all()
    # Upright person: nose above the hips above the ankles in the image.
    assert kp[Landmark.NOSE, 1] < kp[Landmark.LEFT_HIP, 1] < kp[Landmark.LEFT_ANKLE, 1]
    # World landmarks: metres around the hips, y down.
    hip_mid = res.world[[Landmark.LEFT_HIP, Landmark.RIGHT_HIP]].mean(axis=0)
    assert np.abs(hip_mid).max() < 0.05
    assert 0.6 < res.world[Landmark.LEFT_ANKLE, 1] - res.world[Landmark.NOSE, 1] < 2.0


def test_no_person_is_nan():
    with PoseEstimator() as est:
        res = est.estimate(np.zeros((240, 320, 3), np.uint8))
    assert not res.found
    assert np.isnan(res.keypoints).all() and np.isnan(res.world).all()


def test_settings_errors(tmp_path):
    with pytest.raises(UsageError, match="min_detection_confidence must be between 0 and 1"):
        PoseSettings(min_detection_confidence=1.5)
    with pytest.raises(InputFileError, match="pose model file not found"):
        PoseSettings(task_model=tmp_path / "none.task")
    bad = tmp_path / "bad.task"
    bad.write_text("junk")
    with pytest.raises(InputFileError, match=r"bad\.task: not a MediaPipe pose \.task model"):
        PoseEstimator(PoseSettings(task_model=bad)).open()


@pytest.mark.slow
def test_estimate_video_sees_what_a_recording_stores(demo, tmp_path):
    """Scripts and tests read videos through `estimate_video`; their landmarks must be the
    ones ``iaso record`` writes for the same file, frame for frame."""
    video = demo / "videos" / "cam02.mp4"  # BT.709-tagged: OpenCV's decode differs here
    got = estimate_video(video)
    assert got.keypoints.shape == got.world.shape == (100, 33, 3)
    np.testing.assert_allclose(got.times_s, np.arange(100) / 60.0, atol=1e-6)
    assert main(["record", "--source", str(video), "--out", str(tmp_path / "take"),
                 "--no-classify"]) == 0
    rec = csvio.read_pose2d(tmp_path / "take" / pose2d_name(0))
    assert list(rec.frame) == list(range(100))
    np.testing.assert_allclose(rec.keypoints, got.keypoints, atol=1e-6, rtol=1e-7)


def test_estimate_video_of_a_missing_file_is_refused(tmp_path):
    with pytest.raises(InputFileError, match=r"none\.mp4: video file not found"):
        estimate_video(tmp_path / "none.mp4")
