"""Spatio-temporal refinement on a synthetic take with known, rigid bones."""

from __future__ import annotations

import numpy as np
import pytest

from iaso.errors import UsageError
from iaso.skeleton import Landmark
from tests.rigs import ring_rig
from tests.triangulation.synthetic import moving_person, observe, world_landmarks
from triangulation.bones import LIMB_BONES, bone_lengths
from triangulation.offline import OfflineSettings, process_offline
from triangulation.refine import REFINE_BONES, RefineSettings, _symmetric_pairs, refine_points
from triangulation.robust import triangulate_robust

FPS = 60.0


@pytest.fixture(scope="module")
def take():
    """3 cameras, 150 frames of a rigid person (no jitter), 2 px pixel noise."""
    rig = ring_rig(3)
    truth = moving_person(150, seed=3, jitter_m=0.0)
    kp = observe(rig, truth)
    kp[..., :2] += np.random.default_rng(4).normal(0, 2.0, kp[..., :2].shape)
    raw = triangulate_robust(rig, kp)
    und = rig.undistort(kp[..., :2])
    return rig, truth, kp, raw, und


def _cv(points):
    lengths = bone_lengths(points, LIMB_BONES)
    return np.nanmax(np.nanstd(lengths, axis=0) / np.nanmean(lengths, axis=0))


def _error(points, truth):
    return np.nanmedian(np.linalg.norm(points - truth, axis=-1))


def test_refinement_steadies_bones_and_gets_closer_to_truth(take):
    rig, truth, kp, raw, und = take
    refined = refine_points(rig.projections(), raw.points, raw.used, und, kp[..., 2], FPS)
    assert _cv(truth) < 1e-9
    assert _cv(refined) < 0.5 * _cv(raw.points)
    assert _error(refined, truth) < _error(raw.points, truth)
    # true lengths recovered to a few millimetres
    err_len = np.abs(np.nanmedian(bone_lengths(refined), axis=0) - bone_lengths(truth)[0])
    assert err_len.max() < 0.005


def test_exact_views_of_a_rigid_smooth_motion_stay_put():
    rig = ring_rig(3, distortion=False)
    t = np.arange(60) / FPS
    truth = moving_person(1, jitter_m=0.0) + (0.05 * np.sin(2 * np.pi * 0.5 * t))[:, None, None]
    kp = observe(rig, truth)
    used = np.ones(kp.shape[:3], dtype=bool)
    refined = refine_points(rig.projections(), truth, used, kp[..., :2], kp[..., 2], FPS)
    np.testing.assert_allclose(refined, truth, atol=1e-3)


def test_missing_landmarks_stay_missing_and_windows_agree(take):
    rig, _, kp, raw, und = take
    pts = raw.points.copy()
    pts[40:60, Landmark.LEFT_KNEE] = np.nan
    whole = refine_points(rig.projections(), pts, raw.used, und, kp[..., 2], FPS,
                          RefineSettings(window_s=10.0))
    windows = refine_points(rig.projections(), pts, raw.used, und, kp[..., 2], FPS,
                            RefineSettings(window_s=0.5, overlap_s=0.25))
    assert np.isnan(whole[40:60, Landmark.LEFT_KNEE]).all()
    assert np.isnan(windows[40:60, Landmark.LEFT_KNEE]).all()
    assert np.isfinite(whole[:40]).all()
    # windows of 30 frames with 15-frame margins: the same solution to a few millimetres
    assert np.nanpercentile(np.linalg.norm(whole - windows, axis=-1), 95) < 0.003


def test_process_offline_refines_by_default_and_can_skip_it(take):
    rig, truth, kp, _, _ = take
    world = world_landmarks(rig, truth)
    refined = process_offline(rig, kp, world, FPS)
    plain = process_offline(rig, kp, world, FPS, OfflineSettings(refine=None))
    np.testing.assert_array_equal(refined.raw.points, plain.raw.points)
    assert _cv(refined.points) < _cv(plain.points)
    assert _error(refined.points, truth) <= 1.05 * _error(plain.points, truth)


def test_left_and_right_bones_are_paired():
    pairs = _symmetric_pairs(REFINE_BONES)
    names = [(REFINE_BONES[a][0].name, REFINE_BONES[b][0].name) for a, b in pairs]
    assert len(pairs) == 4
    assert ("LEFT_HIP", "RIGHT_HIP") in names and ("LEFT_SHOULDER", "RIGHT_SHOULDER") in names


def test_refine_refuses_bad_input(take):
    rig, _, kp, raw, und = take
    with pytest.raises(ValueError, match="points_2d"):
        refine_points(rig.projections(), raw.points, raw.used, und[:, :10], kp[..., 2], FPS)
    with pytest.raises(UsageError, match="fps must be positive"):
        refine_points(rig.projections(), raw.points, raw.used, und, kp[..., 2], 0.0)
    with pytest.raises(UsageError, match="refine bone_m must be positive"):
        RefineSettings(bone_m=0.0)
    with pytest.raises(UsageError, match="refine max_iter"):
        RefineSettings(max_iter=0)


def test_landmarks_seen_by_one_view_do_not_drift_along_the_ray():
    # two opposite cameras: the face is seen from behind by one, so it is a single-view
    # fill; without the prior it drifted 30 cm along that camera's ray over 30 frames
    rig = ring_rig(2)
    truth = moving_person(100, seed=2)
    kp = observe(rig, truth)
    out = process_offline(rig, kp, world_landmarks(rig, truth), FPS)
    assert out.raw.single_view.any()
    err = np.linalg.norm(out.points - truth, axis=-1)
    assert np.nanmax(err) < 0.06 and np.nanmedian(err) < 0.02
