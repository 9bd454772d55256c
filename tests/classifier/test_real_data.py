"""The issue's targets on the real labelled recordings (skipped without ../shared/data).

Kinect: 35 TUG trials, leave-one-trial-out. Office video: MediaPipe world landmarks through
the capture pipeline's pose estimator, scored by a model fitted on the Kinect rows only.
Targets that the classifier does not reach are strict xfails, with the measured figure and
the reason in the xfail, so that reaching them is noticed. Delays are measured from the
labelled middle (the issue's measure) and from the middle of the body's vertical movement
(`classifier.movement.pelvis_middles`); the Kinect labels put the first well before the
second, which is what makes some targets unreachable for a classifier that follows the body.
"""

from __future__ import annotations

import numpy as np
import pytest

from capture.pose import estimate_video
from classifier.crossval import body_middles, leave_one_recording_out_labels, score
from classifier.datasets import kinect_recordings, office_recording, office_video
from classifier.evaluation import (
    DIRECTIONS,
    SIT_TO_STAND,
    STAND_TO_SIT,
    Evaluation,
    combine,
    evaluate,
    find_transitions,
)
from classifier.features import FEATURE_NAMES, posture_features
from classifier.model import default_samples
from classifier.temporal import centred_mean


@pytest.fixture(scope="module")
def kinect(shared_data):
    return kinect_recordings(shared_data)


def _both(recs, labels) -> tuple[Evaluation, Evaluation]:
    """Pooled evaluations: delays from the labelled middles, and from the body's."""
    return tuple(combine([evaluate(r.truth, lab, r.fps, body_middles(r) if body else None)
                          for r, lab in zip(recs, labels, strict=True)])
                 for body in (False, True))


@pytest.fixture(scope="module")
def kinect_offline(kinect) -> tuple[Evaluation, Evaluation]:
    return _both(kinect, leave_one_recording_out_labels(kinect, default_samples(),
                                                        offline=True))


@pytest.fixture(scope="module")
def kinect_live(kinect) -> tuple[Evaluation, Evaluation]:
    return _both(kinect, leave_one_recording_out_labels(kinect, default_samples(),
                                                        offline=False))


@pytest.fixture(scope="module")
def office(shared_data):
    return office_recording(shared_data, estimate_video(office_video(shared_data)))


def _office(office, offline: bool, body: bool = False) -> Evaluation:
    samples = default_samples()
    return score(office, samples.subset(samples.recording != "office"), offline=offline,
                 body=body)


def _delays_s(ev: Evaluation, direction: str | None = None) -> np.ndarray:
    keys = DIRECTIONS if direction is None else (direction,)
    return np.array([d for k in keys for d in ev.delays_frames[k]]) / ev.fps


def _assert_frames_and_stability(ev: Evaluation, n_transitions: int) -> None:
    assert ev.scores.f1 == 1.0 and ev.scores.precision == 1.0 and ev.scores.recall == 1.0
    assert ev.spurious == 0
    assert sum(ev.missed.values()) == 0
    assert len(_delays_s(ev)) == n_transitions


def test_kinect_labels_put_transitions_before_the_body_moves(kinect):
    """In every one of the 70 transitions the pelvis crosses halfway after the labelled
    middle: +0.26 s (sit->stand) and +0.35 s (stand->sit) on average, up to +0.57 / +0.70 s.
    A classifier switching with the body is late against these labels by that much; no
    constant offset brings stand->sit within 0.25 s (the spread alone is 0.57 s)."""
    offsets = {d: [] for d in DIRECTIONS}
    for r in kinect:
        middles = body_middles(r)
        for tr in find_transitions(r.truth):
            offsets[tr.direction].append((middles[tr.first] - tr.middle) / r.fps)
    up, down = np.array(offsets["sit->stand"]), np.array(offsets["stand->sit"])
    assert len(up) == len(down) == 35
    assert up.min() >= 0.1 and down.min() >= 0.13
    assert up.mean() == pytest.approx(0.256, abs=0.005)
    assert down.mean() == pytest.approx(0.353, abs=0.005)
    assert up.max() == pytest.approx(0.567, abs=0.005)
    assert down.max() == pytest.approx(0.700, abs=0.005)
    assert (down.max() - down.min()) / 2 > 0.25
    assert int((up > 0.4).sum()) == 3 and int((down > 0.4).sum()) == 11


def test_kinect_sit_to_stand_labels_mark_seat_off(kinect):
    """The labelled sit->stand runs from the first forward lean to upright, and its middle is
    seat-off: the peak hip flexion (0.2 s centred mean, within 1 s of the pelvis halfway)
    is -0.013 s from it on average, sd 0.121 s, from -0.23 to +0.27 s. So even a switch
    exactly at seat-off misses the offline max of 0.25 s in one trial, and no posture event
    was found closer (the pelvis halfway has the smallest spread, 0.112 s, but lies +0.26 s
    after)."""
    hip = FEATURE_NAMES.index("hip_flexion_deg")
    offsets = []
    for r in kinect:
        h = centred_mean(posture_features(r.points, r.up_axis)[:, hip], r.t_s, 0.2)
        middles = body_middles(r)
        for tr in find_transitions(r.truth):
            if tr.direction == SIT_TO_STAND:
                m = int(middles[tr.first])
                peak = m - 30 + int(np.nanargmax(h[m - 30: m + 30]))
                offsets.append((peak - tr.middle) / r.fps)
    d = np.array(offsets)
    assert len(d) == 35
    assert d.mean() == pytest.approx(-0.013, abs=0.005)
    assert d.std() == pytest.approx(0.121, abs=0.005)
    assert d.min() == pytest.approx(-0.233, abs=0.005)
    assert d.max() == pytest.approx(0.267, abs=0.005)


def _share_of_pelvis_change(r, tr, frame: int) -> float:
    """How much of the transition's pelvis-height change is done at ``frame`` (0 to 1)."""
    ph = posture_features(r.points, r.up_axis)[:, FEATURE_NAMES.index("pelvis_height")]
    hs = centred_mean(ph, r.t_s, 0.2)
    before = np.nanmedian(hs[max(0, tr.first - 10): tr.first])
    after = np.nanmedian(hs[tr.last + 1: tr.last + 11])
    return float((ph[frame] - before) / (after - before))


def test_kinect_body_has_not_moved_by_the_last_frame_the_live_target_allows(kinect):
    """At the labelled middle + 0.4 s (the latest switch the live target accepts) kinect_00
    is still seated (none of its pelvis rise done; only leaning forward, hip flexion 134
    degrees), and in 5 stand->sit trials less than 20 % of the pelvis descent is done
    (kinect_14: 1 %, kinect_06: 3 %). A causal classifier meeting the target must call the
    new posture before the body has taken it, from the lean alone: a posture guess, which
    a seated person reaching forward, or a standing one bending, would also trigger."""
    done = {SIT_TO_STAND: {}, STAND_TO_SIT: {}}
    for r in kinect:
        for tr in find_transitions(r.truth):
            frame = int(np.floor(tr.middle + 0.4 * r.fps))
            done[tr.direction][r.name] = _share_of_pelvis_change(r, tr, frame)
    up, down = done[SIT_TO_STAND], done[STAND_TO_SIT]
    assert min(up, key=up.get) == "kinect_00" and abs(up["kinect_00"]) < 0.01
    assert sorted(k for k, v in down.items() if v < 0.2) == [
        "kinect_06", "kinect_14", "kinect_21", "kinect_30", "kinect_33"]
    assert down["kinect_14"] == pytest.approx(0.01, abs=0.01)
    assert down["kinect_06"] == pytest.approx(0.03, abs=0.01)


def test_kinect_offline_every_clear_frame_right_and_no_spurious_change(kinect_offline):
    ev, body = kinect_offline
    _assert_frames_and_stability(ev, 70)
    assert ev.scores.tp + ev.scores.tn == 8219
    for k in DIRECTIONS:  # against the body's movement the offline switch is on time
        assert abs(_delays_s(body, k).mean()) <= 0.1


@pytest.mark.xfail(strict=True, reason="no body event times the Kinect labelled middles "
                   "within 0.25 s: seat-off is -0.01 s +- 0.12 s from the sit->stand middle "
                   "but up to +0.27 s (test_kinect_sit_to_stand_labels_mark_seat_off); the "
                   "stand->sit label starts with the turn, which no posture feature shows "
                   "(smallest spread of any event 0.13 s); measured mean +0.18 s / +0.31 s, "
                   "max 0.50 s / 0.60 s")
def test_kinect_offline_delay_targets(kinect_offline):
    ev, _ = kinect_offline
    for k in DIRECTIONS:
        d = _delays_s(ev, k)
        assert abs(d.mean()) <= 0.1 and np.abs(d).max() <= 0.25


def test_kinect_live_every_clear_frame_right_and_no_spurious_change(kinect_live):
    ev, body = kinect_live
    _assert_frames_and_stability(ev, 70)
    # the live switch follows the body's movement: within 0.25 s of its middle
    assert np.abs(_delays_s(body)).max() <= 0.25
    assert np.abs(_delays_s(ev)).max() == pytest.approx(0.67, abs=0.02)


@pytest.mark.xfail(strict=True, reason="at the labelled middle + 0.4 s the body has not "
                   "moved yet in kinect_00 (sit->stand) and kinect_14, kinect_06 (stand->sit)"
                   ": test_kinect_body_has_not_moved_by_the_last_frame_the_live_target_allows"
                   "; measured live max 0.60 s / 0.67 s (at most 0.23 s / 0.07 s after the "
                   "pelvis is halfway)")
def test_kinect_live_delay_target(kinect_live):
    assert np.abs(_delays_s(kinect_live[0])).max() <= 0.4


@pytest.mark.slow
def test_office_offline_meets_every_target(office):
    ev = _office(office, offline=True)
    _assert_frames_and_stability(ev, 4)
    for k in DIRECTIONS:
        d = _delays_s(ev, k)
        assert abs(d.mean()) <= 0.1 and np.abs(d).max() <= 0.25


@pytest.mark.slow
def test_office_live_every_clear_frame_right_and_no_spurious_change(office):
    ev = _office(office, offline=False)
    _assert_frames_and_stability(ev, 4)
    # stand-ups with the pelvis halfway, sit-downs from 30 % of the pelvis descent on
    body = _office(office, offline=False, body=True)
    assert _delays_s(body).min() >= -0.3 and _delays_s(body).max() <= 0.1


@pytest.mark.slow
def test_office_live_delay_target(office):
    """The slow first sit-down (frames 15-45, middle 30; the pelvis halfway only at 41) is
    switched at frame 35 (+0.25 s), knees half bent and the pelvis 30 % of the way down."""
    d = _delays_s(_office(office, offline=False))
    assert np.abs(d).max() <= 0.4
    assert np.abs(d).max() == pytest.approx(0.25, abs=0.01)
