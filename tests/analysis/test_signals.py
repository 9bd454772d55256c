"""Signals from 3D poses: up axes, midpoints, gaps, leg length, walking direction, the
landmark check, and the swap-blind body rotation."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.errors import LandmarkError
from analysis.features import compute_signals
from analysis.signals import check_landmarks, fill_gaps, leg_length, midpoint, up_vector
from iaso.skeleton import Landmark
from tests.analysis.synthetic import SHANK_M, SIT_H, THIGH_M, recording

Z = np.array([0.0, 0.0, 1.0])


def test_up_vector_and_errors():
    assert up_vector("-y").tolist() == [0.0, -1.0, 0.0]
    assert up_vector("+z").tolist() == [0.0, 0.0, 1.0]
    with pytest.raises(ValueError, match="up axis must be one of"):
        up_vector("z")


def test_midpoint_uses_available_landmarks_and_nan_when_none():
    pts = np.full((3, 33, 3), np.nan)
    pts[0, Landmark.LEFT_HIP] = [0, 0, 1]
    pts[0, Landmark.RIGHT_HIP] = [0, 2, 1]
    pts[1, Landmark.LEFT_HIP] = [5, 5, 5]
    mid = midpoint(pts, (Landmark.LEFT_HIP, Landmark.RIGHT_HIP))
    assert mid[0].tolist() == [0, 1, 1]
    assert mid[1].tolist() == [5, 5, 5]
    assert np.isnan(mid[2]).all()


def test_fill_gaps_interpolates_linearly():
    x = np.array([0.0, np.nan, np.nan, 3.0, np.nan])
    assert fill_gaps(x).tolist() == [0.0, 1.0, 2.0, 3.0, 3.0]


def test_leg_length_of_the_stick_figure():
    pts, _ = recording()
    assert leg_length(pts) == pytest.approx(THIGH_M + SHANK_M, abs=0.01)


def test_walking_direction_found_from_the_data():
    pts, _ = recording()
    yaw = np.radians(35.0)
    rot = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
    moved = pts @ rot.T + [1.0, -2.0, 0.3]
    sig = compute_signals(moved, Z, 30.0)
    assert sig.axis_m @ (rot @ [1.0, 0.0, 0.0]) == pytest.approx(1.0, abs=2e-3)
    # seated pelvis height above the floor, taken at the lowest foot landmarks (2 cm up)
    assert sig.height_m.min() == pytest.approx(SIT_H - 0.02, abs=0.01)


def test_body_rotation_is_blind_to_left_right_swaps():
    """A 180 degree turn shows as 180 degrees of rotation whether or not the skeleton's
    left and right are swapped on the way back (a sensor that mirrors a person walking
    away)."""
    pts, track = recording((1,))
    sig = compute_signals(pts, Z, 30.0)
    b = track.boundaries[0]
    fps = 30.0
    before, after = round((b["turn_start"] - 0.2) * fps), round((b["turn_end"] + 0.2) * fps)
    assert abs(sig.rotation_deg[after] - sig.rotation_deg[before]) == pytest.approx(180, abs=8)
    swapped = pts.copy()
    back = slice(after, round(b["approach"] * fps))
    for left, right in ((Landmark.LEFT_HIP, Landmark.RIGHT_HIP),
                        (Landmark.LEFT_SHOULDER, Landmark.RIGHT_SHOULDER)):
        swapped[back, left], swapped[back, right] = pts[back, right], pts[back, left]
    sig2 = compute_signals(swapped, Z, 30.0)
    np.testing.assert_allclose(sig2.rotation_deg[back], sig.rotation_deg[back], atol=0.5)


def test_check_landmarks_names_the_missing_ones():
    pts, _ = recording()
    pts[:, Landmark.LEFT_KNEE] = np.nan
    pts[:, Landmark.RIGHT_KNEE] = np.nan
    with pytest.raises(LandmarkError, match="left_knee, right_knee missing"):
        check_landmarks(pts, "walk.csv")
    with pytest.raises(ValueError, match=r"shape \(N, 33, 3\)"):
        check_landmarks(np.zeros((4, 25, 3)))
