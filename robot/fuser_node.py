"""``iaso node fuser``: pair the camera nodes' keypoints, triangulate, classify, publish, record.

The consuming side is the one-machine pipeline's (`capture.consumer.TakeConsumer`: pairing,
time alignment, 3D, posture, rows, listeners, quality, status), fed from DDS instead of
local pose workers: `robot.intake.Intake` checks each ``Keypoints2D`` message and turns it
into a `capture.consumer.Sample`. The session it records is a normal one
(``pose2d_camN.csv``, ``pose3d.csv``, ``session.json``) without video: only keypoints travel.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

from calibration.toml_io import rig_to_dict
from capture.consumer import POSTURE_COLUMNS, Instant, Limits, Pairing, Sample, TakeConsumer
from capture.fusion import Fuser
from capture.latency import LatencyMeter
from capture.producer import take_blas_threads
from capture.recorder import RecorderOptions, SessionRecorder, prepare_folder
from iaso.rig import Rig
from iaso.session import (
    STOPPED_ON_REQUEST,
    SessionInfo,
    SessionStatus,
    SourceInfo,
    failure_reason,
)
from robot import msgs
from robot.convert import CameraSample
from robot.dds import DdsLink
from robot.intake import Intake, Kind
from robot.receive import RawReader

log = logging.getLogger(__name__)
KEYPOINTS_TOPIC = "keypoints2d"
KEYPOINTS_DEPTH = 256  # reliable, deep: a file-fed camera must not lose a frame
POLL_S = 0.005


@dataclass(frozen=True)
class FuserSettings:
    """Typed settings of the fuser (built once from the CLI)."""

    max_delay_s: float | None = None  # pairing threshold; default half a frame period
    silence_s: float = 5.0
    min_visibility: float = 0.5
    smooth: bool = True
    classify: bool = True
    until_end: bool = False  # stop once every camera has ended or gone silent
    max_frames: int | None = None
    overwrite: bool = False


@dataclass
class FuserSummary:
    frames_3d: int
    status: str
    info: SessionInfo


class FuserNode:
    """One fusing run over the cameras of ``rig`` (already in session order)."""

    def __init__(self, rig: Rig, link: DdsLink, settings: FuserSettings | None = None, *,
                 folder: Path | None = None, listeners: list[Callable[[Instant], None]] | None
                 = None, latency: LatencyMeter | None = None,
                 clock: Callable[[], float] = time.monotonic):
        self.rig = rig
        self.link = link
        self.settings = settings or FuserSettings()
        self.folder = Path(folder) if folder is not None else None
        self.listeners = list(listeners or [])
        self.latency = latency if latency is not None else LatencyMeter()
        self.clock = clock
        self.stop_event = threading.Event()
        self.intake = Intake(rig, silence_s=self.settings.silence_s)
        self.info = self._session_info()
        self.consumer: TakeConsumer | None = None

    def stop(self) -> None:
        self.stop_event.set()

    @property
    def frames(self) -> int:
        return self.consumer.frames if self.consumer is not None else 0

    def _session_info(self) -> SessionInfo:
        now = time.time()
        topic = self.link.ros_name(KEYPOINTS_TOPIC)
        sources = [SourceInfo(i, c.name, "remote", f"dds:{topic}#{c.name}", 0.0, c.size[0],
                              c.size[1]) for i, c in enumerate(self.rig.cameras)]
        st = self.settings
        return SessionInfo(
            sources=sources, mode="multi", world_frame=self.rig.world_frame,
            up_axis=self.rig.up_axis, start_unix=now,
            start_iso=datetime.fromtimestamp(now, timezone.utc).isoformat(timespec="seconds"),
            calibration=rig_to_dict(self.rig),
            settings={"realtime": True, "min_visibility": st.min_visibility,
                      "sync_tolerance_s": st.max_delay_s, "smooth": st.smooth,
                      "silence_s": st.silence_s},
            extra={"robot": {"domain_id": self.link.domain_id, "topic": topic}})

    def run(self) -> FuserSummary:
        """Fuse until stopped (or, with ``until_end``, until every camera is done)."""
        from robot.msgs import Keypoints2D

        st = self.settings
        classifier = None
        if st.classify:
            from classifier.live import LivePostureClassifier

            classifier = LivePostureClassifier(up_axis=self.rig.up_axis)
        recorder = None
        if self.folder is not None:
            prepare_folder(self.folder, overwrite=st.overwrite)
            recorder = SessionRecorder(
                self.folder, self.info, [c.size for c in self.rig.cameras],
                [30.0] * len(self.rig), RecorderOptions(
                    write_video=False, extra_columns=POSTURE_COLUMNS if st.classify else ()))
        self.consumer = TakeConsumer(
            self.info, fuser=Fuser(self.rig, len(self.rig), min_visibility=st.min_visibility,
                                   smooth=st.smooth),
            classifier=classifier, recorder=recorder, listeners=self.listeners,
            limits=Limits(max_frames=st.max_frames), eager=True, latency=self.latency,
            clock=self.clock)
        status, reason = SessionStatus.FAILED, ""  # whatever escapes below ends it failed
        try:
            reader = RawReader(self.link.reader(KEYPOINTS_TOPIC, Keypoints2D,
                                                depth=KEYPOINTS_DEPTH), Keypoints2D)
            with take_blas_threads():
                status, reason = self._loop(reader)
        except KeyboardInterrupt:
            status, reason = SessionStatus.STOPPED, STOPPED_ON_REQUEST
        except BaseException as err:
            reason = failure_reason(err)
            raise
        finally:
            self._finish(status, reason)
        return FuserSummary(self.frames, self.info.status, self.info)

    def _loop(self, reader: RawReader) -> tuple[SessionStatus, str]:
        st, consumer = self.settings, self.consumer
        while not self.stop_event.is_set():
            messages = reader.take()
            now = self.clock()
            for msg in messages:
                for ev in self.intake.receive(msg, now):
                    self._event(ev, now)
            for cam in self.intake.newly_silent(now):
                consumer.end(cam)
            if not consumer.step(caught_up=True):
                return SessionStatus.STOPPED, consumer.limit_reason
            if st.until_end and self.intake.all_done and consumer.finished:
                return SessionStatus.COMPLETE, ""
            if not messages:
                time.sleep(POLL_S)
        return SessionStatus.STOPPED, STOPPED_ON_REQUEST

    def _event(self, ev, now: float) -> None:
        if ev.kind is Kind.FRAME:
            self._frame(ev.camera, ev.sample, now)
        elif ev.kind is Kind.END:
            self.consumer.end(ev.camera)
        else:
            self.consumer.resume(ev.camera)

    def _pairing(self, first: CameraSample) -> Pairing:
        """Files (media time) pair every view; live cameras (wall time) wait at most one
        frame period for a camera that is behind (views from other machines, a network
        between: more than the local pipeline's tolerance)."""
        tol = self.settings.max_delay_s
        if tol is None:
            tol = 0.5 / first.fps
        self.info.settings["time_base"] = "media" if first.time_base == msgs.TIME_MEDIA \
            else "wall"
        return Pairing(tol, first.fps, live=first.time_base == msgs.TIME_WALL,
                       max_wait_s=max(tol, 1.0 / first.fps))

    def _frame(self, cam: int, sample: CameraSample, now: float) -> None:
        consumer = self.consumer
        if consumer.pairing is None:
            consumer.start(self._pairing(sample))
        src = self.info.sources[cam]
        src.fps, (src.width, src.height) = sample.fps, sample.size
        # the remote capture stamp (unix time) on this machine's clock, for the latencies
        t_capture = now - (time.time() - sample.unix_time_s)
        consumer.add(Sample(cam, sample.frame_index, sample.time_s, sample.unix_time_s,
                            sample.keypoints, sample.world, sample.size, t_capture, now))

    def _finish(self, status: SessionStatus, reason: str = "") -> None:
        sync = self.consumer.sync
        self.info.extra["robot"].update({
            "silent": [c.name for c in self.intake.cameras if c.silent],
            "ended": [c.name for c in self.intake.cameras if c.ended],
            "dropped": {c.name: c.dropped for c in self.intake.cameras if c.dropped},
            "unknown_cameras": dict(self.intake.foreign),
            "late_frames": sum(sync.stats.late) if sync is not None else 0})
        self.consumer.finish(status, reason)
