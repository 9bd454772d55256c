"""One camera: ``iaso process`` puts a single-camera session in its room frame, ``iaso tug``
takes it, and the bad inputs give one line and exit 2."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from calibration.importers import bodypose3d
from calibration.toml_io import save_rig
from iaso import csvio
from iaso.cli import main
from iaso.session import SessionInfo, SourceInfo, write_session_info


def _run(capsys, *argv):
    try:
        rc = main(list(argv))
    except SystemExit as exc:  # argparse
        rc = exc.code
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.startswith("iaso")]
    assert "Traceback" not in err
    return rc, lines[-1] if lines else ""


def _labels(folder: Path, n: int) -> np.ndarray:
    out = np.full(n, "", dtype=object)
    with open(folder / "labels.csv", newline="") as f:
        for row in csv.DictReader(f):
            out[int(row["first_frame"]):int(row["last_frame"]) + 1] = row["label"]
    return out


@pytest.fixture(scope="module")
def office(shared_data, tmp_path_factory):
    """The office clip recorded as a single-camera session and processed with the heavy
    model and its camera's intrinsics (bodypose3d's c0)."""
    base = tmp_path_factory.mktemp("office")
    clip = shared_data / "sitstand_office"
    intr = base / "office.toml"
    save_rig(bodypose3d.read(clip / "bodypose3d_calibration", unit_m=0.01), intr)
    out = base / "take"
    assert main(["-q", "record", "--source", str(clip / "cam0.mp4"), "--out", str(out)]) == 0
    assert main(["-q", "process", str(out), "--intrinsics", str(intr), "--intrinsics-camera",
                 "c0"]) == 0
    return clip, out


@pytest.mark.slow
def test_the_office_clip_alone_gives_a_room_frame_path(office):
    clip, out = office
    info = json.loads((out / "session.json").read_text())
    assert info["mode"] == "single" and info["up_axis"] == "+z"
    assert info["world_frame"].startswith("room frame from one camera")
    assert info["settings"]["intrinsics"]["assumed"] is False
    assert info["quality"]["monocular"]["floor"]["contacts"] > 50
    assert info["warnings"] == []
    table = csvio.read_pose3d(out / "pose3d.csv")
    pelvis = table.points[:, [23, 24]].mean(axis=1)
    labels = _labels(clip, len(table))
    standing = np.median(pelvis[labels == "standing", 2])
    sitting = np.median(pelvis[labels == "sitting", 2])
    # a grown man's hips stand about 0.8-0.95 m high and sit about 0.45-0.55 m high
    assert 0.72 < standing < 0.98 and 0.38 < sitting < 0.6
    assert 0.2 < standing - sitting < 0.5
    # he walks in (frames 0-14) and out (171-186): the pelvis travels in the room
    assert np.linalg.norm(pelvis[14, :2] - pelvis[0, :2]) > 0.4
    assert np.linalg.norm(pelvis[186, :2] - pelvis[171, :2]) > 0.3


@pytest.mark.slow
def test_iaso_tug_runs_on_the_single_camera_session(office, tmp_path):
    _, out = office
    assert main(["-q", "tug", str(out), "--out", str(tmp_path / "tug")]) == 0
    result = json.loads((tmp_path / "tug" / "tug.json").read_text())
    assert result["up_axis_hint"] == "+z" and result["trials"]
    # one frontal camera orients the shoulder and hip lines by MediaPipe's depth: while he
    # walks in and out they lie 13 deg from across his path (a Kinect's: 2-10), so the
    # turn and approach would be timed from the path alone, and the report says so
    assert result["line_noise_deg"] > 12.0
    assert any("walking path alone" in w for w in result["warnings"])
    assert "(not used, too noisy)" in (tmp_path / "tug" / "report.html").read_text()


def _session(folder: Path, width: int = 640, height: int = 480) -> Path:
    folder.mkdir(parents=True)
    (folder / "cam0.mp4").write_bytes(b"")  # present; nothing reads it before the checks
    write_session_info(folder, SessionInfo(
        sources=[SourceInfo(0, "cam0", "video", "x.mp4", 30.0, width, height)],
        mode="single", world_frame="MediaPipe world landmarks", up_axis="-y",
        start_unix=0.0, start_iso="2026-01-01T00:00:00+00:00"))
    return folder


def test_a_session_of_unknown_frame_size_has_no_default_intrinsics(capsys, tmp_path):
    folder = _session(tmp_path / "s", width=0, height=0)
    rc, line = _run(capsys, "process", str(folder))
    assert rc == 2 and "frame size unknown (0x0)" in line and "intrinsics" in line


def test_intrinsics_without_the_source_s_camera_are_refused(capsys, tmp_path):
    folder = _session(tmp_path / "s")
    from iaso.rig import Camera, Rig

    K = np.array([[500.0, 0, 320], [0, 500, 240], [0, 0, 1]])
    path = tmp_path / "two.toml"
    save_rig(Rig([Camera("a", (640, 480), K), Camera("b", (640, 480), K)]), path)
    rc, line = _run(capsys, "process", str(folder), "--intrinsics", str(path))
    assert rc == 2 and "none is called 'cam0'" in line and "--intrinsics-camera" in line
    rc, line = _run(capsys, "process", str(folder), "--intrinsics", str(path),
                    "--intrinsics-camera", "a", "--fov-deg", "60")
    assert rc == 2 and "not allowed with argument" in line


def test_intrinsics_of_another_frame_size_are_refused(capsys, tmp_path):
    folder = _session(tmp_path / "s", 1280, 720)
    from iaso.rig import Camera, Rig

    path = tmp_path / "one.toml"
    save_rig(Rig([Camera("c", (640, 480), np.array([[500.0, 0, 320], [0, 500, 240],
                                                    [0, 0, 1]]))]), path)
    rc, line = _run(capsys, "process", str(folder), "--intrinsics", str(path))
    assert rc == 2 and "frames are 1280x720 but calibration camera c expects 640x480" in line


def test_a_height_that_is_not_a_person_s_or_for_a_calibrated_take_is_refused(capsys, tmp_path):
    folder = _session(tmp_path / "s")
    rc, line = _run(capsys, "process", str(folder), "--height-m", "172")
    assert rc == 2 and "--height-m: a person's height in metres between 0.5 and 2.5" in line
    rc, line = _run(capsys, "process", str(folder), "--height-m", "-1.7")
    assert rc == 2 and "--height-m" in line
    two = tmp_path / "two"
    two.mkdir()
    for cam in (0, 1):
        (two / f"cam{cam}.mp4").write_bytes(b"")
    write_session_info(two, SessionInfo(
        sources=[SourceInfo(i, f"cam{i}", "video", "x.mp4", 30.0, 640, 480) for i in (0, 1)],
        mode="multi", world_frame="calibrated", up_axis="+z", start_unix=0.0,
        start_iso="2026-01-01T00:00:00+00:00"))
    rc, line = _run(capsys, "process", str(two), "--height-m", "1.72")
    assert rc == 2 and "--height-m is for a single-camera session" in line
    assert json.loads((folder / "session.json").read_text())["settings"] == {}  # unchanged


def test_iaso_record_refuses_a_height_it_cannot_use_before_anything_is_recorded(capsys,
                                                                                 tmp_path, demo):
    out = tmp_path / "take"
    clip = str(demo / "videos" / "cam03.mp4")
    for extra, want in (
            (["--height-m", "172"], "--height-m: a person's height in metres between 0.5 and"),
            (["--height-m", "1.7", "--calibration", str(tmp_path / "rig.toml")],
             "--intrinsics/--fov-deg/--height-m are for a single camera"),
            (["--height-m", "1.7", "--hip-centred"],
             "the person's height (--height-m) scales a single camera's room frame")):
        rc, line = _run(capsys, "record", "--source", clip, "--out", str(out), *extra)
        assert rc == 2 and want in line, line
        assert not out.exists()


@pytest.mark.slow
def test_a_live_single_camera_take_is_scaled_to_the_person_s_height(demo, tmp_path):
    """``iaso record --height-m``: the live skeleton is the person's size (session.json keeps
    the height and the scale; ``iaso process`` then uses the same height)."""
    out = tmp_path / "take"
    assert main(["-q", "record", "--source", str(demo / "videos" / "cam03.mp4"), "--fov-deg",
                 "59", "--height-m", "1.67", "--max-frames", "30", "--no-video",
                 "--out", str(out)]) == 0
    info = json.loads((out / "session.json").read_text())
    assert info["settings"]["subject_height_m"] == 1.67
    scale = info["quality"]["monocular"]["height_scale"]
    assert 0.8 < scale < 1.2
