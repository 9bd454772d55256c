"""The segmentation on the 35 labelled Kinect TUG trials (real recordings; skipped when
../shared/data is absent). Targets of issue 6: frame accuracy >= 95 % over the 6 labels,
mean |transition error| <= 0.15 s, every trial segmented."""

from __future__ import annotations

import json

import numpy as np
import pytest

from analysis.evaluation import score
from analysis.features import compute_signals
from analysis.segmentation import segment
from iaso.cli import main
from iaso.csvio import Pose3DTable, write_pose3d
from iaso.kinect import KINECT_UP_AXIS, load_kinect_trials


@pytest.fixture(scope="module")
def kinect(shared_data):
    return load_kinect_trials(shared_data / "tug_kinect_dev" / "tug_kinect_dev.npz")


@pytest.fixture(scope="module")
def predictions(kinect):
    return [segment(compute_signals(t.points, KINECT_UP_AXIS, t.fps)) for t in kinect]


def test_every_trial_is_segmented(kinect, predictions):
    assert len(kinect) == 35
    assert all(len(p.trials) == 1 and p.trials[0].complete for p in predictions)


def test_accuracy_targets_on_all_35_trials(kinect, predictions):
    s = score([p.codes for p in predictions], [t.labels for t in kinect], kinect[0].fps)
    assert s.missed == 0
    assert s.frame_accuracy >= 0.95
    assert s.abs_errors().mean() <= 0.15
    assert min(s.phase_accuracy.values()) >= 0.88


def test_held_out_half_is_close_to_the_tuned_half(kinect, predictions):
    # offsets were tuned on the even trials: the odd ones are held out
    acc = []
    for parity in (0, 1):
        idx = [i for i in range(len(kinect)) if i % 2 == parity]
        s = score([predictions[i].codes for i in idx], [kinect[i].labels for i in idx], 30.0)
        acc.append(s.frame_accuracy)
    assert acc[1] >= 0.93
    assert abs(acc[0] - acc[1]) < 0.03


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
    labels = trial.labels
    start = np.argmax(labels == 1) / trial.fps
    seated = (len(labels) - np.argmax(labels[::-1] == 5)) / trial.fps
    assert data["trials"][0]["metrics"]["total_time_s"] == pytest.approx(seated - start,
                                                                          abs=0.5)
