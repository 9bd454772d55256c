"""The per-take skeleton fit on synthetic cameras with known poses."""

from __future__ import annotations

import numpy as np
import pytest

from iaso.errors import UsageError
from kinematics.angles import ANGLE_NAMES, joint_angles
from monocular.placement import place_body
from monocular.skeleton_fit import (
    FIT_BONES,
    FitSettings,
    fit_skeleton,
    symmetric,
    take_bone_lengths,
)
from tests.monocular.synthetic import camera, in_camera, observe, skeleton, walk
from triangulation.filters import butterworth_zero_phase

FPS = 30.0
KNEES_HIPS = [ANGLE_NAMES.index(f"{s}_{j}_flexion_deg") for s in ("left", "right")
              for j in ("knee", "hip")]


def _fit(heading_deg=None, depth_noise_m=0.0, pixel_noise=0.0):
    cam = camera()
    room = skeleton(walk(fps=FPS, heading_deg=heading_deg))
    truth = in_camera(cam, room)
    kp, wl = observe(cam, room, depth_noise_m=depth_noise_m, pixel_noise=pixel_noise)
    placed = place_body(wl, kp[..., :2], kp[..., 2], cam.matrix).apply(wl)
    root = butterworth_zero_phase(placed[:, [23, 24], 2].mean(1), FPS, 2.0)
    lengths = take_bone_lengths(kp[..., :2], kp[..., 2], placed, cam.matrix)
    out = fit_skeleton(kp[..., :2], kp[..., 2], placed, root, cam.matrix, FPS, lengths)
    return truth, placed, out, lengths


def _angle_rmse(a, b):
    d = joint_angles(a, "-y")[:, KNEES_HIPS] - joint_angles(b, "-y")[:, KNEES_HIPS]
    return np.sqrt(np.nanmean(d ** 2, axis=0))


def test_exact_landmarks_give_back_the_exact_skeleton():
    truth, _, out, lengths = _fit()
    assert np.nanmax(np.linalg.norm(out - truth, axis=-1)) < 0.01
    assert _angle_rmse(out, truth).max() < 0.2
    a = [int(x) for x, _ in FIT_BONES]
    b = [int(y) for _, y in FIT_BONES]
    np.testing.assert_allclose(lengths, np.linalg.norm(truth[0, a] - truth[0, b], axis=-1),
                               rtol=0.01)


@pytest.mark.parametrize("heading", [0.0, 90.0, 180.0, 45.0])
def test_mediapipe_s_depth_noise_is_halved_whichever_way_the_person_faces(heading):
    truth, placed, out, _ = _fit(heading, depth_noise_m=0.05, pixel_noise=1.0)
    before, after = _angle_rmse(placed, truth), _angle_rmse(out, truth)  # knee, hip, x2
    assert (after[::2] < 0.55 * before[::2]).all(), (before, after)  # knees
    assert (after[1::2] < 0.7 * before[1::2] + 1.5).all(), (before, after)  # hips
    assert after.max() < 8.0


def test_bone_lengths_are_constant_over_the_take():
    _, placed, out, _ = _fit(depth_noise_m=0.05)
    a = [int(x) for x, _ in FIT_BONES]
    b = [int(y) for _, y in FIT_BONES]

    def cv(p):
        length = np.linalg.norm(p[:, a] - p[:, b], axis=-1)
        return np.nanstd(length, axis=0) / np.nanmean(length, axis=0)

    assert cv(out).max() < 0.5 * cv(placed).max()


def test_twins_are_averaged_and_one_side_stands_for_a_missing_one():
    L = np.array([0.30, 0.25, 0.32, np.nan, 0.40, 0.38, 0.42, 0.36])
    assert [(a.name, b.name) for a, b in FIT_BONES[:4]] == [
        ("LEFT_SHOULDER", "LEFT_ELBOW"), ("LEFT_ELBOW", "LEFT_WRIST"),
        ("RIGHT_SHOULDER", "RIGHT_ELBOW"), ("RIGHT_ELBOW", "RIGHT_WRIST")]
    np.testing.assert_allclose(symmetric(L), [0.31, 0.25, 0.31, 0.25, 0.41, 0.37, 0.41, 0.37])


def test_bad_settings_are_refused():
    with pytest.raises(UsageError, match="bone_m must be positive"):
        FitSettings(bone_m=0.0)
    with pytest.raises(UsageError, match="length_max_tilt_deg < 90"):
        FitSettings(length_max_tilt_deg=95.0)
