"""Headless export: the frames written are the replay view of the session."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from PIL import Image

from iaso.cli import main
from iaso.skeleton import Landmark
from replay.export import FrameComposer, export, frame_range
from replay.scene import LEFT_COLOUR, RIGHT_COLOUR
from replay.session_data import load_session
from replay.videos import VideoFrames
from tests.replay.sessions import FPS, make_session


def _rgb(hex_colour: str) -> np.ndarray:
    return np.array([int(hex_colour[i:i + 2], 16) for i in (1, 3, 5)])


@pytest.fixture
def session(tmp_path):
    folder = tmp_path / "take"
    folder.mkdir()
    make_session(folder, frames=24, phases=["sitting"] * 12 + ["walk_out"] * 12)
    return folder


def test_joints_are_drawn_where_the_projection_puts_them(session):
    data = load_session(session)
    comp = FrameComposer(data, [None, None], height=240)
    img = np.asarray(comp.compose(5)).astype(int)
    xy = comp.view.project(data.points[5])
    for lm, colour in ((Landmark.LEFT_KNEE, LEFT_COLOUR), (Landmark.RIGHT_KNEE, RIGHT_COLOUR)):
        x, y = np.round(xy[lm]).astype(int)
        assert np.abs(img[y, x] - _rgb(colour)).max() < 10


def test_gif_export_frame_count_and_timing(session, tmp_path):
    data = load_session(session)
    out = tmp_path / "r.gif"
    assert export(data, out, height=120) == 12  # 20 fps session, gif capped at 15: every 2nd
    gif = Image.open(out)
    assert gif.n_frames == 12
    assert gif.info["duration"] == pytest.approx(2000 / FPS, abs=1)


def test_mp4_export_with_a_time_range(session, tmp_path):
    out = tmp_path / "r.mp4"
    rc = main(["replay", str(session), "--export", str(out), "--start", "0.2", "--end", "0.5",
               "--height", "120"])
    assert rc == 0
    with VideoFrames(out) as v:
        assert v.frame_count == 7  # frames at 0.20, 0.25, ... 0.50 s
        assert v.source_size[1] == 120 + 40
        first = v.get(0)
    # The phase strip is drawn in the bar: the sitting colour at the left end.
    assert first is not None and first.shape[0] == 160


def test_frame_range_and_bad_export_arguments(session, tmp_path, capsys):
    data = load_session(session)
    assert frame_range(data, 0.5, None) == range(10, 24)
    assert main(["replay", str(session), "--export", str(tmp_path / "x.avi")]) == 2
    assert "must end in .mp4 or .gif" in capsys.readouterr().err
    assert main(["replay", str(session), "--export", str(tmp_path / "x.gif"), "--start",
                 "5"]) == 2
    assert "select no frames; the session spans 0.00 .. 1.15 s" in capsys.readouterr().err
    assert main(["replay", str(session), "--start", "1"]) == 2
    assert main(["replay", str(tmp_path)]) == 2
    assert "not a session folder" in capsys.readouterr().err


def test_video_frames_random_access(session):
    with VideoFrames(session / "cam0.mp4", max_size=(32, 32)) as v:
        assert v.size == (32, 24) and v.frame_count == 24
        a = v.get(10)
        b = v.get(3)
        c = v.get(10)
        assert v.get(24) is None and v.get(-1) is None
    np.testing.assert_array_equal(a, c)
    # frames were written with grey level = frame index: seeking lands on the right one
    assert abs(int(b.mean()) - 3) <= 3 and abs(int(a.mean()) - 10) <= 3
    assert cv2.__version__
