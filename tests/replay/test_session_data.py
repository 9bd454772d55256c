"""Loading sessions for replay, including the awkward ones."""

from __future__ import annotations

import numpy as np
import pytest

from iaso.errors import InputFileError
from iaso.skeleton import Landmark
from replay.session_data import load_session
from replay.view3d import to_z_up
from tests.replay.sessions import FPS, make_session


def test_points_are_turned_z_up_and_posture_is_read(tmp_path):
    written = make_session(tmp_path, frames=12, up_axis="-y")
    data = load_session(tmp_path)
    assert len(data) == 12 and data.up_axis == "-y"
    np.testing.assert_allclose(data.points, to_z_up(written, "-y"), atol=1e-5)
    assert data.points[0, Landmark.NOSE, 2] == pytest.approx(1.6, abs=1e-5)  # head up
    assert data.posture[:6] == ["sitting"] * 6 and data.posture[6] == "standing"
    assert data.problems == [] and data.phases is None


def test_video_frames_follow_time_when_a_camera_dropped_frames(tmp_path):
    make_session(tmp_path, frames=10, drop_every=3)  # camera 1 lost frames 2, 5 and 8
    data = load_session(tmp_path)
    np.testing.assert_array_equal(data.cameras[0].frame_map, np.arange(10))
    np.testing.assert_array_equal(data.cameras[1].frame_map, [0, 1, -1, 2, 3, -1, 4, 5, -1, 6])
    assert data.cameras[1].keypoints.shape == (7, 33, 3)


def test_a_copied_video_keeps_the_frames_that_were_dropped_before_estimation(tmp_path):
    """A file paced --realtime is copied whole; its pose2d rows name the estimated frames."""
    import time as _time

    from capture.recorder import RecorderOptions, SessionRecorder
    from capture.video import VideoWriter
    from iaso.session import SessionInfo, SourceInfo
    from iaso.skeleton import N_LANDMARKS
    from iaso.videofile import VideoFileSource
    from replay.videos import VideoFrames

    size, fps = (64, 48), 20.0
    src_path = tmp_path / "src.mp4"
    with VideoWriter(src_path, size, fps) as w:
        for f in range(10):
            w.write(np.full((size[1], size[0], 3), 20 * f + 10, np.uint8), f / fps)
    info = SessionInfo(sources=[SourceInfo(0, "src", "video", str(src_path), fps, *size)],
                       mode="single", world_frame="test", up_axis="-y",
                       start_unix=_time.time(), start_iso="2026-01-01T00:00:00+00:00")
    out = tmp_path / "take"
    out.mkdir()
    kp = np.column_stack([np.full(N_LANDMARKS, 30.0), np.full(N_LANDMARKS, 20.0),
                          np.ones(N_LANDMARKS)])
    dropped = {2, 5, 6}
    with VideoFileSource(str(src_path), 0) as src:
        rec = SessionRecorder(out, info, [size], [fps], RecorderOptions(copy_sources={0: src}))
        while (frame := src.read()) is not None:
            if frame.index in dropped:
                continue
            rec.add_frame(0, frame.image, frame.time_s, kp, channels="rgb", index=frame.index)
            rec.add_pose3d(frame.index, frame.time_s, 0.0, np.zeros((N_LANDMARKS, 3)),
                           np.full(N_LANDMARKS, np.nan), np.ones(N_LANDMARKS, int))
        rec.close("complete")
    cam = load_session(out).cameras[0]
    kept = [f for f in range(10) if f not in dropped]
    np.testing.assert_array_equal(cam.frame_map, kept)  # 3D frame k shows video frame kept[k]
    assert cam.keypoints.shape[0] == 10 and np.isnan(cam.keypoints[sorted(dropped)]).all()
    reader = VideoFrames(out / "cam0.mp4")
    for k, f in enumerate(kept):
        assert abs(int(reader.get(int(cam.frame_map[k]))[0, 0].mean()) - (20 * f + 10)) <= 8
    reader.close()


def test_sessions_with_only_some_landmarks(tmp_path):
    missing = tuple(lm for lm in Landmark if lm.side == "centre" or "EYE" in lm.name)
    make_session(tmp_path, frames=5, missing=missing)
    data = load_session(tmp_path)
    assert np.isnan(data.points[:, Landmark.NOSE]).all()
    assert np.isfinite(data.points[:, Landmark.LEFT_HIP]).all()


def test_single_camera_session(tmp_path):
    make_session(tmp_path, frames=6, cameras=1)
    data = load_session(tmp_path / "pose3d.csv")  # the CSV inside a session works too
    assert [c.name for c in data.cameras] == ["cam0"]


def test_tug_phases_are_mapped_by_frame(tmp_path):
    phases = ["sitting"] * 3 + ["sit_to_stand"] * 4 + ["walk_out"] * 3
    make_session(tmp_path, frames=10, phases=phases)
    assert load_session(tmp_path).phases == phases


def test_not_a_session_folder(tmp_path):
    with pytest.raises(InputFileError, match=rf"{tmp_path}: not a session folder"):
        load_session(tmp_path)


def test_missing_video_is_reported_not_fatal(tmp_path):
    make_session(tmp_path, frames=6)
    (tmp_path / "cam1.mp4").unlink()
    data = load_session(tmp_path)
    assert data.cameras[1].video_path is None
    assert data.problems == [f"{tmp_path / 'cam1.mp4'}: video missing"]
    np.testing.assert_array_equal(data.cameras[1].frame_map, np.arange(6))


def test_truncated_csv_replays_its_complete_rows(tmp_path):
    make_session(tmp_path, frames=8)
    csv_path = tmp_path / "pose3d.csv"
    text = csv_path.read_text()
    csv_path.write_text(text[: len(text) - 40])  # cut the last row short, as a crash does
    data = load_session(tmp_path)
    assert len(data) == 7
    np.testing.assert_allclose(data.time_s, np.arange(7) / FPS)


def test_broken_csv_names_file_row_and_column(tmp_path):
    make_session(tmp_path, frames=4)
    csv_path = tmp_path / "pose3d.csv"
    lines = csv_path.read_text().splitlines()
    cells = lines[2].split(",")
    cells[3] = "oops"  # nose_x of frame 1
    lines[2] = ",".join(cells)
    csv_path.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputFileError, match=r"pose3d.csv: row 3, column nose_x: expected a "
                                             r"number, got 'oops'"):
        load_session(tmp_path)


def test_broken_2d_table_is_reported_not_fatal(tmp_path):
    make_session(tmp_path, frames=4)
    (tmp_path / "pose2d_cam0.csv").write_text("")
    data = load_session(tmp_path)
    assert "pose2d_cam0.csv: empty file" in data.problems[0]
    assert data.cameras[0].keypoints is None


def test_bad_phases_file(tmp_path):
    make_session(tmp_path, frames=4)
    (tmp_path / "tug_phases.csv").write_text("a,b\n1,2\n")
    data = load_session(tmp_path)
    assert data.phases is None
    assert data.problems == [f"{tmp_path / 'tug_phases.csv'}: expected a header "
                             "frame,time_s,phase"]
    with pytest.raises(InputFileError, match="no such TUG phases file"):
        load_session(tmp_path, phases=tmp_path / "nope.csv")
