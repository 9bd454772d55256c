"""Board specs, the corner model, and printable boards that the detector finds at the
printed scale."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from calibration.boards import Board, parse_board, render_board, save_board
from calibration.detection import detect
from iaso.errors import UsageError


def test_chessboard_spec():
    b = parse_board("chessboard:9x6:25")
    assert (b.kind, b.corner_grid, b.square_m, b.n_corners) == ("chessboard", (9, 6), 0.025, 54)
    assert b.spec() == "chessboard:9x6:25" and not b.symmetric
    pts = b.object_points()
    assert pts.shape == (54, 3) and (pts[:, 2] == 0).all()
    np.testing.assert_allclose(pts[1] - pts[0], [0.025, 0, 0])  # along a row
    np.testing.assert_allclose(pts[9] - pts[0], [0, 0.025, 0])  # next row
    assert parse_board("chessboard:4x4:30").symmetric  # a half turn maps it onto itself
    assert parse_board("chessboard:7x5:30").symmetric


def test_charuco_spec_and_caliscope_toml(shared_data):
    b = parse_board("charuco:4x5:54:40.5:DICT_4X4_1000:inverted")
    assert (b.squares, b.corner_grid, b.inverted, b.dictionary) == ((4, 5), (3, 4), True,
                                                                    "DICT_4X4_1000")
    assert b.marker_m == pytest.approx(0.0405)
    assert parse_board(b.spec()) == b
    # caliscope's charuco.toml: 5.4 cm squares override, aruco_scale 0.75, inverted.
    assert parse_board(str(shared_data / "charuco_4cam" / "charuco.toml")) == b


@pytest.mark.parametrize("spec, message", [
    ("chess:9x6:25", "expected chessboard:COLSxROWS"),
    ("chessboard:9-6:25", "size must be COLSxROWS"),
    ("chessboard:9x6", "expected chessboard"),
    ("chessboard:2x6:25", "at least 3x3 inner corners"),
    ("chessboard:9x6:abc", "sizes must be millimetres"),
    ("charuco:4x5:54:60:DICT_4X4_1000", "smaller than the square"),
    ("charuco:4x5:54:40:4X4", "OpenCV name like DICT_4X4_1000"),
    ("charuco:4x5:54:40:DICT_4X4_1000:upside", "may only be 'inverted'"),
    ("missing_board.toml", "board file not found"),
])
def test_bad_board_specs(spec, message):
    with pytest.raises(UsageError, match=message):
        parse_board(spec)


@pytest.mark.parametrize("spec", ["chessboard:9x6:20", "charuco:5x7:30:22:DICT_4X4_1000",
                                  "charuco:4x5:54:40.5:DICT_4X4_1000:inverted"])
def test_rendered_board_is_found_at_true_scale(spec):
    board = parse_board(spec)
    dpi = 150
    image = render_board(board, dpi=dpi)
    det = detect(board, image)
    assert det is not None and det.n == board.n_corners
    # Adjacent corners are one square apart at the printed resolution.
    px = board.square_m / 0.0254 * dpi
    step = np.linalg.norm(det.corners_px[1] - det.corners_px[0])
    assert det.ids[1] - det.ids[0] == 1 and step == pytest.approx(px, rel=0.01)
    if board.kind == "chessboard":  # corner 0 is the printed top-left one
        assert (det.corners_px[0] < det.corners_px[-1]).all()


def test_saved_png_and_pdf_have_true_size(tmp_path):
    board = parse_board("charuco:4x5:54:40.5:DICT_4X4_1000:inverted")
    png = save_board(board, tmp_path / "b.png", dpi=200)
    with Image.open(png) as im:
        dpi = im.info["dpi"][0]
        pattern_px = 4 * round(0.054 / 0.0254 * 200)
        assert im.size[0] / dpi * 25.4 == pytest.approx(216 + 2 * 27, rel=0.01)  # + margins
        assert pattern_px / dpi * 25.4 == pytest.approx(216, rel=1e-4)  # PNG stores px/m
    pdf = save_board(board, tmp_path / "b.pdf", dpi=200)
    media = next(ln for ln in pdf.read_bytes().split(b"\n") if b"MediaBox" in ln)
    width_pt = float(media.split(b"[")[1].split()[2])
    assert width_pt / 72 * 25.4 == pytest.approx(270, rel=1e-3)  # 216 mm + two 27 mm margins
    with pytest.raises(UsageError, match=r"must end in \.png or \.pdf"):
        save_board(board, tmp_path / "b.jpg")


def test_board_is_frozen_and_checked():
    with pytest.raises(UsageError, match="board kind"):
        Board("circles", 4, 5, 0.02)
