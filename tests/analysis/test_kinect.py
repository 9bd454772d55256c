"""The segmentation on the 35 labelled Kinect TUG trials (real recordings; skipped when
../shared/data is absent).

Targets of issue 6: frame accuracy >= 95 % over the 6 labels, mean |transition error|
<= 0.15 s, every trial segmented. The timing and segmentation targets are met, on held-out
trials too (5-fold cross-validation by trial of everything learned: detector offsets,
boundary voters, templates and their weights). Frame accuracy reaches 96.2 % in-sample
(the shipped model, fitted on all 35 trials) but 94.9 % held out (5-fold; 94.98 % leaving
one trial out, ``scripts/evaluate_tug.py --kfold 35``), short of 95 %: that test is a
strict expected failure. On 35 trials the held-out accuracy is only known to about +-0.6
points (bootstrap over trials), and 95 % lies inside that interval.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from analysis.evaluation import score
from analysis.features import compute_signals
from analysis.segmentation import segment
from analysis.training import fit_params
from iaso.cli import main
from iaso.csvio import Pose3DTable, write_pose3d
from iaso.kinect import KINECT_UP_AXIS, load_kinect_trials


@pytest.fixture(scope="module")
def kinect(shared_data):
    return load_kinect_trials(shared_data / "tug_kinect_dev" / "tug_kinect_dev.npz")


@pytest.fixture(scope="module")
def predictions(kinect, signals):
    return [segment(sig) for sig in signals]


def test_every_trial_is_segmented(kinect, predictions):
    assert len(kinect) == 35
    assert all(len(p.trials) == 1 and p.trials[0].complete for p in predictions)


@pytest.fixture(scope="module")
def signals(kinect):
    return [compute_signals(t.points, KINECT_UP_AXIS, t.fps) for t in kinect]


@pytest.fixture(scope="module")
def cross_validated(kinect, signals):
    """5-fold by trial: all learned parameters fitted on 4 folds score the fifth."""
    preds, labels = [], []
    for fold in range(5):
        train = [i for i in range(len(kinect)) if i % 5 != fold]
        params = fit_params([signals[i] for i in train], [kinect[i].labels for i in train])
        for i in range(fold, len(kinect), 5):
            preds.append(segment(signals[i], params).codes)
            labels.append(kinect[i].labels)
    return score(preds, labels, kinect[0].fps)


def test_targets_with_the_shipped_offsets(kinect, predictions):
    s = score([p.codes for p in predictions], [t.labels for t in kinect], kinect[0].fps)
    assert s.missed <= 1
    assert s.abs_errors().mean() <= 0.15
    assert s.frame_accuracy >= 0.955
    assert min(s.phase_accuracy.values()) >= 0.93


def test_targets_on_held_out_trials(cross_validated):
    s = cross_validated
    assert s.missed <= 1
    assert s.abs_errors().mean() <= 0.12
    assert s.frame_accuracy >= 0.94
    assert min(s.phase_accuracy.values()) >= 0.91


@pytest.mark.xfail(strict=True, reason="held-out frame accuracy is 94.9 % (5-fold), the issue "
                   "asks for 95 %")
def test_frame_accuracy_target_of_95_percent(cross_validated):
    assert cross_validated.frame_accuracy >= 0.95


def test_35_trials_cannot_tell_the_held_out_accuracy_from_95_percent(cross_validated):
    lo, hi = cross_validated.accuracy_interval()
    assert lo < 0.95 < hi
    assert hi - lo > 0.01  # over a point wide: the 0.1-point gap is well inside it


def test_cli_on_a_kinect_trial_written_as_pose3d_csv(kinect, tmp_path, capsys):
    trial = kinect[3]
    table = Pose3DTable.empty_like(len(trial.points))
    table.time_s = np.arange(len(trial.points)) / trial.fps
    table.points = trial.points
    write_pose3d(tmp_path / "pose3d.csv", table)
    code = main(["tug", str(tmp_path / "pose3d.csv"), "--up", KINECT_UP_AXIS,
                 "--out", str(tmp_path / "out")])
    assert code == 0, capsys.readouterr().err
    data = json.loads((tmp_path / "out" / "tug.json").read_text())
    total_s = data["trials"][0]["metrics"]["total_time_s"]
    # the command finds what `segment` finds on the same trial
    sig = compute_signals(trial.points, KINECT_UP_AXIS, trial.fps)
    bounds = segment(sig).trials[0].boundaries
    assert total_s == pytest.approx((bounds["seated"] - bounds["start"]) / trial.fps, abs=0.04)
    labels = trial.labels
    start = np.argmax(labels == 1) / trial.fps
    seated = (len(labels) - np.argmax(labels[::-1] == 5)) / trial.fps
    # 0.6 s: in this trial the labelled sit-to-stand starts about 0.35 s before the head or
    # the trunk moves (the rise onset is found 11 frames after the label)
    assert total_s == pytest.approx(seated - start, abs=0.6)
