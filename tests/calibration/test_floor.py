"""World frame from a floor board: known answers on a synthetic rig, and the planar mirror
ambiguity (cameras below the floor, board behind a camera) rejected with a reason."""

from __future__ import annotations

import logging

import numpy as np
import pytest

from calibration.floor import (
    FLIP,
    Candidate,
    board_candidates,
    floor_from_detections,
    level_rig,
    transform_rig,
)
from iaso.errors import CalibrationError
from iaso.rig import Rig
from tests.calibration.synthetic import CHARUCO, CHESS, floor_pose, floor_rig, observe


def _in_camera0_frame(rig: Rig) -> Rig:
    """The rig as extrinsic calibration returns it: world = camera 0."""
    c0 = rig.cameras[0]
    return transform_rig(rig, c0.rotation_matrix, c0.translation, "camera 0")


def _expected_positions(rig: Rig, pose) -> np.ndarray:
    R, t = pose
    return np.array([FLIP @ R.T @ (c.position - t) for c in rig.cameras])


@pytest.mark.parametrize("board", [CHESS, CHARUCO], ids=["chessboard", "charuco"])
def test_floor_board_defines_origin_and_z_up(board, caplog):
    truth = floor_rig(3)
    pose = floor_pose(spin_deg=25.0)
    views = observe(truth, board, [pose], noise_px=0.1)
    dets = [v.get(0) for v in views]
    assert all(d is not None for d in dets)
    with caplog.at_level(logging.INFO):
        res = floor_from_detections(_in_camera0_frame(truth), board, dets)
    assert res.rig.up_axis == "+z" and res.rig.world_frame == "floor board"
    got = np.array([c.position for c in res.rig.cameras])
    np.testing.assert_allclose(got, _expected_positions(truth, pose), atol=0.01)
    # The board lies at z = 0, so heights are the true camera heights (1.4, 1.8, 2.2 m).
    np.testing.assert_allclose(res.heights_m, [1.4, 1.8, 2.2], atol=0.01)
    # The mirror solution was considered, rejected and reported.
    assert len(res.rejected) == 1 and "below the floor" in res.rejected[0]
    assert "planar mirror ambiguity" in caplog.text


def test_mirrored_board_frame_is_flipped_back():
    """A board frame whose z points up (mirrored corner order, board seen 'through' the
    floor) would put every camera underground; the other orientation is chosen."""
    truth = floor_rig(3, distortion=False)
    R, t = floor_pose()
    mirrored = Candidate(R @ np.diag([1.0, -1.0, -1.0]), t, "mirrored")
    res = level_rig(truth, CHESS, [mirrored])
    assert (res.heights_m > 1.0).all()
    np.testing.assert_allclose(res.heights_m, [1.4, 1.8, 2.2], atol=1e-9)
    assert "printed side up" in res.rejected[0] and "below the floor" in res.rejected[0]


def test_board_behind_a_camera_is_rejected():
    truth = floor_rig(3, distortion=False)
    R, t = floor_pose()
    c0 = truth.cameras[0].position
    behind = Candidate(R, 2 * c0 - t - R[:, 0] * 0.3, "ghost", error_px=0.0)
    true = Candidate(R, t, "true", error_px=0.5)  # worse error, but the only valid one
    res = level_rig(truth, CHESS, [behind, true])
    np.testing.assert_allclose(res.heights_m, [1.4, 1.8, 2.2], atol=1e-9)
    assert any("ghost" in r and "behind cam0" in r for r in res.rejected)


def test_cameras_on_both_sides_of_the_floor_is_an_error():
    truth = floor_rig(3, distortion=False)
    cams = list(truth.cameras)
    under = floor_rig(1, distortion=False).cameras[0]
    under.translation = under.translation + under.rotation_matrix @ np.array([0, 0, 3.0])
    cams[2] = under  # now 1.6 m below the floor plane
    R, t = floor_pose()
    with pytest.raises(CalibrationError, match="no solution keeps every camera above"):
        level_rig(Rig(cams), CHESS, [Candidate(R, t, "board")], seen_by=[0, 1])


def test_single_camera_floor_uses_both_ippe_solutions():
    truth = floor_rig(2)
    one = truth.subset([1])
    pose = floor_pose(spin_deg=-10.0)
    det = observe(one, CHESS, [pose], noise_px=0.1)[0][0]
    cands = board_candidates(_in_camera0_frame(one), CHESS, [det])
    assert len(cands) == 2
    res = floor_from_detections(_in_camera0_frame(one), CHESS, [det])
    assert res.heights_m[0] == pytest.approx(1.8, abs=0.02)


def test_floor_needs_the_board():
    with pytest.raises(CalibrationError, match="no camera sees the board"):
        board_candidates(floor_rig(2), CHESS, [None, None])


@pytest.mark.parametrize("axis", [(1.0, 2.0, 3.0), (0.0, 1.0, 0.0), (-0.3, 0.1, 0.9)])
@pytest.mark.parametrize("short_of_half_turn_rad", [0.0, 1e-9, 1e-7, 9e-7])
def test_a_world_turned_by_nearly_a_half_turn_keeps_every_pixel(axis, short_of_half_turn_rad):
    """A hand-written matrix-to-vector conversion (before scipy's Rotation) was up to 39 deg
    wrong within 1e-6 rad of a half turn, which moved the cameras of a transformed rig."""
    from scipy.spatial.transform import Rotation

    rig = floor_rig()
    k = np.asarray(axis) / np.linalg.norm(axis)
    A = Rotation.from_rotvec((np.pi - short_of_half_turn_rad) * k).as_matrix()
    A = A @ rig.cameras[0].rotation_matrix  # camera 0's new rotation R0 A^T: the near half turn
    b = np.array([0.3, -0.2, 0.1])
    moved = transform_rig(rig, A, b, "turned")
    X = np.random.default_rng(0).uniform(-0.5, 0.5, (50, 3)) + np.array([0.0, 0.0, 1.0])
    np.testing.assert_allclose(moved.project(X @ A.T + b), rig.project(X), atol=1e-6)
