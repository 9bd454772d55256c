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
