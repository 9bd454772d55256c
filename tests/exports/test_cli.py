"""``iaso export trc|c3d|mot`` on a session of known poses, read back by independent readers
(the plain parsers of `tests.exports.readers`, the ``c3d`` library, ezc3d where installed)."""

from __future__ import annotations

import numpy as np
import pytest

from iaso.cli import main
from iaso.skeleton import LANDMARK_NAMES, Landmark
from kinematics.angles import ANGLE_NAMES, joint_angles
from tests.exports.readers import read_mot, read_trc
from tests.kinematics.sessions import FPS, poses, write_session

N = 40


@pytest.fixture
def session(tmp_path):
    pts = poses(N)
    pts[5, Landmark.LEFT_WRIST] = np.nan
    pts[9] = np.nan  # a frame with nobody
    return write_session(tmp_path / "take", pts), pts


def _export(capsys, *argv) -> tuple[int, str, str]:
    code = main(["export", *map(str, argv)])
    out, err = capsys.readouterr()
    return code, out, err


def test_trc_in_millimetres_with_y_up_as_opensim_expects(session, tmp_path, capsys):
    folder, pts = session
    out = tmp_path / "take.trc"
    code, said, err = _export(capsys, "trc", folder, "--out", out)
    assert code == 0, err
    assert f"{N} frames, 33 markers, mm, Y up, 60.00 Hz" in said
    trc = read_trc(out)
    assert trc["path_line"][:3] == ["PathFileType", "4", "(X/Y/Z)"]
    h = trc["header"]
    assert (h["DataRate"], h["CameraRate"], h["NumFrames"], h["NumMarkers"], h["Units"]) == (
        "60.00", "60.00", str(N), "33", "mm")
    assert trc["labels"] == list(LANDMARK_NAMES)
    assert list(trc["frame"]) == list(range(1, N + 1))
    np.testing.assert_allclose(trc["time_s"], 2.0 + np.arange(N) / FPS, atol=1e-6)
    # +z-up session (x, y, z) -> Y-up file (y, z, x), in mm
    want = 1000 * pts[..., [1, 2, 0]]
    np.testing.assert_allclose(trc["points"], want, atol=0.006, equal_nan=True)
    assert np.isnan(trc["points"][9]).all()
    assert np.isnan(trc["points"][5, Landmark.LEFT_WRIST]).all()
    # the file's up is +Y: shoulders above ankles
    y = trc["points"][0, :, 1]
    assert y[Landmark.LEFT_SHOULDER] > y[Landmark.LEFT_ANKLE] + 1000


def test_trc_in_metres_in_the_session_axes(session, tmp_path, capsys):
    folder, pts = session
    out = tmp_path / "take.trc"
    code, said, _ = _export(capsys, "trc", folder, "--out", out, "--units", "m", "--axes",
                            "session", "--prefix", "P01:")
    assert code == 0 and "session axes, +z up" in said
    trc = read_trc(out)
    assert trc["header"]["Units"] == "m"
    assert trc["labels"][Landmark.LEFT_HIP] == "P01:left_hip"
    np.testing.assert_allclose(trc["points"], pts, atol=6e-6, equal_nan=True)


def _c3d_points(path):
    import c3d

    with open(path, "rb") as fh:
        r = c3d.Reader(fh)
        frames = [p.copy() for _, p, _ in r.read_frames()]
        meta = {"labels": [s.strip() for s in r.point_labels], "rate": r.point_rate,
                "units": r.get("POINT:UNITS").string_value.strip(), "first": r.first_frame,
                "last": r.last_frame, "analog": r.analog_used,
                "company": r.get("MANUFACTURER:COMPANY").string_value}
    p = np.stack(frames)
    xyz = np.where(p[..., 3:4] < 0, np.nan, p[..., :3])  # residual -1: invalid
    return xyz, meta


def test_c3d_points_labels_rate_units_read_back_by_the_c3d_library(session, tmp_path, capsys):
    folder, pts = session
    out = tmp_path / "take.c3d"
    code, said, err = _export(capsys, "c3d", folder, "--out", out)
    assert code == 0, err
    assert f"{N} frames, 33 points, mm, Z up" in said
    xyz, meta = _c3d_points(out)
    assert meta["labels"] == list(LANDMARK_NAMES)
    assert meta["rate"] == pytest.approx(60.0)
    assert (meta["units"], meta["first"], meta["last"], meta["analog"]) == ("mm", 1, N, 0)
    assert meta["company"] == "iaso-mocap"
    np.testing.assert_allclose(xyz, 1000 * pts, rtol=1e-6, atol=1e-3, equal_nan=True)


def test_c3d_read_back_by_ezc3d(session, tmp_path, capsys):
    ezc3d = pytest.importorskip("ezc3d", reason="ezc3d has wheels for x86-64 only")
    folder, pts = session
    out = tmp_path / "take.c3d"
    assert _export(capsys, "c3d", folder, "--out", out, "--units", "m")[0] == 0
    c = ezc3d.c3d(str(out))
    params = c["parameters"]["POINT"]
    assert list(params["LABELS"]["value"]) == list(LANDMARK_NAMES)
    assert params["RATE"]["value"][0] == pytest.approx(60.0)
    assert params["UNITS"]["value"][0].strip() == "m"
    xyz = np.moveaxis(c["data"]["points"][:3], -1, 0).transpose(0, 2, 1)  # (N, 33, 3)
    np.testing.assert_allclose(xyz, pts, rtol=1e-6, atol=1e-6, equal_nan=True)


def test_mot_of_the_joint_angles(session, tmp_path, capsys):
    folder, pts = session
    out = tmp_path / "take.mot"
    code, said, err = _export(capsys, "mot", folder, "--out", out)
    assert code == 0, err
    assert f"{N} frames, 19 angles, degrees" in said
    mot = read_mot(out)
    assert mot["header"] == {"version": "3", "nRows": str(N), "nColumns": "20",
                             "inDegrees": "yes", "DataType": "double"}
    assert mot["columns"] == ["time", *(n.removesuffix("_deg") for n in ANGLE_NAMES)]
    np.testing.assert_allclose(mot["data"][:, 0], 2.0 + np.arange(N) / FPS, atol=1e-6)
    np.testing.assert_allclose(mot["data"][:, 1:], joint_angles(pts, "+z"), atol=2e-3,
                               equal_nan=True)
    assert np.isnan(mot["data"][9, 1:]).all()


def test_rosbag_is_still_in_the_export_family(capsys):
    with pytest.raises(SystemExit):
        main(["export", "--help"])
    listed = capsys.readouterr().out
    assert all(f in listed for f in ("trc", "c3d", "mot", "rosbag"))


@pytest.mark.parametrize("fmt", ["trc", "c3d", "mot"])
def test_a_session_without_3d_is_refused(fmt, tmp_path, capsys):
    folder = write_session(tmp_path / "empty", np.full((5, 33, 3), np.nan))
    out = tmp_path / f"x.{fmt}"
    code, _, err = _export(capsys, fmt, folder, "--out", out)
    assert code == 2
    assert err.count("\n") == 1 and "no 3D landmarks to export" in err
    assert list(tmp_path.glob("*.tmp")) == [] and not out.exists()
    (folder / "pose3d.csv").unlink()
    code, _, err = _export(capsys, fmt, folder, "--out", out)
    assert code == 2 and "no pose3d.csv" in err


@pytest.mark.parametrize("fmt", ["trc", "c3d", "mot"])
def test_an_unwritable_path_is_one_line_and_leaves_nothing(fmt, session, tmp_path, capsys):
    folder, _ = session
    code, _, err = _export(capsys, fmt, folder, "--out", tmp_path / "no" / f"x.{fmt}")
    assert code == 2 and err.strip().endswith("does not exist") and err.count("\n") == 1
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        code, _, err = _export(capsys, fmt, folder, "--out", locked / f"x.{fmt}")
        import os

        if os.access(locked, os.W_OK):  # root writes anyway: a folder named like the file
            (locked / f"y.{fmt}").mkdir()
            code, _, err = _export(capsys, fmt, folder, "--out", locked / f"y.{fmt}")
            assert "is a folder" in err and code == 2  # a bad argument
        else:
            assert "cannot write" in err and code == 74  # writing failed (iaso.errors)
        assert err.count("\n") == 1
    finally:
        locked.chmod(0o700)
    assert not list(locked.glob(".*tmp"))


def test_a_c3d_label_longer_than_the_format_allows_writes_nothing(session, tmp_path, capsys):
    folder, _ = session
    out = tmp_path / "x.c3d"
    code, _, err = _export(capsys, "c3d", folder, "--out", out, "--prefix", "P" * 120)
    assert code == 2 and err.count("\n") == 1
    assert "characters; the format allows at most 127" in err
    assert list(tmp_path.iterdir()) == [folder]


def test_wrong_suffix_and_bad_prefix_are_refused(session, tmp_path, capsys):
    folder, _ = session
    code, _, err = _export(capsys, "trc", folder, "--out", folder / "pose3d.csv")
    assert code == 2 and "expected a .trc file name" in err
    code, _, err = _export(capsys, "trc", folder, "--out", tmp_path / "a.trc", "--prefix", "a b")
    assert code == 2 and "--prefix must be printable ASCII without spaces" in err
