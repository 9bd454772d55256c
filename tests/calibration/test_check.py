"""The calibration check: near zero on a rig that did not move, large on one that did."""

from __future__ import annotations

import numpy as np
import pytest

from calibration.check import check_calibration
from calibration.extrinsics import calibrate_extrinsics
from calibration.intrinsics import calibrate_intrinsics
from iaso.errors import CalibrationError
from iaso.rig import Camera, Rig
from tests.calibration.synthetic import CHESS, facing_pose, floor_rig, observe


def _views(rig, noise_px=0.2, seed=0):
    rng = np.random.default_rng(seed)
    poses = [facing_pose(rig, np.array([0.2, 0.1, 0.6]) + rng.uniform(-0.2, 0.2, 3),
                         tuple(rng.uniform(-20, 20, 2))) for _ in range(6)]
    return observe(rig, CHESS, poses, noise_px=noise_px, seed=seed)


def test_unmoved_rig_checks_out():
    rig = floor_rig(3)
    res = check_calibration(rig, CHESS, _views(rig))
    assert (res.rms_px < 0.3).all()  # triangulation absorbs part of the 0.2 px noise
    assert res.board_rms_mm < 1.0 and (res.rms_mm < 1.0).all()
    assert res.square_error_pct == pytest.approx(0.0, abs=0.2)


def test_moved_camera_is_seen():
    rig = floor_rig(3)
    views = _views(rig)
    c = rig.cameras[1]
    moved = Camera(c.name, c.size, c.matrix, c.distortions, c.rotation,
                   c.translation + np.array([0.03, 0.0, 0.0]))  # bumped by 3 cm
    res = check_calibration(Rig([rig.cameras[0], moved, rig.cameras[2]]), CHESS, views)
    assert res.worst_px() > 3.0
    assert res.rms_mm[1] > 10.0  # ~5 px at ~2.6 m: centimetres
    assert res.board_rms_mm < 2.0  # the board keeps its shape: it is its position that moved


def test_single_camera_check_in_mm():
    rig = floor_rig(1)
    res = check_calibration(rig, CHESS, _views(rig, noise_px=0.3)[:1])
    assert res.rms_px[0] == pytest.approx(0.3 * np.sqrt(2), rel=0.3)
    # 0.4 px at ~2.3 m with f = 950 px is about 1 mm.
    assert 0.5 < res.board_rms_mm < 1.5


def test_check_errors():
    rig = floor_rig(2)
    with pytest.raises(CalibrationError, match="1 sources for a calibration of 2 cameras"):
        check_calibration(rig, CHESS, _views(rig)[:1])
    views = _views(rig)
    with pytest.raises(CalibrationError, match="no frame shows the board to two cameras"):
        check_calibration(rig, CHESS, [views[0], {}])


def test_opencv_stereo_sample_checks_out(opencv_stereo):
    board, left, right = opencv_stereo
    cams = [calibrate_intrinsics(board, s.detections, name=n).camera
            for s, n in ((left, "left"), (right, "right"))]
    views = [left.by_frame(), right.by_frame()]
    rig = calibrate_extrinsics(board, views, cams).rig
    res = check_calibration(rig, board, views)
    print(f"opencv_stereo check: {np.round(res.rms_px, 3)} px, board {res.board_rms_mm:.2f} mm, "
          f"squares {res.square_error_pct:+.2f} %")
    assert (res.rms_px < 0.5).all() and res.board_rms_mm < 1.0
    assert abs(res.square_error_pct) < 0.5
