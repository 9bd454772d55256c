"""Robust triangulation on a synthetic rig with known answers: outlier views, swapped
sides, hidden joints."""

from __future__ import annotations

import numpy as np
import pytest

from iaso.errors import UsageError
from iaso.skeleton import MIRROR_PERMUTATION, Landmark
from tests.rigs import ring_rig
from tests.triangulation.synthetic import moving_person, observe, world_landmarks
from triangulation import robust
from triangulation.facing import FACE, facing_cosine
from triangulation.landmarks import triangulate_landmarks
from triangulation.robust import RobustSettings, consensus_subsets, triangulate_robust
from triangulation.swaps import SWAP_GROUPS, detect_swaps

PERM = list(MIRROR_PERMUTATION)


@pytest.fixture(scope="module")
def scene():
    rig = ring_rig(4)
    truth = moving_person(12, seed=3)
    return rig, truth, observe(rig, truth), world_landmarks(rig, truth)


def test_clean_views_recover_the_points_with_all_cameras(scene):
    rig, truth, kp, world = scene
    res = triangulate_robust(rig, kp, world, RobustSettings(face_behind_cosine=None))
    np.testing.assert_allclose(res.points, truth, atol=1e-6)
    assert (res.ncams == 4).all() and res.used.all()
    assert np.nanmax(res.err_px) < 1e-3
    assert not res.swapped.any() and not res.single_view.any()
    assert res.camera_names == ("cam0", "cam1", "cam2", "cam3")


def test_outlier_view_is_dropped_and_point_recovered(scene):
    rig, truth, kp, world = scene
    bad = kp.copy()
    wrist, frames = Landmark.LEFT_WRIST, [2, 5, 7]
    bad[2, frames, wrist, :2] += (80.0, -60.0)  # camera 2 puts the wrist 100 px off
    naive = triangulate_landmarks(rig, bad)
    assert np.linalg.norm(naive.points[frames, wrist] - truth[frames, wrist], axis=-1).min() > 0.01
    res = triangulate_robust(rig, bad, world)
    np.testing.assert_allclose(res.points[frames, wrist], truth[frames, wrist], atol=1e-6)
    assert not res.used[2, frames, wrist].any()
    assert (res.ncams[frames, wrist] == 3).all()
    assert np.nanmax(res.err_px[frames, wrist]) < 1e-3  # mean over the 3 views kept
    assert (res.view_err_px[2, frames, wrist] > 90).all()  # the dropped view's own error
    assert (res.ncams[:, Landmark.RIGHT_WRIST] == 4).all()


def test_no_consistent_pair_leaves_the_point_missing():
    rig = ring_rig(2, distortion=False)
    X = np.array([[0.1, 0.2, 1.0]])
    x = rig.undistort(rig.project(X))
    x[1, 0] += 50.0
    pts, used = consensus_subsets(rig.projections(), x, np.ones((2, 1)), 10.0)
    assert np.isnan(pts).all() and not used.any()


def test_swapped_camera_is_detected_and_corrected(scene):
    rig, truth, kp, world = scene
    bad = kp.copy()
    bad[1, 3:6] = kp[1, 3:6][:, PERM]  # camera 1 labels left as right in frames 3-5
    res = triangulate_robust(rig, bad, world)
    expected = np.zeros((4, 12), dtype=bool)
    expected[1, 3:6] = True
    np.testing.assert_array_equal(res.swapped, expected)
    np.testing.assert_allclose(res.points, truth, atol=1e-6)
    assert res.swaps_per_camera == {"cam0": 0, "cam1": 3, "cam2": 0, "cam3": 0}
    unfixed = triangulate_robust(rig, bad, world, RobustSettings(fix_swaps=False))
    assert np.nanmax(np.linalg.norm(unfixed.points - truth, axis=-1)) > 0.05 or (
        unfixed.ncams[3:6] < 4).any()


def test_legs_only_swap_is_corrected(scene):
    rig, truth, kp, world = scene
    legs = [int(lm) for lm in Landmark if lm >= Landmark.LEFT_KNEE]
    bad = kp.copy()
    bad[3, 7, legs] = kp[3, 7, [PERM[j] for j in legs]]
    res = triangulate_robust(rig, bad, world)
    assert res.swapped[3, 7] and res.swapped.sum() == 1
    assert res.swapped_parts[2, 3, 7] and not res.swapped_parts[:2].any()  # legs only
    np.testing.assert_allclose(res.points, truth, atol=1e-6)


def test_two_camera_swap_resolved_by_chirality_in_a_single_frame(scene):
    rig, truth, kp, _ = scene
    two = rig.subset([0, 1])
    bad = kp[:2, :1].copy()
    bad[1, 0] = bad[1, 0, PERM]
    res = triangulate_robust(two, bad)
    np.testing.assert_array_equal(res.swapped[:, 0], [False, True])
    np.testing.assert_allclose(res.points[0], truth[0], atol=1e-6)


def test_joint_seen_by_one_camera_filled_from_world_landmarks(scene):
    rig, truth, kp, world = scene
    hidden = kp.copy()
    ankle = Landmark.LEFT_ANKLE
    hidden[1:, :, ankle, 2] = 0.1  # only camera 0 sees the left ankle well
    res = triangulate_robust(rig, hidden, world)
    assert res.single_view[:, ankle].all() and res.single_view.sum() == 12
    assert (res.ncams[:, ankle] == 1).all() and np.isnan(res.err_px[:, ankle]).all()
    assert res.used[0, :, ankle].all() and not res.used[1:, :, ankle].any()
    np.testing.assert_allclose(res.points[:, ankle], truth[:, ankle], atol=1e-6)
    without = triangulate_robust(rig, hidden, None)
    assert np.isnan(without.points[:, ankle]).all() and (without.ncams[:, ankle] == 0).all()


def test_single_frame_live_call_matches_batch(scene):
    rig, _truth, kp, world = scene
    batch = triangulate_robust(rig, kp, world)
    one = triangulate_robust(rig, kp[:, 4:5], world[:, 4:5])
    np.testing.assert_allclose(one.points[0], batch.points[4], atol=1e-9)


def _mirrored_limbs_take():
    """Two cameras; camera 0 has arms and legs mirrored in frames 40-44: two views that
    disagree, a tie the torso's decision and continuity settle."""
    rig = ring_rig(2)
    truth = moving_person(90, seed=8)
    kp = observe(rig, truth)
    perm = np.arange(33)
    for part in ("arms", "legs"):
        perm[SWAP_GROUPS[part]] = np.asarray(PERM)[SWAP_GROUPS[part]]
    kp[0, 40:45] = kp[0, 40:45][:, perm]
    # world landmarks as MediaPipe gives them: float32 values
    world = world_landmarks(rig, truth).astype(np.float32)
    return rig, kp, world


def test_a_long_take_in_blocks_is_triangulated_as_in_one_pass(monkeypatch):
    rig, kp, world = _mirrored_limbs_take()
    whole = triangulate_robust(rig, kp, world.astype(np.float64))
    assert whole.swapped_parts[1:, 0, 40:45].all() and whole.swapped_parts.sum() == 10
    # a block boundary inside the mirrored frames: the next block starts from the labels
    # its predecessor ended with
    monkeypatch.setattr(robust, "FRAMES_PER_BLOCK", 7)
    blocks = triangulate_robust(rig, kp, world)
    for name in ("ncams", "used", "swapped", "single_view", "swapped_parts"):
        np.testing.assert_array_equal(getattr(blocks, name), getattr(whole, name), name)
    for name in ("points", "err_px", "view_err_px"):
        np.testing.assert_allclose(getattr(blocks, name), getattr(whole, name), atol=1e-9,
                                   err_msg=name)
    assert blocks.camera_names == whole.camera_names


def test_swap_labels_carried_between_blocks_are_the_ones_continuity_uses():
    rig, kp, _ = _mirrored_limbs_take()
    P = rig.projections()
    und = rig.undistort(kp[..., :2])
    w = np.where(np.isfinite(kp[..., 2]), kp[..., 2], 0.0)
    whole = detect_swaps(P, und, w)
    labels = np.full((33, 3), np.nan)
    first = detect_swaps(P, und[:, :42], w[:, :42], labels_out=labels)
    assert np.isfinite(labels).all()
    rest = detect_swaps(P, und[:, 42:], w[:, 42:], previous=labels)
    np.testing.assert_array_equal(np.concatenate([first, rest], axis=2), whole)
    # without them the tie at the boundary frame is not settled as in one pass
    alone = detect_swaps(P, und[:, 42:], w[:, 42:])
    assert not np.array_equal(alone, whole[:, :, 42:])


def test_bad_inputs_are_refused(scene):
    rig, _, kp, world = scene
    with pytest.raises(ValueError, match=r"keypoints must have shape \(C=4"):
        triangulate_robust(rig, kp[:3])
    with pytest.raises(ValueError, match="world must have the shape"):
        triangulate_robust(rig, kp, world[:, :2])
    with pytest.raises(ValueError, match="at least 2 cameras"):
        triangulate_robust(rig.subset([0]), kp[:1])
    with pytest.raises(UsageError, match="max_reprojection_px must be positive"):
        RobustSettings(max_reprojection_px=0)
    with pytest.raises(UsageError, match="min_visibility"):
        RobustSettings(min_visibility=2)


def test_faces_seen_from_behind_are_not_used(scene):
    rig, truth, kp, world = scene
    behind = facing_cosine(rig, truth) < -0.2
    assert behind.any(axis=1).sum() == 2  # two cameras of the ring see the person's back
    fake = kp.copy()
    face = [int(j) for j in FACE]
    back = truth.copy()
    back[:, face] -= (0.0, 0.2, 0.0)  # the "face" on the back of the head
    fake[:, :, face, :2] = np.where(behind[:, :, None, None], rig.project(back)[:, :, face],
                                    kp[:, :, face, :2])
    res = triangulate_robust(rig, fake, world)
    np.testing.assert_allclose(res.points[:, face], truth[:, face], atol=1e-6)
    assert not (res.used[:, :, face] & behind[:, :, None]).any()
    assert (res.ncams[:, face] == (4 - behind.sum(axis=0))[:, None]).all()
    fooled = triangulate_robust(rig, fake, world, RobustSettings(face_behind_cosine=None))
    assert np.nanmax(np.linalg.norm(fooled.points[:, face] - truth[:, face], axis=-1)) > 0.05


def test_facing_cosine_of_a_person_facing_plus_y():
    rig = ring_rig(4)
    p = moving_person(1, jitter_m=0.0)  # frame 0: no turn, facing +y
    cos = facing_cosine(rig, p)[:, 0]
    toward = np.array([c.position[1] for c in rig.cameras]) > 0
    assert (cos[toward] > 0).all() and (cos[~toward] < 0).all()
    with pytest.raises(ValueError, match="points must have shape"):
        facing_cosine(rig, p[0])
