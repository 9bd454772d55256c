"""The body-movement reference for delays: pelvis halfway crossings on hand-made signals."""

from __future__ import annotations

import numpy as np
import pytest

from classifier.evaluation import SIT_TO_STAND, STAND_TO_SIT, evaluate
from classifier.movement import pelvis_middles


def seq(*parts):
    return np.array([lab for lab, n in parts for _ in range(n)])


TRUTH = seq(("sitting", 20), ("transition", 10), ("standing", 30), ("transition", 10),
            ("sitting", 20))  # transitions 20..29 (middle 24.5), 60..69 (middle 64.5)


def _pelvis():
    h = np.where(np.isin(np.arange(90), range(28, 64)), 1.0, 0.6)
    h[26:28] = [0.7, 0.85]  # rises late in the first transition: halfway (0.8) at 27
    h[64:68] = [0.9, 0.85, 0.75, 0.65]  # drops in the second: halfway at 66
    return h


def test_halfway_crossings():
    m = pelvis_middles(TRUTH, _pelvis(), fps=30.0, smooth_s=0.0)
    assert m == {20: 27.0, 60: 66.0}


def test_delays_from_the_movement_middle():
    pred = seq(("sitting", 27), ("standing", 39), ("sitting", 24))  # switches at 27 and 66
    by_label = evaluate(TRUTH, pred, 30.0)
    assert by_label.delays_frames == {SIT_TO_STAND: [2.5], STAND_TO_SIT: [1.5]}
    body = evaluate(TRUTH, pred, 30.0, pelvis_middles(TRUTH, _pelvis(), 30.0, smooth_s=0.0))
    assert body.delays_frames == {SIT_TO_STAND: [0.0], STAND_TO_SIT: [0.0]}
    assert body.spurious == 0 and body.scores.f1 == 1.0
    # a transition without a reference is matched (not spurious) but not timed
    part = evaluate(TRUTH, pred, 30.0, {20: 27.0})
    assert part.delays_frames == {SIT_TO_STAND: [0.0], STAND_TO_SIT: []}
    assert part.spurious == 0 and part.missed == {SIT_TO_STAND: 0, STAND_TO_SIT: 0}


def test_no_crossing_no_levels_and_bad_input():
    flat = np.full(90, 0.8)
    assert pelvis_middles(TRUTH, flat, 30.0) == {}
    gap = _pelvis()
    gap[10:20] = np.nan
    assert 20 not in pelvis_middles(TRUTH, gap, 30.0, smooth_s=0.0)
    with pytest.raises(ValueError, match=r"\(N,\)"):
        pelvis_middles(TRUTH, flat[:-1], 30.0)
    with pytest.raises(ValueError, match="fps must be positive"):
        pelvis_middles(TRUTH, flat, 0.0)
