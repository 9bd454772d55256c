"""Unsynchronised views brought to the instant: known answers on linear motion."""

from __future__ import annotations

import numpy as np
import pytest

from iaso.dlt import triangulate
from tests.rigs import ring_rig
from tests.triangulation.synthetic import observe, standing_person, world_landmarks
from triangulation.time_align import LiveAligner, align_to_instants

FPS = 30.0


def _track(n: int, offset_s: float):
    """One camera's landmarks moving at a constant 90 px/s in x, captured ``offset_s``
    after instants k / FPS."""
    t = np.arange(n) / FPS + offset_s
    kp = np.zeros((n, 33, 3))
    kp[..., 0] = 100.0 + 90.0 * t[:, None] + 20.0 * np.arange(33)
    kp[..., 1] = 200.0 + 5.0 * np.arange(33)
    kp[..., 2] = 0.9
    return t, kp


def test_linear_motion_is_recovered_at_the_instants():
    n = 10
    inst = np.arange(n) / FPS
    t0, k0 = _track(n, 0.0)
    t1, k1 = _track(n, 0.012)  # 12 ms late: 1.08 px behind the instant
    got = align_to_instants(np.stack([t0, t1]), np.stack([k0, k1]),
                            np.zeros((2, n, 33, 3)), inst, max_gap_s=1.5 / FPS)
    _, want = _track(n, 0.0)
    np.testing.assert_allclose(got.keypoints[0], k0)  # on time: untouched
    # every instant but the first has a frame of camera 1 before it
    np.testing.assert_allclose(got.keypoints[1, 1:], want[1:], atol=1e-9)
    np.testing.assert_allclose(got.keypoints[1, 0], k1[0])  # nothing earlier: as captured
    np.testing.assert_allclose(got.offsets_s, [0.0, 0.012], atol=1e-12)
    assert list(got.interpolated) == [0, 33 * (n - 1)]


def test_early_frames_use_the_next_one_and_gaps_and_jumps_are_left():
    n = 8
    inst = np.arange(n) / FPS
    t1, k1 = _track(n, -0.010)  # captured 10 ms before each instant
    t1[5] = np.nan  # camera absent from instant 5: instants 4 and 6 lose their partner
    k1[5] = np.nan
    k1[2, 7, :2] += 60.0  # landmark 7 jumps in frame 2 (a glitch)
    got = align_to_instants(t1[None], k1[None], np.zeros((1, n, 33, 3)), inst,
                            max_gap_s=1.5 / FPS, max_jump_px=25.0)
    _, want = _track(n, 0.0)
    kp = got.keypoints[0]
    for f in (0, 3):
        np.testing.assert_allclose(kp[f], want[f], atol=1e-9)
    others = np.arange(33) != 7
    for f in (1, 2):  # both pairs of frames around the jump keep landmark 7 as captured
        np.testing.assert_allclose(kp[f, others], want[f, others], atol=1e-9)
        np.testing.assert_allclose(kp[f, 7], k1[f, 7])
    np.testing.assert_allclose(kp[4], k1[4])  # next frame 2 periods away: kept
    assert np.isnan(kp[5]).all()
    np.testing.assert_allclose(kp[6], want[6], atol=1e-9)
    np.testing.assert_allclose(kp[7], k1[7])  # no later frame


def test_triangulation_of_unsynchronised_views_becomes_exact():
    # a person walking at 1.5 m/s seen by two 30 fps cameras half a period apart
    rig = ring_rig(2, distortion=False)
    t60 = np.arange(12) / (2 * FPS)
    truth = standing_person()[None] + np.array([1.5, 0.0, 0.0]) * t60[:, None, None]
    views, world = observe(rig, truth), world_landmarks(rig, truth)
    even, odd = np.arange(2, 11, 2), np.arange(3, 12, 2)
    times = np.stack([t60[even], t60[odd]])
    kp = np.stack([views[0, even], views[1, odd]])
    wl = np.stack([world[0, even], world[1, odd]])
    got = align_to_instants(times, kp, wl, t60[even], max_gap_s=1.5 / FPS, max_jump_px=200)
    err = {name: np.linalg.norm(triangulate(rig.projections(), k[..., :2]) - truth[even],
                                axis=-1)
           for name, k in (("paired as captured", kp), ("aligned", got.keypoints))}
    before = np.median(err["paired as captured"])
    assert before > 0.01  # 2.5 cm of walking between the views, 1.4 cm off the truth
    # from the second instant on (camera 1 has a frame before it), the views meet again to
    # within a millimetre (not exactly: a straight 3D path projects to a slightly curved one)
    assert err["aligned"][1:].max() < min(0.001, 0.1 * before)
    np.testing.assert_allclose(got.world[1, 1:], world[1, even[1:]], atol=1e-9)


def test_a_left_right_swap_between_the_frames_is_not_interpolated():
    from iaso.skeleton import Landmark

    n = 4
    t1, k1 = _track(n, 0.01)
    left, right = int(Landmark.LEFT_KNEE), int(Landmark.RIGHT_KNEE)
    k1[:, right, 0] = k1[:, left, 0] + 80.0  # knees 80 px apart
    k1[2, [left, right]] = k1[2, [right, left]]  # swapped in frame 2 only
    got = align_to_instants(t1[None], k1[None], np.zeros((1, n, 33, 3)), np.arange(n) / FPS,
                            max_gap_s=1.5 / FPS)
    kp = got.keypoints[0]
    for f in (2, 3):  # the pairs (1, 2) and (2, 3) straddle the swap
        np.testing.assert_allclose(kp[f, [left, right]], k1[f, [left, right]])
    _, want = _track(n, 0.0)
    np.testing.assert_allclose(kp[1, 0], want[1, 0], atol=1e-9)  # the rest is aligned
    assert np.abs(kp[1, left] - k1[1, left]).max() > 0.5  # frame 1: before the swap


def test_live_alignment_equals_offline_for_late_cameras():
    # camera 1 captures 12 ms after each instant (the earliest frame's time): live, its view
    # is moved back from its previous frame, exactly as offline; frame 5 is dropped
    n = 9
    inst = np.arange(n) / FPS
    t0, k0 = _track(n, 0.0)
    t1, k1 = _track(n, 0.012)
    t1[5], k1[5] = np.nan, np.nan
    world = np.stack([k0, k1]) / 1000.0
    offline = align_to_instants(np.stack([t0, t1]), np.stack([k0, k1]), world, inst,
                                max_gap_s=1.5 / FPS)
    live = LiveAligner(max_gap_s=1.5 / FPS)
    for f in range(n):
        views = {0: (t0[f], k0[f], world[0, f])}
        if np.isfinite(t1[f]):
            views[1] = (t1[f], k1[f], world[1, f])
        got = live.align(inst[f], views)
        for cam, (kp, wl) in got.items():
            np.testing.assert_allclose(kp, offline.keypoints[cam, f], atol=1e-12)
            np.testing.assert_allclose(wl, offline.world[cam, f], atol=1e-12)
    assert live.moved == {1: int(offline.interpolated[1])} == {1: 33 * 6}  # not 0, 5, 6


def test_shapes_and_settings_are_checked():
    with pytest.raises(ValueError, match="do not agree"):
        align_to_instants(np.zeros((2, 3)), np.zeros((2, 4, 33, 3)), np.zeros((2, 4, 33, 3)),
                          np.zeros(3), max_gap_s=0.05)
    with pytest.raises(ValueError, match="must be > 0"):
        align_to_instants(np.zeros((1, 3)), np.zeros((1, 3, 33, 3)), np.zeros((1, 3, 33, 3)),
                          np.zeros(3), max_gap_s=0.0)


def test_in_place_in_blocks_moves_the_views_as_one_pass(monkeypatch):
    from triangulation import time_align

    rng = np.random.default_rng(4)
    n = 50
    inst = np.arange(n) / FPS
    # capture times jitter either side of the instants; camera 1 misses instants 9 and 20
    times = inst[None] + rng.uniform(-0.014, 0.014, (2, n))
    times[1, [9, 20]] = np.nan
    kp = np.stack([_track(n, 0.0)[1], _track(n, 0.0)[1]]) + rng.normal(0, 3.0, (2, n, 33, 3))
    kp[..., 2] = rng.uniform(0.3, 1.0, (2, n, 33))
    kp[1, [9, 20]] = np.nan
    world = rng.normal(0, 0.3, (2, n, 33, 3)).astype(np.float32)
    one = align_to_instants(times, kp, world, inst, max_gap_s=1.5 / FPS)
    # blocks of 4 frames: rows moved in one block are read by the next one as captured
    monkeypatch.setattr(time_align, "FRAMES_PER_BLOCK", 4)
    kp_in, world_in = kp.copy(), world.copy()
    got = align_to_instants(times, kp_in, world_in, inst, max_gap_s=1.5 / FPS, in_place=True)
    assert got.keypoints is kp_in and got.world is world_in and world_in.dtype == np.float32
    np.testing.assert_array_equal(kp_in, one.keypoints)
    np.testing.assert_allclose(world_in, one.world, rtol=1e-6, atol=1e-7)
    np.testing.assert_array_equal(got.interpolated, one.interpolated)
    assert one.interpolated.min() > 33 * n // 2  # most views were moved
    with pytest.raises(ValueError, match="in_place needs float64 keypoints"):
        align_to_instants(times, kp.astype(np.float32), world, inst, max_gap_s=0.05,
                          in_place=True)
