"""The TUG analysis on the 35 labelled Kinect trials (real recordings; skipped when
../shared/data is absent), held out: every model is fitted on other trials than it scores.

Issue 15 asks every family of `analysis.variations.FAMILIES` (sensor tilted, stops, slower
and faster patients, another frame rate, noise, dropped frames, a late start) to keep the
unchanged trials' accuracy. The fast tests here score every family on five trials with a
model fitted on the other thirty; the held-out score of all 35 (5-fold) is checked against
the issue's targets. The full table (leave one trial out, every family) is
``scripts/evaluate_tug.py``.
"""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from analysis import tug
from analysis.events import lines_reliable
from analysis.heldout import fold_models, prepare_trials, score_family, total_change_s
from analysis.signals import runs
from analysis.training import fit_model
from analysis.tug import analyse
from analysis.variations import (
    FAMILIES,
    ONE_CAMERA,
    PATIENT,
    PATIENT_TWO_CAMERAS,
    SPEEDS,
    TWO_CAMERAS,
    Labelled,
    rotated,
    seen_by_one_camera,
    seen_by_two_cameras,
    two_camera_rig,
)
from iaso.cli import main
from iaso.csvio import Pose3DTable, write_pose3d
from iaso.kinect import KINECT_UP_AXIS, load_kinect_trials
from iaso.skeleton import MIRROR_PERMUTATION

FPS = 30.0
#: Five trials scored by a model fitted on the other thirty.
HELD = (0, 7, 14, 21, 28)


@pytest.fixture(scope="module")
def recs(shared_data) -> list[Labelled]:
    trials = load_kinect_trials(shared_data / "tug_kinect_dev" / "tug_kinect_dev.npz")
    return [Labelled.regular(t.points, t.labels, t.fps, f"trial {t.index}") for t in trials]


@pytest.fixture(scope="module")
def training(recs):
    return prepare_trials(recs, FPS, KINECT_UP_AXIS)


@pytest.fixture(scope="module")
def thirty(training):
    return fit_model([t for i, t in enumerate(training) if i not in HELD], FPS)


#: Scored by ``scripts/evaluate_tug.py`` only: three times as long at twice the rate through
#: two simulated cameras, some 25 s a trial. Its one rule of its own, a long dip at the far
#: end that never reaches the seat's height, is tested on a synthetic trial
#: (`tests.analysis.test_segmentation`).
SLOW_TO_SCORE = (PATIENT_TWO_CAMERAS,)


@pytest.fixture(scope="module")
def families(recs, thirty):
    return {name: score_family(name, change, recs, [thirty], 1, KINECT_UP_AXIS, HELD)
            for name, change in FAMILIES.items() if name not in SLOW_TO_SCORE}


#: One movement slowed, the rest not: the labels' conventions stretch with that movement
#: alone, which no one tempo can follow (see the tests below).
ONE_SLOW_MOVEMENT = ("rise 0.4x as fast", "sitting down 0.4x as fast", "turn 0.4x as fast",
                     "walks 0.5x as fast")


#: Landmarks that wander over 0.3 s by 2 cm, as a pose model's do: the rates' window follows
#: the frame-to-frame jitter, which does not see it, and the hip and shoulder lines (two
#: landmarks each, 20-35 cm apart) swing by several degrees: seated is found late and the
#: approach early (see the test below).
DRIFT = "2 cm drift over 0.3 s"

#: Families with 2 cm of joint noise: it hides the arms' smallest movements, at which the
#: labellers start some rises (trial 7's elbows move 0.7 s before its head), so there the
#: start is found nearer the head's onset, as it was unchanged before the arms counted
#: (0.47 s late in trial 7): on these five trials boundary errors 0.020-0.028 s above the
#: unchanged trials' and a total time that moves by up to 0.47 s.
NOISY = ("2 cm noise", "10 s stop, 2 cm noise")


@pytest.mark.parametrize("name", [n for n in FAMILIES
                                  if n not in (*ONE_SLOW_MOVEMENT, DRIFT,
                                               ONE_CAMERA, TWO_CAMERAS, PATIENT,
                                               *SLOW_TO_SCORE)])
def test_each_family_keeps_the_unchanged_accuracy_on_held_out_trials(families, name):
    fs, base = families[name], families["unchanged"]
    assert fs.incomplete == 0
    assert fs.score.frame_accuracy >= base.score.frame_accuracy - 0.015
    speed = SPEEDS.get(name, 1.0)
    noisy = name in NOISY
    # boundary errors in the trial's own time stay those of the unchanged trials
    assert (fs.score.abs_errors().mean() * speed
            <= base.score.abs_errors().mean() + (0.035 if noisy else 0.02))
    # and each trial's total time moves with its labelled total (in its own time, up to
    # 0.4 s over the 35 trials: 1 s untracked mid-rise, 0.5x and 0.25x speed; a recording
    # cut mid-rise has no labelled start to move with)
    moved = total_change_s(fs, base, speed)
    limit = (0.5 if noisy else 0.4) + 0.5 / FPS
    assert np.all(np.abs(moved[np.isfinite(moved)]) <= limit), moved
    assert np.isfinite(moved).all() == (name != "starts mid-rise")


def test_one_slow_movement_leaves_every_trial_complete(families):
    """Every trial still gives its result; the accuracy drops by up to 5 points (on these
    five trials 93.4 % unchanged: a rise 0.4x as fast 91.0 %, the sitting down 92.2 %, the
    turn 92.0 %, the walks 0.5x as fast 94.5 %)."""
    base = families["unchanged"].score.frame_accuracy
    for name in ONE_SLOW_MOVEMENT:
        assert families[name].incomplete == 0, name
        assert families[name].score.frame_accuracy >= base - 0.05, name


def test_wandering_landmarks_leave_every_trial_complete(families):
    """Every trial still gives its result, 2-3 points of frames lower (on these five trials
    93.2 % against 94.9 %; over all 35, held out, 92.7 % against 94.9 %, seated 0.08 s late
    and the approach 0.08 s early on average: scripts/evaluate_tug.py)."""
    fs, base = families[DRIFT], families["unchanged"]
    assert fs.incomplete == 0
    assert fs.score.frame_accuracy >= base.score.frame_accuracy - 0.03
    moved = total_change_s(fs, base)
    assert np.all(np.abs(moved) <= 0.6), moved


def test_the_issue_s_patient_gets_every_result_with_the_stop_out_of_the_turn(families):
    """Three times as slow, a 6.5 s stop before the turn, 0.8 s of sitting recorded before
    the rise, 1 cm of noise wandering over 0.3 s, 60 fps: every trial complete, the accuracy
    of the unchanged trials, and the turn starting where it is labelled, after the stop (in
    the trial's own time, on these five trials: turn start 0.02 s mean error, 0.05 s at
    most; the start, from 0.27 s of sitting in the patient's own time, 0.32 s in four and
    the first frame in the fifth; all boundaries 0.15 s against 0.13 s). Before the
    stop was judged over the patient's longer windows and its sways kept in it, the noise
    broke it into pieces and the turn started in a gap between them, up to 5.6 s early (over
    all 35 trials, held out: 93.88 % of frames, turn start 0.47 s mean error)."""
    fs, base = families[PATIENT], families["unchanged"]
    assert fs.incomplete == 0
    assert fs.score.frame_accuracy >= base.score.frame_accuracy - 0.015
    turn = np.abs(fs.score.transition_errors_s["turn_start"]) * SPEEDS[PATIENT]
    assert turn.max() <= 0.2
    assert fs.score.abs_errors().mean() * SPEEDS[PATIENT] <= base.score.abs_errors().mean() + 0.04


def test_a_trial_seen_by_one_camera_without_errors_is_where_it_was(recs):
    """The single-camera path on exact 2D and world landmarks gives the trial back, in the
    sensor's axes, up to one rigid motion (the room frame is levelled on the floor, the
    Kinect looks down at it), bone lengths held constant and a 6 Hz low-pass."""
    from iaso.skeleton import LIMB_JOINTS
    from monocular.evaluation import rigid_alignment

    rec = recs[0]
    got = seen_by_one_camera(rec, 0.0, 0.0, 0.0)
    limb = [int(j) for j in LIMB_JOINTS]
    aligned = rigid_alignment(got.points, rec.points)
    err = np.linalg.norm(aligned[:, limb] - rec.points[:, limb], axis=-1)
    assert np.nanmedian(err) < 0.015 and np.nanpercentile(err, 95) < 0.06
    pelvis = np.linalg.norm((aligned - rec.points)[:, [23, 24]].mean(axis=1), axis=-1)
    assert np.nanmedian(pelvis) < 0.01
    # the sensor's axes: up is +y, within the Kinect's own few degrees of pitch
    up = np.nanmedian(got.points[:, [11, 12]].mean(1) - got.points[:, [23, 24]].mean(1), 0)
    assert np.degrees(np.arccos(up[1] / np.linalg.norm(up))) < 20.0


def test_a_trial_seen_by_two_cameras_without_errors_is_where_it_was(recs):
    """Two simulated cameras looking at the far end of the walkway, exact landmarks,
    triangulated by iaso process's offline path: the trial comes back in the sensor's
    frame, within the spatio-temporal refinement's constant bone lengths (which the
    Kinect's skeleton does not keep; without the refinement 1.7 mm median)."""
    from iaso.skeleton import LIMB_JOINTS

    for cam in two_camera_rig(0.5).cameras:  # both look at the point 4 m along the view
        np.testing.assert_allclose(cam.project(np.array([[0.0, 0.0, 4.0]])), [[960, 540]],
                                   atol=1e-6)
    rec = recs[0]
    got = seen_by_two_cameras(rec, 0.5, 0.0, 0.0, 0.0)
    limb = [int(j) for j in LIMB_JOINTS]
    err = np.linalg.norm(got.points[:, limb] - rec.points[:, limb], axis=-1)
    assert np.nanmedian(err) < 0.02 and np.nanpercentile(err, 95) < 0.08


def test_one_camera_s_noisy_line_orientations_are_not_used(recs, families):
    """Through one camera with a pose model's errors (8 cm of relative depth, 3 px, over
    0.2 s) the shoulder and hip lines lie 14-30 deg from across the walkway while walking,
    against 2-10 deg as recorded: the line detectors are left out, the voters fitted
    without the line channels vote, and the result says so; so are the elbows' and wrists'
    events, which that depth places as badly. Every trial is complete (the seated limits
    rise to the noise where no frame is quiet at them). On these five trials 92.3 % against
    94.9 %; over all 35, held out: 91.4 % of frames (87.2 % with the lines used, 90.5 %
    with no voters), against 94.9 % unchanged, which the arms that one camera cannot use
    raised from 94.7 % (scripts/evaluate_tug.py)."""
    fs, base = families[ONE_CAMERA], families["unchanged"]
    assert fs.incomplete == 0
    assert fs.score.frame_accuracy >= base.score.frame_accuracy - 0.03
    model = fit_model(prepare_trials(recs[1:], FPS, KINECT_UP_AXIS), FPS, voters=False)
    seen = analyse(FAMILIES[ONE_CAMERA](recs[0], 0).points, recs[0].time_s, KINECT_UP_AXIS,
                   model)
    recorded = analyse(recs[0].points, recs[0].time_s, KINECT_UP_AXIS, model)
    assert seen.line_noise_deg > 14.0 and recorded.line_noise_deg < 6.0
    assert any("timed from the walking path alone" in w for w in seen.warnings)
    assert not any("walking path alone" in w for w in recorded.warnings)


def test_two_cameras_with_a_pose_model_s_errors_leave_every_trial_complete(families):
    """The robot's default, a calibrated pair 0.5 m apart at the sensor's place, each
    camera's landmarks with a pose model's errors: at 3-5 m a 0.5 m baseline measures depth
    to about 10 cm, so the lines are noise in most trials (26 of 35 over 12 deg) and are left
    out, with the limbs' events. On these five trials 91.7 % against 94.9 %; over all 35,
    held out, 91.8 % (91.6 % before the arms counted in the trials where the lines are
    used; 90.2 % with the lines used in all), against 94.9 % unchanged
    (scripts/evaluate_tug.py)."""
    fs, base = families[TWO_CAMERAS], families["unchanged"]
    assert fs.incomplete == 0
    assert fs.score.frame_accuracy >= base.score.frame_accuracy - 0.035


def test_the_patient_s_stop_at_the_far_end_seen_by_the_pair_is_never_part_of_the_turn(
        recs, training):
    """Trial 25 as the issue's patient through the robot's pair (three times as slow, a
    6.5 s stop before the turn, 60 fps), held out: the lines are noise, the turn is found
    from the walking path, 0.3 m before its farthest point, which the patient reaches just
    before stopping. The turn starts after the stop, 0.05 s before the label (8.35 s
    before it, at the stop's slowing down, when only a stop less than 0.5 s after the
    onset found counted)."""
    i = 25
    model = fit_model([t for k, t in enumerate(training) if k != i], FPS)
    rec = FAMILIES[PATIENT_TWO_CAMERAS](recs[i], i)
    res = analyse(rec.points, rec.time_s, KINECT_UP_AXIS, model, rec.name)
    (trial,) = res.segmentation.trials
    assert trial.complete and not lines_reliable(res.line_noise_deg)
    found = res.timebase.time_of(trial.boundaries["turn_start"])
    ((_, stop_end),) = [(a, b) for a, b in runs(res.canonical.pauses)
                        if b - a > 5 * res.timebase.fps]
    assert res.timebase.time_of(stop_end) <= found
    assert found == pytest.approx(rec.boundary_s("turn_start"), abs=0.3)


@pytest.mark.parametrize("name", ["rise 0.4x as fast", "turn 0.4x as fast",
                                  "sitting down 0.4x as fast"])
def test_a_slow_rise_turn_or_sitting_down_is_played_at_its_own_tempo(recs, thirty, families,
                                                                     name):
    """A rise, a turn or a sitting down 2.5 times as slow as the rest of the trial: played
    at its own tempo over the window the model learnt, it scores better than at the trial's
    one tempo."""
    one_tempo = score_family(name, FAMILIES[name], recs, [replace(thirty, tempo_windows={})],
                             1, KINECT_UP_AXIS, HELD)
    # on these five trials: the rise 93.4 % against 88.6 %, the turn 94.7 % against 92.0 %,
    # the sitting down 93.3 % against 88.9 %
    assert families[name].score.frame_accuracy > one_tempo.score.frame_accuracy + 0.004


@pytest.mark.parametrize("name, gain", [("rise 0.4x as fast", 0.004),
                                        ("turn 0.4x as fast", 0.004),
                                        ("sitting down 0.4x as fast", -0.002)])
def test_a_slow_movement_is_played_again_within_its_phase_found(recs, thirty, families,
                                                                monkeypatch, name, gain):
    """Played at its own tempo only over the window learnt, and not again within the
    phase found (`analysis.canonical.over_phases`), a slow rise's walk off runs too fast
    and standing is found early. On these five trials the rise 93.4 % against 92.6 %, the
    turn 94.7 % against 93.5 %, the sitting down 93.3 % against 93.4 %."""
    monkeypatch.setattr(tug, "phase_windows", lambda canon, seg: [])
    window_only = score_family(name, FAMILIES[name], recs, [thirty], 1, KINECT_UP_AXIS, HELD)
    assert families[name].score.frame_accuracy > window_only.score.frame_accuracy + gain


def test_a_tilted_sensor_changes_nothing(families):
    base = families["unchanged"].score
    for name in ("pitched +10 deg", "pitched -10 deg", "rolled +10 deg", "rolled -10 deg"):
        assert families[name].score.frame_accuracy == pytest.approx(base.frame_accuracy,
                                                                    abs=0.003), name
        moved = total_change_s(families[name], families["unchanged"])
        np.testing.assert_allclose(moved, 0.0, atol=1.5 / FPS, err_msg=name)


def _mirrored(rec: Labelled) -> Labelled:
    """The recording of a person walking the mirror image of the trial (turning the other
    way): the lateral axis reversed and every left landmark swapped with its right twin."""
    pts = rec.points * np.array([-1.0, 1.0, 1.0])
    return replace(rec, points=pts[:, list(MIRROR_PERMUTATION)])


@pytest.mark.parametrize("change", [
    lambda r: rotated(r, [0.0, 1.0, 0.0], 90.0),  # the walkway across the sensor's view
    lambda r: rotated(r, [0.0, 1.0, 0.0], 180.0),  # the walkway the other way round
    _mirrored,
    lambda r: replace(r, points=r.points + np.array([1.5, 0.3, 3.0])),  # elsewhere in the room
], ids=["yawed 90 deg", "yawed 180 deg", "mirrored", "moved 3 m"])
def test_where_the_walkway_lies_and_which_way_the_person_turns_change_nothing(
        recs, thirty, change):
    """Every boundary is made of the body's own frame (its vertical, the walking direction,
    left and right), so the sensor's heading and position and the side the person turns to
    leave every boundary where it was (to rounding)."""
    for i in HELD:
        base = analyse(recs[i].points, recs[i].time_s, KINECT_UP_AXIS, thirty, "trial")
        rec = change(recs[i])
        res = analyse(rec.points, rec.time_s, KINECT_UP_AXIS, thirty, "trial")
        (a,), (b,) = base.segmentation.trials, res.segmentation.trials
        assert a.boundaries == b.boundaries, i


def test_the_tempo_of_slowed_and_hastened_trials_is_measured(families):
    base = np.asarray(families["unchanged"].tempo)
    np.testing.assert_allclose(families["0.5x speed"].tempo, 2 * base, rtol=0.15)
    np.testing.assert_allclose(families["2x speed"].tempo, base / 2, rtol=0.15)


@pytest.fixture(scope="module")
def five_fold(recs, training):
    """5-fold by trial: every model fitted on four folds scores the fifth."""
    models = fold_models(training, 5, FPS)
    return score_family("unchanged", FAMILIES["unchanged"], recs, models, 5, KINECT_UP_AXIS)


def test_targets_on_held_out_trials(five_fold):
    s = five_fold.score
    assert five_fold.incomplete == 0
    assert s.missed <= 1
    assert s.abs_errors().mean() <= 0.12
    assert s.frame_accuracy >= 0.94
    assert min(s.phase_accuracy.values()) >= 0.91


@pytest.mark.xfail(strict=True, reason="held-out frame accuracy is 94.66 % (5-fold; 94.92 % "
                   "leaving one trial out), issue 15 asks for 95 %")
def test_frame_accuracy_target_of_95_percent(five_fold):
    assert five_fold.score.frame_accuracy >= 0.95


def test_cli_on_a_kinect_trial_written_as_pose3d_csv(recs, thirty, tmp_path, capsys):
    trial = recs[HELD[1]]
    table = Pose3DTable.empty_like(len(trial.points))
    table.time_s = trial.time_s
    table.points = trial.points
    write_pose3d(tmp_path / "pose3d.csv", table)
    thirty.save(tmp_path / "model.json")
    code = main(["tug", str(tmp_path / "pose3d.csv"), "--up", KINECT_UP_AXIS,
                 "--model", str(tmp_path / "model.json"), "--out", str(tmp_path / "out")])
    assert code == 0, capsys.readouterr().err
    data = json.loads((tmp_path / "out" / "tug.json").read_text())
    total_s = data["trials"][0]["metrics"]["total_time_s"]
    # the command finds what the analysis finds on the same trial
    res = analyse(trial.points, trial.time_s, KINECT_UP_AXIS, thirty)
    b = res.segmentation.trials[0].boundaries
    assert total_s == pytest.approx((b["seated"] - b["start"]) / FPS, abs=1e-3)
    labels = trial.labels
    start = np.argmax(labels == 1) / FPS
    seated = (len(labels) - np.argmax(labels[::-1] == 5)) / FPS
    assert total_s == pytest.approx(seated - start, abs=0.8)
    # the Kinect looks down at the walkway: the vertical is 7 degrees off its y axis
    assert data["vertical_found"]["angle_to_hint_deg"] == pytest.approx(7.0, abs=1.5)
