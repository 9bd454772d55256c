"""The thesis' measures on hand-made label sequences, and the label file readers."""

from __future__ import annotations

import numpy as np
import pytest

from classifier.evaluation import (
    SIT_TO_STAND,
    STAND_TO_SIT,
    combine,
    delay_stats,
    evaluate,
    find_transitions,
    format_report,
)
from classifier.labelfile import predictions_on_grid, read_predictions, read_reference_labels
from iaso.errors import InputFileError


def seq(*parts):
    return np.array([lab for lab, n in parts for _ in range(n)])


TRUTH = seq(("sitting", 10), ("transition", 5), ("standing", 20), ("transition", 4),
            ("sitting", 11))  # transitions 10..14 (middle 12) and 35..38 (middle 36.5)


def test_transitions_and_directions():
    tr = find_transitions(TRUTH)
    assert [(t.first, t.last, t.direction, t.middle) for t in tr] == [
        (10, 14, SIT_TO_STAND, 12.0), (35, 38, STAND_TO_SIT, 36.5)]
    same = find_transitions(seq(("sitting", 3), ("transition", 2), ("sitting", 3)))
    assert same[0].direction is None


def test_perfect_and_delayed_switches():
    pred = seq(("sitting", 12), ("standing", 25), ("sitting", 13))  # switches at 12 and 37
    ev = evaluate(TRUTH, pred, fps=10.0)
    assert (ev.scores.precision, ev.scores.recall, ev.scores.f1) == (1.0, 1.0, 1.0)
    assert ev.delays_frames == {SIT_TO_STAND: [0.0], STAND_TO_SIT: [0.5]}
    assert ev.spurious == 0
    late = seq(("sitting", 17), ("standing", 20), ("sitting", 13))  # switch at 17: +5 frames
    ev = evaluate(TRUTH, late, fps=10.0)
    assert ev.delays_frames[SIT_TO_STAND] == [5.0]
    # frames 15, 16 are standing but predicted sitting; the switch is not spurious
    assert (ev.scores.tp, ev.scores.fn, ev.scores.fp) == (18, 2, 0)
    assert ev.scores.recall == pytest.approx(0.9)
    assert ev.scores.f1 == pytest.approx(2 * 18 / (2 * 18 + 2))
    assert ev.spurious == 0


def test_spurious_changes_and_flicker_inside_transitions():
    pred = seq(("sitting", 12), ("standing", 25), ("sitting", 13))
    pred[20:23] = "sitting"  # flicker in the middle of standing: 2 spurious changes
    pred[10] = "standing"  # flicker inside the first transition: allowed
    ev = evaluate(TRUTH, pred, fps=10.0)
    assert ev.spurious == 2 and ev.spurious_frames == [20, 23]
    # the switches are the entries that hold, not the flicker
    assert ev.delays_frames == {SIT_TO_STAND: [0.0], STAND_TO_SIT: [0.5]}
    assert (ev.scores.tp, ev.scores.fn) == (17, 3)


def test_unknown_counts_as_not_standing_and_as_a_change():
    pred = seq(("sitting", 12), ("standing", 25), ("sitting", 13))
    pred[25:28] = "unknown"
    ev = evaluate(TRUTH, pred, fps=10.0)
    assert ev.scores.unknown == 3 and ev.scores.fn == 3
    assert ev.spurious == 2


def test_missed_switch_and_early_switch():
    ev = evaluate(TRUTH, np.full(TRUTH.size, "sitting"), fps=10.0)
    assert ev.missed == {SIT_TO_STAND: 1, STAND_TO_SIT: 1}
    assert ev.delays_frames[STAND_TO_SIT] == []
    assert np.isnan(ev.scores.precision) and ev.scores.recall == 0.0
    early = seq(("sitting", 8), ("standing", 29), ("sitting", 13))  # 4 frames early
    ev = evaluate(TRUTH, early, fps=10.0)
    assert ev.delays_frames[SIT_TO_STAND] == [-4.0] and ev.spurious == 0


def test_delay_stats_and_combine_and_report():
    assert delay_stats([1.0, 3.0, 2.0]) == (1.0, 3.0, 2.0, 1.0)
    assert delay_stats([2.0]) == (2.0, 2.0, 2.0, 0.0)
    assert all(np.isnan(delay_stats([])))
    pred = seq(("sitting", 12), ("standing", 25), ("sitting", 13))
    both = combine([evaluate(TRUTH, pred, 10.0), evaluate(TRUTH, pred, 10.0)])
    assert both.scores.tp == 40 and both.delays_frames[STAND_TO_SIT] == [0.5, 0.5]
    text = format_report(both, "title")
    assert "title" in text and "spurious label changes: 0" in text
    assert "stand->sit   2      0     0.5   0.5   0.50  0.00  frames |   0.05" in text


def test_evaluate_input_errors():
    with pytest.raises(ValueError, match="must be"):
        evaluate(TRUTH, TRUTH[:-1], 10.0)
    with pytest.raises(ValueError, match="fps"):
        evaluate(TRUTH, TRUTH, 0.0)


def test_label_files(tmp_path):
    ranges = tmp_path / "r.csv"
    ranges.write_text("first_frame,last_frame,label\n0,2,standing\n3,4,transition\n"
                      "5,6,sitting\n")
    assert read_reference_labels(ranges) == {0: "standing", 1: "standing", 2: "standing",
                                             3: "transition", 4: "transition", 5: "sitting",
                                             6: "sitting"}
    per_frame = tmp_path / "f.csv"
    per_frame.write_text("frame,label,note\n10,sitting,x\n11,transition,\n12,standing,y\n")
    assert read_reference_labels(per_frame) == {10: "sitting", 11: "transition",
                                                12: "standing"}
    for text, msg in (("frame,label\n1,lying\n", "row 2, column label"),
                      ("a,label\n1,sitting\n", "first_frame,last_frame,label or frame,label"),
                      ("first_frame,last_frame,label\n5,2,sitting\n", "before first_frame"),
                      ("frame,label\nx,sitting\n", "expected a frame number"),
                      ("", "empty file")):
        bad = tmp_path / "bad.csv"
        bad.write_text(text)
        with pytest.raises(InputFileError, match=msg):
            read_reference_labels(bad)


def test_predictions_reader_and_grid(tmp_path):
    path = tmp_path / "p.csv"
    path.write_text("frame,time_s,posture\n0,0.0,sitting\n1,0.05,sitting\n3,0.15,standing\n")
    frames, labels, t = read_predictions(path)
    grid, pred, fps = predictions_on_grid(frames, labels, t, None, path)
    assert list(grid) == [0, 1, 2, 3] and list(pred) == ["sitting", "sitting", "unknown",
                                                         "standing"]
    assert fps == pytest.approx(20.0)
    assert predictions_on_grid(frames, labels, t, 30.0, path)[2] == 30.0
    path.write_text("frame,posture\n0,sitting\n1,sitting\n")
    with pytest.raises(InputFileError, match="give --fps"):
        predictions_on_grid(*read_predictions(path), None, path)
    path.write_text("frame,time_s\n0,0\n")
    with pytest.raises(InputFileError, match="missing column posture"):
        read_predictions(path)
    path.write_text("frame,posture\n0,lying\n")
    with pytest.raises(InputFileError, match=r"sitting\|standing\|unknown"):
        read_predictions(path)
