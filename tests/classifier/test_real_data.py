"""The issue's targets on the real labelled recordings (skipped without ../shared/data).

Kinect: 35 TUG trials, leave-one-trial-out. Office video: MediaPipe world landmarks through
the capture pipeline's pose estimator, scored by a model fitted on the Kinect rows only.
Targets that the current classifier does not reach are strict xfails, with the measured
figure in the reason, so that reaching them is noticed.
"""

from __future__ import annotations

import numpy as np
import pytest

from classifier.crossval import leave_one_recording_out, score
from classifier.datasets import kinect_recordings, office_recording
from classifier.evaluation import DIRECTIONS, Evaluation, combine
from classifier.model import default_samples


@pytest.fixture(scope="module")
def kinect(shared_data):
    return kinect_recordings(shared_data)


@pytest.fixture(scope="module")
def kinect_offline(kinect) -> Evaluation:
    return combine(leave_one_recording_out(kinect, default_samples(), offline=True))


@pytest.fixture(scope="module")
def kinect_live(kinect) -> Evaluation:
    return combine(leave_one_recording_out(kinect, default_samples(), offline=False))


@pytest.fixture(scope="module")
def office(shared_data):
    return office_recording(shared_data)


def _office(office, offline: bool) -> Evaluation:
    samples = default_samples()
    return score(office, samples.subset(samples.recording != "office"), offline=offline)


def _delays_s(ev: Evaluation) -> np.ndarray:
    return np.array([d for k in DIRECTIONS for d in ev.delays_frames[k]]) / ev.fps


def _assert_frames_and_stability(ev: Evaluation, n_transitions: int) -> None:
    assert ev.scores.f1 == 1.0 and ev.scores.precision == 1.0 and ev.scores.recall == 1.0
    assert ev.spurious == 0
    assert sum(ev.missed.values()) == 0
    assert len(_delays_s(ev)) == n_transitions


def test_kinect_offline_every_clear_frame_right_and_no_spurious_change(kinect_offline):
    _assert_frames_and_stability(kinect_offline, 70)
    assert kinect_offline.scores.tp + kinect_offline.scores.tn == 8219


@pytest.mark.xfail(strict=True, reason="Kinect phase 1 starts before the body moves, phase 5 includes the turn: "
                   "measured mean +0.18 s / +0.31 s, max 0.50 s / 0.60 s")
def test_kinect_offline_delay_targets(kinect_offline):
    for k in DIRECTIONS:
        d = np.array(kinect_offline.delays_frames[k]) / kinect_offline.fps
        assert abs(d.mean()) <= 0.1 and np.abs(d).max() <= 0.25


@pytest.mark.xfail(strict=True, reason="Kinect tracking glitches while walking (5 trials) "
                   "give 10 spurious changes live; live max delay 1.03 s")
def test_kinect_live_targets(kinect_live):
    _assert_frames_and_stability(kinect_live, 70)
    assert np.abs(_delays_s(kinect_live)).max() <= 0.4


@pytest.mark.slow
def test_office_offline_meets_every_target(office):
    ev = _office(office, offline=True)
    _assert_frames_and_stability(ev, 4)
    for k in DIRECTIONS:
        d = np.array(ev.delays_frames[k]) / ev.fps
        assert abs(d.mean()) <= 0.1 and np.abs(d).max() <= 0.25


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="the slow first sit-down (frames 15-45) is called "
                   "0.9 s after its middle live; F1 0.983")
def test_office_live_targets(office):
    ev = _office(office, offline=False)
    _assert_frames_and_stability(ev, 4)
    assert np.abs(_delays_s(ev)).max() <= 0.4
