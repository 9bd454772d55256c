"""Signals from 3D poses: up axes, midpoints, gaps, leg length, walking direction, the
landmark check, and the swap-blind body rotation."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.channels import CHANNELS, channels
from analysis.errors import LandmarkError
from analysis.features import compute_signals
from analysis.signals import (
    RATE_NOISE_M_S,
    check_landmarks,
    derivative,
    fill_gaps,
    jitter_m,
    leg_length,
    midpoint,
    rate_noise,
    rate_window_s,
    speed_less_noise,
    up_vector,
)
from iaso.skeleton import MIRROR_PERMUTATION, Landmark
from tests.analysis.synthetic import SHANK_M, SIT_H, THIGH_M, recording, render

Z = np.array([0.0, 0.0, 1.0])


def test_up_vector_and_errors():
    assert up_vector("-y").tolist() == [0.0, -1.0, 0.0]
    assert up_vector("+z").tolist() == [0.0, 0.0, 1.0]
    with pytest.raises(ValueError, match="up axis must be one of"):
        up_vector("z")


def test_midpoint_uses_available_landmarks_and_nan_when_none():
    pts = np.full((3, 33, 3), np.nan)
    pts[0, Landmark.LEFT_HIP] = [0, 0, 1]
    pts[0, Landmark.RIGHT_HIP] = [0, 2, 1]
    pts[1, Landmark.LEFT_HIP] = [5, 5, 5]
    mid = midpoint(pts, (Landmark.LEFT_HIP, Landmark.RIGHT_HIP))
    assert mid[0].tolist() == [0, 1, 1]
    assert mid[1].tolist() == [5, 5, 5]
    assert np.isnan(mid[2]).all()


def test_fill_gaps_interpolates_linearly():
    x = np.array([0.0, np.nan, np.nan, 3.0, np.nan])
    assert fill_gaps(x).tolist() == [0.0, 1.0, 2.0, 3.0, 3.0]


def test_leg_length_of_the_stick_figure():
    pts, _ = recording()
    assert leg_length(pts) == pytest.approx(THIGH_M + SHANK_M, abs=0.01)


def test_walking_direction_found_from_the_data():
    pts, _ = recording()
    yaw = np.radians(35.0)
    rot = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
    moved = pts @ rot.T + [1.0, -2.0, 0.3]
    sig = compute_signals(moved, Z, 30.0)
    assert sig.axis_m @ (rot @ [1.0, 0.0, 0.0]) == pytest.approx(1.0, abs=2e-3)
    # seated pelvis height above the floor, taken at the lowest foot landmarks (2 cm up)
    assert sig.height_m.min() == pytest.approx(SIT_H - 0.02, abs=0.01)


def test_body_rotation_is_blind_to_left_right_swaps():
    """A 180 degree turn shows as 180 degrees of rotation whether or not the skeleton's
    left and right are swapped on the way back (a sensor that mirrors a person walking
    away)."""
    pts, track = recording((1,))
    sig = compute_signals(pts, Z, 30.0)
    b = track.boundaries[0]
    fps = 30.0
    before, after = round((b["turn_start"] - 0.2) * fps), round((b["turn_end"] + 0.2) * fps)
    assert abs(sig.rotation_deg[after] - sig.rotation_deg[before]) == pytest.approx(180, abs=8)
    swapped = pts.copy()
    back = slice(after, round(b["approach"] * fps))
    for left, right in ((Landmark.LEFT_HIP, Landmark.RIGHT_HIP),
                        (Landmark.LEFT_SHOULDER, Landmark.RIGHT_SHOULDER)):
        swapped[back, left], swapped[back, right] = pts[back, right], pts[back, left]
    sig2 = compute_signals(swapped, Z, 30.0)
    np.testing.assert_allclose(sig2.rotation_deg[back], sig.rotation_deg[back], atol=0.5)


def test_check_landmarks_names_the_missing_ones():
    pts, _ = recording()
    pts[:, Landmark.LEFT_KNEE] = np.nan
    pts[:, Landmark.RIGHT_KNEE] = np.nan
    with pytest.raises(LandmarkError, match="left_knee, right_knee missing"):
        check_landmarks(pts, "walk.csv")
    with pytest.raises(ValueError, match=r"shape \(N, 33, 3\)"):
        check_landmarks(np.zeros((4, 25, 3)))


def test_the_jitter_is_the_landmark_noise_a_trial_was_rendered_with():
    """Independent noise of 0, 5 and 20 mm on a whole synthetic trial (sitting, rising,
    walking, turning): the jitter is the noise, the movement adding under 1.5 mm."""
    _, track = recording()
    assert jitter_m(render(track, noise_m=0.0)) < 0.0015
    for sd in (0.005, 0.02):
        assert jitter_m(render(track, noise_m=sd, seed=3)) == pytest.approx(sd, rel=0.1)


def test_the_rates_window_grows_with_the_jitter_until_their_noise_is_small():
    """The window stays at 9 frames (0.3 s at 30 fps) for a clean recording; for 2 cm of
    jitter it grows until the slope of that noise has a deviation of at most 0.03 m/s (17
    frames), and never beyond 0.7 s."""
    assert rate_window_s(0.0, 30.0) == pytest.approx(9 / 30)
    assert rate_window_s(0.002, 30.0) == pytest.approx(9 / 30)
    assert rate_window_s(0.02, 30.0) == pytest.approx(17 / 30)
    assert rate_window_s(1.0, 30.0) <= 0.7
    for jitter in (0.01, 0.02, 0.03):
        n = round(rate_window_s(jitter, 60.0) * 60.0)
        assert jitter * 60.0 * np.sqrt(12.0 / (n * (n * n - 1))) <= RATE_NOISE_M_S
        shorter = n - 2
        assert jitter * 60.0 * np.sqrt(12.0 / (shorter * (shorter * shorter - 1))) > \
            RATE_NOISE_M_S


def test_a_rate_s_noise_and_a_speed_less_it():
    """The rate of pure noise has the deviation `rate_noise` gives; a still landmark in that
    noise reads a 3D speed of some 1.6 deviations, less the noise about none, and a walking
    speed of 1 m/s stays within 0.2 %."""
    rng = np.random.default_rng(1)
    fps, window = 30.0, 0.5
    noise = rng.normal(0.0, 0.02, (20000, 3))
    sd = rate_noise(0.02, fps, window)
    v = derivative(noise, fps, window)
    assert v.std(axis=0) == pytest.approx([sd] * 3, rel=0.03)
    assert np.median(np.linalg.norm(v, axis=1)) == pytest.approx(1.54 * sd, rel=0.05)
    assert np.median(speed_less_noise(v, sd)) < 0.3 * sd
    walking = derivative(noise + np.arange(20000)[:, None] / fps * [1.0, 0.0, 0.0], fps, window)
    assert np.median(speed_less_noise(walking, sd)) == pytest.approx(1.0, rel=0.002)


def test_a_noisy_recording_s_head_is_still_while_seated():
    """With 2 cm of noise on every joint, the seated head's speed stays under the
    detectors' 0.1 m/s "quiet" (0 in nine frames of ten: the rates' window follows the
    jitter, and what the noise adds to a speed is taken off); over a clean recording's
    0.3 s window the noise alone reads 0.07 m/s, and 0.11 m/s in one frame in ten."""
    _, track = recording()
    noisy = render(track, noise_m=0.02, seed=5)
    sig = compute_signals(noisy, Z, 30.0)
    assert sig.jitter_m == pytest.approx(0.02, rel=0.1)
    seated = slice(10, 50)  # the first 2 s are seated
    assert np.percentile(sig.head_speed[seated], 90) < 0.01
    fixed = compute_signals(noisy, Z, 30.0, jitter=0.0)
    assert fixed.rate_window_s == pytest.approx(0.3)
    assert np.median(fixed.head_speed[seated]) > 0.06
    assert np.percentile(fixed.head_speed[seated], 90) > 0.1


def test_the_voters_channels_are_blind_to_a_left_right_swap():
    """Every landmark given its twin's position for 0.3 s in the walk: no channel moves by
    more than a few percent of its range (the turn rate is the shoulder and hip lines',
    which a swap leaves where they are; the body heading's turned by 180 deg in a frame)."""
    pts, _ = recording()
    swapped = pts.copy()
    walk = slice(round(4.0 * 30), round(4.3 * 30))
    swapped[walk] = swapped[walk][:, list(MIRROR_PERMUTATION)]
    a = channels(compute_signals(pts, Z, 30.0))
    b = channels(compute_signals(swapped, Z, 30.0))
    span = np.ptp(a, axis=0) + 1e-9
    worst = np.max(np.abs(a - b), axis=0) / span
    assert worst[CHANNELS.index("turn_rate")] < 0.05
    assert np.all(worst < 0.25), dict(zip(CHANNELS, worst.round(3), strict=True))
