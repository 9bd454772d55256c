"""`robot.intake.Intake`: what the fuser lets in, and when a camera counts as silent."""

from __future__ import annotations

import logging

import numpy as np
import pytest

from capture.sync import Synchronizer
from robot import convert, msgs
from robot.intake import Intake, Kind
from tests.rigs import ring_rig


def _msg(name: str, k: int, *, time_base=msgs.TIME_MEDIA, size=(1280, 720), time_s=None):
    kp = np.full((33, 3), 1.0)
    return convert.keypoints_message(name, k, k / 30 if time_s is None else time_s, time_base,
                                     1e9 + k / 30, 30.0, size, kp, np.full((33, 3), np.nan))


@pytest.fixture
def intake():
    return Intake(ring_rig(2), silence_s=1.0, startup_s=1.0)


def test_frames_and_end_of_stream(intake):
    (ev,) = intake.receive(_msg("cam1", 0), now_s=0.0)
    assert ev.kind is Kind.FRAME and ev.camera == 1 and ev.sample.size == (1280, 720)
    np.testing.assert_array_equal(ev.sample.keypoints, np.ones((33, 3)))
    eos = convert.end_of_stream_message("cam1", 1e9, msgs.TIME_MEDIA, 30.0, (1280, 720))
    assert [e.kind for e in intake.receive(eos, now_s=0.1)] == [Kind.END]
    assert intake.cameras[1].ended and not intake.all_done  # cam0 neither ended nor silent


def test_silence_is_reported_once_and_a_camera_comes_back(intake, caplog):
    caplog.set_level(logging.WARNING)
    intake.receive(_msg("cam0", 0), now_s=0.0)
    assert intake.newly_silent(0.9) == []
    intake.receive(_msg("cam0", 1), now_s=1.0)
    assert intake.newly_silent(1.2) == [1]  # cam1 never spoke
    assert intake.newly_silent(1.9) == []
    assert intake.newly_silent(2.1) == [0]  # then cam0 went quiet
    assert intake.newly_silent(9.0) == [] and not intake.all_done  # silent is not the end
    assert [e.kind for e in intake.receive(_msg("cam1", 3), now_s=9.5)] == [Kind.BACK,
                                                                             Kind.FRAME]
    eos = convert.end_of_stream_message("cam1", 1e9, msgs.TIME_MEDIA, 30.0, (1280, 720))
    intake.receive(eos, now_s=9.6)
    assert intake.all_done  # cam1 ended, cam0 silent
    text = caplog.text
    assert text.count("camera cam1 silent") == 1 and "camera cam1 is back" in text


def test_a_camera_not_heard_from_gets_the_startup_time():
    intake = Intake(ring_rig(2), silence_s=1.0)
    intake.receive(_msg("cam0", 0), now_s=0.0)
    for t in (1.0, 2.0, 3.0):
        intake.receive(_msg("cam0", int(t)), now_s=t)
    assert intake.newly_silent(3.5) == []
    assert intake.newly_silent(4.5) == [0]  # heard from: the ordinary silence limit
    assert intake.newly_silent(29.5) == []
    assert intake.newly_silent(30.5) == [1]  # 30 s after the first message of anyone


def test_a_camera_back_is_paired_again():
    sync: Synchronizer[int] = Synchronizer(2, 0.01)
    sync.end(1)
    sync.push(0, 0.0, 0)
    assert [g.members for g in sync.pop_ready()] == [{0: 0}]
    sync.resume(1)
    sync.push(0, 0.1, 1)
    assert sync.pop_ready() == []  # waits for cam1 again
    sync.push(1, 0.1, 2)
    assert [g.members for g in sync.pop_ready()] == [{0: 1, 1: 2}]


def test_bad_samples_are_dropped_and_logged_once(intake, caplog):
    caplog.set_level(logging.WARNING)
    intake.receive(_msg("cam0", 1), now_s=0.0)
    for _ in range(3):
        assert intake.receive(_msg("cam0", 0), now_s=0.1) == []  # time going backwards
        assert intake.receive(_msg("cam1", 5, time_base=msgs.TIME_WALL), now_s=0.1) == []
        assert intake.receive(_msg("cam1", 6, time_s=float("nan")), now_s=0.1) == []
    assert [c.dropped for c in intake.cameras] == [3, 6]
    assert caplog.text.count("cam0 sent time 0.0000 s after 0.0333 s") == 1
    assert caplog.text.count("stamps on a different time line") == 1
    assert caplog.text.count("time_s and fps must be finite") == 1


def test_an_encoder_crop_is_accepted_and_warned_once(intake, caplog):
    caplog.set_level(logging.WARNING)
    for k in range(3):
        (ev,) = intake.receive(_msg("cam0", k, size=(1272, 720)), now_s=0.0)
        assert ev.kind is Kind.FRAME
    assert caplog.text.count("assuming the encoder cropped") == 1
