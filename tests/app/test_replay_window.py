"""The replay window on a display: pictures in sync by time, missing frames, speed box."""

from __future__ import annotations

import numpy as np

from replay.session_data import load_session
from replay.window import ReplayWindow
from tests.app.conftest import pump
from tests.replay.sessions import make_session


def _centre_grey(win, cam: int) -> int:
    photo = win._photos[cam]._PhotoImage__photo  # the Tk photo inside PIL's wrapper
    # 12 px below the centre: clear of the test skeleton, drawn along the middle row
    r, g, b = photo.get(photo.width() // 2, photo.height() // 2 + 12)
    return round((r + g + b) / 3)


def test_camera_pictures_follow_the_3d_frame_by_time(tk_root, tmp_path):
    # Every picture's grey level is 40 * camera + frame; camera 1 lost frames 2, 5 and 8.
    make_session(tmp_path, frames=10, drop_every=3)
    win = ReplayWindow(tk_root, load_session(tmp_path))
    for index, expected in ((4, (4, 44)), (7, (7, 47)), (0, (0, 40))):
        win.seek_frame(index)
        pump(tk_root, timeout_s=0.1)
        assert abs(_centre_grey(win, 0) - expected[0]) <= 3
        assert abs(_centre_grey(win, 1) - expected[1]) <= 3
    win.seek_frame(5)  # camera 1 has no picture at 0.25 s: the panel says so
    pump(tk_root, timeout_s=0.1)
    assert abs(_centre_grey(win, 0) - 5) <= 3
    assert _centre_grey(win, 1) == 0x20


def test_speed_box_and_single_camera_session(tk_root, tmp_path):
    make_session(tmp_path, frames=6, cameras=1)
    win = ReplayWindow(tk_root, load_session(tmp_path))
    win.set_speed(0.25)
    assert win.speed_var.get() == "0.25x" and win.timeline.speed == 0.25
    win.set_speed(9)
    assert win.speed_var.get() == "4x"
    assert len(win._photos) == 1
    win.end()
    pump(tk_root, timeout_s=0.1)
    assert win.time_label.cget("text").startswith("frame 5 / 5")
    assert win.posture_label.cget("text") == "posture: standing"
    win.close()
    assert win._closed and all(v is None or v._cap is None for v in win.videos)


def test_one_frame_and_no_landmarks_at_all(tk_root, tmp_path):
    from iaso.skeleton import Landmark

    make_session(tmp_path, frames=1, cameras=1, missing=tuple(Landmark))
    win = ReplayWindow(tk_root, load_session(tmp_path))
    win.toggle()
    pump(tk_root, timeout_s=0.1)
    assert win.timeline.index == 0 and not win.timeline.playing
    assert all(win.stick.canvas.itemcget(i, "state") == "hidden"
               for i in (*win.stick.joint_items, *win.stick.bone_items))
    assert np.isnan(win.stick.joint_centres()).all()
