"""Joint angles on skeletons built from known angles; frame invariance; missing landmarks."""

from __future__ import annotations

import numpy as np
import pytest

from iaso.errors import UsageError
from iaso.skeleton import Landmark
from kinematics.angles import (
    ANGLE_NAMES,
    ANGLES,
    angle_between_deg,
    angle_confidence,
    joint_angles,
    up_vector,
)
from tests.kinematics.skeletons import Pose, Side, build, rotation

IDX = {n: i for i, n in enumerate(ANGLE_NAMES)}

POSES = {
    "standing": Pose(),
    "seated": Pose(trunk_flexion=10, left=Side(hip_flexion=95, knee_flexion=90),
                   right=Side(hip_flexion=92, knee_flexion=85, ankle_dorsiflexion=5)),
    "mid-stance": Pose(
        trunk_flexion=6, trunk_lateral_lean=-4, trunk_rotation=12, pelvis_obliquity=5,
        left=Side(hip_flexion=-12, hip_abduction=3, knee_flexion=8, ankle_dorsiflexion=12,
                  shoulder_flexion=25, shoulder_abduction=9, elbow_flexion=30),
        right=Side(hip_flexion=30, hip_abduction=-6, knee_flexion=55,
                   ankle_dorsiflexion=-20, shoulder_flexion=-20, shoulder_abduction=12,
                   elbow_flexion=15)),
    "knee hyperextended, arm raised": Pose(
        trunk_flexion=-8, trunk_lateral_lean=7, trunk_rotation=-25, pelvis_obliquity=-3,
        left=Side(knee_flexion=-6, shoulder_flexion=150, shoulder_abduction=20,
                  elbow_flexion=120),
        right=Side(hip_flexion=60, hip_abduction=25, knee_flexion=110,
                   ankle_dorsiflexion=25, shoulder_flexion=70, elbow_flexion=90)),
}


def _check(values: np.ndarray, pose: Pose) -> None:
    for name, want in pose.expected().items():
        assert values[IDX[name]] == pytest.approx(want, abs=1e-9), name


def test_every_column_is_defined_once_with_its_landmarks():
    assert len(set(ANGLE_NAMES)) == len(ANGLES) == 19
    assert set(Pose().expected()) == set(ANGLE_NAMES)
    knee = ANGLES[IDX["left_knee_flexion_deg"]]
    assert knee.landmarks == (Landmark.LEFT_HIP, Landmark.LEFT_KNEE, Landmark.LEFT_ANKLE)


@pytest.mark.parametrize("name", list(POSES))
def test_known_angles(name):
    _check(joint_angles(build(POSES[name]), "+z"), POSES[name])


@pytest.mark.parametrize("heading_deg", [0, 47, 180, 301])
def test_walking_in_any_direction_anywhere_changes_nothing(heading_deg):
    pose = POSES["mid-stance"]
    p = build(pose) @ rotation("z", heading_deg).T + np.array([2.5, -1.0, 0.0])
    _check(joint_angles(p, "+z"), pose)


def test_a_frame_with_another_up_axis_gives_the_same_angles():
    """MediaPipe world landmarks have y down: z up -> -y up by a rotation of -90 deg about x."""
    pose = POSES["knee hyperextended, arm raised"]
    p = build(pose) @ rotation("x", 90).T  # +z -> -y
    _check(joint_angles(p, "-y"), pose)


def test_batch_matches_single_poses():
    poses = np.stack([build(p) for p in POSES.values()])
    out = joint_angles(poses, "+z")
    assert out.shape == (len(POSES), len(ANGLE_NAMES))
    for i, pose in enumerate(POSES.values()):
        _check(out[i], pose)


def test_a_missing_landmark_makes_only_the_angles_that_need_it_nan():
    p = build(POSES["mid-stance"])
    p[Landmark.LEFT_KNEE] = np.nan
    out = joint_angles(p, "+z")
    gone = {n for n in ANGLE_NAMES if n.startswith("left_") and
            any(k in n for k in ("hip", "knee", "ankle"))}
    assert gone == {n for n in ANGLE_NAMES if np.isnan(out[IDX[n]])}
    _check_subset(out, POSES["mid-stance"], set(ANGLE_NAMES) - gone)


def _check_subset(values, pose, names):
    exp = pose.expected()
    for n in names:
        assert values[IDX[n]] == pytest.approx(exp[n], abs=1e-9), n


def test_knee_flexion_is_unsigned_when_the_other_hip_is_missing():
    pose = POSES["knee hyperextended, arm raised"]
    p = build(pose)
    p[Landmark.RIGHT_HIP] = np.nan
    out = joint_angles(p, "+z")
    assert out[IDX["left_knee_flexion_deg"]] == pytest.approx(6.0)  # was -6: sign unknown
    assert np.isnan(out[IDX["right_knee_flexion_deg"]])
    assert np.isnan(out[IDX["pelvis_obliquity_deg"]])
    assert np.isnan(out[IDX["left_hip_flexion_deg"]])
    assert out[IDX["left_elbow_flexion_deg"]] == pytest.approx(120.0)


def test_an_arm_held_out_sideways_has_no_flexion_but_its_abduction():
    pose = Pose(right=Side(shoulder_abduction=85.0, shoulder_flexion=40.0))
    out = joint_angles(build(pose), "+z")
    assert np.isnan(out[IDX["right_shoulder_flexion_deg"]])
    assert out[IDX["right_shoulder_abduction_deg"]] == pytest.approx(85.0)


def test_nothing_detected_gives_all_nan():
    assert np.isnan(joint_angles(np.full((2, 33, 3), np.nan), "+z")).all()


def test_confidence_is_the_least_confident_landmark_of_each_angle():
    conf = np.ones(33)
    conf[Landmark.LEFT_ANKLE] = 0.5
    conf[Landmark.RIGHT_SHOULDER] = np.nan  # counts as 0
    c = angle_confidence(conf)
    assert c[IDX["left_knee_flexion_deg"]] == 0.5
    assert c[IDX["left_ankle_dorsiflexion_deg"]] == 0.5
    assert c[IDX["right_knee_flexion_deg"]] == 1.0
    assert c[IDX["trunk_flexion_deg"]] == 0.0  # needs both shoulders
    assert c[IDX["left_hip_flexion_deg"]] == 0.0
    assert c[IDX["right_elbow_flexion_deg"]] == 0.0
    assert c[IDX["left_elbow_flexion_deg"]] == 1.0
    assert angle_confidence(np.stack([conf, conf])).shape == (2, len(ANGLE_NAMES))


def test_angle_between_vectors():
    assert angle_between_deg([1, 0, 0], [0, 2, 0]) == pytest.approx(90.0)
    assert angle_between_deg([1, 0, 0], [-3, 0, 0]) == pytest.approx(180.0)
    assert np.isnan(angle_between_deg([0, 0, 0], [1, 0, 0]))
    assert np.isnan(angle_between_deg([np.nan, 0, 0], [1, 0, 0]))


def test_bad_input_is_refused():
    with pytest.raises(UsageError, match="up axis must be one of"):
        joint_angles(build(Pose()), "up")
    with pytest.raises(ValueError, match=r"shape \(N, 33, 3\)"):
        joint_angles(np.zeros((4, 17, 3)), "+z")
    with pytest.raises(ValueError, match=r"shape \(N, 33\)"):
        angle_confidence(np.zeros((2, 3)))
    np.testing.assert_array_equal(up_vector("-y"), [0, -1, 0])
