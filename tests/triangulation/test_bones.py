"""Bone-length outlier rejection with known stretched bones."""

from __future__ import annotations

import numpy as np
import pytest

from iaso.errors import UsageError
from iaso.skeleton import BONES, Landmark
from tests.triangulation.synthetic import moving_person
from triangulation.bones import LIMB_BONES, bone_lengths, reject_bone_outliers


def test_limb_bones_are_the_eight_arm_and_leg_segments():
    names = {(a.name, b.name) for a, b in LIMB_BONES}
    assert len(LIMB_BONES) == 8
    assert ("LEFT_HIP", "LEFT_KNEE") in names and ("RIGHT_ELBOW", "RIGHT_WRIST") in names
    assert all(bone in BONES for bone in LIMB_BONES)


def test_the_joint_that_jumped_is_dropped():
    p = moving_person(40, seed=2, jitter_m=0.003)
    p[20, Landmark.LEFT_ANKLE] += (0.0, 0.0, 0.2)  # a 20 cm jump: shank 20 % too short
    out, rejected = reject_bone_outliers(p, tolerance=0.15)
    assert rejected[20, Landmark.LEFT_ANKLE]
    assert rejected.sum() == 1
    assert np.isnan(out[20, Landmark.LEFT_ANKLE]).all()
    lengths = bone_lengths(out)
    assert np.nanstd(lengths, axis=0).max() < 0.02


def test_refuses_bad_settings():
    p = moving_person(10)
    with pytest.raises(UsageError, match="tolerance"):
        reject_bone_outliers(p, tolerance=1.5)
    with pytest.raises(UsageError, match="odd"):
        reject_bone_outliers(p, window=2)
    with pytest.raises(ValueError, match="shape"):
        reject_bone_outliers(p[:, :10])


def test_running_median_of_a_long_take_is_taken_in_blocks_with_the_same_values(monkeypatch):
    """The medians of a take longer than a block equal the one-pass medians exactly,
    NaN windows included (memory: `MEDIAN_BLOCK` frames at a time)."""
    import numpy as np

    import triangulation.bones as bones

    rng = np.random.default_rng(5)
    pts = rng.normal(size=(1300, 33, 3))
    pts[rng.random(pts.shape[:2]) < 0.2] = np.nan
    pts[400:430] = np.nan  # a whole window without a value
    blocked = bones.running_median(pts, 21)
    monkeypatch.setattr(bones, "MEDIAN_BLOCK", 10_000)
    np.testing.assert_array_equal(blocked, bones.running_median(pts, 21))
    assert blocked.shape == pts.shape and np.isnan(blocked[415]).all()
