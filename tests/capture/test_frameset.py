"""Live multi-camera frame sets: the pose workers get frames taken at the same moment."""

from __future__ import annotations

import queue
import threading
import time

import numpy as np

from capture.frameset import FrameSetPicker
from capture.workers import EndOfStream
from iaso.frames import Frame


def _frame(cam: int, k: int, t: float) -> Frame:
    return Frame(cam, k, t, t, t, np.zeros((2, 2, 3), np.uint8))


def test_slow_workers_get_matching_sets_and_drops_are_counted():
    stop = threading.Event()
    inputs = [queue.Queue(), queue.Queue()]
    outputs = [queue.Queue(maxsize=1), queue.Queue(maxsize=1)]
    picker = FrameSetPicker(inputs, outputs, stop, poll_s=0.001)
    picker.start()
    # camera 1 runs 7 ms behind camera 0, both at 30 fps; workers take a frame every 4th.
    got: list[tuple[float, float]] = []
    for k in range(40):
        inputs[0].put(_frame(0, k, k / 30))
        inputs[1].put(_frame(1, k, k / 30 + 0.007))
        if k % 4 == 3:
            time.sleep(0.02)
            a, b = outputs[0].get(timeout=1), outputs[1].get(timeout=1)
            got.append((a.time_s, b.time_s))
    for q in inputs:
        q.put(EndOfStream(0))
    picker.join(timeout=2)
    stop.set()
    assert len(got) == 10
    assert all(abs(a - b) < 0.5 / 30 for a, b in got)  # every set pairs within half a period
    assert [a for a, _ in got] == sorted(a for a, _ in got)
    for cam in (0, 1):  # every frame is either estimated, waiting, or counted as dropped
        waiting = sum(1 for _ in range(outputs[cam].qsize())
                      if not isinstance(outputs[cam].get_nowait(), EndOfStream))
        assert picker.skipped[cam] + len(got) + waiting == 40


def test_end_of_stream_is_passed_on():
    stop = threading.Event()
    inputs, outputs = [queue.Queue(), queue.Queue()], [queue.Queue(), queue.Queue()]
    picker = FrameSetPicker(inputs, outputs, stop, poll_s=0.001)
    picker.start()
    inputs[0].put(EndOfStream(0))
    inputs[1].put(EndOfStream(1))
    picker.join(timeout=2)
    assert not picker.is_alive()
    assert isinstance(outputs[0].get_nowait(), EndOfStream)
    assert isinstance(outputs[1].get_nowait(), EndOfStream)
