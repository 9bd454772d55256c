"""``iaso tug`` end to end on synthetic pose3d.csv files, and its answers to bad input."""

from __future__ import annotations

import base64
import csv
import json
import re
from pathlib import Path

import numpy as np
import pytest

from iaso import __version__
from iaso.cli import main
from iaso.csvio import Pose3DTable, write_pose3d
from iaso.session import SessionInfo, write_session_info
from iaso.skeleton import Landmark
from tests.analysis import synthetic as syn

FPS = 30.0


def _write(path: Path, pts: np.ndarray, posture: list[str] | None = None,
           fps: float = FPS) -> Path:
    table = Pose3DTable.empty_like(len(pts))
    table.frame = np.arange(len(pts)) + 100
    table.time_s = np.arange(len(pts)) / fps + 5.0
    table.points = pts
    if posture is not None:
        table.extra["posture"] = posture
    path.parent.mkdir(parents=True, exist_ok=True)
    write_pose3d(path, table)
    return path


def _run(capsys, *argv: str) -> tuple[int, str]:
    code = main(["tug", *argv])
    return code, capsys.readouterr().err


def test_tug_on_a_bare_csv_writes_json_phases_and_report(tmp_path, capsys):
    pts, track = syn.recording((1,), pause_s=1.5)
    csv_path = _write(tmp_path / "walk.csv", pts)
    out = tmp_path / "out"
    code, err = _run(capsys, str(csv_path), "--up", "+z", "--out", str(out), "--pdf")
    assert code == 0, err
    data = json.loads((out / "tug.json").read_text())
    assert data["software"]["version"] == __version__
    assert data["input"] == str(csv_path)
    assert data["fps"] == pytest.approx(FPS)
    (trial,) = data["trials"]
    assert trial["complete"]
    names = [p["phase"] for p in trial["phases"]]
    assert names == ["sit_to_stand", "walk_out", "pause", "walk_out", "turn", "walk_back",
                     "turn_to_sit"]
    truth = track.boundaries[0]
    # times are on the recording's time line (time_s starts at 5 s)
    assert trial["phases"][0]["start_s"] == pytest.approx(5.0 + truth["start"], abs=0.2)
    assert trial["boundaries_s"]["seated"] == pytest.approx(5.0 + truth["seated"], abs=0.2)
    assert trial["metrics"]["turn_side"] == "left"
    assert trial["metrics"]["steps"] == {"walk_out": 4, "walk_back": 3}
    assert trial["chair_position_m"] == pytest.approx([0.0, 0.0, syn.SIT_H], abs=0.02)
    assert data["walk_direction"] == pytest.approx([1.0, 0.0, 0.0], abs=0.05)  # 3 deg
    assert data["vertical"] == pytest.approx([0.0, 0.0, 1.0], abs=0.01)
    with open(out / "tug_phases.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == len(pts)
    assert rows[0] == {"frame": "100", "time_s": "5.0000", "phase": "sitting"}
    assert {r["phase"] for r in rows} == {*names, "sitting"}
    html = (out / "report.html").read_text()
    pngs = re.findall(r"data:image/png;base64,([A-Za-z0-9+/=]+)", html)
    assert len(pngs) == 3 + 1  # and one joint-angle plot per trial
    assert all(base64.b64decode(p)[:8] == b"\x89PNG\r\n\x1a\n" for p in pngs)
    assert "turn peak velocity deg s" in html and "walk out" in html
    assert "<h3>Gait</h3>" in html and "Trial 1: joint angles" in html
    gait = trial["metrics"]["gait"]
    assert set(gait) == {"walk_out", "walk_back"} and gait["walk_out"]["steps"] >= 0
    assert (out / "report.pdf").read_bytes()[:5] == b"%PDF-"


def test_tug_on_a_session_folder_takes_up_axis_and_fps_from_it(tmp_path, capsys):
    pts, _ = syn.recording((-1,))
    as_y_down = np.stack([pts[..., 0], -pts[..., 2], pts[..., 1]], axis=-1)  # up = -y
    session = tmp_path / "session"
    _write(session / "pose3d.csv", as_y_down, posture=["sit"] * len(pts), fps=60.0)
    write_session_info(session, SessionInfo(
        sources=[], mode="single", world_frame="hips", up_axis="-y", start_unix=0.0,
        start_iso="2026-01-01T00:00:00Z"))
    out = tmp_path / "out"
    code, err = _run(capsys, str(session), "--out", str(out))
    assert code == 0, err
    data = json.loads((out / "tug.json").read_text())
    assert data["up_axis"] == "-y"
    assert data["fps"] == pytest.approx(60.0)  # from time_s: the frames are played at 60 fps
    metrics = data["trials"][0]["metrics"]
    assert metrics["turn_side"] == "right"
    assert metrics["posture"]["walk_out"] == {"sit": 1.0}


def test_recording_cut_short_gets_a_partial_report(tmp_path, capsys):
    pts, track = syn.recording((1,))
    cut = int((track.boundaries[0]["turn_end"] + 1.0) * FPS)
    csv_path = _write(tmp_path / "cut.csv", pts[:cut])
    code, err = _run(capsys, str(csv_path), "--up", "+z", "--out", str(tmp_path / "o"))
    assert code == 0, err
    assert "INCOMPLETE" in err
    trial = json.loads((tmp_path / "o" / "tug.json").read_text())["trials"][0]
    assert not trial["complete"]
    assert trial["metrics"]["total_time_s"] is None
    assert trial["phases"][-1]["phase"] == "walk_back"
    assert (tmp_path / "o" / "report.html").is_file()


def _sitting_only() -> np.ndarray:
    track = syn.Track()
    syn.sit(track, 5.0)
    return syn.render(track)


def _starts_standing() -> np.ndarray:
    pts, track = syn.recording((1,))
    return pts[int((track.boundaries[0]["standing"] + 0.3) * FPS):]


def _no_knees() -> np.ndarray:
    pts, _ = syn.recording((1,))
    pts[:, [Landmark.LEFT_KNEE, Landmark.RIGHT_KNEE]] = np.nan
    return pts


def _hip_centred() -> np.ndarray:
    pts, _ = syn.recording((1,))
    hips = (pts[:, Landmark.LEFT_HIP] + pts[:, Landmark.RIGHT_HIP]) / 2
    return pts - hips[:, None, :]


@pytest.mark.parametrize(("make", "up", "message"), [
    (lambda: np.full((200, 33, 3), np.nan), "+z", r"no person in any of the 200 frames"),
    (lambda: syn.recording((1,))[0][:60], "+z", r"60 frames = 2\.0 s .* at least 3 s"),
    (_no_knees, "+z", r"landmark\(s\) left_knee, right_knee missing"),
    (lambda: syn.recording((1,))[0], "-z", r"head is 1\.\d+ m below the feet.*pass --up"),
    (_sitting_only, "+z", r"the person never stands up"),
    (_starts_standing, "+z", r"no sitting at the start"),
    (_hip_centred, "+z", r"hip-centred landmarks .* no walking path"),
], ids=["no person", "too short", "no knees", "upside down", "never stands", "no sitting",
        "hip-centred"])
def test_unusable_recordings_exit_2_with_a_clear_message(tmp_path, capsys, make, up, message):
    csv_path = _write(tmp_path / "bad.csv", make())
    code, err = _run(capsys, str(csv_path), f"--up={up}", "--out", str(tmp_path / "o"))
    assert code == 2
    assert err.startswith(f"iaso: error: {csv_path}: ")
    assert re.search(message, err), err
    assert not (tmp_path / "o" / "tug.json").exists()


def test_usage_errors(tmp_path, capsys):
    pts, _ = syn.recording((1,))
    csv_path = _write(tmp_path / "walk.csv", pts)
    code, err = _run(capsys, str(csv_path), "--out", str(tmp_path / "o"))
    assert code == 2 and "pass --up" in err
    code, err = _run(capsys, str(tmp_path / "missing.csv"), "--up", "+z", "--out", "o")
    assert code == 2 and "no such file or session folder" in err
    code, err = _run(capsys, str(csv_path), "--up", "+z", "--fps", "-1", "--out", "o")
    assert code == 2 and "--fps must be positive" in err
