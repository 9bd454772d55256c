"""The app at its edges: bad input, a source that vanishes, closing mid-take, TUG analysis."""

from __future__ import annotations

import time

import numpy as np
import pytest

from app.main import App
from app.sessions_panel import analysis_available, list_sessions
from iaso import csvio
from iaso.session import SessionInfo, read_session_info, write_session_info
from tests.app.conftest import pump
from tests.replay.sessions import make_session


def _dialog_texts(app) -> list[str]:
    return [d.message for d in app.status.dialogs if d.top.winfo_exists()]


def test_bad_sessions_are_reported_and_the_app_keeps_running(tk_root, tmp_path):
    app = App(tk_root, tmp_path)
    empty = tmp_path / "not_a_session"
    empty.mkdir()
    assert app.open_replay(empty) is None
    text = f"cannot replay: {empty}: not a session folder (no session.json)"
    assert app.status.cget("text") == text and _dialog_texts(app) == [text]

    broken = tmp_path / "broken"
    broken.mkdir()
    make_session(broken, frames=5)
    lines = (broken / "pose3d.csv").read_text().splitlines()
    lines[0] = "frame,time_s"  # header without landmarks
    (broken / "pose3d.csv").write_text("\n".join(lines) + "\n")
    assert app.open_replay(broken) is None
    assert f"{broken / 'pose3d.csv'}: no landmark columns found" in app.status.cget("text")

    no_video = tmp_path / "no_video"
    no_video.mkdir()
    make_session(no_video, frames=5)
    (no_video / "cam0.mp4").unlink()
    win = app.open_replay(no_video)
    assert win is not None
    assert f"{no_video / 'cam0.mp4'}: video missing" in app.status.cget("text")
    assert f"{no_video / 'cam0.mp4'}: video missing" in win.status.cget("text")
    win.step(2)
    assert win.timeline.index == 2  # the rest replays
    app.sessions.refresh()
    names = [app.sessions.table.item(i, "text") for i in app.sessions.table.get_children()]
    assert names == ["no_video", "broken"]  # newest name first, only session folders
    pump(tk_root, timeout_s=0.2)
    assert tk_root.winfo_exists()


def test_start_without_sources_or_with_a_bad_calibration(tk_root, tmp_path, demo):
    app = App(tk_root, tmp_path)
    app.recorder.button.invoke()
    assert "no sources" in app.status.cget("text") and not app.recorder.recording
    app.sources.add_spec(str(demo / "videos" / "cam01.mp4"))
    app.sources.set_calibration(tmp_path / "missing.toml")
    app.recorder.button.invoke()
    assert pump(tk_root, lambda: app.recorder.job.done, timeout_s=30)
    pump(tk_root, timeout_s=0.2)
    assert str(tmp_path / "missing.toml") in app.status.cget("text")
    assert app.status.cget("text").startswith("recording stopped:")
    assert app.recorder.button.cget("text") == "Start recording"


def test_scan_cameras_lists_only_cameras_that_open(tk_root, tmp_path):
    from app.sources_panel import device_indices, probe_cameras

    app = App(tk_root, tmp_path)
    app.sources.scan_button.invoke()
    assert pump(tk_root, lambda: app.sources.scan_button.instate(["!disabled"]), timeout_s=60)
    expected = probe_cameras()
    assert app.sources.specs() == [str(i) for i in expected]
    found = ", ".join(map(str, expected)) or "none"
    assert app.status.cget("text") == (f"cameras that open: {found} (of "
                                       f"{len(device_indices())} device nodes)")


@pytest.mark.slow
def test_a_source_that_vanishes_mid_preview(tk_root, tmp_path, image_folder):
    """The frames of an image source disappear while it is previewed: the take ends with a
    message naming the file, the session keeps what was recorded, the app keeps running."""
    import shutil

    source = tmp_path / "frames"
    shutil.copytree(image_folder, source)
    app = App(tk_root, tmp_path)
    app.sources.add_spec(str(source))
    app.recorder.realtime_var.set(True)
    app.recorder.name_var.set("take")
    app.recorder.button.invoke()
    assert pump(tk_root, lambda: app.preview.shown >= 3, timeout_s=60)
    files = sorted(source.iterdir())
    for f in files[150:]:
        f.unlink()
    assert pump(tk_root, lambda: app.recorder.job.done, timeout_s=60)
    pump(tk_root, timeout_s=0.3)
    msg = app.status.cget("text")
    assert msg.startswith("recording stopped: ") and f"{files[150]}: cannot be read" in msg
    assert any(f"{files[150]}" in t for t in _dialog_texts(app))
    info = read_session_info(tmp_path / "take")
    assert info.status == "failed" and info.frames_3d > 0
    assert len(csvio.read_pose3d(tmp_path / "take" / "pose3d.csv")) == info.frames_3d
    assert tk_root.winfo_exists()


@pytest.mark.slow
def test_stop_button_ends_the_take(tk_root, tmp_path, image_folder):
    app = App(tk_root, tmp_path)
    app.sources.add_spec(str(image_folder))
    app.recorder.realtime_var.set(True)
    app.recorder.name_var.set("take")
    app.recorder.button.invoke()
    assert app.recorder.button.cget("text") == "Stop recording"
    assert pump(tk_root, lambda: app.preview.shown >= 3, timeout_s=60)
    app.recorder.button.invoke()
    assert app.recorder.button.cget("text") == "Stopping…"
    assert pump(tk_root, lambda: app.recorder.button.cget("text") == "Start recording",
                timeout_s=30)
    info = read_session_info(tmp_path / "take")
    n = len(csvio.read_pose3d(tmp_path / "take" / "pose3d.csv"))
    assert info.status == "stopped" and 0 < n == info.frames_3d < 200
    assert app.status.cget("text").startswith(f"saved {tmp_path / 'take'}: {n} frames in ")
    assert app.preview.posture_var.get().startswith("posture: ")


@pytest.mark.slow
def test_closing_the_window_mid_take_stops_and_saves(tk_root, tmp_path, image_folder):
    app = App(tk_root, tmp_path)
    app.sources.add_spec(str(image_folder))
    app.recorder.realtime_var.set(True)  # 6.7 s at 30 fps: still running when we close
    app.recorder.name_var.set("take")
    app.recorder.button.invoke()
    assert pump(tk_root, lambda: app.preview.shown >= 2, timeout_s=60)
    t_close = time.monotonic()
    tk_root.tk.call(tk_root.protocol("WM_DELETE_WINDOW"))  # what the close button runs
    assert pump(tk_root, lambda: app.closed, timeout_s=30)
    assert time.monotonic() - t_close < 30
    info = read_session_info(tmp_path / "take")
    assert info.status == "stopped"
    table = csvio.read_pose3d(tmp_path / "take" / "pose3d.csv")
    assert 0 < len(table) == info.frames_3d < 200
    assert info.sources[0].frames >= len(table)


@pytest.fixture
def kinect_session(shared_data, tmp_path):
    """A real labelled TUG trial (Kinect v2) as a 3D-only session folder."""
    from iaso.kinect import load_kinect_trials

    trial = load_kinect_trials(shared_data / "tug_kinect_dev" / "tug_kinect_dev.npz")[0]
    folder = tmp_path / "kinect_tug"
    folder.mkdir()
    n = len(trial.points)
    table = csvio.Pose3DTable.empty_like(n)
    table.time_s = np.arange(n) / trial.fps
    table.points = trial.points
    csvio.write_pose3d(folder / "pose3d.csv", table)
    write_session_info(folder, SessionInfo(sources=[], mode="single", world_frame="kinect v2",
                                           up_axis="+y", start_unix=0.0,
                                           start_iso="2020-01-01T00:00:00+00:00",
                                           status="complete", frames_3d=n,
                                           duration_s=n / trial.fps))
    return folder, trial


@pytest.mark.skipif(not analysis_available(), reason="the analysis package is not installed")
def test_analyse_then_replay_shows_the_phases(tk_root, tmp_path, kinect_session, xdisplay):
    folder, trial = kinect_session
    app = App(tk_root, tmp_path)
    app.notebook.select(1)
    app.sessions.select(folder)
    assert app.sessions.analyse_button.instate(["!disabled"])
    app.sessions.analyse_button.invoke()
    assert pump(tk_root, lambda: (folder / "tug_phases.csv").is_file()
                and app.sessions.analyse_button.instate(["!disabled"]), timeout_s=60)
    assert app.status.cget("text").startswith("TUG analysis written to")
    app.sessions.open_button.invoke()
    win = app.replays[-1]
    win.master.geometry("900x640+0+0")
    pump(tk_root, timeout_s=0.5)
    names = {s.phase for s in win.spans}
    assert {"sitting", "sit_to_stand", "walk_out", "turn", "walk_back"} <= names
    # A click on the walk-back span of the timeline jumps into it.
    span = next(s for s in win.spans if s.phase == "walk_back")
    mid = (span.start + span.end) / 2
    x = win._x_of(mid)
    win.timeline_canvas.event_generate("<ButtonPress-1>", x=int(x), y=5)
    pump(tk_root, timeout_s=0.2)
    assert span.start <= win.timeline.index <= span.end
    assert "walk_back" in win.posture_label.cget("text")
    # The phase found agrees with the trial's own label there more often than not.
    labels = ("sitting", "sit_to_stand", "walk_out", "turn", "walk_back", "turn_to_sit")
    assert labels[int(trial.labels[win.timeline.index])] in ("walk_back", "turn")
    pump(tk_root, timeout_s=0.3)
    from PIL import ImageGrab

    shot = tmp_path / "replay_tug.png"
    top = win.master
    x0, y0 = top.winfo_rootx(), top.winfo_rooty()
    ImageGrab.grab(xdisplay=xdisplay).crop(
        (x0, y0, x0 + top.winfo_width(), y0 + top.winfo_height())).save(shot)
    import os
    import shutil

    if os.environ.get("IASO_SCREENSHOTS"):
        shutil.copy(shot, os.environ["IASO_SCREENSHOTS"])


@pytest.mark.slow
def test_process_offline_from_the_recordings_tab(tk_root, tmp_path, demo, demo_rig_file):
    """A two-camera take re-processed from the app: the pose model chosen is the one run
    (session.json says so, and the 2D landmarks are that model's), the table shows the
    session again, and a session without videos gets one clear message."""
    import json
    import shutil

    from capture.pose import estimate_video
    from iaso.cli import main
    from iaso.session import pose2d_name, video_name

    take = tmp_path / "take"
    assert main(["record", "--source", str(demo / "videos" / "cam01.mp4"), "--source",
                 str(demo / "videos" / "cam02.mp4"), "--calibration", str(demo_rig_file),
                 "--out", str(take), "--max-frames", "20", "--no-classify"]) == 0
    (take / "pose2d_cam0.csv").write_text("frame\n")  # spoilt, so the run must rewrite it
    app = App(tk_root, tmp_path)
    app.notebook.select(1)
    app.sessions.select(take)
    assert app.sessions.model_var.get() in ("full", "heavy")
    app.sessions.model_var.set("full")
    app.sessions.process_button.invoke()
    assert app.sessions.process_button.instate(["disabled"])
    assert pump(tk_root, lambda: app.sessions.process_button.instate(["!disabled"]),
                timeout_s=120)
    text = app.status.cget("text")
    assert text.startswith(f"processed {take}: 20 frames") and text.endswith("(pose model full)")
    info = json.loads((take / "session.json").read_text())
    assert info["quality"]["processed"]["pose_model"] == "full"
    got = csvio.read_pose2d(take / pose2d_name(0)).keypoints
    np.testing.assert_allclose(got, estimate_video(take / video_name(0)).keypoints, atol=1e-4)
    assert app.sessions.selected() == take
    row = app.sessions.table.item(app.sessions.table.selection()[0], "values")
    assert row[6] == "full"  # the processed column

    bare = tmp_path / "bare"
    bare.mkdir()
    shutil.copy(take / "session.json", bare)
    app.sessions.refresh(select=bare)
    app.sessions.process_button.invoke()
    assert pump(tk_root, lambda: app.sessions.process_button.instate(["!disabled"]),
                timeout_s=60)
    msg = f"{bare / 'cam0.mp4'}: raw video missing; cannot re-process this session"
    assert app.status.cget("text") == msg and _dialog_texts(app) == [msg]


@pytest.mark.slow
def test_export_for_sharing_blurs_the_faces_beside_the_session(tk_root, tmp_path, demo):
    """The Recordings tab's export writes the take's video with the face blurred into
    SESSION_faces_blurred (frame for frame, private), which is not listed as a session."""
    import stat

    from app.sessions_panel import shared_folder
    from iaso.cli import main
    from iaso.videofile import frames_rgb

    take = tmp_path / "take"
    assert main(["record", "--source", str(demo / "videos" / "cam01.mp4"), "--out", str(take),
                 "--max-frames", "20", "--no-classify", "-q"]) == 0
    app = App(tk_root, tmp_path)
    app.notebook.select(1)
    app.sessions.select(take)
    app.sessions.share_button.invoke()
    assert app.sessions.share_button.instate(["disabled"])
    assert pump(tk_root, lambda: app.sessions.share_button.instate(["!disabled"]),
                timeout_s=120)
    out = shared_folder(take)
    assert app.status.cget("text") == f"faces blurred: 1 videos in {out}"
    video = out / "cam0_faces_blurred.mp4"
    assert stat.S_IMODE(video.stat().st_mode) == 0o600
    blurred, source = frames_rgb(video), frames_rgb(take / "cam0.mp4")
    assert len(blurred) == len(source) == 20
    assert np.abs(blurred[10].astype(float) - source[10]).mean() > 0.5  # the face changed
    assert [p for p, _ in list_sessions(tmp_path)] == [take]
