"""Publishing a take's posture, position and skeleton (and TUG phases) as ROS 2 topics.

``iaso record --publish`` adds `Publisher.on_instant` as a pipeline listener. The listener
runs on the pipeline thread, so it only hands the instant to a slot that holds one instant
(and one for the TUG phase); a publisher thread builds the messages and writes them. An
instant still unsent when the next comes is replaced and counted: a topic is never more than
one instant behind, and publishing never blocks or slows capture. Writes never wait for
subscribers either (reliable, keep-last, no blocking time: one that vanished costs nothing).
The position goes out first (it drives the robot), then the posture, then the skeleton; the
time the position and posture were written is the take's ``published`` latency
(`capture.latency`).

Topics (``<prefix>`` defaults to ``/iaso``):

==========================  ===================================  ========================
``<prefix>/posture``        ``std_msgs/msg/String``               every instant
``<prefix>/posture_change`` ``std_msgs/msg/String``               on change, latched
``<prefix>/position``       ``geometry_msgs/msg/PointStamped``    pelvis (mid-hip)
``<prefix>/skeleton``       ``visualization_msgs/msg/MarkerArray`` landmarks + bones
``<prefix>/tug_phase``      ``std_msgs/msg/String``               on each phase, latched
==========================  ===================================  ========================
"""

from __future__ import annotations

import logging
import math
import re
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial

import numpy as np

from capture.latency import LatencyMeter
from iaso.errors import UsageError
from robot.dds import DEFAULT_TOPIC_PREFIX, DdsLink

log = logging.getLogger(__name__)
DEFAULT_QUEUE_SIZE = 32
SINGLE_FRAME_ID = "mediapipe_world"
TOPICS = ("posture", "posture_change", "position", "skeleton", "tug_phase")


def frame_id_for(world_frame: str | None) -> str:
    """A tf-style frame id from a calibration's world frame (``"qualisys lab"`` ->
    ``qualisys_lab``); ``mediapipe_world`` for uncalibrated takes."""
    if not world_frame:
        return SINGLE_FRAME_ID
    slug = re.sub(r"[^A-Za-z0-9_]+", "_", world_frame.strip()).strip("_").lower()
    if not slug or slug[0].isdigit():
        slug = f"frame_{slug}"
    return slug


@dataclass
class SendStats:
    submitted: int = 0
    sent: int = 0
    dropped: int = 0  # pushed out of the full queue by newer jobs; the caller never waited
    failed: int = 0
    cpu_s: float = 0.0  # CPU time the sending thread spent building and writing messages


class SendThread(threading.Thread):
    """Runs jobs off the caller's thread.

    ``submit`` never waits: jobs go into a bounded deque, and when it is full the oldest job
    is dropped (counted); a job submitted with a ``key`` replaces the unsent job of that key
    instead (one pending job per key: the newest instant, the newest phase). While jobs keep
    coming (within `STREAM_S` of the last one) the thread polls every `POLL_S` (a job waits
    1 ms on average), so the caller only appends; the caller takes no lock then.
    A `queue.Queue`, or waking the thread through an event for each job, made the caller wait
    for the GIL the woken thread took: about 1 ms per call on average on the pipeline thread,
    against 0.1 ms polling (benchmarks/bench_publish.py). Idle, the thread sleeps on an event
    and costs nothing.
    """

    POLL_S = 0.002
    STREAM_S = 0.5
    IDLE_WAIT_S = 0.1

    def __init__(self, name: str, maxsize: int = DEFAULT_QUEUE_SIZE):
        super().__init__(name=name, daemon=True)
        self._jobs: deque[Callable[[], None]] = deque(maxlen=maxsize)
        self._latest: dict[str, Callable[[], None]] = {}
        self._closing = threading.Event()
        self._wake = threading.Event()
        self._sleeping = False
        self._last_job_s = 0.0
        self._submitted = 0
        self._taken = 0
        self._sent = 0
        self._failed = 0
        self._cpu_s = 0.0
        self._failures_logged: set[str] = set()

    @property
    def stats(self) -> SendStats:
        dropped = self._submitted - self._taken - len(self._jobs) - len(self._latest)
        return SendStats(self._submitted, self._sent, max(dropped, 0), self._failed,
                         self._cpu_s)

    def submit(self, job: Callable[[], None], key: str | None = None) -> bool:
        """Queue ``job`` without waiting (``key``: in place of the unsent job of that key);
        False when that pushed an older job out."""
        self._submitted += 1
        if key is not None:
            pushed_out = self._latest.pop(key, None) is not None  # atomic: no lock needed
            self._latest[key] = job
        else:
            pushed_out = len(self._jobs) == self._jobs.maxlen
            self._jobs.append(job)
        if self._sleeping:
            self._wake.set()
        return not pushed_out

    def _next_job(self) -> Callable[[], None] | None:
        try:
            return self._jobs.popleft()
        except IndexError:
            pass
        try:
            return self._latest.popitem()[1]
        except KeyError:
            return None

    def run(self) -> None:
        from cyclonedds.core import DDSException

        while True:
            job = self._next_job()
            if job is None:
                if self._closing.is_set():
                    return
                self._sleep()
                continue
            self._taken += 1
            self._last_job_s = time.monotonic()
            t_cpu = time.thread_time()
            try:
                job()
                self._sent += 1
            except (DDSException, ValueError) as err:
                self._failed += 1
                kind = type(err).__name__
                if kind not in self._failures_logged:
                    self._failures_logged.add(kind)
                    log.warning("%s: could not publish (%s); later failures are counted only",
                                self.name, err)
            finally:
                self._cpu_s += time.thread_time() - t_cpu

    def _sleep(self) -> None:
        if time.monotonic() - self._last_job_s < self.STREAM_S:
            time.sleep(self.POLL_S)
            return
        self._sleeping = True
        if not (self._jobs or self._latest):  # re-check: a job queued before the flag
            self._wake.wait(self.IDLE_WAIT_S)
        self._wake.clear()
        self._sleeping = False

    def close(self, timeout_s: float = 5.0) -> None:
        """Send what is queued, then stop the thread."""
        self._closing.set()
        self._wake.set()
        if self.is_alive():
            self.join(timeout=timeout_s)


class Publisher:
    """The take's ROS 2 topics on one `DdsLink` (see the module notes)."""

    def __init__(self, link: DdsLink, frame_id: str, *, distro: str = "galactic",
                 latency: LatencyMeter | None = None):
        from robot import msgs

        if distro not in msgs.DISTROS:
            raise UsageError(f"--ros-distro must be one of {', '.join(msgs.DISTROS)}, "
                             f"got {distro!r}")
        self.link = link
        self.frame_id = frame_id
        self.distro = distro
        self.latency = latency
        self._w = {
            "posture": link.writer("posture", msgs.String),
            "posture_change": link.writer("posture_change", msgs.String, depth=1, latched=True),
            "position": link.writer("position", msgs.PointStamped),
            "skeleton": link.writer("skeleton", msgs.MARKER_TYPES[distro][1]),
            "tug_phase": link.writer("tug_phase", msgs.String, depth=1, latched=True),
        }
        self._last_posture: str | None = None
        self._thread = SendThread("publisher")
        self._thread.start()

    @property
    def stats(self) -> SendStats:
        return self._thread.stats

    def on_instant(self, instant) -> None:
        """Pipeline listener: hand the instant (a `capture.consumer.Instant`) over, in place
        of one still unsent; never waits."""
        self._thread.submit(partial(self._send_instant, instant.unix_time_s,
                                    np.array(instant.pose3d.points, dtype=np.float64),
                                    instant.posture, instant.t_capture_s), key="instant")

    def publish_tug_phase(self, phase: str) -> None:
        """Announce a Timed Up and Go phase (``"sit_to_stand"``, ``"walk_out"``, ...)."""
        from robot import msgs

        self._thread.submit(partial(self._w["tug_phase"].write, msgs.String(data=phase)),
                            key="tug_phase")

    def _send_instant(self, unix_time_s: float, points: np.ndarray, posture: str,
                      t_capture_s: float = math.nan) -> None:
        from robot import convert

        position = convert.position_message(points, unix_time_s, self.frame_id)
        if position is not None:
            self._w["position"].write(position)
        self._w["posture"].write(convert.posture_message(posture))
        if posture != self._last_posture:
            self._last_posture = posture
            self._w["posture_change"].write(convert.posture_message(posture))
        if self.latency is not None and t_capture_s == t_capture_s:
            self.latency.record("published", t_capture_s, time.monotonic())
        self._w["skeleton"].write(convert.skeleton_message(points, unix_time_s, self.frame_id,
                                                           distro=self.distro))

    def close(self) -> None:
        """Flush the queue, then leave the DDS domain; logs the drop count if any."""
        self._thread.close()
        s = self.stats
        if s.dropped or s.failed:
            log.warning("publisher: %d of %d instants dropped (queue full), %d failed",
                        s.dropped, s.submitted, s.failed)
        self.link.close()


def open_publisher(rig=None, *, domain_id: int | None = None,
                   topic_prefix: str = DEFAULT_TOPIC_PREFIX, distro: str = "galactic",
                   latency: LatencyMeter | None = None) -> Publisher:
    """A `Publisher` for a take with calibration ``rig`` (None: uncalibrated take).

    Raises `iaso.errors.UsageError` for a bad domain id or prefix, and when the
    ``cyclonedds`` package (``pip install 'iaso-mocap[ros]'``) is missing. ``distro``:
    the ``visualization_msgs`` layout of the subscribers (``galactic`` or ``humble``);
    ``latency``: where the ``published`` stage goes (the take's `capture.latency`).
    """
    link = open_link(domain_id=domain_id, topic_prefix=topic_prefix)
    try:
        return Publisher(link, frame_id_for(rig.world_frame if rig is not None else None),
                         distro=distro, latency=latency)
    except UsageError:
        link.close()
        raise


def open_link(*, domain_id: int | None = None,
              topic_prefix: str = DEFAULT_TOPIC_PREFIX) -> DdsLink:
    """A `DdsLink`, with a clear error when Cyclone DDS is not installed."""
    try:
        import cyclonedds.domain  # noqa: F401
    except ImportError as err:
        raise UsageError("publishing needs Cyclone DDS: pip install 'iaso-mocap[ros]' (on a "
                         "Jetson see docs/robot.md)") from err
    return DdsLink(domain_id=domain_id, topic_prefix=topic_prefix)
