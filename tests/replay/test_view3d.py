"""The orbit camera and the scene: known answers."""

from __future__ import annotations

import numpy as np
import pytest

from iaso.session import UP_AXES
from iaso.skeleton import BONES, Landmark
from replay.scene import (
    CENTRE_COLOUR,
    LEFT_COLOUR,
    RIGHT_COLOUR,
    bone_colours,
    bone_segments,
    floor_grid,
)
from replay.view3d import Bounds, OrbitView, to_z_up, z_up_rotation

UNIT = {"+x": (1, 0, 0), "-x": (-1, 0, 0), "+y": (0, 1, 0), "-y": (0, -1, 0),
        "+z": (0, 0, 1), "-z": (0, 0, -1)}


@pytest.mark.parametrize("up", UP_AXES)
def test_up_axis_becomes_plus_z_by_a_proper_rotation(up):
    r = z_up_rotation(up)
    np.testing.assert_allclose(r @ np.array(UNIT[up], float), [0, 0, 1])
    np.testing.assert_allclose(r @ r.T, np.eye(3))
    assert np.linalg.det(r) == pytest.approx(1.0)


def test_unknown_up_axis():
    with pytest.raises(ValueError, match="up axis must be one of"):
        z_up_rotation("up")


def test_mediapipe_world_head_is_above_the_feet():
    # MediaPipe world landmarks: y points down.
    head, foot = to_z_up(np.array([[0, -0.7, 0], [0, 0.9, 0]], float), "-y")
    assert head[2] == pytest.approx(0.7) and foot[2] == pytest.approx(-0.9)


def test_front_view_known_pixels():
    # Azimuth 0, elevation 0: looking along -x; +y is screen right, +z is screen up.
    v = OrbitView(width=200, height=100, azimuth_deg=0, elevation_deg=0, extent_m=2.0,
                  target=np.zeros(3))
    assert v.pixels_per_m == 50  # 100 px short side / 2 m
    xy = v.project(np.array([[0, 0, 0], [5, 1, 0], [0, 0, 1], [np.nan, 0, 0]], float))
    np.testing.assert_allclose(xy[:3], [[100, 50], [150, 50], [100, 0]])
    assert np.isnan(xy[3]).all()


def test_top_view_and_equal_aspect():
    v = OrbitView(width=300, height=300, azimuth_deg=0, elevation_deg=89.999, extent_m=3,
                  zoom=2.0)
    xy = v.project(np.array([[0, 0, 0], [0, 1, 0], [-1, 0, 0]], float))
    # One metre along y and one along -x have the same length on screen (equal aspect).
    assert np.linalg.norm(xy[1] - xy[0]) == pytest.approx(200, rel=1e-6)
    assert np.linalg.norm(xy[2] - xy[0]) == pytest.approx(200, rel=1e-4)


def test_rotation_preserves_distances_and_depth_orders():
    v = OrbitView(azimuth_deg=-60, elevation_deg=20)
    right, up, towards = v.axes()
    np.testing.assert_allclose(np.cross(right, up), towards, atol=1e-12)
    near, far = v.depth(np.array([towards, -towards]))
    assert near > far


def test_orbit_clamps_elevation_and_wraps_azimuth():
    v = OrbitView(azimuth_deg=170, elevation_deg=80)
    v.orbit(20, 30)
    assert v.azimuth_deg == pytest.approx(-170) and v.elevation_deg == 89
    v.zoom_by(1000)
    assert v.zoom == 20


def test_bounds_from_data_ignore_nan_and_have_a_minimum_size():
    pts = np.array([[0, 0, 0], [1, 2, 3], [np.nan, 5, 5]], float)
    b = Bounds.of(pts, percentile=0)
    np.testing.assert_allclose(b.low, [0, 0, 0])
    np.testing.assert_allclose(b.high, [1, 2, 3])
    assert b.extent_m == 3
    assert Bounds.of(np.full((4, 3), np.nan)).extent_m == 1.0
    assert Bounds.of(np.zeros((1, 3))).extent_m == 0.5


def test_framing_keeps_the_box_inside_the_viewport():
    b = Bounds(np.array([0.0, 0, 0]), np.array([4.0, 1, 2]))
    v = OrbitView.framing(b, 400, 300)
    corners = np.array([[x, y, z] for x in (0, 4) for y in (0, 1) for z in (0, 2)], float)
    xy = v.project(corners)
    assert (xy[:, 0] >= 0).all() and (xy[:, 0] <= 400).all()
    assert (xy[:, 1] >= 0).all() and (xy[:, 1] <= 300).all()


def test_bones_are_coloured_by_side():
    colours = dict(zip(BONES, bone_colours(), strict=True))
    assert colours[(Landmark.LEFT_HIP, Landmark.LEFT_KNEE)] == LEFT_COLOUR
    assert colours[(Landmark.RIGHT_ELBOW, Landmark.RIGHT_WRIST)] == RIGHT_COLOUR
    assert colours[(Landmark.LEFT_SHOULDER, Landmark.RIGHT_SHOULDER)] == CENTRE_COLOUR


def test_bone_segments_follow_the_bone_list():
    pts = np.arange(33 * 3, dtype=float).reshape(33, 3)
    seg = bone_segments(pts)
    assert seg.shape == (len(BONES), 2, 3)
    k = BONES.index((Landmark.LEFT_HIP, Landmark.LEFT_KNEE))
    np.testing.assert_array_equal(seg[k], pts[[Landmark.LEFT_HIP, Landmark.LEFT_KNEE]])


def test_floor_grid_lies_on_the_floor_and_covers_the_footprint():
    b = Bounds(np.array([-0.2, 0.1, 0.05]), np.array([2.3, 0.6, 1.8]))
    g = floor_grid(b, spacing_m=0.5)
    assert np.all(g[..., 2] == 0.05)
    assert g[..., 0].min() <= -0.2 and g[..., 0].max() >= 2.3
    assert g[..., 1].min() <= 0.1 and g[..., 1].max() >= 0.6
    np.testing.assert_allclose(np.diff(np.unique(g[..., 0])), 0.5)
