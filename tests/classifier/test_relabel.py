"""Relabelling a long real recording's ``pose3d.csv``: the labels of the whole recording at
once, written row by row, every other cell as it was."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from classifier import neighbours
from classifier.datasets import kinect_recordings
from classifier.labelling import label_recording
from classifier.model import default_model
from classifier.relabel import classify_csv
from iaso.csvio import Pose3DTable, read_pose3d, write_pose3d


@pytest.fixture(scope="module")
def kinect_csv(shared_data, tmp_path_factory):
    """Twelve Kinect TUG trials end to end (3,800 frames, up +y) as a ``pose3d.csv`` with a
    foreign column and a stale ``posture`` column in the middle of the extras."""
    recs = kinect_recordings(shared_data)[:12]
    points = np.concatenate([r.points for r in recs])
    table = Pose3DTable.empty_like(len(points))
    table.time_s = np.arange(len(points)) / recs[0].fps
    table.points = points
    table.extra = {"operator": ["anna, \"b\""] * len(points), "posture": ["x"] * len(points),
                   "note": [f"n{i}" for i in range(len(points))]}
    path = tmp_path_factory.mktemp("relabel") / "pose3d.csv"
    write_pose3d(path, table)
    return path


def _rows(path):
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.reader(fh))


@pytest.mark.parametrize("offline", [True, False])
def test_a_long_recording_gets_the_labels_of_the_whole_at_once_and_nothing_else_changes(
        kinect_csv, tmp_path, monkeypatch, offline):
    model = default_model()
    out = tmp_path / "labelled.csv"
    labels, conf = classify_csv(kinect_csv, "+y", model, offline=offline, out=out)
    table = read_pose3d(kinect_csv)
    assert len(labels) == len(table) > 3 * neighbours.QUERY_CHUNK
    assert {"sitting", "standing"} <= set(labels)
    monkeypatch.setattr(neighbours, "QUERY_CHUNK", 10**9)  # every frame's distances at once
    want_labels, want_conf = label_recording(table.points, table.time_s, "+y", model,
                                             offline=offline)
    np.testing.assert_array_equal(labels, want_labels)
    np.testing.assert_array_equal(conf, want_conf)
    before, after = _rows(kinect_csv), _rows(out)
    header = before[0] + ["posture_confidence"]
    assert after[0] == header
    p, c = header.index("posture"), header.index("posture_confidence")
    assert len(after) == len(before)
    for i, (a, b) in enumerate(zip(after[1:], before[1:], strict=True)):
        assert a[p] == labels[i] and a[c] == f"{conf[i]:.3f}"
        assert a[:p] + a[p + 1:c] == b[:p] + b[p + 1:]
    labelled = read_pose3d(out)
    np.testing.assert_array_equal(labelled.points, table.points)
    assert labelled.extra["operator"][0] == "anna, \"b\""
