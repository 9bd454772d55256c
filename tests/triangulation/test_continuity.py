"""Offline relabelling of tied left/right decisions on a synthetic two-camera take."""

from __future__ import annotations

import numpy as np
import pytest

from iaso.errors import UsageError
from iaso.skeleton import MIRROR_PERMUTATION, Landmark
from tests.rigs import ring_rig
from tests.triangulation.synthetic import moving_person, observe
from triangulation.continuity import _apply, relabel_by_continuity
from triangulation.offline import OfflineSettings
from triangulation.robust import triangulate_robust
from triangulation.swaps import SWAP_GROUPS

ARMS = list(SWAP_GROUPS).index("arms")


@pytest.fixture(scope="module")
def take():
    """Two cameras; camera 0 has its arms mirrored in frames 40-44 (found and fixed)."""
    rig = ring_rig(2)
    truth = moving_person(90, seed=8)
    kp = observe(rig, truth)
    arms = SWAP_GROUPS["arms"]
    perm = np.arange(33)
    perm[arms] = np.asarray(MIRROR_PERMUTATION)[arms]
    kp[0, 40:45] = kp[0, 40:45][:, perm]
    raw = triangulate_robust(rig, kp)
    return truth, raw


def test_per_frame_result_is_right_and_left_alone(take):
    truth, raw = take
    assert raw.swapped_parts[ARMS, 0, 40:45].all()
    err = np.linalg.norm(raw.points - truth, axis=-1)
    assert np.nanmax(err) < 0.01
    same, flipped = relabel_by_continuity(raw)
    assert not flipped.any() and same is raw


def test_wrong_tie_decisions_are_relabelled_back(take):
    truth, raw = take
    wrong = np.zeros((len(SWAP_GROUPS), raw.points.shape[0]), dtype=bool)
    wrong[ARMS, 41:44] = True  # as if the complement had been chosen: cam 1 mirrored
    bad = _apply(raw, wrong)
    assert bad.swapped_parts[ARMS, 1, 41:44].all() and not bad.swapped_parts[ARMS, 0, 41:44].any()
    wrist = Landmark.LEFT_WRIST
    assert np.linalg.norm(bad.points[42, wrist] - truth[42, wrist]) > 0.2
    fixed, flipped = relabel_by_continuity(bad)
    np.testing.assert_array_equal(flipped, wrong)
    np.testing.assert_array_equal(fixed.points, raw.points)
    np.testing.assert_array_equal(fixed.used, raw.used)
    np.testing.assert_array_equal(fixed.swapped_parts, raw.swapped_parts)


def test_relabelling_in_place_gives_the_same_result_without_a_copy(take):
    _, raw = take
    wrong = np.zeros((len(SWAP_GROUPS), raw.points.shape[0]), dtype=bool)
    wrong[ARMS, 41:44] = True
    copied, _ = relabel_by_continuity(_apply(raw, wrong))
    bad = _apply(raw, wrong)
    points = bad.points
    fixed, flipped = relabel_by_continuity(bad, in_place=True)
    np.testing.assert_array_equal(flipped, wrong)
    assert fixed.points is points and bad.points is points  # relabelled where it was
    for name in ("points", "err_px", "ncams", "view_err_px", "used", "single_view",
                 "swapped_parts"):
        np.testing.assert_array_equal(getattr(fixed, name), getattr(copied, name), name)
    np.testing.assert_array_equal(fixed.points, raw.points)


def test_relabel_window_must_be_odd():
    with pytest.raises(UsageError, match="relabel_window"):
        OfflineSettings(relabel_window=20)
