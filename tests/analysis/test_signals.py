"""Signals from 3D poses: up axes, levelling a tilted walkway, landmark and upright checks."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.errors import LandmarkError, UpsideDownError
from analysis.features import compute_signals
from analysis.signals import (
    check_landmarks,
    check_upright,
    fill_gaps,
    leg_length,
    level_frame,
    midpoint,
    up_vector,
)
from iaso.skeleton import Landmark
from tests.analysis.synthetic import SHANK_M, THIGH_M, recording


def _rotation_x(deg: float) -> np.ndarray:
    a = np.radians(deg)
    return np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])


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


def test_level_frame_removes_a_camera_tilt():
    # pelvis walking along y at constant height, seen by a camera tilted by 6 degrees
    n = 100
    path = np.stack([np.zeros(n), np.linspace(0, 3, n), np.full(n, 0.9)], axis=1)
    tilted = path @ _rotation_x(6.0).T
    frame = level_frame(tilted, np.ones(n, bool), np.array([0.0, 0.0, 1.0]))
    heights = frame.height(tilted)
    assert np.ptp(heights) < 1e-9
    assert np.degrees(np.arccos(frame.up @ [0, 0, 1])) == pytest.approx(6.0, abs=0.01)


def test_walking_direction_and_tilt_found_from_the_data():
    pts, _ = recording()
    yaw = np.radians(35.0)
    rot = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
    moved = (pts @ rot.T) @ _rotation_x(5.0).T + [1.0, -2.0, 0.3]
    sig = compute_signals(moved, "+z", 30.0)
    walk_dir = sig.axis_xy[0] * sig.frame.h1 + sig.axis_xy[1] * sig.frame.h2
    true_dir = _rotation_x(5.0) @ rot @ [1.0, 0.0, 0.0]
    assert walk_dir @ true_dir == pytest.approx(1.0, abs=2e-3)
    assert sig.height_m.min() == pytest.approx(0.50, abs=0.02)  # seated pelvis height


def test_check_landmarks_names_the_missing_ones():
    pts, _ = recording()
    pts[:, Landmark.LEFT_KNEE] = np.nan
    pts[:, Landmark.RIGHT_KNEE] = np.nan
    with pytest.raises(LandmarkError, match="left_knee, right_knee missing"):
        check_landmarks(pts, "walk.csv")
    with pytest.raises(ValueError, match=r"shape \(N, 33, 3\)"):
        check_landmarks(np.zeros((4, 25, 3)))


def test_check_upright_detects_a_wrong_up_axis():
    pts, _ = recording()
    check_upright(pts, up_vector("+z"))
    with pytest.raises(UpsideDownError, match=r"with up axis -z the head is 1\.\d+ m below"):
        check_upright(pts, up_vector("-z"), "walk.csv")
