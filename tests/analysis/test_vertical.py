"""The vertical found from the body: a tilted sensor, rotation invariance, the hint check
and the floor contact check."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.signals import midpoint
from analysis.variations import Labelled, rotated
from analysis.vertical import angle_deg, estimate_vertical
from iaso.skeleton import Landmark
from tests.analysis import synthetic as syn

FPS = 30.0
Z = np.array([0.0, 0.0, 1.0])


def _rotation(axis, deg) -> np.ndarray:
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    a = np.radians(deg)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(a) * kx + (1 - np.cos(a)) * kx @ kx


@pytest.mark.parametrize(("axis", "deg"), [([0, 1, 0], 15.0), ([0, 1, 0], -15.0),
                                           ([1, 0, 0], 10.0), ([1, 1, 0], -8.0)],
                         ids=["pitched +15", "pitched -15", "rolled +10", "tilted -8"])
def test_a_tilted_sensor_gives_the_true_vertical(axis, deg):
    pts, _ = syn.recording()
    r = _rotation(axis, deg)
    v = estimate_vertical(pts @ r.T, FPS, Z)
    assert angle_deg(v.up, r @ Z) < 1.0
    assert v.angle_to_hint_deg == pytest.approx(abs(deg), abs=1.0)
    assert v.method == "body axis + level walk"
    assert v.warnings == []


@pytest.mark.parametrize("deg", [15.0, -15.0])
def test_a_slow_walker_s_walk_is_levelled_too(deg):
    """Four times as slow (walks at 0.25 m/s, never the usual 0.3 m/s): the walk is
    levelled at the patient's own speed, so a pitched sensor still gives the true vertical."""
    pts, _ = syn.recording(slow=4.0)
    r = _rotation([0, 1, 0], deg)
    v = estimate_vertical(pts @ r.T, FPS, Z)
    assert v.method == "body axis + level walk"
    assert angle_deg(v.up, r @ Z) < 1.0


def test_the_vertical_turns_with_the_recording_whatever_the_hint():
    pts, track = syn.recording((-1,))
    rec = Labelled.regular(pts, track.labels, FPS)
    base = estimate_vertical(pts, FPS, Z).up
    for axis, deg in (([1, 0, 0], 25.0), ([0.3, 1, 0.2], -40.0)):
        moved = rotated(rec, axis, deg)
        v = estimate_vertical(moved.points, FPS, np.array([0.0, 1.0, 0.0]))
        assert angle_deg(v.up, _rotation(axis, deg) @ base) < 0.05


def test_a_hint_more_than_20_degrees_off_is_reported():
    pts, _ = syn.recording()
    v = estimate_vertical(pts, FPS, np.array([0.0, 1.0, 0.0]), "walk.csv")
    assert angle_deg(v.up, Z) < 1.0
    assert v.angle_to_hint_deg == pytest.approx(90.0, abs=1.0)
    assert v.warnings == [
        "walk.csv: the vertical found from the body is 90 deg from the given up axis; the "
        "body's is used (check --up or the calibration's up axis)"]
    upside_down = estimate_vertical(pts, FPS, -Z, "walk.csv")
    assert upside_down.angle_to_hint_deg == pytest.approx(180.0, abs=1.0)
    assert "180 deg from the given up axis" in upside_down.warnings[0]


def test_feet_never_still_on_the_floor_are_reported():
    pts, _ = syn.recording()
    feet = [Landmark.LEFT_ANKLE, Landmark.RIGHT_ANKLE, Landmark.LEFT_HEEL, Landmark.RIGHT_HEEL,
            Landmark.LEFT_FOOT_INDEX, Landmark.RIGHT_FOOT_INDEX]
    t = np.arange(len(pts)) / FPS
    pts[:, feet, 2] += 0.3 * np.sin(2 * np.pi * 1.5 * t)[:, None]  # never still
    v = estimate_vertical(pts, FPS, Z, "walk.csv")
    assert v.floor_contact_s < 1.0
    assert v.warnings == [f"walk.csv: the feet are still on the floor for only "
                          f"{v.floor_contact_s:.1f} s; the floor height (and the pelvis height "
                          "above it) is uncertain"]


def test_without_a_walk_the_body_axis_alone_is_used():
    track = syn.Track()
    syn.sit(track, 1.0)
    syn.sit_to_stand(track)
    syn.stand_still(track, 3.0)
    pts = syn.render(track)
    v = estimate_vertical(pts, FPS)
    assert v.method == "body axis" and v.hint is None and v.angle_to_hint_deg is None
    # standing straight: the ankle-to-shoulder line is vertical
    assert angle_deg(v.up, Z) < 2.0
    assert np.isfinite(midpoint(pts, (Landmark.LEFT_HIP,))).all()
