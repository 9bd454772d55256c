"""The floor from the resting feet, the room frame on it, and a camera that moves."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from iaso.skeleton import Landmark
from monocular.floor import FloorError, camera_moved, fit_floor, floor_uncertain, room_frame
from tests.monocular.synthetic import TOE_HEIGHT, camera, in_camera, skeleton, walk

FPS = 30.0


def _truth(cam):
    """The true floor in the camera frame: unit normal (up) and the camera's height."""
    n = cam.rotation_matrix @ np.array([0.0, 0.0, 1.0])
    return n, cam.position[2]


def _deg(a, b):
    return math.degrees(math.acos(np.clip(a @ b, -1, 1)))


@pytest.mark.parametrize("pitch, roll", [(12.0, 3.0), (25.0, -10.0), (0.0, 0.0)])
def test_a_walk_seen_exactly_gives_the_exact_floor(pitch, roll):
    cam = camera(height_m=1.1, pitch_deg=pitch, roll_deg=roll)
    pts = in_camera(cam, skeleton(walk(fps=FPS)))
    floor = fit_floor(pts, FPS)
    n, h = _truth(cam)
    assert _deg(floor.normal, n) < 0.3
    # the plane runs through the resting feet, TOE_HEIGHT to a few cm above the floor
    assert h - 0.06 < floor.camera_height_m < h - TOE_HEIGHT + 0.005
    assert floor.contacts.sum() > 50 and floor.rms_m < 0.02


def test_the_feet_s_depth_noise_tilts_the_floor_by_little():
    cam = camera()
    pts = in_camera(cam, skeleton(walk(seconds=8.0, fps=FPS)))
    rng = np.random.default_rng(0)
    pts = pts * (1 + rng.normal(0, 0.02, pts.shape[:2]))[..., None]  # 2 % along each ray
    floor = fit_floor(pts, FPS)
    n, h = _truth(cam)
    assert _deg(floor.normal, n) < 4.0
    assert abs(floor.camera_height_m - h) < 0.12


def test_the_room_frame_has_the_camera_above_its_origin_looking_along_x():
    cam = camera(height_m=1.3, pitch_deg=20.0, roll_deg=5.0)
    room_truth = skeleton(walk(fps=FPS))
    floor = fit_floor(in_camera(cam, room_truth), FPS)
    room = room_frame(floor)
    R = room.rotation
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    camera_in_room = room.to_room(np.zeros(3))
    np.testing.assert_allclose(camera_in_room[:2], 0.0, atol=1e-9)
    assert camera_in_room[2] == pytest.approx(floor.camera_height_m)
    view = room.direction_to_room(np.array([0.0, 0.0, 1.0]))
    assert view[1] == pytest.approx(0.0, abs=1e-9) and view[0] > 0.9
    # the synthetic room already is such a frame: the person is where they were
    got = room.to_room(in_camera(cam, room_truth))
    pelvis = room_truth[:, [Landmark.LEFT_HIP, Landmark.RIGHT_HIP]].mean(1)
    np.testing.assert_allclose(got[:, [23, 24]].mean(1)[:, :2], pelvis[:, :2], atol=0.03)


def test_feet_never_resting_give_no_floor():
    cam = camera()
    pts = in_camera(cam, skeleton(walk(fps=FPS)))
    pts[:, [Landmark.LEFT_HEEL, Landmark.RIGHT_HEEL, Landmark.LEFT_FOOT_INDEX,
            Landmark.RIGHT_FOOT_INDEX]] = np.nan
    with pytest.raises(FloorError, match="foot contacts"):
        fit_floor(pts, FPS)


def test_a_camera_that_turns_during_the_take_is_told():
    cam = camera(pitch_deg=10.0)
    pts = in_camera(cam, skeleton(walk(seconds=9.0, fps=FPS)))
    F = len(pts)
    # the camera pitches down by 0..20 degrees over the take (a straight walk: the two ends'
    # floors could be one tilted floor, but not one the standing body is upright on)
    turn = Rotation.from_euler("x", np.linspace(0, 20, F)[:, None], degrees=True).as_matrix()
    moving = np.einsum("fij,fnj->fni", turn, pts)
    still = fit_floor(pts, FPS)
    assert still.drift_m < 0.03 and camera_moved(still) is None
    moved = fit_floor(moving, FPS)
    assert moved.tilt_from_prior_deg > 40.0  # one plane through two floors
    assert "camera probably moved" in camera_moved(moved)


def test_feet_resting_in_one_place_leave_the_floor_uncertain_and_say_so():
    """Stepping on the spot for 2 s (the pose2sim demo's person balances in one place):
    the contacts cannot tilt a plane and the floor is the trunk's vertical, uncertain by
    its 15 deg prior; a 6 s walk pins it."""
    cam = camera()
    walked = fit_floor(in_camera(cam, skeleton(walk(fps=FPS))), FPS)
    on_the_spot = fit_floor(in_camera(cam, skeleton(
        walk(seconds=2.0, fps=FPS, start=(4.0, 0.0), end=(4.01, 0.0)))), FPS)
    assert walked.tilt_sd_deg < 5.0 and floor_uncertain(walked) is None
    assert on_the_spot.tilt_sd_deg > 12.0
    assert "floor is uncertain by 15 deg" in floor_uncertain(on_the_spot)
    assert on_the_spot.summary()["tilt_sd_deg"] == pytest.approx(on_the_spot.tilt_sd_deg,
                                                                 abs=0.05)
