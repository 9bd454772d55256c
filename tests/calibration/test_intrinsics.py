"""Intrinsics on real recordings against other tools, view choice, and refusals."""

from __future__ import annotations

import logging

import cv2
import numpy as np
import pytest

from calibration.boards import parse_board
from calibration.detection import Detection, detect_frames
from calibration.frames import FrameSource
from calibration.importers import qualisys, temugeb
from calibration.intrinsics import (
    LiveViewSelector,
    calibrate_intrinsics,
    check_rms,
    coverage_fraction,
    coverage_image,
    select_views,
)
from iaso.errors import CalibrationError
from tests.calibration.synthetic import CHESS, facing_pose, floor_rig, observe


def _opencv_direct(board, detections):
    obj = [board.object_points()[d.ids].astype(np.float32) for d in detections]
    img = [d.corners_px.astype(np.float32) for d in detections]
    rms, K, *_ = cv2.calibrateCamera(obj, img, detections[0].image_size, None, None)
    return rms, K


def test_opencv_stereo_sample_against_opencv(opencv_stereo):
    board, left, right = opencv_stereo
    for found in (left, right):
        ref_rms, K_ref = _opencv_direct(board, found.detections)
        res = calibrate_intrinsics(board, found.detections, drop_blurred=False)
        K = res.camera.matrix
        print(f"{found.spec}: ours RMS {res.rms_px:.3f} px f {K[0, 0]:.1f}/{K[1, 1]:.1f} c "
              f"{K[0, 2]:.1f}/{K[1, 2]:.1f}; OpenCV on all views RMS {ref_rms:.3f} f "
              f"{K_ref[0, 0]:.1f}/{K_ref[1, 1]:.1f} c {K_ref[0, 2]:.1f}/{K_ref[1, 2]:.1f}")
        assert not res.principal_point_fixed  # 13 views: estimated
        np.testing.assert_allclose(K[[0, 1, 0, 1], [0, 1, 2, 2]],
                                   K_ref[[0, 1, 0, 1], [0, 1, 2, 2]], rtol=0.10)
        np.testing.assert_allclose(K[[0, 1], [0, 1]], K_ref[[0, 1], [0, 1]], rtol=0.02)
        assert res.rms_px < 1.1 * ref_rms
        assert res.camera.size == (640, 480)


def test_stereo_chessboard_focal_lengths(shared_data):
    folder = shared_data / "stereo_chessboard"
    board = parse_board("chessboard:4x7:31.9")
    ref = temugeb.read(folder / "reference_result", unit_m=0.01)
    for k in (0, 1):
        spec = str(folder / f"frames*/camera{k}_*.png")
        with FrameSource(spec) as src:
            res = calibrate_intrinsics(board, detect_frames(board, src, spec).detections,
                                       drop_blurred=False)
        np.testing.assert_allclose(np.diag(res.camera.matrix)[:2],
                                   np.diag(ref.cameras[k].matrix)[:2], rtol=0.03)


def test_pose2sim_demo_against_qualisys(demo):
    """Six usable views per camera: the principal point is fixed at the image centre
    (see calibration.intrinsics); focal lengths within 2 %, centre within 40 px."""
    reference = qualisys.read(demo / "calibration" / "Calib.qca.txt")
    board = parse_board("chessboard:4x7:60")
    for cam in reference.cameras:
        spec = str(demo / "calibration" / "intrinsics" / f"int_{cam.name}_img")
        with FrameSource(spec) as src:
            found = detect_frames(board, src, spec)
        res = calibrate_intrinsics(board, found.detections, name=cam.name, drop_blurred=False)
        K, Q = res.camera.matrix, cam.matrix
        assert res.camera.size == cam.size == (1088, 1920)
        assert res.principal_point_fixed
        free = calibrate_intrinsics(board, found.detections, principal_point="free",
                                    drop_blurred=False).camera.matrix
        print(f"{cam.name}: {len(res.view_names)} views; f {K[0, 0]:.1f} vs Qualisys "
              f"{Q[0, 0]:.1f} ({100 * (K[0, 0] / Q[0, 0] - 1):+.2f} %); centre "
              f"{np.hypot(*(K[:2, 2] - Q[:2, 2])):.1f} px off; free principal point: f "
              f"{100 * (free[0, 0] / Q[0, 0] - 1):+.2f} %, centre "
              f"{np.hypot(*(free[:2, 2] - Q[:2, 2])):.1f} px off")
        np.testing.assert_allclose(np.diag(K)[:2], np.diag(Q)[:2], rtol=0.02)
        assert np.abs(K[:2, 2] - Q[:2, 2]).max() < 40


def test_too_few_views():
    truth = floor_rig(1)
    views = observe(truth, CHESS, [facing_pose(truth, (0.2, 0.1, 0.6), (10 * k, 0.0))
                                   for k in range(3)])[0]
    with pytest.raises(CalibrationError, match="too few views: the board was found in 3"):
        calibrate_intrinsics(CHESS, list(views.values()), name="cam0")


def test_synthetic_camera_is_recovered():
    truth = floor_rig(1)
    rng = np.random.default_rng(5)
    poses = [facing_pose(truth, np.array([0.2, 0.1, 0.6]) + rng.uniform(-0.6, 0.6, 3),
                         tuple(rng.uniform(-35, 35, 2)), rng.uniform(-30, 30))
             for _ in range(30)]
    dets = list(observe(truth, CHESS, poses, noise_px=0.15)[0].values())
    res = calibrate_intrinsics(CHESS, dets, model="full")
    np.testing.assert_allclose(res.camera.matrix, truth.cameras[0].matrix, rtol=0.01, atol=2.0)
    assert res.rms_px == pytest.approx(0.15 * np.sqrt(2), rel=0.15)  # 2-D error of 0.15 px/axis
    img = coverage_image(res)
    assert img.shape == (720, 1280, 3)


def test_rms_above_threshold_needs_accept(caplog):
    with pytest.raises(CalibrationError, match=r"RMS 1\.50 px is above 1 px: not saved"):
        check_rms(1.5, "cam0 intrinsics")
    with caplog.at_level(logging.WARNING):
        check_rms(1.5, "cam0 intrinsics", accept=True)
    assert "saved only because of --accept" in caplog.text


def _det(frame, shift, n=12):
    grid = np.stack(np.meshgrid(np.arange(4), np.arange(3)), -1).reshape(-1, 2) * 40.0
    return Detection(frame, str(frame), np.arange(n), grid + shift, (1280, 720), 100.0)


def test_live_selector_takes_still_new_views():
    sel = LiveViewSelector(still_px=2.0, still_frames=3, new_fraction=0.05)
    moving = [sel.offer(_det(k, (100 + 20 * k, 100))) for k in range(5)]
    assert not any(moving)
    still = [sel.offer(_det(5 + k, (400 + 0.3 * k, 300))) for k in range(3)]
    assert still == [False, False, True]
    again = [sel.offer(_det(8 + k, (401, 300))) for k in range(4)]
    assert not any(again)  # same place: not new
    assert sel.offer(None) is False
    elsewhere = [sel.offer(_det(20 + k, (900, 500))) for k in range(3)]
    assert elsewhere[-1] and len(sel.taken) == 2


def test_select_views_drops_duplicates_and_blur():
    board = parse_board("chessboard:4x3:40")
    dets = [_det(0, (100, 100)), _det(1, (100.5, 100)), _det(2, (600, 300))]
    blurred = Detection(3, "3", np.arange(12), dets[2].corners_px + 300, (1280, 720), 1.0)
    kept = select_views(board, [*dets, blurred])
    assert [d.frame for d in kept] == [0, 2] or [d.frame for d in kept] == [1, 2]
    assert coverage_fraction(kept, (1280, 720)) == pytest.approx(8 / 64)  # 2x2 cells each


def test_many_views_are_thinned_to_the_most_different():
    truth = floor_rig(1)
    rng = np.random.default_rng(11)
    poses = [facing_pose(truth, np.array([0.2, 0.1, 0.6]) + rng.uniform(-0.6, 0.6, 3),
                         tuple(rng.uniform(-35, 35, 2)), rng.uniform(-30, 30))
             for _ in range(80)]
    dets = list(observe(truth, CHESS, poses)[0].values())
    assert len(dets) > 30
    kept = select_views(CHESS, dets, max_views=12)
    assert len(kept) == 12
    centres = np.array([d.corners_px.mean(axis=0) for d in kept])
    every = np.array([d.corners_px.mean(axis=0) for d in dets])
    # The chosen views span (nearly) the whole range of board positions seen.
    assert (np.ptp(centres, axis=0) > 0.8 * np.ptp(every, axis=0)).all()


def test_partial_charuco_views_only_when_complete_ones_are_few():
    board = parse_board("charuco:5x4:40:30:DICT_4X4_50")  # 4x3 = 12 corners
    grid = np.stack(np.meshgrid(np.arange(4), np.arange(3)), -1).reshape(-1, 2) * 40.0

    def view(frame, ids, shift):
        return Detection(frame, str(frame), np.asarray(ids), grid[ids] + shift, (1280, 720),
                         100.0)

    complete = [view(k, np.arange(12), (60 * k, 30 * k)) for k in range(10)]
    partial = [view(20 + k, np.arange(7), (500 + 40 * k, 300)) for k in range(5)]
    tiny = [view(40, np.arange(4), (900, 100))]
    assert {d.frame for d in select_views(board, complete + partial + tiny)} == set(range(10))
    few = select_views(board, complete[:3] + partial + tiny)
    assert {d.frame for d in few} == {0, 1, 2, 20, 21, 22, 23, 24}  # 4 corners: too few
