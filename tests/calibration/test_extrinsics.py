"""Extrinsics: known poses recovered on a synthetic rig; real stereo pairs and the
4-camera ChArUco recording against other tools' results."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from calibration.boards import parse_board
from calibration.detection import detect_frames
from calibration.extrinsics import calibrate_extrinsics, check_synchronised
from calibration.frames import FrameSource
from calibration.importers import caliscope, temugeb
from calibration.intrinsics import calibrate_intrinsics
from calibration.poses import fit_rigid
from iaso.errors import CalibrationError
from iaso.rig import Camera
from tests.calibration.synthetic import CHARUCO, CHESS, facing_pose, floor_rig, observe


def _intrinsics_only(rig):
    return [Camera(c.name, c.size, c.matrix, c.distortions) for c in rig.cameras]


def _relative_positions(rig):
    """Camera centres in camera 0's frame, shape (C, 3)."""
    c0 = rig.cameras[0]
    return np.array([c0.rotation_matrix @ c.position + c0.translation for c in rig.cameras])


def _poses(rig, n=16, seed=1):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        centre = np.array([0.2, 0.1, 0.6]) + rng.uniform(-0.3, 0.3, 3)
        out.append(facing_pose(rig, centre, tuple(rng.uniform(-30, 30, 2)), rng.uniform(-40, 40)))
    return out


@pytest.mark.parametrize("board", [CHESS, CHARUCO], ids=["chessboard", "charuco"])
def test_bundle_recovers_known_rig(board):
    truth = floor_rig(3)
    views = observe(truth, board, _poses(truth), noise_px=0.2)
    assert all(len(v) >= 8 for v in views)
    res = calibrate_extrinsics(board, views, _intrinsics_only(truth))
    assert res.method == "bundle"
    np.testing.assert_allclose(_relative_positions(res.rig), _relative_positions(truth),
                               atol=0.005)
    assert (res.rms_px < 0.3).all() and (res.rms_px > 0.1).all()  # the 0.2 px noise


def test_stereo_recovers_known_pair():
    truth = floor_rig(2)
    views = observe(truth, CHESS, _poses(truth, seed=4), noise_px=0.2)
    res = calibrate_extrinsics(CHESS, views, _intrinsics_only(truth))
    assert res.method == "stereo"
    np.testing.assert_allclose(_relative_positions(res.rig), _relative_positions(truth),
                               atol=0.005)


def test_views_not_synchronised():
    with pytest.raises(CalibrationError, match="views not synchronised: a has 111, b has 90"):
        check_synchronised(["a", "b"], [111, 90])


def test_board_never_seen_by_two_cameras_together():
    truth = floor_rig(2)
    views = observe(truth, CHESS, _poses(truth, seed=2), noise_px=0.2)
    half = [{f: d for f, d in views[0].items() if f % 2 == 0},
            {f: d for f, d in views[1].items() if f % 2 == 1}]  # shifted: never together
    with pytest.raises(CalibrationError, match="are the views synchronised"):
        calibrate_extrinsics(CHESS, half, _intrinsics_only(truth))


def test_intrinsics_of_another_resolution_are_refused():
    truth = floor_rig(2)
    views = observe(truth, CHESS, _poses(truth, seed=3))
    cams = _intrinsics_only(truth)
    cams[1] = Camera("cam1", (640, 480), cams[1].matrix)
    with pytest.raises(CalibrationError, match="calibrated at 640x480"):
        calibrate_extrinsics(CHESS, views, cams)


def test_opencv_stereo_sample_against_opencv(opencv_stereo):
    """Stereo RMS and baseline against OpenCV's calibrateCamera + stereoCalibrate on all
    13 pairs (the reference tool for this sample)."""
    board, left, right = opencv_stereo
    obj = [board.object_points().astype(np.float32)] * 13
    L = [d.corners_px.astype(np.float32) for d in left.detections]
    R = [d.corners_px.astype(np.float32) for d in right.detections]
    _, K1, D1, _, _ = cv2.calibrateCamera(obj, L, (640, 480), None, None)
    _, K2, D2, _, _ = cv2.calibrateCamera(obj, R, (640, 480), None, None)
    ref_rms, *_, T_ref, _, _ = cv2.stereoCalibrate(obj, L, R, K1, D1, K2, D2, (640, 480),
                                                   flags=cv2.CALIB_FIX_INTRINSIC)
    cams = [calibrate_intrinsics(board, s.detections, name=n).camera
            for s, n in ((left, "left"), (right, "right"))]
    res = calibrate_extrinsics(board, [left.by_frame(), right.by_frame()], cams)
    ours = float(np.sqrt(np.mean(res.rms_px**2)))
    print(f"stereo RMS ours {ours:.3f} px, OpenCV on all views {ref_rms:.3f} px; baseline "
          f"ours {np.linalg.norm(res.rig.cameras[1].translation) * 1000:.2f} mm, OpenCV "
          f"{np.linalg.norm(T_ref) * 1000:.2f} mm")
    assert ours < 1.1 * ref_rms  # lower is fine: outlier views dropped
    assert np.linalg.norm(res.rig.cameras[1].translation) == pytest.approx(
        np.linalg.norm(T_ref), rel=0.02)


def test_stereo_chessboard_against_reference(shared_data):
    folder = shared_data / "stereo_chessboard"
    board = parse_board("chessboard:4x7:31.9")
    ref = temugeb.read(folder / "reference_result", unit_m=0.01)
    cams, views = [], []
    for k in (0, 1):
        with FrameSource(str(folder / f"frames*/camera{k}_*.png")) as src:
            cams.append(calibrate_intrinsics(board, detect_frames(board, src, "x").detections,
                                             name=f"camera{k}").camera)
        with FrameSource(str(folder / f"frames_pair/camera{k}_*.png")) as src:
            views.append(detect_frames(board, src, "pair").by_frame())
    res = calibrate_extrinsics(board, views, cams)
    for ours, theirs in zip(res.rig.cameras, ref.cameras, strict=True):
        assert ours.matrix[0, 0] == pytest.approx(theirs.matrix[0, 0], rel=0.03)
        assert ours.matrix[1, 1] == pytest.approx(theirs.matrix[1, 1], rel=0.03)
    diff = res.rig.cameras[1].translation - ref.cameras[1].translation
    print(f"camera1 T ours {res.rig.cameras[1].translation} m, reference "
          f"{ref.cameras[1].translation} m, difference {np.linalg.norm(diff) * 100:.2f} cm")
    assert np.linalg.norm(diff) < 0.02


def test_charuco_4cam_against_caliscope(charuco_4cam, shared_data):
    board, found = charuco_4cam
    ref = caliscope.read(shared_data / "charuco_4cam" / "camera_array.toml")
    cams = [calibrate_intrinsics(board, f.detections, name=f"cam_{k}").camera
            for k, f in enumerate(found)]
    for ours, theirs in zip(cams, ref.cameras, strict=True):
        assert ours.matrix[0, 0] == pytest.approx(theirs.matrix[0, 0], rel=0.03)
        assert ours.matrix[1, 1] == pytest.approx(theirs.matrix[1, 1], rel=0.03)
    res = calibrate_extrinsics(board, [f.by_frame() for f in found], cams)
    assert res.method == "bundle" and len(res.rig) == 4
    ours = np.array([c.position for c in res.rig.cameras])
    theirs = np.array([c.position for c in ref.cameras])
    R, t = fit_rigid(ours, theirs)  # same four cameras, each tool's own world frame
    residual = np.linalg.norm(ours @ R.T + t - theirs, axis=1)
    d_ours = np.linalg.norm(ours[:, None] - ours[None], axis=-1)
    d_theirs = np.linalg.norm(theirs[:, None] - theirs[None], axis=-1)
    print(f"per-camera RMS {np.round(res.rms_px, 3)} px; position residual after alignment "
          f"{np.round(residual * 100, 2)} cm; worst pairwise distance difference "
          f"{np.abs(d_ours - d_theirs).max() * 100:.2f} cm")
    assert (residual < 0.03).all()
    assert np.abs(d_ours - d_theirs).max() < 0.03


def test_shuffled_frames_are_flagged(caplog):
    """Frames of one camera paired with other moments of the other: the per-frame relative
    poses disagree, which is reported as unsynchronised views."""
    import logging

    truth = floor_rig(3)
    views = observe(truth, CHESS, _poses(truth, n=20, seed=6), noise_px=0.2)
    frames = sorted(views[1])
    views[1] = {f: views[1][g] for f, g in zip(frames, frames[3:] + frames[:3], strict=True)}
    with caplog.at_level(logging.WARNING):
        calibrate_extrinsics(CHESS, views, _intrinsics_only(truth))
    assert "views not synchronised" in caplog.text


def test_camera_never_seen_with_the_others():
    truth = floor_rig(3)
    views = observe(truth, CHESS, _poses(truth, n=16, seed=8), noise_px=0.2)
    views[2] = {f + 1000: d for f, d in views[2].items()}  # its frames match no other's
    views[2].update({f: views[2].pop(f + 1000) for f in list(views[0])[:1] if f + 1000 in
                     views[2]})  # one shared frame is not enough
    with pytest.raises(CalibrationError, match="cam2 never sees the board in 3"):
        calibrate_extrinsics(CHESS, views, _intrinsics_only(truth))
