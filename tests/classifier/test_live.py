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
    p = default_model().predict_proba(posture_features(points[40:58], "+z"))[:, 1]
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


def _knee_bend(thigh_deg: float, shank_deg: float, trunk_deg: float, fps: float = 30.0):
    """Standing 2 s, down to a pose over 0.5 s, held 1 s, back up over 0.5 s, standing 2 s."""
    up = np.array([2.0, 1.0, 3.0])
    down = np.array([thigh_deg, shank_deg, trunk_deg])
    ramp = (1 - np.cos(np.pi * (np.arange(15) + 0.5) / 15)) / 2
    angles = ([up] * 60 + [up + u * (down - up) for u in ramp] + [down] * 30
              + [down + u * (up - down) for u in ramp] + [up] * 60)
    return np.array([sk.pose(*a) for a in angles]), np.arange(len(angles)) / fps


def test_a_knee_bend_with_the_trunk_upright_is_no_sit_down():
    """Knees bent to 75 degrees, pelvis 44 % of the way down to seat height, trunk upright
    (hip flexion 60): past the sit-down rule's pelvis share (30 %) and knee midpoint, but
    the shape vote stays standing, so the label does too."""
    points, t = _knee_bend(45.0, -30.0, 15.0)
    f = posture_features(points[80], "+z")
    assert f[0] == pytest.approx(75.0) and f[1] == pytest.approx(60.0)
    assert f[5] == pytest.approx(0.78, abs=0.01)
    labels, _ = label_recording(points, t, "+z", default_model(), offline=False)
    assert set(labels) == {"standing"}
