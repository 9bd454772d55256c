"""`iaso record` end to end on the real demo recording (pose2sim Demo_SinglePerson)."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from iaso import csvio
from iaso.cli import main
from iaso.session import read_session_info

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def two_cam_session(demo, demo_rig_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("rec") / "take"
    rc = main(["record", "--source", str(demo / "videos" / "cam01.mp4"),
               "--source", str(demo / "videos" / "cam02.mp4"),
               "--calibration", str(demo_rig_file), "--out", str(out), "--max-frames", "40"])
    assert rc == 0
    return out


def test_session_description(two_cam_session):
    info = read_session_info(two_cam_session)
    assert info.status == "stopped"  # --max-frames ended it
    assert info.mode == "multi" and info.up_axis == "+z"
    assert info.frames_3d == 40
    assert [s.name for s in info.sources] == ["cam01", "cam02"]
    assert [(s.width, s.height) for s in info.sources] == [(1080, 1920)] * 2
    assert [s.drops for s in info.sources] == [0, 0]
    assert [s.unpaired for s in info.sources] == [0, 0]
    assert info.calibration["cam_0"]["name"] == "cam01"
    assert info.settings["sync_tolerance_s"] == pytest.approx(0.5 / 60, rel=1e-3)
    assert info.quality["reprojection_px"]["limb"]["median"] < 10


def test_pose3d_matches_the_format_and_is_plausible(two_cam_session):
    header = (two_cam_session / "pose3d.csv").read_text().splitlines()[0].split(",")
    assert header[:6] == ["frame", "time_s", "unix_time", "nose_x", "nose_y", "nose_z"]
    assert "right_foot_index_ncams" in header and header[-2:] == ["posture",
                                                                  "posture_confidence"]
    t = csvio.read_pose3d(two_cam_session / "pose3d.csv")
    assert len(t) == 40
    np.testing.assert_allclose(np.diff(t.time_s), 1 / 60, atol=1e-4)
    hips = t.points[:, 23:25]
    assert np.isfinite(hips).all()
    # A standing adult in a Z-up lab frame: hips about 0.8-1.1 m above the floor.
    assert 0.7 < np.median(hips[..., 2]) < 1.2
    assert np.isin(t.ncams, [0, 1, 2]).all()  # 1: filled from one camera's world landmarks
    assert (t.ncams[:, 23:29] == 2).mean() > 0.9


def test_pose2d_and_video_rows_agree(two_cam_session):
    for cam in (0, 1):
        t2 = csvio.read_pose2d(two_cam_session / f"pose2d_cam{cam}.csv")
        assert len(t2) == 40
        assert np.nanmax(t2.keypoints[..., 0]) < 1080 and np.nanmin(t2.keypoints[..., 2]) >= 0
        cap = cv2.VideoCapture(str(two_cam_session / f"cam{cam}.mp4"))
        n = 0
        while cap.read()[0]:
            n += 1
        assert n == 40


def test_single_camera_mode_is_in_the_room_frame(demo, tmp_path):
    out = tmp_path / "single"
    assert main(["record", "--source", str(demo / "videos" / "cam03.mp4"), "--out", str(out),
                 "--max-frames", "30", "--no-video", "--fov-deg", "59"]) == 0
    info = json.loads((out / "session.json").read_text())
    assert info["mode"] == "single" and info["up_axis"] == "+z"
    assert info["world_frame"].startswith("room frame from one camera (cam03)")
    assert info["settings"]["intrinsics"]["assumed"] is True
    assert "intrinsics are assumed" in info["warnings"][0]
    assert info["quality"]["monocular"]["floor"] is not None
    t = csvio.read_pose3d(out / "pose3d.csv")
    assert len(t) == 30
    # the demo's subject stands 3.4 m from cam03 (59 deg is its field of view across the
    # 1920 px of its portrait frames), the pelvis about a metre over the floor
    pelvis = t.points[:, 23:25].mean(axis=1)
    assert 2.5 < np.median(pelvis[:, 0]) < 4.5 and 0.7 < np.median(pelvis[:, 2]) < 1.2
    assert (t.ncams[np.isfinite(t.points[..., 0])] == 1).all()
    assert not (out / "cam0.mp4").exists()


def test_single_camera_hip_centred_keeps_mediapipe_s_world_landmarks(demo, tmp_path):
    out = tmp_path / "single"
    assert main(["record", "--source", str(demo / "videos" / "cam03.mp4"), "--out", str(out),
                 "--max-frames", "10", "--no-video", "--hip-centred"]) == 0
    info = json.loads((out / "session.json").read_text())
    assert info["mode"] == "single" and info["up_axis"] == "-y"
    t = csvio.read_pose3d(out / "pose3d.csv")
    assert len(t) == 10
    # World landmarks: origin between the hips, metres.
    mid_hip = t.points[:, 23:25].mean(axis=1)
    assert np.abs(mid_hip).max() < 0.05
    assert (t.ncams[np.isfinite(t.points[..., 0])] == 1).all()
