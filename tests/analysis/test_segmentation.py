"""Phase segmentation on synthetic TUG recordings with known phase times."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.evaluation import score
from analysis.events import BOUNDARIES
from analysis.features import compute_signals
from analysis.segmentation import PHASE_CODE, segment
from tests.analysis import synthetic as syn

FPS = 30.0
#: The boundaries follow the labelling convention learnt on the Kinect trials (e.g. the
#: turn ends some time after the turn point), which differs from the synthetic figure's own
#: event times by a few frames.
TOL_S = 0.25


def _segment(pts: np.ndarray, up: str = "+z"):
    return segment(compute_signals(pts, up, FPS))


def _check_boundaries(seg, track) -> None:
    assert len(seg.trials) == len(track.boundaries)
    for trial, truth in zip(seg.trials, track.boundaries, strict=True):
        assert trial.complete, trial.problems
        for name in BOUNDARIES:
            assert trial.boundaries[name] / FPS == pytest.approx(truth[name], abs=TOL_S), name


@pytest.mark.parametrize("side", [1, -1], ids=["left turn", "right turn"])
def test_single_trial_phases_match_known_times(side):
    pts, track = syn.recording((side,))
    seg = _segment(pts)
    _check_boundaries(seg, track)
    s = score([seg.codes], [np.asarray(track.labels)], FPS)
    assert s.frame_accuracy > 0.95
    assert [p[0] for p in seg.trials[0].phases] == [
        "sit_to_stand", "walk_out", "turn", "walk_back", "turn_to_sit"]


def test_pause_in_the_walk_is_its_own_phase():
    pts, track = syn.recording((1,), pause_s=2.0)
    seg = _segment(pts)
    _check_boundaries(seg, track)
    labels = np.asarray(track.labels)
    true_pause = labels == syn.CODES["pause"]
    pred_pause = seg.codes == PHASE_CODE["pause"]
    assert (pred_pause & true_pause).sum() >= 0.85 * true_pause.sum()
    assert (pred_pause & ~true_pause).sum() <= 3
    names = [p[0] for p in seg.trials[0].phases]
    assert names == ["sit_to_stand", "walk_out", "pause", "walk_out", "turn", "walk_back",
                     "turn_to_sit"]
    # scored as the walk it interrupts
    s = score([seg.codes], [np.where(true_pause, syn.CODES["walk_out"], labels)], FPS)
    assert s.frame_accuracy > 0.95


def test_two_trials_in_one_recording_are_each_found():
    pts, track = syn.recording((1, -1))
    seg = _segment(pts)
    _check_boundaries(seg, track)
    assert seg.trials[0].end_frame < seg.trials[1].first_frame
    between = seg.codes[seg.trials[0].end_frame:seg.trials[1].first_frame]
    assert (between == PHASE_CODE["sitting"]).all()


def test_a_60_fps_recording_gets_the_same_boundaries_in_seconds():
    """The learned voters and templates count frames at 30 fps; at 60 fps their lags,
    windows and votes are scaled, so the boundaries agree in seconds."""
    pts30, _ = syn.recording((1,))
    pts60, track60 = syn.recording((1,), fps=60.0)
    b30 = segment(compute_signals(pts30, "+z", 30.0)).trials[0].boundaries
    trial = segment(compute_signals(pts60, "+z", 60.0)).trials[0]
    assert trial.complete
    for name in BOUNDARIES:
        assert trial.boundaries[name] / 60.0 == pytest.approx(track60.boundaries[0][name],
                                                              abs=TOL_S), name
        assert trial.boundaries[name] / 60.0 == pytest.approx(b30[name] / 30.0, abs=0.1), name


def test_y_up_data_in_another_orientation():
    pts, track = syn.recording((-1,))
    # x -> z (depth), z -> y (up), walking towards a camera like the Kinect
    as_y_up = np.stack([pts[..., 1], pts[..., 2], 4.0 - pts[..., 0]], axis=-1)
    seg = _segment(as_y_up, "+y")
    _check_boundaries(seg, track)


def test_recording_cut_during_the_walk_back_is_a_partial_trial():
    pts, track = syn.recording((1,))
    b = track.boundaries[0]
    cut = int((b["turn_end"] + 1.0) * FPS)
    seg = _segment(pts[:cut])
    (trial,) = seg.trials
    assert not trial.complete
    assert any("ends before the person sits down" in p for p in trial.problems)
    assert trial.boundaries["approach"] is None and trial.boundaries["seated"] is None
    assert [p[0] for p in trial.phases] == ["sit_to_stand", "walk_out", "turn", "walk_back"]
    assert trial.phases[-1][2] == cut
    assert trial.boundaries["turn_end"] / FPS == pytest.approx(b["turn_end"], abs=TOL_S)


def test_standing_up_and_sitting_down_without_walking_is_not_forced_into_phases():
    track = syn.Track()
    syn.sit(track, 2.0)
    syn.sit_to_stand(track)
    syn.walk(track, 0.3, 0.3, "walk_out", step_m=0.3)
    syn.sit_down(track, (0.0, 0.0))
    syn.sit(track, 2.0, track.last("x"), track.last("y"))
    seg = _segment(syn.render(track))
    (trial,) = seg.trials
    assert not trial.complete
    assert any("no turn found" in p for p in trial.problems)
    names = {p[0] for p in trial.phases}
    assert "turn" not in names and "walk_back" not in names
    assert "unlabelled" in names


def test_only_hips_knees_ankles_feet_shoulders_and_head_are_enough():
    pts, track = syn.recording((1,))
    keep = [syn.L.NOSE, syn.L.LEFT_SHOULDER, syn.L.RIGHT_SHOULDER, syn.L.LEFT_HIP,
            syn.L.RIGHT_HIP, syn.L.LEFT_KNEE, syn.L.RIGHT_KNEE, syn.L.LEFT_ANKLE,
            syn.L.RIGHT_ANKLE, syn.L.LEFT_FOOT_INDEX, syn.L.RIGHT_FOOT_INDEX]
    sparse = np.full_like(pts, np.nan)
    sparse[:, keep] = pts[:, keep]
    _check_boundaries(_segment(sparse), track)
