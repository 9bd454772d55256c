"""The variations of labelled recordings do what they say, and keep the labels true."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.evaluation import boundary_frames
from analysis.variations import (
    FAMILIES,
    Labelled,
    cut,
    resampled,
    resized,
    retimed,
    rotated,
    with_drift,
    with_drops,
    with_gap,
    with_noise,
    with_stop,
    with_swaps,
)
from tests.analysis import synthetic as syn

FPS = 30.0


@pytest.fixture(scope="module")
def rec() -> Labelled:
    pts, track = syn.recording()
    return Labelled.regular(pts, np.asarray(track.labels) % 6, FPS, "synthetic")


def test_rotation_keeps_the_body_and_turns_it(rec):
    r = rotated(rec, [1, 0, 0], 90.0)
    np.testing.assert_allclose(r.points[..., 1], -rec.points[..., 2], atol=1e-12)
    np.testing.assert_allclose(r.points[..., 2], rec.points[..., 1], atol=1e-12)
    assert (r.labels == rec.labels).all()


@pytest.mark.parametrize("speed", [0.5, 2.0])
def test_retimed_stretches_time_and_labels_alike(rec, speed):
    r = retimed(rec, speed)
    assert r.time_s[-1] == pytest.approx(rec.time_s[-1] / speed, abs=1 / FPS)
    for name in ("standing", "turn_end", "seated"):
        assert r.boundary_s(name) == pytest.approx(rec.boundary_s(name) / speed, abs=1 / FPS)
    # the pelvis passes the same places
    k = round(len(r.labels) / 2)
    src = round(k * speed)
    np.testing.assert_allclose(r.points[k], rec.points[src], atol=0.05)


def test_resampled_at_60_fps(rec):
    r = resampled(rec, 60.0)
    assert r.fps == 60.0 and len(r.labels) == 2 * len(rec.labels) - 1
    np.testing.assert_allclose(r.points[::2], rec.points, atol=1e-12)
    assert r.boundary_s("turn_start") == pytest.approx(rec.boundary_s("turn_start"),
                                                       abs=1 / 60)


def test_a_stop_is_inserted_still_and_labelled_as_the_phase_it_interrupts(rec):
    at = rec.boundary_s("turn_start") - 1 / FPS
    r = with_stop(rec, at, 5.0, ramp_s=0.5, sway_m=0.005)
    assert r.time_s[-1] == pytest.approx(rec.time_s[-1] + 5.5, abs=1 / FPS)
    # the turn starts once the person speeds up again: after the ramp down (0.25 s longer
    # than walking), the stop, and the first frame of the ramp up
    shift = r.boundary_s("turn_start") - rec.boundary_s("turn_start")
    assert 5.25 < shift < 5.5
    assert r.boundary_s("standing") == pytest.approx(rec.boundary_s("standing"), abs=1 / FPS)
    still = (r.time_s > at + 0.3) & (r.time_s < at + 5.2)
    assert (r.labels[still] == 2).all()  # walk out
    pelvis = r.points[still, 23]
    assert np.ptp(pelvis, axis=0).max() < 0.05  # a few millimetres of sway, no walking


def test_noise_drops_and_cut(rec):
    n = with_noise(rec, 0.02, seed=1)
    assert np.nanstd(n.points - rec.points) == pytest.approx(0.02, rel=0.05)
    d = with_drops(rec, 0.1, seed=1)
    assert len(d.labels) == pytest.approx(0.9 * len(rec.labels), rel=0.05)
    assert d.time_s[0] == 0.0 and d.time_s[-1] == rec.time_s[-1]
    c = cut(rec, 2.8)
    assert c.time_s[0] == pytest.approx(0.0, abs=1e-9)
    assert "start" not in boundary_frames(c.labels) and c.labels[0] == 1


def test_drift_has_its_size_and_wanders_where_noise_jumps(rec):
    def lag_corr(x: Labelled, lag: int) -> float:
        e = (x.points - rec.points).reshape(len(rec.points), -1)
        a, b = e[:-lag].ravel(), e[lag:].ravel()
        ok = np.isfinite(a) & np.isfinite(b)
        return float(np.corrcoef(a[ok], b[ok])[0, 1])

    d, n = with_drift(rec, 0.02, 0.3, seed=1), with_noise(rec, 0.02, seed=1)
    assert np.nanstd(d.points - rec.points) == pytest.approx(0.02, rel=0.05)
    # a Gaussian kernel of 0.3 s: exp(-(t / 0.6 s)^2) apart by t
    assert lag_corr(d, 3) == pytest.approx(np.exp(-(0.1 / 0.6) ** 2), abs=0.03)
    assert lag_corr(d, 18) == pytest.approx(np.exp(-1.0), abs=0.1)
    assert abs(lag_corr(n, 3)) < 0.02


def test_every_family_keeps_all_six_boundaries_but_the_cut_one(rec):
    for name, change in FAMILIES.items():
        b = boundary_frames(change(rec, 0).labels)
        expected = {"standing", "turn_start", "turn_end", "approach", "seated"}
        assert set(b) == (expected if name == "starts mid-rise" else {"start", *expected}), name


def _pelvis(x: Labelled) -> np.ndarray:
    return (x.points[:, 23] + x.points[:, 24]) / 2


def _thigh(x: Labelled) -> np.ndarray:
    return np.linalg.norm(x.points[:, 25] - x.points[:, 23], axis=1)


def test_a_smaller_person_walks_the_same_path_with_a_smaller_body(rec):
    r = resized(rec, 0.8, up=(0, 0, 1))
    pelvis, thigh = _pelvis, _thigh
    np.testing.assert_allclose(pelvis(r)[:, :2], pelvis(rec)[:, :2], atol=1e-12)
    floor = np.nanpercentile(rec.points[:, [27, 28], 2], 10)
    np.testing.assert_allclose(pelvis(r)[:, 2] - floor, 0.8 * (pelvis(rec)[:, 2] - floor),
                               atol=1e-12)
    np.testing.assert_allclose(thigh(r), 0.8 * thigh(rec), rtol=1e-12)
    assert (r.labels == rec.labels).all()


def test_a_gap_in_tracking_keeps_the_rows_and_empties_them(rec):
    at = rec.boundary_s("turn_start") - 1.0
    g = with_gap(rec, at, 1.0)
    assert len(g.labels) == len(rec.labels) and (g.time_s == rec.time_s).all()
    gone = np.isnan(g.points).all(axis=(1, 2))
    np.testing.assert_array_equal(gone, np.abs(rec.time_s - at) < 0.5)
    assert gone.sum() == pytest.approx(1.0 * FPS, abs=1)
    np.testing.assert_array_equal(g.points[~gone], rec.points[~gone])


def test_left_and_right_swapped_for_moments(rec):
    s = with_swaps(rec, 5, 0.3, seed=2)
    swapped = ~np.isclose(s.points[:, 23], rec.points[:, 23]).all(axis=1)
    assert swapped.sum() == pytest.approx(5 * 0.3 * FPS, abs=3)  # 5 moments (they may touch)
    np.testing.assert_array_equal(s.points[swapped][:, 23], rec.points[swapped][:, 24])
    np.testing.assert_array_equal(s.points[swapped][:, 0], rec.points[swapped][:, 0])  # nose
    np.testing.assert_array_equal(s.points[~swapped], rec.points[~swapped])
    assert (s.labels == rec.labels).all()
