"""Detection: consistent corner order, and a reason for every board not found."""

from __future__ import annotations

import logging

import cv2
import numpy as np
import pytest

from calibration.boards import parse_board, render_board
from calibration.detection import canonical_order, detect, detect_frames, diagnose
from calibration.frames import Frame, FrameSource, source_kind
from iaso.errors import BoardNotFoundError, CalibrationError, InputFileError


def _scene(board_spec: str, scale: float = 1.0, size=(1280, 720)):
    """The rendered board pasted, scaled, into a grey frame."""
    board = parse_board(board_spec)
    img = render_board(board, dpi=100)
    if scale != 1.0:
        img = cv2.resize(img, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
    frame = np.full((size[1], size[0]), 128, np.uint8)
    h, w = img.shape
    frame[40:40 + h, 60:60 + w] = img[:size[1] - 40, :size[0] - 60]
    return board, cv2.cvtColor(frame, cv2.COLOR_GRAY2BGR)


def test_corner_zero_is_the_same_physical_corner_after_a_half_turn():
    board, frame = _scene("chessboard:9x6:20", scale=0.8)
    a = detect(board, frame)
    b = detect(board, cv2.rotate(frame, cv2.ROTATE_180))
    h, w = frame.shape[:2]
    np.testing.assert_allclose(b.corners_px, np.array([w - 1, h - 1]) - a.corners_px, atol=0.2)


def test_mirrored_grid_order_is_made_clockwise():
    ij = np.stack(np.meshgrid(np.arange(5), np.arange(4)), -1).astype(float) * 30 + 100
    mirrored = ij[::-1]  # rows bottom-up: counter-clockwise in the image
    fixed = canonical_order(mirrored, None, symmetric=True)
    np.testing.assert_allclose(fixed, ij)


def test_symmetric_chessboard_is_warned(tmp_path, caplog):
    board, frame = _scene("chessboard:8x6:20", scale=0.8)
    cv2.imwrite(str(tmp_path / "a.png"), frame)
    with caplog.at_level(logging.WARNING), FrameSource(str(tmp_path)) as src:
        found = detect_frames(board, src, str(tmp_path))
    assert len(found.detections) == 1
    assert "orientation is ambiguous" in caplog.text


def test_wrong_corner_count_suggests_the_visible_one(shared_data, tmp_path):
    spec = str(shared_data / "opencv_stereo" / "left0[12].jpg")
    board = parse_board("chessboard:8x6:25")
    with FrameSource(spec) as src, pytest.raises(BoardNotFoundError) as err:
        detect_frames(board, src, spec)
    msg = str(err.value)
    assert "left02.jpg: wrong corner count" in msg and "at least 9x6" in msg
    assert "chessboard:9x6:25" in msg


def test_board_too_small_in_the_frame(tmp_path):
    board, frame = _scene("chessboard:9x6:20", scale=0.08)
    cv2.imwrite(str(tmp_path / "far.png"), frame)
    with FrameSource(str(tmp_path)) as src, pytest.raises(BoardNotFoundError,
                                                           match="board too small in the frame"):
        detect_frames(board, src, str(tmp_path))


def test_blank_image_has_no_contrast():
    board = parse_board("chessboard:9x6:20")
    assert "no contrast" in diagnose(board, np.full((480, 640, 3), 90, np.uint8))


def test_inverted_charuco_hint():
    plain, frame = _scene("charuco:5x7:30:22:DICT_4X4_1000", scale=0.5)
    assert detect(plain, frame) is not None
    inverted = parse_board("charuco:5x7:30:22:DICT_4X4_1000:inverted")
    assert detect(inverted, frame) is None
    assert "remove ':inverted'" in diagnose(inverted, frame)
    _, inv_frame = _scene("charuco:5x7:30:22:DICT_4X4_1000:inverted", scale=0.5)
    assert detect(inverted, inv_frame) is not None
    assert "add ':inverted'" in diagnose(plain, inv_frame)


def test_wrong_dictionary_hint():
    _, frame = _scene("charuco:5x7:30:22:DICT_5X5_100", scale=0.5)
    board = parse_board("charuco:5x7:30:22:DICT_6X6_250")
    assert detect(board, frame) is None
    assert "another dictionary (DICT_5X5_100)" in diagnose(board, frame)


def test_images_of_different_sizes(tmp_path):
    board, frame = _scene("chessboard:9x6:20", scale=0.8)
    cv2.imwrite(str(tmp_path / "a.png"), frame)
    cv2.imwrite(str(tmp_path / "b.png"), cv2.resize(frame, (640, 360)))
    with FrameSource(str(tmp_path)) as src, pytest.raises(  # the reader's own check
            InputFileError, match=r"b\.png: image is 640x360, expected 1280x720 like a\.png"):
        detect_frames(board, src, str(tmp_path))
    frames = [Frame(0, "a.png", frame), Frame(1, "b.png", cv2.resize(frame, (640, 360)))]
    with pytest.raises(CalibrationError, match=r"images of different sizes: a\.png is "
                                               r"1280x720 but b\.png is 640x360"):
        detect_frames(board, frames, str(tmp_path))


def test_sources(tmp_path):
    assert source_kind("0") == "device"
    with pytest.raises(InputFileError, match="no such file"):
        source_kind(str(tmp_path / "nothing.mp4"))
    with pytest.raises(InputFileError, match="no images"):
        list(FrameSource(str(tmp_path / "*.png")))
    (tmp_path / "bad.png").write_bytes(b"not a png")
    with pytest.raises(InputFileError, match="cannot be read as an image"):
        list(FrameSource(str(tmp_path)))
