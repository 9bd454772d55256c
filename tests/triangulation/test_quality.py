"""Quality summary of known results."""

from __future__ import annotations

import json

import numpy as np
import pytest

from iaso.skeleton import Landmark
from tests.rigs import ring_rig
from tests.triangulation.synthetic import moving_person, observe, world_landmarks
from triangulation.quality import bone_length_cv, format_quality, lag_frames, quality_summary
from triangulation.robust import triangulate_robust


def test_bone_length_cv_of_known_lengths():
    p = np.zeros((4, 33, 3))
    p[:, Landmark.LEFT_KNEE, 2] = -np.array([0.4, 0.44, 0.4, 0.44])  # thigh 0.4/0.44 m
    p[:, Landmark.RIGHT_KNEE, 2] = -0.4
    p[:, Landmark.LEFT_ANKLE] = p[:, Landmark.LEFT_KNEE] - (0, 0, 0.4)
    p[:, Landmark.RIGHT_ANKLE] = p[:, Landmark.RIGHT_KNEE] - (0, 0, 0.4)
    cv = bone_length_cv(p)
    assert abs(cv["left_thigh"] - 100 * 0.02 / 0.42) < 1e-3
    assert cv["right_thigh"] == 0 and cv["thigh"] == cv["left_thigh"]
    assert cv["shank"] == 0


def test_summary_of_a_synthetic_take():
    rig = ring_rig(4)
    truth = moving_person(10)
    kp = observe(rig, truth)
    kp[1:, :, Landmark.LEFT_ANKLE, 2] = 0.1  # one view only
    kp[:, :, Landmark.NOSE, 2] = 0.0  # missing everywhere
    kp[2, 0] = kp[2, 0, list(range(33))]
    res = triangulate_robust(rig, kp, world_landmarks(rig, truth))
    q = quality_summary(res, truth)
    json.dumps(q)
    assert q["frames"] == 10
    assert q["share"]["single_view"] == round(1 / 33, 4)
    assert q["share"]["missing"] == round(1 / 33, 4)
    assert q["share"]["multi_view"] == round(31 / 33, 4)
    assert q["share"]["limb_single_view"] == round(1 / 12, 4)
    assert q["reprojection_px"]["limb"]["median"] < 1e-3
    assert q["reprojection_px"]["limb"]["n"] == 10 * 11 * 4
    assert q["swaps_corrected"] == {"cam0": 0, "cam1": 0, "cam2": 0, "cam3": 0}
    assert set(q["bone_length_cv_percent"]) == {"raw", "final"}
    text = format_quality(q)
    assert "from 1 view 3.0 %" in text and "missing 3.0 %" in text


def test_lag_frames_finds_a_known_delay():
    t = np.arange(200) / 60.0
    ref = np.stack([np.sin(2 * np.pi * 0.7 * t), 0.5 * t, np.cos(2 * np.pi * 1.3 * t)], -1)
    ref = 0.2 * ref[:, None, :] * np.ones((1, 4, 1))
    late = np.roll(ref, 3, axis=0)
    late[:3] = ref[:3]
    lags = lag_frames(late, ref)
    assert lags.size == 12
    np.testing.assert_allclose(lags, 3.0, atol=0.05)
    np.testing.assert_allclose(lag_frames(ref, ref), 0.0, atol=0.02)  # parabola bias
    with pytest.raises(ValueError, match="same shape"):
        lag_frames(ref, ref[:, :2])
