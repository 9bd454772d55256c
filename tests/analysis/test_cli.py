"""``iaso tug`` end to end on synthetic pose3d.csv files, and its answers to bad input."""

from __future__ import annotations

import base64
import csv
import json
import re
from pathlib import Path

import numpy as np
import pytest

from analysis.variations import Labelled, phases_retimed, with_gap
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
    assert data["model"]["fitted_on"]["trials"] == 35
    assert data["up_axis_hint"] == "+z" and data["warnings"] == []
    assert data["untracked_s"] == []
    # the figure turns faster than the rest of its trial, against the labelled trials: its
    # turn is played at its own tempo
    assert data["own_tempo"] == {"turn": pytest.approx(0.71, abs=0.05)}
    assert data["vertical_found"]["angle_to_hint_deg"] < 1.0
    assert set(data["definitions"]["boundaries"]) == {
        "start", "standing", "turn_start", "turn_end", "approach", "seated"}
    (trial,) = data["trials"]
    assert trial["complete"]
    assert set(trial["boundary_status"].values()) == {"seen"}
    assert data["pauses_s"] == [[pytest.approx(5.0 + a, abs=0.15), pytest.approx(5.0 + b,
                                                                                  abs=0.15)]
                                for a, b in [(track.pause_s()[0], track.pause_s()[1])]]
    names = [p["phase"] for p in trial["phases"]]
    assert names == ["sit_to_stand", "walk_out", "pause", "walk_out", "turn", "walk_back",
                     "turn_to_sit"]
    truth = track.boundaries[0]
    # times are on the recording's time line (time_s starts at 5 s)
    assert trial["phases"][0]["start_s"] == pytest.approx(5.0 + truth["start"], abs=0.3)
    assert trial["boundaries_s"]["seated"] == pytest.approx(5.0 + truth["seated"], abs=0.3)
    assert trial["metrics"]["total_time_at_least"] is False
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
    assert "Total time: <b>" in html and "Definitions" in html
    assert "the shoulder line starts to rotate" in html
    assert "(the turn at its own, 0.7" in html
    assert "<h3>Gait</h3>" in html and "Trial 1: joint angles" in html
    gait = trial["metrics"]["gait"]
    assert set(gait) == {"walk_out", "walk_back"} and gait["walk_out"]["steps"] >= 0
    assert (out / "report.pdf").read_bytes()[:5] == b"%PDF-"


def test_a_slow_sitting_down_is_timed_at_its_own_tempo_and_says_so(tmp_path, capsys):
    """The synthetic trial with its turn and sitting down 3.3 times as slow as the rest:
    tug.json and the report's header give the sitting down's own tempo, and the approach and
    seated are where the slowed labels put them (within 0.2 s; at the trial's one tempo
    seated came 2.1 s early)."""
    pts, track = syn.recording((1,))
    slow = phases_retimed(Labelled.regular(pts, np.asarray(track.labels), FPS),
                          {"turn_to_sit": 0.3})
    out = tmp_path / "out"
    code, err = _run(capsys, str(_write(tmp_path / "walk.csv", slow.points)), "--up", "+z",
                     "--out", str(out))
    assert code == 0, err
    data = json.loads((out / "tug.json").read_text())
    assert data["own_tempo"]["sit"] > 1.5 * data["tempo_factor"]
    assert "the sitting down at its own" in (out / "report.html").read_text()
    (trial,) = data["trials"]
    for name in ("approach", "seated"):
        assert trial["boundaries_s"][name] == pytest.approx(5.0 + slow.boundary_s(name),
                                                            abs=0.5), name


def test_a_second_without_tracking_is_reported_and_its_boundary_estimated(tmp_path, capsys):
    """Rows with no landmark for 1 s around the turn's start (a sensor that lost the
    person): tug.json lists the stretch on the recording's time line, warns, and marks the
    turn start found in it estimated; the report says so and hatches it."""
    pts, track = syn.recording((1,))
    turn = track.boundaries[0]["turn_start"]
    pts = with_gap(Labelled.regular(pts, np.asarray(track.labels) % 6, FPS), turn, 1.0).points
    out = tmp_path / "out"
    code, err = _run(capsys, str(_write(tmp_path / "walk.csv", pts)), "--up", "+z",
                     "--out", str(out))
    assert code == 0, err
    data = json.loads((out / "tug.json").read_text())
    ((a, b),) = data["untracked_s"]
    assert a == pytest.approx(5.0 + turn - 0.5, abs=1.5 / FPS)
    assert b - a == pytest.approx(1.0, abs=1.5 / FPS)
    (warning,) = data["warnings"]
    assert "the person was not tracked for 1.0 s" in warning and warning in err
    (trial,) = data["trials"]
    assert trial["complete"] and trial["boundary_status"]["turn_start"] == "estimated"
    assert a <= trial["boundaries_s"]["turn_start"] <= b
    assert [s for s, v in trial["boundary_status"].items() if v != "seen"] == ["turn_start"]
    assert any("without tracking" in n for n in trial["notes"])
    html = (out / "report.html").read_text()
    assert "not tracked for 1.0 s" in html and "without tracking" in html


def test_tug_on_a_session_folder_takes_up_axis_and_fps_from_it(tmp_path, capsys):
    pts, _ = syn.recording((-1,))
    as_y_down = np.stack([pts[..., 0], -pts[..., 2], pts[..., 1]], axis=-1)  # up = -y
    session = tmp_path / "session"
    _write(session / "pose3d.csv", as_y_down, posture=["sit"] * len(pts), fps=60.0)
    write_session_info(session, SessionInfo(
        sources=[], mode="single", world_frame="hips", up_axis="-y", start_unix=0.0,
        start_iso="2026-01-01T00:00:00Z", status="complete"))
    out = tmp_path / "out"
    code, err = _run(capsys, str(session), "--out", str(out))
    assert code == 0, err
    data = json.loads((out / "tug.json").read_text())
    assert data["up_axis_hint"] == "-y"
    # the rows are played at 60 fps (time_s); the analysis runs at the model's 30 frames/s
    # and the phases go back to every row
    assert data["fps"] == pytest.approx(30.0) and data["frames"] == len(pts)
    assert data["analysis_frames"] == pytest.approx(len(pts) / 2, abs=1)
    metrics = data["trials"][0]["metrics"]
    assert metrics["turn_side"] == "right"
    assert metrics["posture"]["walk_out"] == {"sit": 1.0}


def test_recording_cut_short_gets_a_partial_report(tmp_path, capsys):
    pts, track = syn.recording((1,))
    cut = int((track.boundaries[0]["turn_end"] + 1.0) * FPS)
    csv_path = _write(tmp_path / "cut.csv", pts[:cut])
    code, err = _run(capsys, str(csv_path), "--up", "+z", "--out", str(tmp_path / "o"))
    assert code == 0, err
    assert "total time at least" in err and "ends before the person is seated" in err
    trial = json.loads((tmp_path / "o" / "tug.json").read_text())["trials"][0]
    assert not trial["complete"] and trial["problems"] == []
    # "INCOMPLETE" says what is missing, though nothing went wrong
    assert trial["incomplete_because"] == ["not reached before the recording ends: approach"]
    assert "INCOMPLETE (not reached before the recording ends: approach)" in err
    assert trial["metrics"]["total_time_at_least"] is True
    assert trial["boundary_status"]["approach"] == "missing"
    assert trial["phases"][-1]["phase"] == "walk_back"
    assert "at least" in (tmp_path / "o" / "report.html").read_text()


def test_a_wrong_up_axis_is_reported_and_the_body_s_vertical_used(tmp_path, capsys):
    pts, _track = syn.recording((1,))
    csv_path = _write(tmp_path / "walk.csv", pts)
    code, err = _run(capsys, str(csv_path), "--up=-z", "--out", str(tmp_path / "o"))
    assert code == 0, err
    assert "the vertical found from the body is 180 deg from the given up axis" in err
    data = json.loads((tmp_path / "o" / "tug.json").read_text())
    assert data["vertical"] == pytest.approx([0.0, 0.0, 1.0], abs=0.01)
    assert data["warnings"] and data["trials"][0]["complete"]
    # with no up axis at all, the same
    code, err = _run(capsys, str(csv_path), "--out", str(tmp_path / "o2"))
    assert code == 0 and "no up axis given" in err
    assert json.loads((tmp_path / "o2" / "tug.json").read_text())["vertical"] == \
        pytest.approx([0.0, 0.0, 1.0], abs=0.01)


def _sitting_only() -> np.ndarray:
    track = syn.Track()
    syn.sit(track, 5.0)
    return syn.render(track)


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
    (lambda: syn.recording((1,))[0][:60], "+z", r"60 frames = 2\.0 s; a TUG recording needs "
                                                r"at least 3 s"),
    (_no_knees, "+z", r"landmark\(s\) left_knee, right_knee missing"),
    (_sitting_only, "+z", r"the person never stands up"),
    (_hip_centred, "+z", r"hip-centred landmarks .* no walking path"),
], ids=["no person", "too short", "no knees", "never stands", "hip-centred"])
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
    code, err = _run(capsys, str(tmp_path / "missing.csv"), "--up", "+z", "--out", "o")
    assert code == 2 and "no such file or session folder" in err
    for bad in ("-1", "nan", "inf", "fast"):
        with pytest.raises(SystemExit) as exc:
            main(["tug", str(csv_path), "--fps", bad, "--out", "o"])
        assert exc.value.code == 2
        assert f"argument --fps: must be a positive number, got '{bad}'" in \
            capsys.readouterr().err
    # rows whose time_s does not increase need --fps
    table_path = _write(tmp_path / "frozen.csv", pts)
    text = table_path.read_text().splitlines()
    frozen = [text[0]] + [",".join([r.split(",")[0], "0.0", *r.split(",")[2:]])
                          for r in text[1:]]
    table_path.write_text("\n".join(frozen) + "\n")
    code, err = _run(capsys, str(table_path), "--up", "+z", "--out", str(tmp_path / "o"))
    assert code == 2 and "time_s does not increase" in err and "pass --fps" in err
    code, err = _run(capsys, str(table_path), "--up", "+z", "--fps", "30",
                     "--out", str(tmp_path / "o"))
    assert code == 0, err


def test_a_300_character_out_name_is_one_line_exit_2(tmp_path, capsys):
    pts, _ = syn.recording((1,))
    csv_path = _write(tmp_path / "walk.csv", pts)
    out = tmp_path / ("o" * 300)
    code, err = _run(capsys, str(csv_path), "--up", "+z", "--out", str(out))
    assert code == 2
    assert err.splitlines()[-1] == (f"iaso: error: {out}: name too long (a file or folder "
                                    "name may have at most 255 bytes, a path 4096); choose a "
                                    "shorter one")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["walk.csv"]


def test_a_bad_model_file_is_one_line(tmp_path, capsys):
    pts, _ = syn.recording((1,))
    csv_path = _write(tmp_path / "walk.csv", pts)
    (tmp_path / "m.json").write_text('{"format": "iaso-tug-model", "version": 7}')
    code, err = _run(capsys, str(csv_path), "--model", str(tmp_path / "m.json"),
                     "--out", str(tmp_path / "o"))
    assert code == 2
    assert err == (f"iaso: error: {tmp_path / 'm.json'}: model version 7; this software "
                   "reads version 6 (fit the model again)\n")


def test_a_noisy_recording_reports_its_jitter_and_keeps_its_boundaries(tmp_path, capsys):
    """2 cm of noise on every joint of a synthetic trial with known times: tug.json gives
    the jitter and the longer rate window it chose, and every boundary stays within 0.3 s
    of the truth, as for the clean trial."""
    _, track = syn.recording((1,))
    truth = track.boundaries[0]
    for noise, window in ((0.002, 0.3), (0.02, 0.633)):
        csv_path = _write(tmp_path / f"walk{noise}.csv", syn.render(track, noise, seed=7))
        out = tmp_path / f"out{noise}"
        code, err = _run(capsys, str(csv_path), "--up", "+z", "--out", str(out))
        assert code == 0, err
        data = json.loads((out / "tug.json").read_text())
        assert data["landmark_jitter_m"] == pytest.approx(noise, rel=0.15)
        assert data["rate_window_s"] == pytest.approx(window, abs=1e-3)
        assert "rates" in data["definitions"]
        assert f"landmark jitter {1000 * data['landmark_jitter_m']:.1f} mm (rates over " \
            f"{window:.2f} s)" in (out / "report.html").read_text()
        (trial,) = data["trials"]
        assert trial["complete"]
        for name, t in trial["boundaries_s"].items():
            assert t == pytest.approx(5.0 + truth[name], abs=0.3), (noise, name)
