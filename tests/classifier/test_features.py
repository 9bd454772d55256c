"""Posture features on synthetic skeletons with known angles; invariance to camera placement."""

from __future__ import annotations

import numpy as np
import pytest

from classifier.features import FEATURE_NAMES, posture_features, up_vector
from classifier.model import default_model
from iaso.errors import UsageError
from iaso.skeleton import Landmark
from tests.classifier import skeletons as sk

IDX = {n: i for i, n in enumerate(FEATURE_NAMES)}


@pytest.mark.parametrize(("thigh", "shank", "trunk"), [(0, 0, 0), (90, 0, 0), (88, 8, 8),
                                                       (45, -10, 30), (60, 20, 15)])
def test_known_angles(thigh, shank, trunk):
    f = posture_features(sk.pose(thigh, shank, trunk), "+z")
    assert f[IDX["knee_flexion_deg"]] == pytest.approx(abs(thigh - shank), abs=1e-6)
    assert f[IDX["hip_flexion_deg"]] == pytest.approx(thigh + trunk, abs=1e-6)
    assert f[IDX["thigh_inclination_deg"]] == pytest.approx(thigh, abs=1e-6)
    assert f[IDX["shank_inclination_deg"]] == pytest.approx(abs(shank), abs=1e-6)
    assert f[IDX["trunk_inclination_deg"]] == pytest.approx(trunk, abs=1e-6)
    expect = (sk.THIGH_M * np.cos(np.radians(thigh)) + sk.SHANK_M * np.cos(np.radians(shank)))
    assert f[IDX["pelvis_height"]] == pytest.approx(expect / (sk.THIGH_M + sk.SHANK_M))


def test_batch_matches_single_and_shape():
    poses = np.stack([sk.standing(), sk.sitting()])
    f = posture_features(poses, "+z")
    assert f.shape == (2, len(FEATURE_NAMES))
    np.testing.assert_allclose(f[1], posture_features(sk.sitting(), "+z"))


def test_one_leg_hidden_gives_the_same_features():
    p = sk.pose(80, 5, 10)
    hidden = p.copy()
    for lm in (Landmark.RIGHT_KNEE, Landmark.RIGHT_ANKLE, Landmark.RIGHT_HEEL,
               Landmark.RIGHT_FOOT_INDEX):
        hidden[lm] = np.nan
    np.testing.assert_allclose(posture_features(hidden, "+z"), posture_features(p, "+z"),
                               atol=1e-9)


def test_missing_landmarks_give_nan_features():
    p = sk.standing()
    p[[Landmark.LEFT_ANKLE, Landmark.RIGHT_ANKLE]] = np.nan
    f = posture_features(p, "+z")
    assert np.isnan(f[[IDX["knee_flexion_deg"], IDX["shank_inclination_deg"],
                       IDX["pelvis_height"]]]).all()
    assert f[IDX["thigh_inclination_deg"]] == pytest.approx(2.0)
    assert np.isnan(posture_features(np.full((33, 3), np.nan), "+z")).all()


@pytest.mark.parametrize("deg", [0, 37, 180, 290])
def test_rotation_about_up_and_translation_change_nothing(deg):
    p = sk.pose(70, 10, 20)
    moved = p @ sk.rotation_z(deg).T + np.array([3.0, -2.0, 0.7])
    np.testing.assert_allclose(posture_features(moved, "+z"), posture_features(p, "+z"),
                               atol=1e-9)


@pytest.mark.parametrize("make", [sk.standing, sk.sitting])
def test_other_up_axis_same_features_and_label(make):
    model = default_model()
    p = make()
    # The same body seen in MediaPipe's world frame (y down) and in a frame with x up,
    # each turned and moved somewhere else.
    as_minus_y = (p @ sk.rotation_z(123).T) @ sk.Z_UP_TO_MINUS_Y.T + [0.3, 1.0, -2.0]
    to_x_up = np.array([[0, 0, 1.0], [0, 1, 0], [-1, 0, 0]])  # +z -> +x
    as_plus_x = p @ to_x_up.T - 5.0
    f = posture_features(p, "+z")
    np.testing.assert_allclose(posture_features(as_minus_y, "-y"), f, atol=1e-9)
    np.testing.assert_allclose(posture_features(as_plus_x, "+x"), f, atol=1e-9)
    labels = {str(model.predict(posture_features(q, up)[None])[0])
              for q, up in ((p, "+z"), (as_minus_y, "-y"), (as_plus_x, "+x"))}
    assert labels == {"standing" if make is sk.standing else "sitting"}


def test_up_vector_and_bad_axes():
    np.testing.assert_array_equal(up_vector("-y"), [0, -1, 0])
    np.testing.assert_array_equal(up_vector("+z"), [0, 0, 1])
    for bad in ("z", "+w", "up", "", "++z"):
        with pytest.raises(UsageError, match="up axis must be one of"):
            posture_features(sk.standing(), bad)


def test_bad_shape():
    with pytest.raises(ValueError, match=r"\(N, 33, 3\)"):
        posture_features(np.zeros((5, 25, 3)), "+z")


def test_knee_and_trunk_features_are_the_shared_joint_angle_definitions():
    from kinematics.angles import ANGLE_NAMES, joint_angles

    poses = np.stack([sk.pose(t, s, k) for t, s, k in [(0, 0, 0), (88, 8, 8), (45, -10, 30)]])
    f = posture_features(poses, "+z")
    a = joint_angles(poses, "+z")
    knees = np.abs(a[:, [ANGLE_NAMES.index(f"{s}_knee_flexion_deg") for s in ("left", "right")]])
    np.testing.assert_allclose(f[:, IDX["knee_flexion_deg"]], knees.mean(axis=1), atol=1e-9)
    np.testing.assert_allclose(f[:, IDX["trunk_inclination_deg"]],
                               a[:, ANGLE_NAMES.index("trunk_inclination_deg")], atol=1e-9)
