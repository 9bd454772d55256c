"""``iaso node camera``: capture + pose on this machine, 2D keypoints out over DDS.

The one-camera capture pipeline runs unchanged (reader and pose threads); its listener
queues each frame's landmarks for a sender thread that writes ``iaso_msgs/Keypoints2D`` on
``<prefix>/keypoints2d`` (reliable, deep history). When the source ends an END_OF_STREAM
message tells the fuser not to wait for this camera.
"""

from __future__ import annotations

import dataclasses
import logging
import signal
import time
from functools import partial

from capture.pipeline import Instant, Pipeline, PipelineSettings, RunSummary
from iaso.sources import source_kind
from robot import convert, msgs
from robot.dds import DdsLink
from robot.fuser_node import KEYPOINTS_DEPTH, KEYPOINTS_TOPIC
from robot.publisher import SendThread

log = logging.getLogger(__name__)
ACK_TIMEOUT_S = 10.0


class KeypointsSender:
    """Pipeline listener publishing camera 0's landmarks of each instant."""

    def __init__(self, link: DdsLink, name: str, time_base: int, *, queue_size: int = 256):
        self.name = name
        self.time_base = time_base
        self.writer = link.writer(KEYPOINTS_TOPIC, msgs.Keypoints2D, depth=KEYPOINTS_DEPTH)
        self.thread = SendThread(f"keypoints-{name}", queue_size)
        self.thread.start()
        self.fps = 0.0
        self.size = (0, 0)
        self.pipeline: Pipeline | None = None  # where the source's frame rate is read

    def wait_for_subscriber(self, timeout_s: float) -> bool:
        """Wait until a fuser matched our writer (a file source would otherwise start
        before anyone listens); False after ``timeout_s``."""
        t_end = time.monotonic() + timeout_s
        while not self.writer.get_matched_subscriptions():
            if time.monotonic() > t_end:
                return False
            time.sleep(0.05)
        return True

    def on_instant(self, inst: Instant) -> None:
        sample = inst.samples.get(0)
        if sample is None:
            return
        if not self.fps and self.pipeline is not None and self.pipeline.sources:
            self.fps = float(self.pipeline.sources[0].fps)
        self.size = sample.size
        t = sample.unix_time_s if self.time_base == msgs.TIME_WALL else sample.time_s
        self.thread.submit(partial(self._send, sample.index, t, sample.unix_time_s,
                                   sample.size, sample.keypoints, sample.world))

    def _send(self, index, time_s, unix_time_s, size, keypoints, world) -> None:
        self.writer.write(convert.keypoints_message(
            self.name, index, time_s, self.time_base, unix_time_s, self.fps, size,
            keypoints, world))

    def finish(self) -> None:
        """Send what is queued and the END_OF_STREAM marker; wait for the fuser's acks."""
        self.thread.submit(lambda: self.writer.write(convert.end_of_stream_message(
            self.name, time.time(), self.time_base, self.fps or 1.0, self.size)))
        self.thread.close(timeout_s=ACK_TIMEOUT_S)
        from cyclonedds.util import duration

        if self.writer.get_matched_subscriptions():
            self.writer.wait_for_acks(duration(seconds=ACK_TIMEOUT_S))
        s = self.thread.stats
        if s.dropped:
            log.warning("camera %s: %d of %d frames not sent (queue full)", self.name,
                        s.dropped, s.submitted)


def run_camera_node(spec: str, name: str, link: DdsLink, settings: PipelineSettings, *,
                    wait_subscriber_s: float = 0.0) -> tuple[RunSummary, KeypointsSender]:
    """Run capture + pose on ``spec`` and publish its keypoints as camera ``name``. The node
    sends views, not 3D (the fuser's): ``settings`` is run without the single-camera room
    frame, whose floor fits on the take's thread held the views back (2.3 s at once, the
    first fit, in a take here)."""
    settings = dataclasses.replace(settings, room_frame=False)
    live = source_kind(spec) == "device"
    sender = KeypointsSender(link, name, msgs.TIME_WALL if live else msgs.TIME_MEDIA)
    if wait_subscriber_s > 0 and not sender.wait_for_subscriber(wait_subscriber_s):
        log.warning("camera %s: no fuser after %.0f s; publishing anyway", name,
                    wait_subscriber_s)
    pipe = Pipeline([spec], rig=None, settings=settings, folder=None,
                    listeners=[sender.on_instant])
    previous = {s: signal.signal(s, lambda *_: pipe.stop()) for s in (signal.SIGINT,
                                                                      signal.SIGTERM)}
    sender.pipeline = pipe
    try:
        summary = pipe.run()
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
        sender.finish()
    return summary, sender

