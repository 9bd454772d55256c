"""Pairing across cameras by time stamp."""

from __future__ import annotations

import pytest

from capture.sync import Synchronizer


def _feed(sync, events):
    out = []
    for cam, t in events:
        sync.push(cam, t, (cam, t))
        out += sync.pop_ready()
    return out


def test_pairs_within_tolerance_whatever_the_arrival_order():
    sync = Synchronizer(2, tolerance_s=0.5 / 60)
    events = [(1, 0.0), (1, 1 / 60), (0, 0.001), (0, 1 / 60 + 0.002), (1, 2 / 60), (0, 2 / 60)]
    groups = _feed(sync, events)
    sync.end(0)
    sync.end(1)
    groups += sync.pop_ready()
    assert [sorted(g.members) for g in groups] == [[0, 1]] * 3
    assert groups[0].time_s == 0.0
    assert sync.stats.complete == 3 and sync.stats.unpaired == [0, 0]


def test_a_dropped_frame_leaves_an_instant_with_the_cameras_available():
    sync = Synchronizer(2, tolerance_s=0.5 / 30)
    events = [(0, k / 30) for k in range(5)] + [(1, k / 30) for k in (0, 1, 3, 4)]
    groups = _feed(sync, events)
    sync.end(0)
    sync.end(1)
    groups += sync.pop_ready()
    assert [sorted(g.members) for g in groups] == [[0, 1], [0, 1], [0], [0, 1], [0, 1]]
    assert sync.stats.unpaired == [1, 0]
    assert sync.stats.missing == [0, 1]
    assert sync.finished


def test_waits_for_a_camera_that_has_not_delivered_yet():
    sync = Synchronizer(2, tolerance_s=0.01)
    assert _feed(sync, [(0, 0.0), (0, 0.033)]) == []
    groups = _feed(sync, [(1, 0.0)])
    assert len(groups) == 1 and sorted(groups[0].members) == [0, 1]


def test_live_mode_gives_up_on_a_silent_camera():
    sync = Synchronizer(2, tolerance_s=0.01, max_lag_s=0.5)
    groups = _feed(sync, [(0, k * 0.1) for k in range(8)])
    assert groups and all(list(g.members) == [0] for g in groups)
    assert groups[0].time_s == 0.0


def test_offsets_larger_than_the_tolerance_are_not_paired():
    sync = Synchronizer(2, tolerance_s=0.005)
    groups = _feed(sync, [(0, 0.0), (1, 0.01)])
    sync.end(0)
    sync.end(1)
    groups += sync.pop_ready()
    assert [list(g.members) for g in groups] == [[0], [1]]


@pytest.mark.parametrize(("n", "tol"), [(0, 0.01), (2, -1.0)])
def test_bad_arguments(n, tol):
    with pytest.raises(ValueError):
        Synchronizer(n, tol)
