"""The real Tk app under Xvfb: record two demo videos, stop, replay, step, scrub, look."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from app.main import App
from iaso import csvio
from iaso.session import read_session_info
from iaso.skeleton import Landmark
from replay.scene import LEFT_COLOUR, RIGHT_COLOUR
from replay.session_data import load_session
from tests.app.conftest import pump

pytestmark = pytest.mark.slow
FRAMES = 40


def _rgb(hex_colour: str) -> np.ndarray:
    return np.array([int(hex_colour[i:i + 2], 16) for i in (1, 3, 5)])


def _screenshot(display: str, path: Path, widget=None):
    from PIL import ImageGrab

    img = ImageGrab.grab(xdisplay=display)
    if widget is not None:
        top = widget.winfo_toplevel()
        x, y = top.winfo_rootx(), top.winfo_rooty()
        img = img.crop((x, y, x + top.winfo_width(), y + top.winfo_height()))
    img.save(path)
    return img


def _keep_screenshot(path: Path) -> None:
    """With IASO_SCREENSHOTS=DIR the screenshots are also kept there (docs/screenshots)."""
    target = os.environ.get("IASO_SCREENSHOTS")
    if target:
        shutil.copy(path, Path(target) / path.name)


def _assert_drawn_as_projected(win, points):
    drawn = win.stick.joint_centres()
    expected = win.stick.view.project(points)
    visible = np.isfinite(points).all(axis=1)
    assert visible.sum() >= 20
    np.testing.assert_array_equal(np.isfinite(drawn).all(axis=1), visible)
    np.testing.assert_allclose(drawn[visible], expected[visible], atol=0.01)


def _record(app, root, demo, rig, folder_name):
    app.sources.add_spec(str(demo / "videos" / "cam01.mp4"))
    app.sources.add_spec(str(demo / "videos" / "cam02.mp4"))
    app.sources.set_calibration(rig)
    app.recorder.max_frames_var.set(FRAMES)
    app.recorder.name_var.set(folder_name)
    app.recorder.button.invoke()
    assert app.recorder.recording
    seen = []

    def finished():
        job = app.recorder.job
        if job.status():
            seen.append([c.processed for c in job.status()])
        return job.done and app.recorder.button.cget("text") == "Start recording"

    assert pump(root, finished, timeout_s=240), "recording did not finish"
    return seen


def test_record_stop_replay_step_and_scrub(tk_root, xdisplay, demo, demo_rig_file, tmp_path):
    root = tk_root
    app = App(root, tmp_path)
    seen = _record(app, root, demo, demo_rig_file, "take")
    folder = tmp_path / "take"
    # What was recorded: the frame count on disk, in the status table and the status bar.
    info = read_session_info(folder)
    assert info.status == "stopped" and info.frames_3d == FRAMES  # the frame limit
    assert len(csvio.read_pose3d(folder / "pose3d.csv")) == FRAMES
    assert [s.frames for s in info.sources] == [FRAMES, FRAMES]
    assert int(app.recorder.table.item("cam0", "values")[0]) == FRAMES
    assert f"{FRAMES} frames" in app.status.cget("text")
    assert seen and app.preview.shown >= 1  # the live preview ran during the take
    assert app.preview.stick is not None  # and the live 3D view
    shot = tmp_path / "app.png"
    _screenshot(xdisplay, shot, root)
    _keep_screenshot(shot)

    # The new take is selected in the recordings list: open it in the replay.
    app.notebook.select(1)
    assert app.sessions.selected() == folder
    pump(root, timeout_s=0.3)
    shot = tmp_path / "app_recordings.png"
    _screenshot(xdisplay, shot, root)
    _keep_screenshot(shot)
    app.sessions.open_button.invoke()
    win = app.replays[-1]
    win.master.geometry("+0+0")
    pump(root, timeout_s=0.5)
    data = load_session(folder)
    assert win.timeline.index == 0
    _assert_drawn_as_projected(win, data.points[0])

    # Keyboard: real key presses through the X server.
    win.master.focus_force()
    pump(root, timeout_s=0.3)
    for key, expected in (("Right", 1), ("Right", 2), ("Left", 1), ("End", FRAMES - 1),
                          ("Home", 0)):
        win.master.event_generate(f"<{key}>")
        pump(root, timeout_s=0.05)
        assert win.timeline.index == expected, key
    _assert_drawn_as_projected(win, data.points[0])

    # Buttons, slider, and a click on the timeline jump to frames.
    win.buttons["1 >"].invoke()
    assert win.timeline.index == 1
    win.slider.set(17)
    pump(root, timeout_s=0.2)
    assert win.timeline.index == 17
    assert win.time_label.cget("text").startswith(f"frame {int(data.frame[17])} ")
    _assert_drawn_as_projected(win, data.points[17])
    width = win.timeline_canvas.winfo_width()
    win.timeline_canvas.event_generate("<ButtonPress-1>", x=int(width * 0.75), y=5)
    pump(root, timeout_s=0.1)
    assert win.timeline.index == round(int(width * 0.75) / width * (FRAMES - 1))
    win.seek_frame(25)

    # Rotate with the mouse and zoom with the wheel: the drawing follows the new view.
    az = win.stick.view.azimuth_deg
    c = win.stick.canvas
    c.event_generate("<ButtonPress-1>", x=200, y=200)
    c.event_generate("<B1-Motion>", x=250, y=210)
    c.event_generate("<ButtonRelease-1>", x=250, y=210)
    c.event_generate("<Button-4>", x=250, y=210)
    pump(root, timeout_s=0.1)
    assert win.stick.view.azimuth_deg == pytest.approx(az - 50 * 0.4)
    assert win.stick.view.zoom == pytest.approx(1.1)
    _assert_drawn_as_projected(win, data.points[25])

    # Playback at 4x reaches the end by itself.
    win.set_speed(4.0)
    win.home()
    win.master.event_generate("<space>")
    assert win.timeline.playing
    assert pump(root, lambda: not win.timeline.playing, timeout_s=10)
    assert win.timeline.index == FRAMES - 1

    # Look at it: the screenshot shows the knees in their side colours where projected.
    win.seek_frame(25)
    pump(root, timeout_s=0.3)
    shot = tmp_path / "replay.png"
    img = np.asarray(_screenshot(xdisplay, shot, win.stick.canvas)).astype(int)
    _keep_screenshot(shot)
    xy = win.stick.view.project(data.points[25])
    ox = win.stick.canvas.winfo_rootx() - win.master.winfo_rootx()
    oy = win.stick.canvas.winfo_rooty() - win.master.winfo_rooty()
    for lm, colour in ((Landmark.LEFT_KNEE, LEFT_COLOUR), (Landmark.RIGHT_KNEE, RIGHT_COLOUR)):
        x, y = np.round(xy[lm]).astype(int)
        assert np.abs(img[oy + y, ox + x] - _rgb(colour)).max() < 12, lm.name
    app.close()
    pump(root, timeout_s=0.5)
    assert app.closed


@pytest.mark.skipif(shutil.which("xdotool") is None, reason="xdotool not installed")
def test_keyboard_through_xdotool(tk_root, xdisplay, tmp_path):
    """Key presses typed into the X server (not synthesised in Tk) step the replay."""
    from replay.window import ReplayWindow
    from tests.replay.sessions import make_session

    folder = tmp_path / "s"
    folder.mkdir()
    make_session(folder, frames=10)
    win = ReplayWindow(tk_root, load_session(folder))
    pump(tk_root, timeout_s=0.3)
    tk_root.focus_force()
    pump(tk_root, timeout_s=0.2)
    wid = str(tk_root.winfo_id())
    for key in ("Right", "Right", "Right", "Left"):
        subprocess.run(["xdotool", "key", "--window", wid, key], check=True,
                       env={**os.environ, "DISPLAY": xdisplay})
        pump(tk_root, timeout_s=0.1)
    assert win.timeline.index == 2
    subprocess.run(["xdotool", "key", "End"], check=True, env={**os.environ,
                                                              "DISPLAY": xdisplay})
    pump(tk_root, timeout_s=0.2)
    assert win.timeline.index == 9


def test_one_camera_is_a_first_class_choice(tk_root, xdisplay, demo, tmp_path):
    """Single camera (no calibration): the lens choice, the person's height and what to
    trust are shown; the take is in its room frame (z up), scaled to the height given, said
    in session.json and the status line."""
    from app.sources_panel import SINGLE_CAMERA_TRUST

    root = tk_root
    app = App(root, tmp_path)
    app.sources.add_spec(str(demo / "videos" / "cam03.mp4"))
    assert app.sources.single_var.get()  # one camera is the default
    app.sources.fov_var.set(59.0)  # the demo's portrait frames, across their 1920 px
    app.sources.height_var.set("1,67")  # a comma is read as the decimal point
    app.recorder.max_frames_var.set(FRAMES)
    app.recorder.name_var.set("one")
    pump(root, timeout_s=0.3)
    assert app.sources.single.winfo_ismapped()
    labels = [w.cget("text") for w in app.sources.single.winfo_children()
              if w.winfo_class() == "TLabel"]
    assert SINGLE_CAMERA_TRUST in labels
    app.recorder.button.invoke()
    assert pump(root, lambda: app.recorder.job.done and app.recorder.button.cget("text")
                == "Start recording", timeout_s=240), "recording did not finish"
    info = read_session_info(tmp_path / "one")
    assert info.mode == "single" and info.up_axis == "+z"
    assert info.world_frame.startswith("room frame from one camera")
    assert info.settings["intrinsics"]["assumed"] and "59 deg" in info.settings["intrinsics"][
        "source"]
    assert "intrinsics are assumed" in app.status.cget("text")
    assert info.settings["subject_height_m"] == 1.67
    assert 0.8 < info.quality["monocular"]["height_scale"] < 1.2
    shot = tmp_path / "app_single_camera.png"
    _screenshot(xdisplay, shot, root)
    _keep_screenshot(shot)
    app.sources.single_var.set(False)
    app.sources._single_changed()
    pump(root, timeout_s=0.2)
    assert not app.sources.single.winfo_ismapped()
    app.close()
    pump(root, timeout_s=0.5)
