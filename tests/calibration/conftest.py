"""Board detections on the real recordings, computed once per test session."""

from __future__ import annotations

import logging

import pytest

from calibration.boards import parse_board
from calibration.detection import detect_frames
from calibration.frames import FrameSource


def _detect(board, spec: str, step: int = 1):
    with FrameSource(spec, step=step) as src:
        return detect_frames(board, src, spec)


@pytest.fixture(scope="session")
def opencv_stereo(shared_data):
    """OpenCV's 9x6 stereo sample: (board, left detections, right detections)."""
    board = parse_board("chessboard:9x6:25")
    folder = shared_data / "opencv_stereo"
    return board, _detect(board, str(folder / "left*.jpg")), _detect(board, str(folder /
                                                                            "right*.jpg"))


@pytest.fixture(scope="session")
def charuco_4cam(shared_data):
    """caliscope's 4-camera ChArUco videos: (board, [detections per camera]), every second
    frame (6 fps video: neighbours are near-duplicates; the full set is measured by
    scripts/calibration_report.py)."""
    folder = shared_data / "charuco_4cam"
    board = parse_board(str(folder / "charuco.toml"))
    return board, [_detect(board, str(folder / "calibration" / "extrinsic" / f"cam_{i}.mp4"),
                           step=2) for i in range(4)]


@pytest.fixture(autouse=True)
def _restore_logging():
    """``iaso.cli.main`` configures the root logger on the test's captured stderr; undo it
    so later tests do not log into a closed stream."""
    root = logging.getLogger()
    handlers, level = list(root.handlers), root.level
    yield
    for h in root.handlers[:]:
        if h not in handlers:
            root.removeHandler(h)
    root.setLevel(level)
