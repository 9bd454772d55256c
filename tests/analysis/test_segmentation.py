"""Phase segmentation on synthetic TUG recordings with known phase times, through the whole
analysis: stops, slow patients, tilted sensors, frame rates, partial recordings."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from analysis.evaluation import score
from analysis.events import BOUNDARIES, DETECTORS, Bout, _rises_through
from analysis.features import compute_signals
from analysis.pauses import find_pauses, upright_threshold
from analysis.segmentation import (
    PHASE_CODE,
    Params,
    after_stops,
    combine,
    find_bouts,
    upright_mask,
)
from analysis.signals import runs
from analysis.timebase import to_rows
from analysis.tug import analyse
from analysis.variations import (
    Labelled,
    _sitting_down_at,
    phases_retimed,
    rotated,
    with_gap,
    with_stop,
)
from tests.analysis import synthetic as syn

FPS = 30.0
Z = np.array([0.0, 0.0, 1.0])
#: The boundaries follow the labelling convention learnt on the Kinect trials (e.g. the
#: turn ends some time after the turn point, the start is put before the head moves), which
#: differs from the synthetic figure's own event times by up to 0.27 s (the start).
TOL_S = 0.3
PHASE_ORDER = ["sit_to_stand", "walk_out", "turn", "walk_back", "turn_to_sit"]


def _analyse(model, pts: np.ndarray, up: str = "+z", fps: float = FPS):
    return analyse(pts, None, up, model, "synthetic", rate=fps)


def _seconds(res, trial, name: str) -> float:
    return trial.boundaries[name] / res.timebase.fps


def _check_boundaries(res, track, tol_s: float = TOL_S) -> None:
    trials = res.segmentation.trials
    assert len(trials) == len(track.boundaries)
    for trial, truth in zip(trials, track.boundaries, strict=True):
        assert trial.complete, trial.problems
        for name in BOUNDARIES:
            assert _seconds(res, trial, name) == pytest.approx(truth[name], abs=tol_s), name


def _names(trial) -> list[str]:
    return [p[0] for p in trial.phases]


@pytest.mark.parametrize("side", [1, -1], ids=["left turn", "right turn"])
def test_single_trial_phases_match_known_times(model, side):
    pts, track = syn.recording((side,))
    res = _analyse(model, pts)
    _check_boundaries(res, track)
    s = score([res.segmentation.codes], [np.asarray(track.labels)], FPS)
    # The figure's own event times are not the Kinect labellers' convention (TOL_S): 0.942
    # when every boundary was its events' median, 0.9351 with the mean at the four inner
    # ones, which is better held out on the labelled trials (`analysis.segmentation.combine`).
    assert s.frame_accuracy > 0.935
    (trial,) = res.segmentation.trials
    assert _names(trial) == PHASE_ORDER
    assert set(trial.status.values()) == {"seen"} and trial.notes == []
    assert res.canonical.tempo == pytest.approx(1.1, abs=0.1)


def test_a_stop_mid_walk_is_a_pause(model):
    pts, track = syn.recording((1,), pause_s=4.0)
    res = _analyse(model, pts)
    _check_boundaries(res, track)
    labels = np.asarray(track.labels)
    true_pause = labels == syn.CODES["pause"]
    pred_pause = res.segmentation.codes == PHASE_CODE["pause"]
    assert (pred_pause & true_pause).sum() >= 0.9 * true_pause.sum()
    assert (pred_pause & ~true_pause).sum() <= 3
    assert _names(res.segmentation.trials[0]) == ["sit_to_stand", "walk_out", "pause",
                                                  "walk_out", "turn", "walk_back",
                                                  "turn_to_sit"]
    # scored as the walk it interrupts
    s = score([res.segmentation.codes], [np.where(true_pause, syn.CODES["walk_out"], labels)],
              FPS)
    assert s.frame_accuracy > 0.945  # 0.947: the figure is not the labellers (TOL_S)


def test_a_10_s_stop_before_the_turn_is_a_pause_and_the_turn_starts_after_it(model):
    """The Parkinson's case: a long standing stop at the far end, then the turn. No frame
    of the stop is part of the turn, and the turn starts when the body starts turning."""
    pts, track = syn.recording((1,), stop_before_turn_s=10.0)
    res = _analyse(model, pts)
    _check_boundaries(res, track)
    (trial,) = res.segmentation.trials
    assert _names(trial) == ["sit_to_stand", "walk_out", "pause", "turn", "walk_back",
                             "turn_to_sit"]
    turn_start = track.boundaries[0]["turn_start"]
    stop = slice(round((turn_start - 10.0) * FPS), round(turn_start * FPS))
    codes = res.segmentation.codes[stop]
    assert (codes == PHASE_CODE["turn"]).sum() == 0
    assert (codes == PHASE_CODE["pause"]).mean() > 0.95
    assert trial.phases[2][2] - trial.phases[2][1] == pytest.approx(10.0 * FPS, abs=6)
    assert res.metrics[0].total_time_s == pytest.approx(
        track.boundaries[0]["seated"] - track.boundaries[0]["start"], abs=0.5)


def test_a_slow_patient_s_stop_in_noisy_landmarks_is_never_part_of_the_turn(model):
    """The issue's Parkinson's patient through noisier landmarks: twice as slow, a 6 s stop
    before the turn, 1.5 cm of noise on every joint. No frame of the stop is turn, and
    every boundary is within 0.2 s of where it is without the noise (measured: 0.07 s)."""
    clean, track = syn.recording((1,), stop_before_turn_s=6.0, slow=2.0)
    res = _analyse(model, syn.render(track, 0.015, seed=1))
    (trial,), (without,) = res.segmentation.trials, _analyse(model, clean).segmentation.trials
    assert trial.complete
    for name in BOUNDARIES:
        assert _seconds(res, trial, name) == pytest.approx(_seconds(res, without, name),
                                                           abs=0.2), name
    turn_start = track.boundaries[0]["turn_start"]
    stop = slice(round((turn_start - 6.0) * FPS), round(turn_start * FPS))
    codes = res.segmentation.codes[stop]
    assert (codes == PHASE_CODE["turn"]).sum() == 0
    assert (codes == PHASE_CODE["pause"]).mean() > 0.95


class _Path:
    """The signals `after_stops` reads: a walk out to 3 m at frame 100 and back, the
    shoulder and hip lines turning 20 deg between frames 60 and 70."""

    fps = FPS
    path_m = np.concatenate([np.linspace(0.0, 3.0, 101), np.linspace(2.97, 0.0, 100)])
    rotation_deg = np.interp(np.arange(201), [60, 70], [0.0, 20.0])

    def __len__(self) -> int:
        return 201


@pytest.mark.parametrize("lines, stop, snapped", [
    (True, 92, False),   # 1 s after the onset found, and the lines say the body turned
    (False, 92, True),   # 0.27 m from the farthest point: the walk out ended there
    (False, 85, False),  # 0.48 m from it: the person walks on after the stop
    (False, 74, True),   # less than 0.5 s after the onset; the lines' 20 deg not read
    (True, 74, False),   # ... where the lines are trusted: a freeze in the turn
])
def test_a_turn_found_before_a_stop_at_the_far_end_starts_after_it(lines, stop, snapped):
    bout = Bout(10, 190, slice(0, 10), slice(190, 201), 100, 0.0)
    out = after_stops({"turn_start": 60, "approach": None}, [stop], _Path(), Params(), bout,
                      lines)
    assert out["turn_start"] == (stop if snapped else 60)


@pytest.mark.parametrize("into_s", [0.3, 0.8])
def test_a_freeze_in_the_turn_is_a_pause_inside_it(model, into_s):
    """A 3 s freeze 0.3 s or 0.8 s after the turn starts: the body has turned before it
    (by 10 deg or more), so the turn starts where it does without the freeze, and the
    freeze is a pause between two parts of the turn, never walk out."""
    pts, track = syn.recording((1,))
    rec = Labelled.regular(pts, np.asarray(track.labels) % 6, FPS)
    at = rec.boundary_s("turn_start") + into_s
    res = _analyse(model, with_stop(rec, at, 3.0, seed=2).points)
    (trial,) = res.segmentation.trials
    assert trial.complete
    assert _seconds(res, trial, "turn_start") == pytest.approx(
        track.boundaries[0]["turn_start"], abs=TOL_S)
    assert _names(trial)[:5] == ["sit_to_stand", "walk_out", "turn", "pause", "turn"]


def test_a_stop_in_front_of_the_chair_is_part_of_the_turn_to_sit(model):
    """Back at the chair, turned, the person stands 5 s before sitting down: the turn to
    sit starts where it does without the stop, and the stop is a pause inside it."""
    pts, track = syn.recording((1,))
    rec = Labelled.regular(pts, np.asarray(track.labels) % 6, FPS)
    at = rec.boundary_s("seated") - 2.1  # before the pelvis lowers (the sit takes 2 s)
    res = _analyse(model, with_stop(rec, at, 5.0, seed=3).points)
    (trial,) = res.segmentation.trials
    assert trial.complete
    assert _seconds(res, trial, "approach") == pytest.approx(
        track.boundaries[0]["approach"], abs=TOL_S)
    assert _names(trial)[-3:] == ["turn_to_sit", "pause", "turn_to_sit"]


def test_a_hold_on_the_way_down_is_not_yet_seated(model):
    """Sitting down, the person holds still a third of the way up for 3 s, then sits:
    seated is when the pelvis reaches the seat (within 0.3 s of the changed recording's
    label), not at the hold (3.9 s early before the seat was looked for below it), so the
    total time includes the hold. (It reads 0.7 s long: the hold lengthens the sit-down,
    so the tempo reads slower and the start is put 0.4 s earlier.)"""
    pts, track = syn.recording((1,))
    rec = Labelled.regular(pts, np.asarray(track.labels) % 6, FPS)
    held = with_stop(rec, _sitting_down_at(rec, 0.35), 3.0, seed=4)
    res = _analyse(model, held.points)
    (trial,) = res.segmentation.trials
    assert trial.complete
    assert _seconds(res, trial, "seated") == pytest.approx(held.boundary_s("seated"),
                                                           abs=TOL_S)
    assert res.metrics[0].total_time_s == pytest.approx(
        held.boundary_s("seated") - held.boundary_s("start"), abs=0.8)


def test_a_40_s_trial_of_a_slow_patient(model):
    """Every movement 3.6 times as slow (a 3 m TUG of 44 s): every boundary found, the
    tempo measured, the total time within 5 %. The slowed figure eases below 0.1 m/s for
    about a second at the end of its rise and before it sits; on its own scale that is
    slow movement, not a stop, so no pause is found (`PauseRule.at_tempo`)."""
    pts, track = syn.recording((1,), slow=3.6, walk_m=3.0)
    truth = track.boundaries[0]
    total = truth["seated"] - truth["start"]
    assert 40.0 < total < 45.0
    res = _analyse(model, pts)
    (trial,) = res.segmentation.trials
    assert trial.complete
    assert res.canonical.tempo > 3.5
    assert not res.canonical.pauses.any()
    assert find_pauses(compute_signals(pts, Z, FPS)).any()  # at the trials' pace: stops
    assert res.metrics[0].total_time_s == pytest.approx(total, rel=0.05)
    walks = [n for n in _names(trial) if n != "pause"]
    assert [n for k, n in enumerate(walks) if k == 0 or n != walks[k - 1]] == PHASE_ORDER
    # every boundary within the synthetic tolerance in the trial's own time (the tempo found
    # is that of the slowed figure against the Kinect trials')
    for name in BOUNDARIES:
        if name == "standing":  # see below
            continue
        assert _seconds(res, trial, name) == pytest.approx(
            truth[name], abs=TOL_S * res.canonical.tempo), name
    # standing is the pelvis within 3 % of its standing height, which the slowed figure
    # reaches 1.5 s before its rise ends (it eases into its last centimetre)
    assert truth["standing"] - 1.6 < _seconds(res, trial, "standing") < truth["standing"]


@pytest.mark.parametrize("deg", [15.0, -15.0])
def test_a_sensor_pitched_15_degrees_gives_the_same_phases(model, deg):
    pts, track = syn.recording((1,))
    level = _analyse(model, pts)
    tilted = rotated(Labelled.regular(pts, track.labels, FPS), [0, 1, 0], deg)
    res = _analyse(model, tilted.points)  # the hint is still +z: 15 degrees off
    assert res.vertical.angle_to_hint_deg == pytest.approx(15.0, abs=1.0)
    assert res.vertical.warnings == []
    for name in BOUNDARIES:
        assert res.segmentation.trials[0].boundaries[name] == pytest.approx(
            level.segmentation.trials[0].boundaries[name], abs=1), name


@pytest.mark.parametrize("fps", [15.0, 60.0, 120.0])
def test_any_frame_rate_gives_the_same_boundaries_in_seconds(model, fps):
    pts30, _ = syn.recording((1,))
    b30 = _analyse(model, pts30).segmentation.trials[0].boundaries
    pts, track = syn.recording((1,), fps=fps)
    res = _analyse(model, pts, fps=fps)
    _check_boundaries(res, track, TOL_S + 0.5 / fps)  # a boundary falls on a frame
    trial = res.segmentation.trials[0]
    for name in BOUNDARIES:
        assert _seconds(res, trial, name) == pytest.approx(b30[name] / 30.0, abs=0.1), name
    # the phases go back to every recorded row
    rows = to_rows(res.segmentation.codes, res.timebase)
    assert len(rows) == len(pts)
    # one 15 fps frame is 67 ms of the boundaries' errors; the figure is not labelled by the
    # Kinect labellers' convention (see test_single_trial_phases_match_known_times)
    expected = 0.93 if fps < 30 else 0.935
    assert score([rows], [np.asarray(track.labels)], fps).frame_accuracy > expected


def test_two_trials_in_one_recording_are_each_found(model):
    pts, track = syn.recording((1, -1))
    res = _analyse(model, pts)
    _check_boundaries(res, track)
    t0, t1 = res.segmentation.trials
    assert t0.end_frame < t1.first_frame
    between = res.segmentation.codes[t0.end_frame:t1.first_frame]
    assert (between == PHASE_CODE["sitting"]).all()


def test_y_up_data_in_another_orientation(model):
    pts, track = syn.recording((-1,))
    # x -> z (depth), z -> y (up), walking towards a camera like the Kinect
    as_y_up = np.stack([pts[..., 1], pts[..., 2], 4.0 - pts[..., 0]], axis=-1)
    _check_boundaries(_analyse(model, as_y_up, "+y"), track)


def test_a_recording_starting_mid_rise_starts_at_its_first_frame(model):
    pts, track = syn.recording((1,))
    truth = track.boundaries[0]
    first = round((truth["start"] + 0.8) * FPS)  # half way up
    res = _analyse(model, pts[first:])
    (trial,) = res.segmentation.trials
    assert trial.complete
    assert trial.boundaries["start"] == 0 and trial.status["start"] == "estimated"
    assert trial.notes == ["the recording starts while the person is rising: the start is "
                           "its first frame"]
    assert _names(trial) == PHASE_ORDER
    m = res.metrics[0]
    assert m.total_time_at_least
    assert m.total_time_s == pytest.approx(truth["seated"] - first / FPS, abs=TOL_S)


def test_a_recording_ending_in_the_walk_back_gives_what_it_can(model):
    pts, track = syn.recording((1,))
    b = track.boundaries[0]
    cut = int((b["turn_end"] + 1.0) * FPS)
    res = _analyse(model, pts[:cut])
    (trial,) = res.segmentation.trials
    assert not trial.complete and trial.problems == []
    assert trial.boundaries["approach"] is None and trial.status["approach"] == "missing"
    assert trial.boundaries["seated"] == cut and trial.status["seated"] == "estimated"
    assert "ends before the person is seated" in trial.notes[0]
    assert _names(trial) == ["sit_to_stand", "walk_out", "turn", "walk_back"]
    assert trial.phases[-1][2] == cut
    assert trial.boundaries["turn_end"] / FPS == pytest.approx(b["turn_end"], abs=TOL_S)
    m = res.metrics[0]
    assert m.total_time_at_least and m.total_time_s == pytest.approx(cut / FPS - b["start"],
                                                                     abs=TOL_S)


def test_standing_up_and_sitting_down_without_walking_is_not_forced_into_phases(model):
    track = syn.Track()
    syn.sit(track, 2.0)
    syn.sit_to_stand(track)
    syn.walk(track, 0.3, 0.3, "walk_out", step_m=0.3)
    syn.sit_down(track, (0.0, 0.0))
    syn.sit(track, 2.0, track.last("x"), track.last("y"))
    res = _analyse(model, syn.render(track))
    (trial,) = res.segmentation.trials
    assert not trial.complete
    assert any("no turn found" in p for p in trial.problems)
    names = set(_names(trial))
    assert "turn" not in names and "walk_back" not in names
    assert "unlabelled" in names
    assert res.metrics[0].total_time_s is None


def test_only_hips_knees_ankles_feet_shoulders_and_head_are_enough(model):
    pts, track = syn.recording((1,))
    keep = [syn.L.NOSE, syn.L.LEFT_SHOULDER, syn.L.RIGHT_SHOULDER, syn.L.LEFT_HIP,
            syn.L.RIGHT_HIP, syn.L.LEFT_KNEE, syn.L.RIGHT_KNEE, syn.L.LEFT_ANKLE,
            syn.L.RIGHT_ANKLE, syn.L.LEFT_FOOT_INDEX, syn.L.RIGHT_FOOT_INDEX]
    sparse = np.full_like(pts, np.nan)
    sparse[:, keep] = pts[:, keep]
    _check_boundaries(_analyse(model, sparse), track)


def test_a_boundary_in_a_second_without_tracking_is_estimated_and_says_so(model):
    """The person is lost for 1 s around the start of the turn (every landmark NaN): the
    stretch is reported, the turn start found in it is estimated with a note, and the
    boundaries outside it are still seen and right."""
    pts, track = syn.recording((1,))
    truth = track.boundaries[0]
    pts = with_gap(Labelled.regular(pts, np.asarray(track.labels) % 6, FPS),
                   truth["turn_start"], 1.0).points
    lost = np.isnan(pts).all(axis=(1, 2))
    res = _analyse(model, pts)
    ((a, b),) = res.untracked
    assert (a, b) == (np.flatnonzero(lost)[0], np.flatnonzero(lost)[-1] + 1)
    assert any("not tracked for 1.0 s" in w for w in res.warnings)
    (trial,) = res.segmentation.trials
    assert trial.complete
    assert trial.status["turn_start"] == "estimated"
    assert any(n.startswith("turn start falls in 1.0 s without tracking") for n in trial.notes)
    for name in ("start", "standing", "approach", "seated"):
        assert trial.status[name] == "seen", name
        assert _seconds(res, trial, name) == pytest.approx(truth[name], abs=TOL_S), name
    assert a <= trial.boundaries["turn_start"] <= b


def test_a_rise_slower_than_the_rest_of_the_trial_is_timed_at_its_own_tempo(model):
    """The synthetic trial with its sit-to-stand 2.5 times as slow (the labels stretch with
    it): the rise is played at its own tempo, and every boundary after standing is where it
    is known. The start and standing follow the labelling conventions learnt on the Kinect
    trials, which differ from the synthetic figure's own event times (at its normal pace
    the start comes 0.13 s early and standing 0.2 s); those differences stretch with the
    rise (here the start 0.53 s early, standing 0.3 s, within 2.5 times 0.2 s). The
    Kinect trials with a rise 0.4x
    as fast score 1.4 points higher at the rise's own tempo (scripts/evaluate_tug.py)."""
    pts, track = syn.recording((1,))
    rec = Labelled.regular(pts, np.asarray(track.labels) % 6, FPS)
    (base,) = _analyse(model, rec.points).segmentation.trials
    at_pace = {name: base.boundaries[name] / FPS - rec.boundary_s(name)
               for name in ("start", "standing")}
    slow = phases_retimed(rec, {"sit_to_stand": 0.4})
    res = _analyse(model, slow.points)
    assert res.canonical.own_tempo["rise"] / res.canonical.tempo > 2.0
    (trial,) = res.segmentation.trials
    assert trial.complete and set(trial.status.values()) == {"seen"}
    for name in BOUNDARIES[2:]:
        assert _seconds(res, trial, name) == pytest.approx(slow.boundary_s(name),
                                                           abs=TOL_S), name
    err = {name: _seconds(res, trial, name) - slow.boundary_s(name) for name in at_pace}
    assert at_pace["standing"] < 0 and 2.5 * at_pace["standing"] - 1 / FPS <= err["standing"] < 0
    assert -1.2 < err["start"] < 0.0


def test_a_rotation_onset_is_where_it_last_rose_through_its_level_before_its_peak():
    # a noise swing to 18 deg at frames 10-12, then the real turn from frame 30 to 90 deg
    x = np.zeros(60)
    x[10:13] = 18.0
    x[30:] = np.minimum(90.0, 3.0 * (np.arange(30) + 1))
    assert _rises_through(x, 15.0, 0, 60) == 35.0  # 3 * 6 = 18 > 15 at frame 35
    assert _rises_through(x, 15.0, 0, 13) == 10.0  # before the turn: the swing is the peak
    assert _rises_through(x + 20.0, 15.0, 5, 60) == 5.0  # above it all along: the start
    assert np.isnan(_rises_through(np.full(60, 10.0), 15.0, 0, 60))  # never above
    assert np.isnan(_rises_through(x, 15.0, 20, 20))  # nothing to search


def test_seated_limits_rise_to_the_noise_only_where_no_frame_is_quiet_at_them():
    """A seated detector takes its own limit; only where no frame is that quiet (a pose
    model's landmarks seen by one camera, noisier than the limit while seated) does it take
    3 robust deviations of the rate over the seated rest (the `one camera` family of
    test_kinect: without this, a trial of five had no seated boundary)."""
    from analysis.events import SETTLED_SD, _noise_level, _settles

    rng = np.random.default_rng(0)
    rate = np.concatenate([np.linspace(1.0, 0.2, 30), rng.normal(0.0, 0.1, 200)])
    rest = slice(30, 230)
    assert _noise_level(rate, rest) == pytest.approx(SETTLED_SD * 0.1, rel=0.1)
    assert _noise_level(rate, slice(0, 2)) == 0.0

    def quiet_at(limit):  # first frame of the settling ramp under the limit
        below = np.nonzero(np.abs(rate[:30]) < limit)[0]
        return float(below[0]) if len(below) else float("nan")

    assert _settles(quiet_at, 0.5, 0.3) == quiet_at(0.5)  # found at its own limit
    assert np.isnan(quiet_at(0.1)) and _settles(quiet_at, 0.1, 0.3) == quiet_at(0.3)
    assert np.isnan(_settles(quiet_at, 0.1, 0.05))  # the noise is lower: nothing to raise


def test_a_long_stop_at_the_far_end_with_the_pelvis_reading_low_is_no_sitting():
    """A patient stops 8 s at the far end while the pelvis there reads lower than the
    sit/stand midpoint (a sensor losing the legs, a vertical a few degrees off): longer than
    `Params.far_dip_s`, but never down near the seat's height, so it is no sitting and the
    trial is one bout. Down at the seat's height it would be a sitting (two bouts)."""
    pts, _ = syn.recording((1,), stop_before_turn_s=8.0)
    sig = compute_signals(pts, Z, FPS)
    h = sig.height_rel
    threshold = upright_threshold(h)
    seated = float(np.median(h[: round(FPS)]))
    far = (sig.path_m - sig.path_m[0] > 1.5) & (h > threshold)
    assert far.sum() / FPS > 8.0
    for level, bouts in ((threshold - 0.3 * (threshold - seated), 1), (seated + 0.02, 2)):
        low = replace(sig, height_rel=np.where(far, level, h))
        assert len(runs(upright_mask(low, Params()))) == bouts, level
    # without the depth rule, only the 3 s one: split
    low = replace(sig, height_rel=np.where(far, threshold - 0.3 * (threshold - seated), h))
    assert len(runs(upright_mask(low, Params(far_dip_rel=1.0)))) == 2


def test_a_boundary_is_the_mean_of_its_shifted_events_and_the_start_their_median():
    fps = 30.0
    events = {d: np.nan for names in DETECTORS.values() for d in names}
    a, b, c = DETECTORS["start"][:3]
    events.update({a: 10.0, b: 12.0, c: 20.0})
    first, second = DETECTORS["standing"][:2]
    events.update({first: 13.0, second: 13.0})  # 13: one frame after the start
    d, e, f = DETECTORS["turn_end"]
    events.update({d: 100.0, e: 103.0, f: 112.0})  # mean 105, median 103
    bounds = combine(events, {a: 0.1, b: 0.0, c: -0.1, f: -0.1}, fps)
    assert bounds["start"] == 13  # median of 13, 12, 17: one moved event leaves it
    assert bounds["standing"] == 14
    assert bounds["turn_start"] is None
    assert bounds["turn_end"] == 104  # (100 + 103 + 109) / 3
    # the seated: the mean of its events, their median where the lines and limbs are noise
    g, h, k = DETECTORS["seated"][:3]
    events.update({g: 200.0, h: 203.0, k: 212.0})
    assert combine(events, {}, fps)["seated"] == 205
    assert combine(events, {}, fps, ("start", "seated"))["seated"] == 203


def test_the_arms_events_follow_the_body_through_left_right_swaps():
    """The synthetic figure's arms hang from its shoulders: the elbows start moving with the
    forward lean that begins the rise (2.0 s), its wrists come to rest as it sits (12.9 s).
    Left and right swapped for 0.3 s just before the rise (a tracker confusing the sides)
    change neither: each pair is followed from frame to frame."""
    from analysis.events import detect_events

    pts, track = syn.recording((1,))
    known = track.boundaries[0]
    sig = compute_signals(pts, Z, FPS)
    bout = find_bouts(sig, Params())[0]
    ev = detect_events(sig, bout)
    assert abs(ev["elbows_move"] / FPS - known["start"]) <= 0.2
    assert abs(ev["wrists_rest"] / FPS - known["seated"]) <= 0.2
    swapped = pts.copy()
    r = bout.rise
    for left, right in ((13, 14), (15, 16)):  # elbows, wrists
        swapped[r - 20:r - 11, [left, right]] = swapped[r - 20:r - 11, [right, left]]
    sig2 = compute_signals(swapped, Z, FPS)
    ev2 = detect_events(sig2, find_bouts(sig2, Params())[0])
    for d in ("elbows_move", "wrists_rest"):
        assert ev2[d] == ev[d], d


def test_a_limit_on_a_magnitude_rises_to_what_the_seated_rest_reads():
    from analysis.events import AT_REST_MAX, AT_REST_QUANTILE, _at_rest

    rest = np.linspace(0.0, 0.2, 101)  # a noisy rest: its 90th percentile reads 0.18
    x = np.concatenate([rest, np.full(20, 0.5), [np.nan]])
    assert _at_rest(x, slice(0, 101), 0.1) == pytest.approx(0.2 * AT_REST_QUANTILE)
    assert _at_rest(x, slice(0, 101), 0.3) == 0.3  # a quiet rest keeps the limit
    assert _at_rest(x, slice(121, 122), 0.1) == 0.1  # nothing read: the limit
    # no rest (a recording that begins mid-rise, moving): at most AT_REST_MAX times it
    assert _at_rest(x, slice(101, 121), 0.1) == pytest.approx(0.1 * AT_REST_MAX)


def test_only_stretches_of_0_2_s_without_a_shoulder_or_hip_are_unseen_lines():
    pts, _ = syn.recording((1,))
    pts = pts.copy()
    pts[100, 11] = np.nan  # one frame without the left shoulder: bridged
    pts[200:206, 24] = np.nan  # 0.2 s without the right hip: a stretch without tracking
    sig = compute_signals(pts, Z, FPS, "synthetic")
    assert np.flatnonzero(~sig.lines_seen).tolist() == list(range(200, 206))
