"""The replay's frame/time logic, without a display."""

from __future__ import annotations

import numpy as np
import pytest

from iaso.errors import InputFileError
from replay.timeline import (
    Timeline,
    clean_times,
    map_frames,
    nearest_index,
    phase_spans,
    span_at,
)

T = np.arange(10) / 10.0  # 10 frames at 10 fps


def test_step_clamps_and_pauses():
    tl = Timeline(T)
    tl.play()
    assert tl.step(3) == 3 and not tl.playing
    assert tl.step(-10) == 0
    assert tl.step(100) == 9
    assert tl.home() == 0 and tl.end() == 9


def test_step_wraps_when_looping():
    tl = Timeline(T, loop=True)
    assert tl.step(-1) == 9
    assert tl.step(2) == 1


def test_seek_by_time_picks_the_closest_frame():
    tl = Timeline(T)
    assert tl.seek_time(0.34) == 3
    assert tl.seek_time(0.36) == 4
    assert tl.seek_time(-5) == 0
    assert tl.seek_time(99) == 9
    assert tl.current_time_s == pytest.approx(0.9)


def test_playback_follows_wall_time_and_speed():
    tl = Timeline(T)
    tl.play()
    assert tl.advance(0.25) == 2  # t = 0.25 s: frame 2 (0.2 s) is the last one due
    tl.speed = 2.0
    assert tl.advance(0.1) == 4  # +0.2 s of session time -> t = 0.45
    assert tl.advance(10) == 9 and not tl.playing  # clamped at the end, stopped


def test_playback_loops():
    tl = Timeline(T, loop=True)
    tl.play()
    assert tl.advance(1.05) == 1  # 0.9 s to the end, then 0.15 s into the next round
    assert tl.playing


def test_paused_timeline_does_not_move():
    tl = Timeline(T)
    assert tl.advance(5.0) == 0


def test_play_at_the_end_restarts():
    tl = Timeline(T)
    tl.end()
    tl.play()
    assert tl.index == 0 and tl.playing


def test_speed_is_clamped_to_quarter_and_four():
    tl = Timeline(T)
    tl.speed = 10
    assert tl.speed == 4.0
    tl.speed = 0.01
    assert tl.speed == 0.25
    tl.speed = 1.0
    assert tl.faster() == 2.0 and tl.faster() == 4.0 and tl.faster() == 4.0
    assert tl.slower() == 2.0


def test_empty_or_unsorted_time_lines_are_refused():
    with pytest.raises(InputFileError, match="at least one frame"):
        Timeline(np.zeros(0))
    with pytest.raises(ValueError, match="non-decreasing"):
        Timeline(np.array([0.0, 0.2, 0.1]))


def test_nearest_index_with_tolerance():
    times = np.array([0.0, 0.1, 0.2, 0.3])
    assert nearest_index(times, 0.12) == 1
    assert nearest_index(times, 0.29) == 3
    assert nearest_index(times, 0.26, tolerance_s=0.03) == -1
    assert nearest_index(times, float("nan")) == -1
    assert nearest_index(np.zeros(0), 1.0) == -1


def test_video_frames_are_mapped_by_time_across_drops():
    # The camera lost its frames at 0.2 s and 0.5 s: rows shift, times do not.
    video_t = np.array([0.0, 0.1, 0.3, 0.4, 0.6, 0.7, 0.8, 0.9])
    fmap = map_frames(T, video_t, tolerance_s=0.075)
    np.testing.assert_array_equal(fmap, [0, 1, -1, 2, 3, -1, 4, 5, 6, 7])


def test_clean_times_fills_nan_and_sorts():
    t = clean_times(np.array([0.0, np.nan, 0.2, 0.15]), fps=10)
    np.testing.assert_allclose(t, [0.0, 0.1, 0.2, 0.2])


def test_phase_spans_and_lookup():
    phases = ["", "sitting", "sitting", "sit_to_stand", "walk_out", "walk_out", ""]
    spans = phase_spans(phases, np.arange(7) * 0.5)
    assert [(s.phase, s.start, s.end) for s in spans] == [
        ("sitting", 1, 2), ("sit_to_stand", 3, 3), ("walk_out", 4, 5)]
    assert spans[2].start_s == 2.0 and spans[2].end_s == 2.5
    assert span_at(spans, 5).phase == "walk_out"
    assert span_at(spans, 0) is None


def test_a_single_frame_recording():
    tl = Timeline(np.array([2.5]))
    tl.play()
    assert tl.advance(1.0) == 0 and not tl.playing
    assert tl.step(1) == 0 and tl.seek_time(0) == 0 and tl.duration_s == 0
