"""The capture pipeline: sources -> pose (one thread per camera) -> sync -> 3D -> recording.

Threads live only here and in `capture.workers`: one reader and one pose worker per camera,
joined by bounded queues and one stop event; pairing, triangulation, classification and
writing run on the thread that calls `Pipeline.run`. Listeners (status line, GUI preview,
robot link) are called with each `Instant` and must return quickly.
"""

from __future__ import annotations

import contextlib
import logging
import queue
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path

from calibration.toml_io import rig_to_dict
from capture.frameset import FrameSetPicker
from capture.fusion import (
    SINGLE_UP_AXIS,
    SINGLE_WORLD_FRAME,
    Fuser,
    check_frame_size,
    match_rig,
)
from capture.pose import PoseSettings
from capture.recorder import RecorderOptions, SessionRecorder, prepare_folder
from capture.sync import Synchronizer
from capture.take_loop import Instant, TakeLoop
from capture.workers import InlineFrames, PoseWorker, SourceReader
from iaso.errors import IasoError
from iaso.rig import Rig
from iaso.session import SessionInfo, SourceInfo
from iaso.sources import FrameSource, open_source

log = logging.getLogger(__name__)
POSTURE_COLUMNS = ("posture", "posture_confidence")


@dataclass(frozen=True)
class PipelineSettings:
    """Typed settings of one take (built once from the CLI or the app)."""

    realtime: bool = False
    max_frames: int | None = None
    duration_s: float | None = None
    sync_tolerance_s: float | None = None  # default: half the shortest frame period
    min_visibility: float = 0.5
    smooth: bool = True
    classify: bool = True
    write_video: bool = True
    live_queue_size: int = 2
    pose: PoseSettings = field(default_factory=PoseSettings)
    calibration_cameras: tuple[str, ...] | None = None
    image_fps: float | None = None
    overwrite: bool = False
    time_offsets_s: tuple[float, ...] | None = None  # added to each video source's times
    #: False: no 3D per instant (``iaso process`` triangulates the whole take in one batch
    #: afterwards); listeners get all-NaN `Instant.pose3d` and no pose3d.csv is written.
    fuse: bool = True


@dataclass
class CameraStatus:
    name: str
    processed: int
    fps: float
    drops: int
    unpaired: int


@dataclass
class RunSummary:
    folder: Path | None
    frames_3d: int
    wall_s: float
    status: str
    cameras: list[CameraStatus]
    info: SessionInfo


class Pipeline:
    """One take from ``specs`` (``--source`` values), optionally recorded into ``folder``."""

    def __init__(self, specs: list[str], *, rig: Rig | None = None,
                 settings: PipelineSettings | None = None, folder: Path | None = None,
                 listeners: list[Callable[[Instant], None]] | None = None,
                 clock: Callable[[], float] = time.monotonic):
        if not specs:
            raise ValueError("at least one source is required")
        self.specs = list(specs)
        self.rig = rig
        self.settings = settings or PipelineSettings()
        self.folder = Path(folder) if folder is not None else None
        self.listeners = list(listeners or [])
        self.clock = clock
        self.stop_event = threading.Event()
        self._readers: list[SourceReader | InlineFrames] = []
        self._workers: list[PoseWorker] = []
        #: the pairing of this take, and each camera's recent pose-result clock times (for
        #: its fps); both fed by `capture.take_loop.TakeLoop`
        self.sync: Synchronizer | None = None
        self.fps_window: list[list[float]] = []
        self._picker: FrameSetPicker | None = None
        self.sources: list[FrameSource] = []

    def stop(self) -> None:
        """Ask the take to end (from any thread); `run` then closes every file."""
        self.stop_event.set()

    def status(self) -> list[CameraStatus]:
        """Per-camera processed frames, recent fps, drops and unpaired frames."""
        out = []
        for cam, src in enumerate(self.sources):
            w = self._workers[cam] if cam < len(self._workers) else None
            r = self._readers[cam] if cam < len(self._readers) else None
            stamps = self.fps_window[cam] if cam < len(self.fps_window) else []
            fps = (len(stamps) - 1) / (stamps[-1] - stamps[0]) if len(stamps) > 1 and \
                stamps[-1] > stamps[0] else 0.0
            unpaired = self.sync.stats.unpaired[cam] if self.sync else 0
            out.append(CameraStatus(src.name, w.processed if w else 0, fps,
                                    self._drops(cam) if r else 0, unpaired))
        return out

    def _drops(self, cam: int) -> int:
        """Frames camera ``cam`` delivered that were never estimated."""
        picked = self._picker.skipped[cam] if self._picker is not None else 0
        return self._readers[cam].drops + picked

    def run(self) -> RunSummary:
        with contextlib.ExitStack() as stack:
            t0 = self.clock()
            offsets = self.settings.time_offsets_s or (0.0,) * len(self.specs)
            for cam, spec in enumerate(self.specs):
                src = open_source(spec, cam, clock=self.clock, fps=self.settings.image_fps,
                                  time_offset_s=offsets[cam])
                stack.enter_context(src)
                src.set_clock_origin(t0)
                self.sources.append(src)
            rig = self._prepare_rig()
            return self._run_opened(rig)

    def _prepare_rig(self) -> Rig | None:
        if self.rig is None:
            if len(self.sources) > 1:
                log.warning("%d sources but no calibration: 3D comes from camera 0's MediaPipe "
                            "world landmarks only", len(self.sources))
            return None
        cams = list(self.settings.calibration_cameras or []) or None
        rig = match_rig(self.rig, [s.name for s in self.sources], cams)
        for cam, src in enumerate(self.sources):
            check_frame_size(src.spec, src.size, rig, cam)
        return rig

    def _session_info(self, rig: Rig | None) -> SessionInfo:
        now = time.time()
        sources = [SourceInfo(i, s.name, s.kind, s.spec, float(s.fps), s.size[0], s.size[1])
                   for i, s in enumerate(self.sources)]
        st = self.settings
        return SessionInfo(
            sources=sources, mode="multi" if rig else "single",
            world_frame=rig.world_frame if rig else SINGLE_WORLD_FRAME,
            up_axis=rig.up_axis if rig else SINGLE_UP_AXIS, start_unix=now,
            start_iso=datetime.fromtimestamp(now, timezone.utc).isoformat(timespec="seconds"),
            calibration=rig_to_dict(rig) if rig else None,
            settings={"realtime": st.realtime, "min_visibility": st.min_visibility,
                      "sync_tolerance_s": self._tolerance(), "smooth": st.smooth,
                      "min_detection_confidence": st.pose.min_detection_confidence,
                      "min_tracking_confidence": st.pose.min_tracking_confidence,
                      "pose_model": st.pose.name},
        )

    def _tolerance(self) -> float:
        if self.settings.sync_tolerance_s is not None:
            return self.settings.sync_tolerance_s
        return 0.5 / max(s.fps for s in self.sources)

    def _posture(self, up_axis: str):
        if not self.settings.classify:
            return None
        from classifier.live import LivePostureClassifier

        return LivePostureClassifier(up_axis=up_axis)

    def _copy_sources(self) -> dict[int, FrameSource]:
        """Video files read to their end: their stream is copied into the session, every
        frame of it (read as fast as possible, each has its ``pose2d`` row; paced
        ``--realtime``, the rows name the frames that were estimated). A take cut short by a
        frame or time limit re-encodes instead, so that its video ends where its rows end."""
        st = self.settings
        if st.max_frames is not None or st.duration_s is not None:
            return {}
        return {cam: s for cam, s in enumerate(self.sources)
                if s.kind == "video" and not s.live and getattr(s, "copyable", False)}

    def _run_opened(self, rig: Rig | None) -> RunSummary:
        st = self.settings
        n = len(self.sources)
        info = self._session_info(rig)
        classifier = self._posture(info.up_axis)
        live = any(s.live for s in self.sources) or st.realtime
        recorder = None
        if self.folder is not None:
            prepare_folder(self.folder, overwrite=st.overwrite)
            extra = (*POSTURE_COLUMNS,) if classifier else ()
            recorder = SessionRecorder(
                self.folder, info, [s.size for s in self.sources], [s.fps for s in self.sources],
                RecorderOptions(write_video=st.write_video, extra_columns=extra,
                                copy_sources=self._copy_sources()))
        self.sync = Synchronizer(n, self._tolerance(), max_lag_s=1.0 if live else None)
        self.fps_window = [[] for _ in range(n)]
        fuser = Fuser(rig, n, min_visibility=st.min_visibility, smooth=st.smooth)
        results: queue.Queue = queue.Queue(maxsize=8 * n)
        picked: list[queue.Queue] = []
        for src in self.sources:
            if live:
                frames: queue.Queue | InlineFrames = queue.Queue(maxsize=st.live_queue_size)
                self._readers.append(SourceReader(src, frames, self.stop_event,
                                                  realtime=st.realtime))
                if n > 1:  # the picker hands out frame sets (see capture.frameset)
                    picked.append(queue.Queue(maxsize=1))
            else:
                frames = InlineFrames(src, st.max_frames)
                self._readers.append(frames)
            self._workers.append(PoseWorker(src.camera, picked[-1] if picked else frames,
                                            results, self.stop_event, st.pose))
        if picked:
            self._picker = FrameSetPicker([r.frames for r in self._readers], picked,
                                          self.stop_event)
        threads = [t for t in (*self._workers, self._picker, *self._readers)
                   if isinstance(t, threading.Thread)]
        for t in threads:
            if isinstance(t, SourceReader):  # live sources start once the models are loaded
                for w in self._workers:
                    w.ready.wait(timeout=60)
            t.start()
        loop = TakeLoop(self, fuser, classifier, recorder, results, fixed_batch=not live)
        wall0 = time.monotonic()
        status = "complete"
        try:
            loop.run()
            status = loop.end_status
        except KeyboardInterrupt:
            status = "complete (stopped by user)"
        except IasoError:
            status = "failed"
            raise
        finally:
            self.stop_event.set()
            for t in threads:
                t.join(timeout=10)
            info.frames_3d = loop.frames
            info.duration_s = loop.last_time - loop.first_time if loop.frames else 0.0
            for cam, s in enumerate(info.sources):
                s.drops = self._drops(cam)
                s.unpaired = self.sync.stats.unpaired[cam]
                s.frames = self._workers[cam].processed
            info.quality = loop.quality(fuser)
            if recorder is not None:
                recorder.close(status)
        return RunSummary(self.folder, loop.frames, time.monotonic() - wall0, status,
                          self.status(), info)
