"""A pose model's output simulated with errors of a given size, and those errors measured
back the way ``scripts/evaluate_monocular.py`` measures MediaPipe's."""

from __future__ import annotations

import numpy as np
import pytest

from monocular.evaluation import pose_model_errors
from monocular.simulate import pose_model_view, wandering
from tests.monocular.synthetic import camera, in_camera, skeleton, walk

FPS = 30.0


def test_exact_views_are_the_projections_and_the_hip_centred_points():
    cam = camera()
    pts = in_camera(cam, skeleton(walk(fps=FPS)))
    kp, world = pose_model_view(pts, cam.matrix)
    h = pts @ cam.matrix.T
    np.testing.assert_allclose(kp[..., :2], h[..., :2] / h[..., 2:3], atol=1e-9)
    assert (kp[..., 2] == 1.0).all()
    np.testing.assert_allclose(world[:, 23] + world[:, 24], 0.0, atol=1e-12)
    np.testing.assert_allclose(world[:, 0] - world[:, 23], pts[:, 0] - pts[:, 23], atol=1e-12)
    gone = pts.copy()
    gone[:, 2] = np.nan  # a landmark the source lacks is unseen
    kp, _ = pose_model_view(gone, cam.matrix)
    assert np.isnan(kp[:, 2, :2]).all() and (kp[:, 2, 2] == 0.0).all()


def test_wandering_noise_has_its_size_and_its_time_scale():
    rng = np.random.default_rng(0)
    d = wandering(rng, (3000, 40), 0.08, 6.0)
    assert d.std() == pytest.approx(0.08, rel=1e-9)
    a, b = d[:-6].ravel(), d[6:].ravel()
    # a Gaussian kernel of 6 frames: exp(-(lag / 12)^2) apart by lag
    assert np.corrcoef(a, b)[0, 1] == pytest.approx(np.exp(-0.25), abs=0.03)
    white = wandering(rng, (3000, 40), 0.08, 0.0)
    assert abs(np.corrcoef(white[:-1].ravel(), white[1:].ravel())[0, 1]) < 0.02


def test_the_errors_simulated_are_the_errors_measured():
    cam = camera()
    pts = in_camera(cam, skeleton(walk(seconds=60.0, fps=FPS)))
    kp, world = pose_model_view(pts, cam.matrix, depth_sd_m=0.08, pixel_sd=3.0,
                                corr_frames=0.2 * FPS, seed=1)
    got = pose_model_errors(world, kp[..., :2], pts, cam.matrix, FPS)
    # the hips' own depth errors enter every joint's depth relative to them: 0.08 sqrt(1.5)
    # for the others, 0.08 sqrt(0.5) for the hips themselves (2 of the 12 limb joints)
    want = 0.08 * np.sqrt((10 * 1.5 + 2 * 0.5) / 12)
    assert got.depth_rms_m == pytest.approx(want, rel=0.1)  # wandering: few independent samples
    # a Gaussian kernel of 0.2 s: the correlation is 1/e two kernel widths apart, 0.4 s
    assert got.depth_corr_s == pytest.approx(0.4, abs=0.05)
    # the median of a 2D Gaussian's length: sd sqrt(2 ln 2)
    assert got.pixel_median == pytest.approx(3.0 * np.sqrt(2 * np.log(2)), rel=0.05)
