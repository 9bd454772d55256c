"""Scoring one camera against a reference: alignment, distances and angle errors."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from monocular.evaluation import Distances, angle_errors, pelvis, rigid_alignment, rmse
from tests.monocular.synthetic import skeleton, walk


def test_one_rigid_alignment_undoes_a_rotation_and_shift_of_the_whole_take():
    ref = skeleton(walk(fps=30.0))
    R = Rotation.from_euler("zyx", [40, 10, -5], degrees=True).as_matrix()
    moved = ref @ R.T + [1.0, -2.0, 0.5]
    np.testing.assert_allclose(rigid_alignment(moved, ref), ref, atol=1e-9)


def test_alignment_does_not_scale():
    ref = skeleton(walk(fps=30.0))
    centre = np.nanmean(ref[:, :, :], axis=(0, 1))
    bigger = (ref - centre) * 1.1 + centre
    got = rigid_alignment(bigger, ref)
    d = np.linalg.norm(pelvis(got) - pelvis(ref), axis=-1)
    assert np.median(d) > 0.01  # a 10 % larger take stays 10 % larger


def test_distances_and_rmse_know_their_answers():
    d = Distances.of([0.01, 0.02, np.nan, 0.03, 0.04, 0.05])
    assert (d.median, d.n) == (0.03, 5) and d.p90 == pytest.approx(0.046)
    np.testing.assert_allclose(rmse([[3.0, np.nan], [4.0, 2.0]]), [np.sqrt(12.5), 2.0])
    assert np.isnan(Distances.of([np.nan]).median)


def test_angle_errors_are_zero_for_the_same_take_in_another_frame():
    ref = skeleton(walk(fps=30.0))
    R = Rotation.from_euler("x", 90, degrees=True).as_matrix()  # +z up becomes -y up
    other = ref @ R.T
    names = ("left_knee_flexion_deg", "trunk_inclination_deg")
    e = angle_errors(other, "-y", ref, "+z", names)
    np.testing.assert_allclose(e, 0.0, atol=1e-9)
