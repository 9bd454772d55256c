"""Bad input to ``iaso record`` / ``iaso process``: one clear line, exit 2, nothing lost."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest

from calibration.importers import qualisys
from calibration.toml_io import save_rig
from iaso import csvio
from iaso.cli import main
from iaso.errors import EXIT_IO, RecordingError
from iaso.session import read_session_info


def _run(capsys, *argv):
    try:
        rc = main(list(argv))
    except SystemExit as exc:  # argparse
        rc = exc.code
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.startswith("iaso")]
    assert "Traceback" not in err
    return rc, lines[-1] if lines else ""


@pytest.fixture
def demo_video(demo):
    return str(demo / "videos" / "cam01.mp4")


def test_bad_flags(capsys, tmp_path):
    rc, line = _run(capsys, "record", "--source", "x.mp4", "--out", str(tmp_path),
                    "--max-frames", "-3")
    assert rc == 2 and "--max-frames: must be > 0, got -3" in line
    rc, line = _run(capsys, "record", "--out", str(tmp_path))
    assert rc == 2 and "--source" in line
    rc, line = _run(capsys, "record", "--source", "x.mp4", "--out", str(tmp_path),
                    "--min-visibility", "2")
    assert rc == 2 and "between 0 and 1" in line
    rc, line = _run(capsys, "record", "--source", "x.mp4", "--out", str(tmp_path),
                    "--min-visibility", "-0.1")
    assert rc == 2 and "between 0 and 1, got -0.1" in line


def test_missing_camera(capsys, tmp_path):
    rc, line = _run(capsys, "record", "--source", "63", "--out", str(tmp_path / "s"))
    assert rc == 2 and line == "iaso: error: camera 63: cannot open (no such device, or busy)"
    assert not (tmp_path / "s").exists()


def test_missing_camera_prints_one_line_without_opencv_chatter(tmp_path):
    # OpenCV's own warnings go to the process's stderr, which capsys does not see
    import sys

    proc = subprocess.run([sys.executable, "-m", "iaso.cli", "record", "--source", "63",
                           "--out", str(tmp_path / "s")], capture_output=True, text=True,
                          timeout=120, env={"PATH": "/usr/bin:/bin", "GLOG_minloglevel": "2"})
    assert proc.returncode == 2
    assert proc.stderr.splitlines() == ["iaso: error: camera 63: cannot open (no such "
                                        "device, or busy)"]


def test_unreadable_video(capsys, tmp_path):
    bad = tmp_path / "broken.mp4"
    bad.write_bytes(b"\x00" * 1000)
    rc, line = _run(capsys, "record", "--source", str(bad), "--out", str(tmp_path / "s"))
    assert rc == 2 and line == f"iaso: error: {bad}: cannot be decoded as video"


def test_calibration_with_missing_or_malformed_field(capsys, tmp_path, demo_video):
    cal = tmp_path / "rig.toml"
    cal.write_text('[cam_0]\nname = "cam01"\nsize = [1088, 1920]\n')
    rc, line = _run(capsys, "record", "--source", demo_video, "--calibration", str(cal),
                    "--out", str(tmp_path / "s"))
    assert rc == 2 and line == f"iaso: error: {cal}: [cam_0].matrix is missing"
    cal.write_text('[cam_0]\nsize = [1088, 1920]\nmatrix = [[1, 0, 0, 0], [0, 1, 0, 0], '
                   '[0, 0, 1, 0]]\n')
    rc, line = _run(capsys, "record", "--source", demo_video, "--calibration", str(cal),
                    "--out", str(tmp_path / "s"))
    assert rc == 2 and line == f"iaso: error: {cal}: [cam_0].matrix must be 3x3, got 3x4"
    cal.write_text("[cam_0\n")
    rc, line = _run(capsys, "record", "--source", demo_video, "--calibration", str(cal),
                    "--out", str(tmp_path / "s"))
    assert rc == 2 and "not valid TOML" in line


def test_frame_size_that_does_not_fit_the_calibration(capsys, tmp_path, demo, demo_video):
    rig = qualisys.read(demo / "calibration" / "Calib.qca.txt").subset([0])
    rig.cameras[0].size = (1920, 1080)
    save_rig(rig, tmp_path / "rig.toml")
    rc, line = _run(capsys, "record", "--source", demo_video, "--calibration",
                    str(tmp_path / "rig.toml"), "--out", str(tmp_path / "s"))
    assert rc == 2
    assert "frames are 1080x1920 but calibration camera cam01 expects 1920x1080" in line


def test_encoder_crop_is_accepted_with_a_warning(caplog, demo, demo_video):
    from capture.fusion import check_frame_size

    rig = qualisys.read(demo / "calibration" / "Calib.qca.txt")
    check_frame_size(demo_video, (1080, 1920), rig, 0)
    assert "assuming the encoder cropped" in caplog.text


def test_unwritable_output_folder(capsys, demo_video):
    rc, line = _run(capsys, "record", "--source", demo_video, "--out", "/dev/null/take")
    assert rc == 74 and "/dev/null/take: output folder is not writable" in line


def test_existing_session_is_not_overwritten(capsys, tmp_path, demo_video):
    (tmp_path / "session.json").write_text("{}")
    rc, line = _run(capsys, "record", "--source", demo_video, "--out", str(tmp_path))
    assert rc == 2 and "already holds a session" in line
    assert (tmp_path / "session.json").read_text() == "{}"


def test_process_on_a_folder_that_is_not_a_session(capsys, tmp_path):
    rc, line = _run(capsys, "process", str(tmp_path))
    assert rc == 2 and line == f"iaso: error: {tmp_path}: not a session folder (no session.json)"


def test_csv_writer_on_a_full_disk():
    with pytest.raises(RecordingError, match="/dev/full: write failed"):
        w = csvio.CsvWriter(Path("/dev/full"), ["a", "b"])
        w.write(["1", "2"])
        w.close()


@pytest.fixture
def tiny_disk(small_disk):
    return small_disk("600k")


@pytest.mark.slow
def test_disk_full_mid_take_keeps_what_was_written(capsys, tiny_disk, demo_video):
    out = tiny_disk / "take"
    rc, line = _run(capsys, "record", "--source", demo_video, "--out", str(out))
    assert rc == EXIT_IO and "No space left on device" in line  # a failed write
    t = csvio.read_pose3d(out / "pose3d.csv")  # what was recorded still parses
    assert len(t) > 0 and np.isfinite(t.points[:, 23]).any()
    info = read_session_info(out)  # and says it failed, and why (it used to say recording)
    assert info.status == "failed" and "No space left on device" in info.status_reason
    assert not (out / "session.json.tmp").exists() and not (out / "session.lock").exists()


def test_truncated_csv_keeps_complete_rows(tmp_path):
    t = csvio.Pose3DTable.empty_like(3)
    t.points[:] = 1.5
    t.time_s[:] = [0.0, 0.1, 0.2]
    csvio.write_pose3d(tmp_path / "p.csv", t)
    text = (tmp_path / "p.csv").read_text()
    (tmp_path / "p.csv").write_text(text[: len(text) - 40])  # cut the last row short
    back = csvio.read_pose3d(tmp_path / "p.csv")
    assert len(back) == 2
    np.testing.assert_allclose(back.points, 1.5)


def test_malformed_csv_cell_names_row_and_column(tmp_path):
    p = tmp_path / "p.csv"
    p.write_text("frame,time_s,left_hip_x,left_hip_y,left_hip_z\n0,0.0,1,2,3\n1,0.1,1,abc,3\n")
    with pytest.raises(Exception, match=r"row 3, column left_hip_y: expected a number"):
        csvio.read_pose3d(p)
