"""``iaso node fuser``: pair the camera nodes' keypoints, triangulate, classify, publish, record.

The same parts as the one-machine pipeline (`capture.sync.Synchronizer`,
`triangulation.time_align.LiveAligner`, `capture.fusion.Fuser`, the live posture classifier,
`capture.recorder.SessionRecorder`), fed from DDS instead of local pose workers. The session
it records is a normal one (``pose2d_camN.csv``, ``pose3d.csv``, ``session.json``) without
video: only keypoints travel.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from calibration.toml_io import rig_to_dict
from capture.fusion import Fuser
from capture.pipeline import POSTURE_COLUMNS, Instant
from capture.pose import PoseResult
from capture.recorder import RecorderOptions, SessionRecorder, prepare_folder
from capture.sync import Group, Synchronizer
from iaso.rig import Rig
from iaso.session import SessionInfo, SourceInfo
from robot import msgs
from robot.convert import CameraSample
from robot.dds import DdsLink
from robot.intake import Intake, Kind
from robot.receive import RawReader
from triangulation.time_align import LiveAligner, max_gap_for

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
                 = None, clock: Callable[[], float] = time.monotonic):
        self.rig = rig
        self.link = link
        self.settings = settings or FuserSettings()
        self.folder = Path(folder) if folder is not None else None
        self.listeners = list(listeners or [])
        self.clock = clock
        self.stop_event = threading.Event()
        self.intake = Intake(rig, silence_s=self.settings.silence_s)
        self.fuser = Fuser(rig, len(rig), min_visibility=self.settings.min_visibility,
                           smooth=self.settings.smooth)
        self.sync: Synchronizer[CameraSample] | None = None
        self.aligner: LiveAligner | None = None  # made with the pairing, at the first frame
        self.recorder: SessionRecorder | None = None
        self.frames = 0
        self.late = 0
        self._last_group_s = float("-inf")
        self._classifier = None
        self._quality: list[tuple[np.ndarray, np.ndarray]] = []  # (raw, final) points
        self.info = self._session_info()

    def stop(self) -> None:
        self.stop_event.set()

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
        if st.classify:
            from classifier.live import LivePostureClassifier

            self._classifier = LivePostureClassifier(up_axis=self.rig.up_axis)
        if self.folder is not None:
            prepare_folder(self.folder, overwrite=st.overwrite)
            self.recorder = SessionRecorder(
                self.folder, self.info, [c.size for c in self.rig.cameras],
                [30.0] * len(self.rig), RecorderOptions(
                    write_video=False, extra_columns=POSTURE_COLUMNS if st.classify else ()))
        reader = RawReader(self.link.reader(KEYPOINTS_TOPIC, Keypoints2D,
                                            depth=KEYPOINTS_DEPTH), Keypoints2D)
        status = "complete"
        try:
            status = self._loop(reader)
        except KeyboardInterrupt:
            status = "complete (stopped by user)"
        finally:
            self._finish(status)
        return FuserSummary(self.frames, self.info.status, self.info)

    def _loop(self, reader: RawReader) -> str:
        st = self.settings
        while not self.stop_event.is_set():
            messages = reader.take()
            now = self.clock()
            for msg in messages:
                for ev in self.intake.receive(msg, now):
                    self._event(ev)
            for cam in self.intake.newly_silent(now):
                if self.sync is not None:
                    self.sync.end(cam)
            if self.sync is not None:
                for group in self.sync.pop_ready():
                    self._instant(group)
                    if st.max_frames is not None and self.frames >= st.max_frames:
                        return "complete"
            if st.until_end and self.intake.all_done and (self.sync is None
                                                          or self.sync.finished):
                return "complete"
            if not messages:
                time.sleep(POLL_S)
        return "complete (stopped)"

    def _event(self, ev) -> None:
        if ev.kind is Kind.FRAME:
            self._frame(ev.camera, ev.sample)
        elif self.sync is not None:
            (self.sync.end if ev.kind is Kind.END else self.sync.resume)(ev.camera)

    def _make_sync(self, first: CameraSample) -> Synchronizer[CameraSample]:
        tol = self.settings.max_delay_s
        if tol is None:
            tol = 0.5 / first.fps
        self.info.settings["sync_tolerance_s"] = tol
        self.info.settings["time_base"] = "media" if first.time_base == msgs.TIME_MEDIA \
            else "wall"
        live = first.time_base == msgs.TIME_WALL
        sync: Synchronizer[CameraSample] = Synchronizer(len(self.rig), tol,
                                                        max_lag_s=1.0 if live else None)
        self.aligner = LiveAligner(max_gap_for(first.fps))
        for cam, c in enumerate(self.intake.cameras):
            if c.silent or c.ended:
                sync.end(cam)
        return sync

    def _frame(self, cam: int, sample: CameraSample) -> None:
        if self.sync is None:
            self.sync = self._make_sync(sample)
        if sample.time_s < self._last_group_s:
            self.late += 1  # a camera that came back with frames already decided without it
            return
        src = self.info.sources[cam]
        src.fps, (src.width, src.height) = sample.fps, sample.size
        if self.recorder is not None:
            self.recorder.add_frame(cam, None, sample.time_s, sample.keypoints)
        self.sync.push(cam, sample.time_s, sample)

    def _instant(self, group: Group[CameraSample]) -> None:
        # cameras on other machines are not synchronised: each view moved to the instant
        views = {c: (s.time_s, s.keypoints, s.world) for c, s in group.members.items()}
        poses = {c: PoseResult(*v) for c, v in self.aligner.align(group.time_s, views).items()}
        fused, raw = self.fuser.fuse(group.time_s, poses)
        first = group.members[min(group.members)]
        label, conf = "unknown", float("nan")
        if self._classifier is not None:
            label, conf = self._classifier.update(fused.points, group.time_s)
        extra = (label, "" if conf != conf else f"{conf:.3f}") if self._classifier else ()
        if self.recorder is not None:
            self.recorder.add_pose3d(self.frames, group.time_s, first.unix_time_s,
                                     fused.points, fused.err_px, fused.ncams, extra)
        if self.frames == 0:
            self.info.extra["first_time_s"] = group.time_s
        self._last_group_s = group.time_s
        if self.recorder is not None:  # for the take's quality summary
            self._quality.append((raw.points, fused.points))
        else:  # a live fuser without --out keeps no history
            self.fuser.results.clear()
        inst = Instant(self.frames, group.time_s, first.unix_time_s, {}, fused, label, conf)
        self.frames += 1
        for listener in self.listeners:
            listener(inst)

    def _finish(self, status: str) -> None:
        from capture.quality import take_quality

        info = self.info
        info.frames_3d = self.frames
        first = info.extra.pop("first_time_s", None)
        info.duration_s = self._last_group_s - first if first is not None else 0.0
        for cam in range(len(self.rig)):
            info.sources[cam].unpaired = self.sync.stats.unpaired[cam] if self.sync else 0
        info.extra["robot"].update({
            "silent": [c.name for c in self.intake.cameras if c.silent],
            "ended": [c.name for c in self.intake.cameras if c.ended],
            "dropped": {c.name: c.dropped for c in self.intake.cameras if c.dropped},
            "unknown_cameras": dict(self.intake.foreign), "late_frames": self.late})
        if self._quality:
            raw, final = (np.stack(x) for x in zip(*self._quality, strict=True))
            info.quality = take_quality(self.fuser.results, raw, final)
        if self.recorder is not None:
            self.recorder.close(status)
        else:
            info.status = status
