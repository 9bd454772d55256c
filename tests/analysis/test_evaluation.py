"""Scoring against labels: pause mapping, frame accuracy, transition errors, offset tuning."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.evaluation import Score, event_agreement, map_for_scoring, score, tune_offsets
from analysis.heldout import FamilyScore, total_change_s
from analysis.segmentation import PHASE_CODE

P, U = PHASE_CODE["pause"], PHASE_CODE["unlabelled"]


def test_pause_is_scored_as_the_walk_it_interrupts():
    codes = [0, 1, 2, P, P, 2, 3, 4, P, 5, 0]
    assert map_for_scoring(codes).tolist() == [0, 1, 2, 2, 2, 2, 3, 4, 4, 5, 0]
    # between standing up and walking: the walk that follows
    assert map_for_scoring([1, P, 2]).tolist() == [1, 2, 2]
    assert map_for_scoring([3, P, 4]).tolist() == [3, 4, 4]
    assert map_for_scoring([1, U, 2]).tolist() == [1, -1, 2]


def test_score_counts_frames_and_timing_errors():
    truth = np.repeat([0, 1, 2, 3, 4, 5, 0], 10)
    pred = truth.copy()
    pred[10:12] = 0  # sit-to-stand starts 2 frames late
    pred[40:43] = 3  # walk back starts 3 frames late
    s = score([pred], [truth], fps=10.0)
    assert s.frames == 70 and s.correct == 65
    assert s.frame_accuracy == pytest.approx(65 / 70)
    assert s.phase_accuracy["sit_to_stand"] == pytest.approx(0.8)
    assert s.transition_errors_s["start"] == [pytest.approx(0.2)]
    assert s.transition_errors_s["turn_end"] == [pytest.approx(0.3)]
    assert s.transition_errors_s["seated"] == [0.0]
    assert s.missed == 0
    assert s.abs_errors().mean() == pytest.approx(0.5 / 6)


def test_transition_errors_from_the_rows_time_stamps():
    truth = np.repeat([0, 1, 2, 3, 4, 5, 0], 10)
    pred = truth.copy()
    pred[10:12] = 0  # two rows late
    times = np.cumsum(np.where(np.arange(70) < 11, 0.1, 0.5))  # rows 0.5 s apart after row 10
    s = score([pred], [truth], fps=10.0, times=[times])
    assert s.transition_errors_s["start"] == [pytest.approx(0.5 + 0.5)]


def test_score_reports_missed_transitions_and_rejects_mismatches():
    truth = np.repeat([0, 1, 2, 3, 4, 5, 0], 5)
    pred = np.where(truth == 3, 2, truth)  # no turn predicted
    s = score([pred], [truth], 30.0)
    assert s.missed == 2
    with pytest.raises(ValueError, match="prediction of 3 frames for a trial of 35"):
        score([pred[:3]], [truth], 30.0)
    with pytest.raises(ValueError, match="2 predictions for 1 labelled trials"):
        score([pred, pred], [truth], 30.0)


def test_accuracy_interval_resamples_trials():
    truth = np.repeat([0, 1, 2, 3, 4, 5, 0], 10)
    right, half_wrong = truth.copy(), truth.copy()
    half_wrong[:35] = 9  # 35 of 70 frames wrong
    s = score([right, half_wrong], [truth, truth], 30.0)
    assert s.trial_frames == [70, 70] and s.trial_correct == [70, 35]
    assert s.frame_accuracy == pytest.approx(0.75)
    # two trials: the draws are (right, right), (right, half), (half, half), so the pooled
    # accuracy is 1, 0.75 or 0.5 and the middle 95 % of draws reach both ends
    assert s.accuracy_interval() == (pytest.approx(0.5), pytest.approx(1.0))
    # the middle 40 % of draws (2000 of every 4000) lie on 0.75, the half-and-half draws
    assert s.accuracy_interval(level=0.4) == (pytest.approx(0.75), pytest.approx(0.75))
    same = score([half_wrong] * 5, [truth] * 5, 30.0)
    assert same.accuracy_interval() == (pytest.approx(0.5), pytest.approx(0.5))


def test_tune_offsets_is_the_median_lag():
    truth = np.repeat([0, 1, 2, 3, 4, 5, 0], 10)  # start at frame 10
    events = [{"a": 8.0}, {"a": 7.0}, {"a": 12.0}]
    offsets = tune_offsets(events, [truth] * 3, {"start": ("a",), "seated": ("b",)}, fps=10.0)
    assert offsets == {"a": pytest.approx(0.2), "b": 0.0}


def test_the_total_time_moved_by_a_change_leaves_the_labels_scatter_out():
    """Errors against the labels: a trial reported 0.3 s longer than labelled, 0.6 s longer
    at half speed, is 0.3 s longer in its own time: it did not move; one 0.1 s short that
    comes out 0.1 s long at half speed (0.05 s in its own time) moved 0.15 s; a trial without
    a total, or whose changed labels lack a start, has none."""
    base = FamilyScore("unchanged", Score({}, {}, {}), total_errors_s=[0.3, -0.1, 0.2, 0.0],
                       labelled_whole=[True] * 4)
    slow = FamilyScore("0.5x", Score({}, {}, {}), total_errors_s=[0.6, 0.1, float("nan"), 0.0],
                       labelled_whole=[True, True, True, False])
    np.testing.assert_allclose(total_change_s(slow, base, 0.5), [0.0, 0.15, np.nan, np.nan])
    np.testing.assert_allclose(total_change_s(base, base), [0.0] * 4)


def test_event_agreement_scores_each_event_held_out_and_finds_one_event_found_twice():
    # a: labels 0.1 s after the event, with errors -0.1, 0, +0.1, +0.2 s about it;
    # b: the same event 0.5 s later (correlation 1); c: fires in three trials only
    a = [0.0, 0.1, 0.2, 0.3]
    b = [x + 0.5 for x in a]
    c = [0.2, float("nan"), 0.2, 0.5]
    ag = event_agreement({"a": a, "b": b, "c": c})
    assert ag.detectors == ("a", "b", "c")
    # trial 0: the others' median 0.2, error -0.2; trial 1: median 0.2, -0.1;
    # trial 2: median 0.1, +0.1; trial 3: median 0.1, +0.2
    assert ag.held_out_s[0] == pytest.approx(0.15)
    assert ag.held_out_s[1] == pytest.approx(0.15)
    # c: trial 0 median(0.2, 0.5) = 0.35 -> -0.15; trial 2 the same; trial 3 median 0.2 -> +0.3
    assert ag.held_out_s[2] == pytest.approx(0.2)
    assert ag.fired == (4, 4, 3)
    assert ag.correlation[0, 1] == pytest.approx(1.0)
    assert ag.correlation.shape == (3, 3)
    # per trial, mean of the shifted events: (-0.2 - 0.2 - 0.15) / 3, (-0.1 - 0.1) / 2,
    # (0.1 + 0.1 - 0.15) / 3, (0.2 + 0.2 + 0.3) / 3
    expect = np.mean(np.abs([-0.55 / 3, -0.1, 0.05 / 3, 0.7 / 3]))
    assert ag.combined_s["mean"] == pytest.approx(expect)
    assert ag.combined_s["median"] == pytest.approx(np.mean([0.2, 0.1, 0.1, 0.2]))
