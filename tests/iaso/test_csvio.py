"""Reading session tables as the README promises: extra columns, missing or empty landmark
columns, a last line cut short; the same answer from the fast and the cell-by-cell reader."""

from __future__ import annotations

import numpy as np
import pytest

from iaso import csvio
from iaso.errors import InputFileError
from iaso.skeleton import N_LANDMARKS, Landmark


def _table(n: int = 5) -> csvio.Pose3DTable:
    rng = np.random.default_rng(0)
    t = csvio.Pose3DTable.empty_like(n)
    t.time_s[:] = np.arange(n) / 20
    t.unix_time[:] = 1.7e9 + t.time_s
    t.points[:] = rng.normal(0, 1, (n, N_LANDMARKS, 3)).round(4)
    t.points[1, Landmark.NOSE] = np.nan
    t.err_px[:] = 2.5
    t.ncams[:] = 2
    t.ncams[1, Landmark.NOSE] = 0
    t.err_px[1, Landmark.NOSE] = np.nan
    t.extra = {"posture": ["sitting", "", "standing", "standing", "unknown"],
               "posture_confidence": ["0.9", "", "0.8", "0.7", "0"]}
    return t


def _same(a: csvio.Pose3DTable, b: csvio.Pose3DTable) -> None:
    np.testing.assert_array_equal(a.frame, b.frame)
    for name in ("time_s", "unix_time", "points", "err_px", "ncams"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), equal_nan=True)
    assert a.extra == b.extra


def test_round_trip_keeps_numbers_gaps_and_text(tmp_path):
    t = _table()
    csvio.write_pose3d(tmp_path / "p.csv", t)
    _same(csvio.read_pose3d(tmp_path / "p.csv"), t)


def test_extra_missing_and_empty_landmark_columns(tmp_path):
    p = tmp_path / "p.csv"
    p.write_text("frame,time_s,note,left_hip_x,left_hip_y,left_hip_z,nose_x,nose_y,nose_z\n"
                 "0,0.0,a,1,2,3,,,\n1,0.05,b,4,5,6,,,\n")
    got = csvio.read_pose3d(p)
    np.testing.assert_allclose(got.points[:, Landmark.LEFT_HIP], [[1, 2, 3], [4, 5, 6]])
    assert np.isnan(got.points[:, Landmark.NOSE]).all()  # empty columns
    assert np.isnan(got.points[:, Landmark.RIGHT_HIP]).all()  # absent columns
    assert np.isnan(got.unix_time).all() and (got.ncams == 0).all()
    assert got.extra == {"note": ["a", "b"]}


@pytest.mark.parametrize("cut", [1, 40, 200])
def test_a_last_line_cut_short_is_dropped(tmp_path, cut):
    t = _table()
    csvio.write_pose3d(tmp_path / "p.csv", t)
    text = (tmp_path / "p.csv").read_text()
    (tmp_path / "p.csv").write_text(text[:-cut])
    got = csvio.read_pose3d(tmp_path / "p.csv")
    assert len(got) == 4
    np.testing.assert_allclose(got.points, t.points[:4], equal_nan=True)


def test_quoted_cells_and_windows_line_ends_read_the_same(tmp_path):
    t = _table()
    t.extra["posture"][0] = "sitting, upright"  # the writer quotes it
    csvio.write_pose3d(tmp_path / "p.csv", t)
    _same(csvio.read_pose3d(tmp_path / "p.csv"), t)
    text = (tmp_path / "p.csv").read_text()
    (tmp_path / "crlf.csv").write_bytes(text.replace("\n", "\r\n").encode())
    _same(csvio.read_pose3d(tmp_path / "crlf.csv"), t)


def test_a_row_longer_than_the_header_and_a_bad_cell(tmp_path):
    p = tmp_path / "p.csv"
    p.write_text("frame,time_s,left_hip_x,left_hip_y,left_hip_z\n0,0.0,1,2,3,9\n1,0.1,1,2,3\n")
    np.testing.assert_allclose(csvio.read_pose3d(p).points[:, Landmark.LEFT_HIP], [[1, 2, 3]] * 2)
    p.write_text("frame,time_s,left_hip_x,left_hip_y,left_hip_z\n0,0.0,1,2,3\n1,0.1,1,abc,3\n")
    with pytest.raises(InputFileError, match=r"row 3, column left_hip_y: expected a number"):
        csvio.read_pose3d(p)


def test_pose2d_round_trip_and_not_utf8(tmp_path):
    kp = np.random.default_rng(1).uniform(0, 100, (3, N_LANDMARKS, 3)).round(3)
    p = tmp_path / "pose2d_cam0.csv"
    with csvio.CsvWriter(p, csvio.pose2d_columns()) as w:
        for i in range(3):
            w.write(csvio.pose2d_row(i, i / 20, kp[i]))
    got = csvio.read_pose2d(p)
    np.testing.assert_allclose(got.keypoints, kp)
    np.testing.assert_allclose(got.time_s, [0, 0.05, 0.1])
    p.write_bytes(p.read_bytes().replace(b"0.05", b"\xff\xfe"))
    with pytest.raises(InputFileError, match="cannot read as UTF-8"):
        csvio.read_pose2d(p)
