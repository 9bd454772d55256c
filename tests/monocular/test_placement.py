"""The body placed in the camera frame from its world landmarks and 2D landmarks."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from iaso.skeleton import Landmark
from monocular.placement import place_body
from tests.monocular.synthetic import camera, in_camera, observe, skeleton, walk


def _scene(F=40, seed=0):
    rng = np.random.default_rng(seed)
    world = skeleton(walk(seconds=F / 30))[:F]
    world = world - world[:, [Landmark.LEFT_HIP, Landmark.RIGHT_HIP]].mean(1, keepdims=True)
    R = Rotation.from_rotvec(rng.normal(0, 0.15, (F, 3))).as_matrix()  # within ~30 deg
    t = np.stack([rng.uniform(-1, 1, F), rng.uniform(-0.5, 0.5, F), rng.uniform(2, 6, F)], 1)
    K = np.array([[1000.0, 0, 640], [0, 1000, 360], [0, 0, 1]])
    X = np.einsum("fij,fnj->fni", R, world) + t[:, None]
    uv = X[..., :2] / X[..., 2:] * 1000 + [640, 360]
    return world, uv, K, R, t


def test_exact_world_landmarks_and_pixels_give_the_exact_pose():
    world, uv, K, R, t = _scene()
    got = place_body(world, uv, np.ones(uv.shape[:2]), K)
    assert got.placed.all()
    np.testing.assert_allclose(got.rotation, R, atol=1e-9)
    np.testing.assert_allclose(got.translation, t, atol=1e-9)
    assert np.nanmax(got.rms_px) < 1e-6


def test_pixel_noise_moves_the_body_by_little():
    world, uv, K, _, t = _scene(seed=1)
    noisy = uv + np.random.default_rng(2).normal(0, 2.0, uv.shape)
    got = place_body(world, noisy, np.ones(uv.shape[:2]), K)
    depth_err = np.abs(got.translation[:, 2] - t[:, 2]) / t[:, 2]
    assert np.median(depth_err) < 0.01 and depth_err.max() < 0.05  # 2 px on a ~400 px body
    assert 1.0 < np.median(got.rms_px) < 3.0


def test_one_wild_landmark_does_not_drag_the_body():
    world, uv, K, _, t = _scene(seed=3)
    bad = uv.copy()
    bad[:, Landmark.LEFT_WRIST] += 300.0
    got = place_body(world, bad, np.ones(uv.shape[:2]), K)
    assert np.max(np.abs(got.translation - t)) < 0.05


def test_frames_without_the_trunk_are_not_placed():
    world, uv, K, _, _ = _scene(F=5)
    uv[2, Landmark.LEFT_HIP] = np.nan
    w = np.ones(uv.shape[:2])
    w[3, :] = 0.0
    got = place_body(world, uv, w, K)
    assert got.placed.tolist() == [True, True, False, False, True]
    assert np.isnan(got.translation[2]).all() and np.isnan(got.rms_px[3])


def test_a_synthetic_camera_places_the_walking_person_where_they_are():
    cam = camera()
    truth = skeleton(walk())
    kp, wl = observe(cam, truth)
    got = place_body(wl, kp[..., :2], kp[..., 2], cam.matrix)
    np.testing.assert_allclose(got.apply(wl), in_camera(cam, truth), atol=1e-8)
