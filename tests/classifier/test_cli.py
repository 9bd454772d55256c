"""``iaso classify`` end to end on synthetic recordings, and its answers to bad input."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from classifier.model import MODEL_VERSION
from iaso.cli import main
from iaso.csvio import Pose3DTable, read_pose3d, write_pose3d
from iaso.session import SessionInfo, SourceInfo, write_session_info
from iaso.skeleton import Landmark
from tests.classifier import skeletons as sk

FPS = 30.0
SOME = (Landmark.LEFT_HIP, Landmark.RIGHT_HIP, Landmark.LEFT_KNEE, Landmark.LEFT_ANKLE,
        Landmark.LEFT_SHOULDER, Landmark.RIGHT_SHOULDER)  # right leg not tracked at all


def _sequence():
    return sk.sequence([("standing", 2.0), ("sitting", 3.0), ("standing", 2.0)], fps=FPS)


def _partial_csv(path: Path, points: np.ndarray, t: np.ndarray, landmarks=SOME) -> None:
    """A pose3d.csv of "another system": only some landmark columns, plus a foreign one."""
    cols = ["frame", "time_s"] + [f"{lm.column}_{a}" for lm in landmarks for a in "xyz"]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow([*cols, "operator"])
        for i in range(len(t)):
            w.writerow([i, f"{t[i]:.6f}", *(f"{v:.5f}" for lm in landmarks for v in points[i, lm]),
                        "anna"])


def _expect_matches_truth(labels, truth):
    clear = truth != "transition"
    assert np.array_equal(np.asarray(labels)[clear], truth[clear])


@pytest.mark.parametrize("offline", [True, False])
def test_relabel_partial_csv_in_place(tmp_path, capsys, offline):
    points, t, truth = _sequence()
    path = tmp_path / "other.csv"
    _partial_csv(path, points @ sk.Z_UP_TO_MINUS_Y.T, t)
    before = path.read_text().splitlines()
    argv = ["classify", str(path), "--up", "-y"] + (["--offline"] if offline else [])
    assert main(argv) == 0
    assert f"{len(t)} frames labelled" in capsys.readouterr().out
    table = read_pose3d(path)
    _expect_matches_truth(table.extra["posture"], truth)
    conf = np.array(table.extra["posture_confidence"], dtype=float)
    clear = truth != "transition"
    assert (conf[clear] > 0.5).all() and ((conf >= 0.0) & (conf <= 1.0)).all()
    after = path.read_text().splitlines()
    # every other cell is untouched; the posture columns are appended
    assert after[0] == before[0] + ",posture,posture_confidence"
    assert all(a.startswith(b + ",") for a, b in zip(after[1:], before[1:], strict=True))
    # a second run rewrites the same columns instead of adding more
    assert main(argv) == 0
    assert path.read_text().splitlines()[0] == after[0]


def test_session_folder_up_axis_from_session_json_and_out_copy(tmp_path, capsys):
    points, t, truth = _sequence()
    folder = tmp_path / "session"
    folder.mkdir()
    table = Pose3DTable.empty_like(len(t))
    table.time_s = t
    table.points = points @ sk.rotation_z(40).T + [2.0, 1.0, 0.0]  # calibrated, z up
    write_pose3d(folder / "pose3d.csv", table)
    info = SessionInfo(sources=[SourceInfo(0, "cam0", "video", "x.mp4", FPS, 640, 480)],
                       mode="multi", world_frame="calibration", up_axis="+z", start_unix=0.0,
                       start_iso="1970-01-01T00:00:00+00:00", status="complete")
    write_session_info(folder, info)
    original = (folder / "pose3d.csv").read_text()
    out = tmp_path / "labelled.csv"
    assert main(["classify", str(folder), "--offline", "--out", str(out)]) == 0
    assert "up +z" in capsys.readouterr().out
    assert (folder / "pose3d.csv").read_text() == original
    _expect_matches_truth(read_pose3d(out).extra["posture"], truth)


def test_train_then_use_and_evaluate(tmp_path, capsys):
    points, t, truth = _sequence()
    samples = tmp_path / "samples.csv"
    from classifier.features import posture_features
    from classifier.model import SampleTable, write_samples

    keep = truth != "transition"
    f = posture_features(points, "+z")[keep]
    write_samples(samples, SampleTable(np.full(keep.sum(), "synthetic"),
                                       np.flatnonzero(keep), truth[keep], f))
    model = tmp_path / "model.json"
    assert main(["classify", "train", "--samples", str(samples), "--out", str(model),
                 "--neighbors", "5"]) == 0
    assert "k=5" in capsys.readouterr().out
    path = tmp_path / "rec.csv"
    _partial_csv(path, points, t)
    assert main(["classify", str(path), "--up", "+z", "--offline", "--model", str(model)]) == 0
    labels = tmp_path / "labels.csv"
    with open(labels, "w") as fh:
        fh.write("frame,label,comment\n")
        for i, lab in enumerate(truth):
            fh.write(f"{i},{lab},x\n")
    capsys.readouterr()
    assert main(["classify", "evaluate", str(path), "--labels", str(labels)]) == 0
    report = capsys.readouterr().out
    assert "(30 fps)" in report
    assert "    1.000   1.000   1.000" in report
    assert "spurious label changes: 0" in report
    assert "sit->stand   1      0" in report and "stand->sit   1      0" in report


def _error(capsys, argv) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    return err[0]


def test_bad_inputs(tmp_path, capsys):
    points, t, _ = _sequence()
    path = tmp_path / "rec.csv"
    _partial_csv(path, points, t)
    assert "no session.json beside it; give the up axis with --up" in _error(
        capsys, ["classify", str(path)])
    assert "invalid choice: '+w'" in _error(capsys, ["classify", str(path), "--up", "+w"])
    arms = tmp_path / "arms.csv"
    _partial_csv(arms, points, t, (Landmark.NOSE, Landmark.LEFT_WRIST, Landmark.LEFT_HIP))
    assert "no frame has the landmarks posture needs" in _error(
        capsys, ["classify", str(arms), "--up", "+z"])
    model = tmp_path / "model.json"
    model.write_text(json.dumps({"format": "iaso-posture-model", "version": MODEL_VERSION + 1}))
    assert f"posture model version {MODEL_VERSION + 1}, this iaso reads version" in _error(
        capsys, ["classify", str(path), "--up", "+z", "--model", str(model)])
    model.write_bytes(b"\x00\x01garbage")
    assert "not a posture model" in _error(
        capsys, ["classify", str(path), "--up", "+z", "--model", str(model)])
    assert "no such file or session folder" in _error(
        capsys, ["classify", str(tmp_path / "nope.csv"), "--up", "+z"])
    assert "missing column posture" in _error(
        capsys, ["classify", "evaluate", str(path), "--labels", str(path)])
    bad_samples = tmp_path / "s.csv"
    bad_samples.write_text("label,knee_flexion_deg\nsitting,90\n")
    assert "missing column(s)" in _error(
        capsys, ["classify", "train", "--samples", str(bad_samples), "--out",
                 str(tmp_path / "m.json")])
    assert "--neighbors must be at least 1" in _error(
        capsys, ["classify", "train", "--samples", str(bad_samples), "--out", "m", "--neighbors",
                 "0"])
    folder = tmp_path / "sess"
    folder.mkdir()
    (folder / "session.json").write_text(json.dumps({"sources": [], "mode": "single",
                                                     "world_frame": "w", "up_axis": "up",
                                                     "start_unix": 0, "start_iso": ""}))
    (folder / "pose3d.csv").write_text(path.read_text())
    assert "up_axis must be one of" in _error(capsys, ["classify", str(folder)])
