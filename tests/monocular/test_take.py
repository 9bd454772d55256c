"""A single-camera take in the room frame, on a synthetic camera with a known pose."""

from __future__ import annotations

import numpy as np
import pytest

from iaso.errors import UsageError
from iaso.rig import Camera
from iaso.skeleton import Landmark
from kinematics.angles import ANGLE_NAMES, joint_angles
from monocular.camera import MonoCamera, assumed_camera
from monocular.take import MonocularError, MonocularSettings, process_monocular
from tests.monocular.synthetic import camera, in_camera, observe, skeleton, walk

FPS = 30.0
HIPS = [Landmark.LEFT_HIP, Landmark.RIGHT_HIP]
FEET = [Landmark.LEFT_HEEL, Landmark.RIGHT_HEEL, Landmark.LEFT_FOOT_INDEX,
        Landmark.RIGHT_FOOT_INDEX]


def _measured(cam: Camera) -> MonoCamera:
    return MonoCamera(Camera(cam.name, cam.size, cam.matrix), "synthetic", assumed=False)


def _take(depth_noise_m=0.0, pixel_noise=0.0, **walk_args):
    cam = camera(height_m=1.1, pitch_deg=15.0, roll_deg=4.0)
    room = skeleton(walk(fps=FPS, sit_s=3.0, **walk_args))
    kp, wl = observe(cam, room, depth_noise_m=depth_noise_m, pixel_noise=pixel_noise)
    return cam, room, kp, wl


def test_an_exact_take_is_where_it_was_in_the_room():
    cam, room, kp, wl = _take()
    got = process_monocular(kp, wl, _measured(cam), FPS)
    assert got.up_axis == "+z" and got.world_frame.startswith("room frame from one camera")
    assert got.warnings == ()
    # the synthetic room is the room frame (camera above the origin, looking along +x),
    # with the floor fitted through the resting foot landmarks a few cm above the floor
    floor_offset = 1.1 - got.floor.camera_height_m
    assert 0.0 < floor_offset < 0.06
    want = room - [0.0, 0.0, floor_offset]
    err = np.linalg.norm(got.points - want, axis=-1)
    assert np.nanmedian(err) < 0.01 and np.nanpercentile(err, 95) < 0.03


def test_the_person_s_height_puts_an_average_sized_skeleton_at_the_person_s_depth():
    """MediaPipe's skeleton is an average adult's: for a person 9 % taller it is 8 % small,
    and one camera places it 8 % too close. With the measured height it is where it was."""
    from monocular.stature import skeleton_stature_m

    cam, room, kp, wl = _take()
    small = 0.92 * wl
    pelvis = room[:, HIPS].mean(axis=1)
    depth = np.linalg.norm(in_camera(cam, pelvis), axis=-1)
    as_is = process_monocular(kp, small, _measured(cam), FPS)
    got = process_monocular(kp, small, _measured(cam), FPS,
                            MonocularSettings(subject_height_m=skeleton_stature_m(room)))
    assert as_is.height_scale is None and got.height_scale == pytest.approx(1 / 0.92, rel=1e-9)
    assert got.summary()["height_scale"] == pytest.approx(1 / 0.92, abs=1e-4)
    for result, ratio in ((as_is, 0.92), (got, 1.0)):
        placed = np.linalg.norm(result.camera_points[:, HIPS].mean(axis=1), axis=-1)
        assert np.nanmedian(placed / depth) == pytest.approx(ratio, abs=0.01)
    floor_offset = 1.1 - got.floor.camera_height_m
    err = np.linalg.norm(got.points - (room - [0.0, 0.0, floor_offset]), axis=-1)
    assert np.nanmedian(err) < 0.01 and np.nanpercentile(err, 95) < 0.03
    with pytest.raises(UsageError, match=r"between 0\.5 and 2\.5"):
        MonocularSettings(subject_height_m=172.0)


def test_standing_and_sitting_pelvis_heights_and_the_walk_with_mediapipe_s_noise():
    cam, room, kp, wl = _take(depth_noise_m=0.04, pixel_noise=1.0)
    got = process_monocular(kp, wl, _measured(cam), FPS)
    pelvis = got.points[:, HIPS].mean(axis=1)
    truth = room[:, HIPS].mean(axis=1)
    walking, sitting = slice(0, 150), slice(-60, None)
    assert np.median(pelvis[walking, 2]) == pytest.approx(np.median(truth[walking, 2]), abs=0.08)
    assert np.median(pelvis[sitting, 2]) == pytest.approx(np.median(truth[sitting, 2]), abs=0.08)
    path = pelvis[walking, :2] - truth[walking, :2]
    assert np.median(np.linalg.norm(path - np.median(path, axis=0), axis=1)) < 0.05
    walked = np.linalg.norm(pelvis[149, :2] - pelvis[0, :2])
    assert walked == pytest.approx(np.linalg.norm(truth[149, :2] - truth[0, :2]), rel=0.1)


@pytest.mark.parametrize("heading", [0.0, 90.0, 180.0])
def test_knee_and_hip_flexion_do_not_depend_on_the_way_the_person_faces(heading):
    cam, room, kp, wl = _take(depth_noise_m=0.04, pixel_noise=1.0, heading_deg=heading)
    got = process_monocular(kp, wl, _measured(cam), FPS)
    cols = [ANGLE_NAMES.index(f"{s}_{j}_flexion_deg") for s in ("left", "right")
            for j in ("knee", "hip")]
    err = joint_angles(got.points, "+z")[:, cols] - joint_angles(room, "+z")[:, cols]
    assert np.sqrt(np.nanmean(err ** 2, axis=0)).max() < 8.0


def test_assumed_intrinsics_are_said_and_scale_distances_along_the_view():
    cam, room, kp, wl = _take()
    got = process_monocular(kp, wl, assumed_camera("cam0", cam.size, 80.0), FPS)
    assert any("intrinsics are assumed" in w for w in got.warnings)
    assert got.camera.distance_uncertainty > 0.2
    # 80 deg gives a shorter focal length than the true one (1100 px): the person is placed
    # nearer by the ratio of the two, the heights barely change
    f = got.camera.camera.matrix[0, 0]
    pelvis = got.points[:, HIPS].mean(axis=1)
    truth = room[:, HIPS].mean(axis=1)
    assert np.median(pelvis[:, 0] / truth[:, 0]) == pytest.approx(f / 1100.0, rel=0.05)


def test_feet_never_seen_keep_the_camera_frame_and_say_why():
    cam, _, kp, wl = _take()
    kp[:, FEET] = np.nan
    wl[:, FEET] = np.nan
    got = process_monocular(kp, wl, _measured(cam), FPS)
    assert got.floor is None and got.up_axis == "-y"
    assert got.world_frame.startswith("camera frame") and "no floor" in got.warnings[0]


def test_a_take_in_which_nobody_can_be_placed_is_refused():
    cam, _, kp, wl = _take()
    kp[:, HIPS] = np.nan
    with pytest.raises(MonocularError, match="no frame shows the person's shoulders and hips"):
        process_monocular(kp, wl, _measured(cam), FPS, where="cam0.mp4")


def test_feet_mediapipe_only_guesses_are_no_floor():
    cam, _, kp, wl = _take()
    kp[:, FEET, 2] = 0.2  # hidden (behind a desk): MediaPipe still places them, unsure
    got = process_monocular(kp, wl, _measured(cam), FPS)
    assert got.floor is None and "no floor" in got.warnings[0]
