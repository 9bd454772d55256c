"""Live multi-camera capture: give the pose workers frames taken at the same moment.

When the pose workers cannot keep up with live cameras, frames must be dropped. Dropping
independently per camera leaves the cameras' surviving frames at unrelated times, and few of
them pair. The picker instead waits until every worker has taken its previous frame, takes
the newest frame of the camera that is furthest behind as the instant, and hands every
camera its frame closest to that instant. Older frames are dropped (and counted); newer ones
wait for the next set.
"""

from __future__ import annotations

import queue
import threading
import time
from collections import deque

from capture.workers import EndOfStream
from iaso.frames import Frame


class FrameSetPicker(threading.Thread):
    """Between the live readers' queues (``inputs``) and the pose workers' (``outputs``)."""

    def __init__(self, inputs: list[queue.Queue], outputs: list[queue.Queue],
                 stop: threading.Event, *, poll_s: float = 0.002):
        super().__init__(name="frameset", daemon=True)
        self.inputs, self.outputs, self.stop = inputs, outputs, stop
        self.poll_s = poll_s
        n = len(inputs)
        self._pending: list[deque[Frame]] = [deque() for _ in range(n)]
        self._ended = [False] * n
        self.skipped = [0] * n

    def run(self) -> None:
        while not self.stop.is_set() and not all(self._ended):
            self._drain()
            if self._ready():
                self._dispatch()
            else:
                time.sleep(self.poll_s)

    def _drain(self) -> None:
        for cam, q in enumerate(self.inputs):
            while True:
                try:
                    item = q.get_nowait()
                except queue.Empty:
                    break
                if isinstance(item, EndOfStream):
                    self._ended[cam] = True
                    self.skipped[cam] += len(self._pending[cam])
                    self._pending[cam].clear()
                    self.outputs[cam].put(item)
                    break
                self._pending[cam].append(item)

    def _ready(self) -> bool:
        live = [c for c in range(len(self.inputs)) if not self._ended[c]]
        return bool(live) and all(self._pending[c] and self.outputs[c].empty() for c in live)

    def _dispatch(self) -> None:
        live = [c for c in range(len(self.inputs)) if not self._ended[c]]
        t_ref = min(self._pending[c][-1].time_s for c in live)
        for c in live:
            frames = self._pending[c]
            best = min(range(len(frames)), key=lambda k: abs(frames[k].time_s - t_ref))
            for _ in range(best):
                frames.popleft()
                self.skipped[c] += 1
            self.outputs[c].put(frames.popleft())
