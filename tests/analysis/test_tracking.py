"""Stretches without tracking, and the boundaries in them."""

from __future__ import annotations

import numpy as np

from analysis.events import Bout
from analysis.segmentation import Segmentation, Trial
from analysis.tracking import mark_untracked, untracked_runs, untracked_warnings

FPS = 30.0


def _points(lost: list[tuple[int, int]], n: int = 100) -> np.ndarray:
    p = np.zeros((n, 33, 3))
    for a, b in lost:
        p[a:b, 23] = np.nan  # the left hip alone is enough to lose the person
    return p


def test_stretches_of_at_least_0_2_s_without_the_hips_are_untracked():
    # 5 frames (0.17 s) are bridged; 6 frames (0.2 s) and 30 (1 s) are reported
    assert untracked_runs(_points([(10, 15), (30, 36), (60, 90)]), FPS) == [(30, 36), (60, 90)]
    p = _points([])
    p[40:70, :, :] = np.nan
    p[40:70, 23:25] = 0.0  # the hips seen: tracked
    assert untracked_runs(p, FPS) == []


def test_a_seen_boundary_in_a_stretch_or_at_its_first_frame_after_is_estimated():
    bounds = {"start": 5, "standing": 30, "turn_start": 45, "turn_end": 46, "approach": 70,
              "seated": 90}
    status = {k: "seen" for k in bounds} | {"seated": "estimated"}
    trial = Trial(0, Bout(5, 90, slice(0, 5), slice(91, 100), 45, 0.0), bounds, [], True, [],
                  0, 100, status, [])
    seg = mark_untracked(Segmentation(np.zeros(100, np.int64), [trial]), [(31, 46), (85, 95)],
                         FPS, t0=2.0)
    (t,) = seg.trials
    assert {k for k, v in t.status.items() if v == "estimated"} == {"turn_start", "turn_end",
                                                                   "seated"}
    # seated was estimated already (for its own reason): no second note
    assert t.notes == [
        "turn start falls in 0.5 s without tracking (3.03-3.53 s): it is where the landmarks "
        "filled across it put it",
        "turn end falls in 0.5 s without tracking (3.03-3.53 s): it is where the landmarks "
        "filled across it put it"]
    assert untracked_warnings([(31, 46)], FPS, "x.csv", t0=2.0) == [
        "x.csv: the person was not tracked for 0.5 s (3.03-3.53 s); the landmarks there are "
        "filled by straight lines"]
