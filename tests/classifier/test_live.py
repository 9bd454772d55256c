"""The per-frame API `iaso record` calls."""

from __future__ import annotations

import numpy as np
import pytest

from classifier.features import posture_features
from classifier.labelling import label_recording
from classifier.live import LivePostureClassifier
from classifier.model import default_model
from iaso.errors import UsageError
from tests.classifier import skeletons as sk


def test_live_labels_a_sit_stand_sequence_with_small_lag():
    points, t, truth = sk.sequence([("standing", 2.0), ("sitting", 3.0), ("standing", 2.0)])
    clf = LivePostureClassifier(up_axis="+z")
    out = [clf.update(points[i], t[i]) for i in range(len(t))]
    labels = np.array([lab for lab, _ in out])
    clear = truth != "transition"
    assert np.array_equal(labels[clear], truth[clear])
    conf = np.array([c for _, c in out])
    assert (conf[clear] > 0.5).all() and (conf <= 1.0).all()
    # the same as labelling the whole recording in live mode
    again, _ = label_recording(points, t, "+z", default_model(), offline=False)
    assert np.array_equal(again, labels)


def test_unknown_when_the_person_is_lost_and_when_legs_are_missing():
    clf = LivePostureClassifier(model=default_model(), up_axis="-y")
    lost = np.full((33, 3), np.nan)
    assert clf.update(lost, 0.0) == ("unknown", 0.0)
    standing = sk.standing() @ sk.Z_UP_TO_MINUS_Y.T
    for i in range(10):
        label, conf = clf.update(standing, 0.1 + i / 30)
    assert label == "standing" and conf > 0.9
    assert clf.update(lost, 0.5)[0] == "standing"  # a short gap holds the label
    assert clf.update(lost, 1.2) == ("unknown", 0.0)


def test_bad_arguments():
    with pytest.raises(UsageError, match="up axis must be one of"):
        LivePostureClassifier(up_axis="z")
    clf = LivePostureClassifier(up_axis="+z")
    with pytest.raises(ValueError, match=r"\(33, 3\)"):
        clf.update(np.zeros((25, 3)), 0.0)


def test_a_tracking_glitch_holds_the_label():
    """Legs folded up for 0.6 s while standing (as the Kinect does during a turn): the pose
    is voted sitting, but it cannot be reached in one frame, so the label holds."""
    points, t, _ = sk.sequence([("standing", 3.0)])
    points[40:58] = sk.pose(90.0, -30.0, 10.0)  # knee 120 degrees, thigh horizontal
    clf = LivePostureClassifier(up_axis="+z")
    out = [clf.update(points[i], t[i]) for i in range(len(t))]
    assert [lab for lab, _ in out] == ["standing"] * len(t)
    assert all(c == 0.5 for _, c in out[40:58])
    p = default_model().standing_probability(posture_features(points[40:58], "+z"))
    assert (p < 0.5).all()  # what the shape alone would have said


def test_live_switch_comes_with_the_movement():
    """A 1 s sit-down and stand-up: the live switch is within 0.2 s after the middle."""
    points, t, truth = sk.sequence([("standing", 2.0), ("sitting", 3.0), ("standing", 2.0)])
    labels, conf = label_recording(points, t, "+z", default_model(), offline=False)
    assert (conf[truth != "transition"] > 0.5).all()
    tr = np.flatnonzero(truth == "transition")
    middles = [tr[tr < 150].mean(), tr[tr > 150].mean()]
    switches = np.flatnonzero(labels[1:] != labels[:-1]) + 1
    assert len(switches) == 2
    assert (conf[switches] >= 0.5).all()  # a switch the shape vote does not back yet: 0.5
    assert all(0 <= s - m <= 0.2 * 30 for s, m in zip(switches, middles, strict=True))
