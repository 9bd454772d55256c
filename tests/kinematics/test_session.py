"""``angles.csv`` of a session: ``iaso angles``, its table format and its confidence."""

from __future__ import annotations

import numpy as np
import pytest

from iaso import csvio
from iaso.cli import main
from iaso.skeleton import Landmark
from kinematics.angles import ANGLE_NAMES, joint_angles
from kinematics.session import session_angles
from kinematics.table import AnglesTable, angles_columns, read_angles, write_angles
from tests.kinematics.sessions import poses, write_session

IDX = {n: i for i, n in enumerate(ANGLE_NAMES)}


def test_iaso_angles_writes_the_angles_of_every_frame(tmp_path, capsys):
    pts = poses(30)
    pts[7, Landmark.LEFT_ANKLE] = np.nan
    ncams = np.where(np.isfinite(pts).all(axis=-1), 3, 0)
    ncams[:, Landmark.RIGHT_WRIST] = 1  # seen by one camera only
    folder = write_session(tmp_path / "s", pts, ncams=ncams, first_frame=40)
    assert main(["angles", str(folder)]) == 0
    assert "30 frames, 19 angles" in capsys.readouterr().out
    t = read_angles(folder / "angles.csv")
    assert list(t.frame) == list(range(40, 70))
    np.testing.assert_allclose(t.time_s, 2.0 + np.arange(30) / 60, atol=1e-6)
    np.testing.assert_allclose(t.degrees, joint_angles(pts, "+z"), atol=0.005, equal_nan=True)
    assert np.isnan(t.degrees[7, IDX["left_knee_flexion_deg"]])
    assert t.confidence[7, IDX["left_knee_flexion_deg"]] == 0.0
    assert t.confidence[8, IDX["left_knee_flexion_deg"]] == 1.0
    assert (t.confidence[:, IDX["right_elbow_flexion_deg"]] == 0.5).all()


def test_a_single_camera_session_takes_its_confidence_from_the_visibility(tmp_path):
    pts = poses(5) @ np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]]).T  # z up -> -y up
    folder = write_session(tmp_path / "s", pts, mode="single", up_axis="-y")
    with csvio.CsvWriter(folder / "pose2d_cam0.csv", csvio.pose2d_columns()) as w:
        for i in range(5):
            kp = np.full((33, 3), 0.9)
            kp[Landmark.LEFT_KNEE, 2] = 0.3
            w.write(csvio.pose2d_row(i, 2.0 + i / 60 + 0.002, kp))  # frame times, 2 ms off
    t = session_angles(folder)
    np.testing.assert_allclose(t.degrees, joint_angles(poses(5), "+z"), atol=1e-3)
    assert (t.confidence[:, IDX["left_knee_flexion_deg"]] == pytest.approx(0.3))
    assert (t.confidence[:, IDX["right_knee_flexion_deg"]] == pytest.approx(0.9))


def test_the_table_reads_back_what_was_written(tmp_path):
    deg = np.array([[1.234, np.nan] * 9 + [-170.0], [0.0] * 19])
    conf = np.array([[1.0] * 19, [0.5] * 19])
    path = tmp_path / "angles.csv"
    write_angles(path, AnglesTable(np.array([3, 4]), np.array([0.1, 0.2]), deg, conf))
    t = read_angles(path)
    np.testing.assert_allclose(t.degrees, np.round(deg, 2), equal_nan=True)
    np.testing.assert_array_equal(t.confidence, conf)
    assert t.column("trunk_flexion_deg")[0] == pytest.approx(1.23)
    assert path.read_text().splitlines()[0] == ",".join(angles_columns())
    assert not (tmp_path / "angles.csv.tmp").exists()


def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys):
    assert main(["angles", str(tmp_path / "nothing")]) == 2
    assert "no such file or session folder" in capsys.readouterr().err
    folder = write_session(tmp_path / "s", poses(3))
    (folder / "pose3d.csv").unlink()
    assert main(["angles", str(folder)]) == 2
    assert "session has no pose3d.csv" in capsys.readouterr().err
    bad = tmp_path / "angles.csv"
    bad.write_text("frame,time_s\n1,0.0\n")
    with pytest.raises(Exception, match="missing column"):
        read_angles(bad)
