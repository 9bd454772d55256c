"""The joint angles the replay shows beside the stickman."""

from __future__ import annotations

import numpy as np

from kinematics.angles import ANGLE_NAMES, joint_angles
from replay.angles_text import angle_lines
from replay.session_data import load_session
from tests.kinematics.sessions import poses, write_session


def test_lines_give_each_joint_left_and_right_rounded_and_dashes_where_undefined():
    a = np.full(len(ANGLE_NAMES), np.nan)
    a[ANGLE_NAMES.index("left_knee_flexion_deg")] = 41.6
    a[ANGLE_NAMES.index("right_knee_flexion_deg")] = -0.3
    a[ANGLE_NAMES.index("trunk_flexion_deg")] = 12.2
    lines = angle_lines(a)
    assert lines[0].split() == ["angles", "(deg)", "L", "R"]
    assert "knee flexion        42     0" in lines
    assert "trunk flexion       12" in lines
    assert "hip flexion         --    --" in lines
    two_sided = [line for line in lines[1:] if line.startswith(("hip", "knee", "ankle"))]
    assert {len(line) for line in two_sided} == {len(lines[0])}  # R under R


def test_a_replayed_session_carries_the_angles_of_its_points(tmp_path):
    pts = poses(6)
    folder = write_session(tmp_path / "s", pts)
    data = load_session(folder)
    np.testing.assert_allclose(data.angles, joint_angles(pts, "+z"), atol=1e-3)
