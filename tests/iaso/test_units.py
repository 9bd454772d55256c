"""Skeletons not in metres are refused by every command that reads 3D landmarks (#20 item 5).

The real Kinect TUG trials (metres once read by `iaso.kinect`) are written as a session in
metres, centimetres (x100) and millimetres (x1000): every reader of ``pose3d.csv`` takes the
first and refuses the other two with one line naming the file and the likely unit, exit 2.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from iaso.cli import main
from iaso.errors import InputFileError
from iaso.kinect import KINECT_UP_AXIS, load_kinect_trials
from iaso.skeleton import Landmark
from iaso.units import body_scale, require_metres
from tests.kinematics.sessions import write_session

TRIAL = 3


@pytest.fixture(scope="module")
def trial_points(shared_data) -> np.ndarray:
    trials = load_kinect_trials(shared_data / "tug_kinect_dev" / "tug_kinect_dev.npz")
    return trials[TRIAL].points


@pytest.fixture(scope="module")
def sessions(trial_points, tmp_path_factory) -> dict[float, object]:
    root = tmp_path_factory.mktemp("units")
    return {k: write_session(root / f"x{k:g}", trial_points * k, up_axis=KINECT_UP_AXIS,
                             fps=30.0) for k in (1.0, 100.0, 1000.0)}


def test_the_kinect_legs_measure_as_a_persons_in_metres(trial_points):
    scale = body_scale(trial_points)
    assert scale is not None and scale.limb == "leg (hip-knee-ankle)"
    assert 0.6 < scale.median_length < 1.0
    assert scale.samples > 0.9 * 2 * len(trial_points)
    assert require_metres(trial_points, "t.csv") == scale


@pytest.mark.parametrize(("factor", "unit"), [(1000.0, "millimetres"), (100.0, "centimetres"),
                                              (10.0, "decimetres"), (39.37, "inches")])
def test_a_skeleton_in_another_unit_is_refused_naming_it(trial_points, factor, unit):
    with pytest.raises(InputFileError, match=rf"^t\.csv: median leg \(hip-knee-ankle\) "
                       rf"[0-9.]+ long, a person's is about 0\.8 m: the coordinates look "
                       rf"like {unit}; 3D landmarks must be in metres"):
        require_metres(trial_points * factor, "t.csv")


def test_a_seated_upper_body_is_judged_by_its_arms(trial_points):
    pts = trial_points.copy()
    legs = [Landmark.LEFT_KNEE, Landmark.RIGHT_KNEE, Landmark.LEFT_ANKLE, Landmark.RIGHT_ANKLE]
    pts[:, legs] = np.nan
    assert body_scale(pts).limb == "arm (shoulder-elbow-wrist)"
    assert 0.35 < body_scale(pts).median_length < 0.75
    with pytest.raises(InputFileError, match=r"median arm .* look like millimetres"):
        require_metres(pts * 1000, "t.csv")


def test_a_recording_with_nobody_in_it_is_not_judged():
    assert require_metres(np.full((5, 33, 3), np.nan), "t.csv") is None
    assert require_metres(np.zeros((0, 33, 3)), "t.csv") is None


def test_a_child_and_a_tall_adult_in_metres_pass(trial_points):
    for k in (0.5, 1.3):
        require_metres(trial_points * k, "t.csv")


def _commands(folder, out):
    return {
        "tug": ["tug", str(folder), "--out", str(out / "tug")],
        "classify": ["classify", str(folder), "--out", str(out / "labelled.csv")],
        "export trc": ["export", "trc", str(folder), "--out", str(out / "t.trc")],
        "export c3d": ["export", "c3d", str(folder), "--out", str(out / "t.c3d")],
        "export mot": ["export", "mot", str(folder), "--out", str(out / "t.mot")],
        "angles": ["angles", str(folder)],
        "replay": ["replay", str(folder), "--export", str(out / "r.gif"), "--end", "0.2",
                   "--height", "120"],
    }


@pytest.mark.parametrize("command", list(_commands("s", __import__("pathlib").Path("o"))))
@pytest.mark.parametrize(("factor", "unit"), [(1000.0, "millimetres"), (100.0, "centimetres")])
def test_every_reader_of_pose3d_refuses_it_in_one_line_with_exit_2(
        sessions, tmp_path, capsys, command, factor, unit):
    folder = sessions[factor]
    code = main(_commands(folder, tmp_path)[command])
    said = capsys.readouterr().err
    assert code == 2
    assert "Traceback" not in said and said.count("iaso: error") == 1
    err = said.splitlines()[-1]  # (after matplotlib's note on its first run, if any)
    assert err.startswith(f"iaso: error: {folder / 'pose3d.csv'}: median leg (hip-knee-ankle)")
    assert f"look like {unit}" in err
    assert not any(tmp_path.iterdir())  # nothing written


def test_tug_of_the_trial_in_metres_gives_human_gait_speeds(sessions, tmp_path, capsys):
    code = main(["tug", str(sessions[1.0]), "--out", str(tmp_path)])
    assert code == 0, capsys.readouterr().err
    data = json.loads((tmp_path / "tug.json").read_text())
    speeds = [v for t in data["trials"] for v in t["metrics"]["gait_speed_m_s"].values()]
    assert speeds and all(0.2 < s < 2.5 for s in speeds)


@pytest.mark.parametrize("command", ["classify", "export trc", "angles"])
def test_the_other_readers_take_the_trial_in_metres(sessions, tmp_path, capsys, command):
    code = main(_commands(sessions[1.0], tmp_path)[command])
    assert code == 0, capsys.readouterr().err
