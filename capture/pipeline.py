"""The capture pipeline: sources -> pose (one thread per camera) -> sync -> 3D -> recording.

`Pipeline` opens a take's sources, matches the calibration, describes the session and wires
the two sides of the take: `capture.producer.LocalProducer` (readers and pose workers, the
threads) feeding `capture.consumer.TakeConsumer` (pairing, 3D, posture, rows, listeners,
quality and status) on the thread that calls `Pipeline.run`. Listeners (status line, GUI
preview, robot link) are called with each `Instant` and must return quickly.
"""

from __future__ import annotations

import contextlib
import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import datetime, timezone
from functools import partial
from pathlib import Path

from calibration.toml_io import rig_to_dict
from capture.consumer import POSTURE_COLUMNS, Instant, Limits, Pairing, TakeConsumer
from capture.fusion import (
    SINGLE_UP_AXIS,
    SINGLE_WORLD_FRAME,
    Fuser,
    check_frame_size,
    match_rig,
)
from capture.latency import LatencyMeter, log_startup
from capture.looped import LoopedSource
from capture.pose import PoseSettings, WarmEstimators
from capture.producer import LocalProducer, ProducerSettings
from capture.recorder import RecorderOptions, SessionRecorder, prepare_folder
from iaso.errors import IasoError, UsageError
from iaso.rig import Rig
from iaso.session import SessionInfo, SourceInfo
from iaso.sources import FrameSource, open_source, source_kind

__all__ = ["POSTURE_COLUMNS", "CameraStatus", "Instant", "Pipeline", "PipelineSettings",
           "RunSummary"]
log = logging.getLogger(__name__)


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
    pose: PoseSettings = field(default_factory=PoseSettings)
    calibration_cameras: tuple[str, ...] | None = None
    image_fps: float | None = None
    overwrite: bool = False
    time_offsets_s: tuple[float, ...] | None = None  # added to each video source's times
    loop: bool = False  # video files and image folders start again at their end
    #: without a calibration: camera 0 in its room frame (`capture.single_camera`), with
    #: the ``intrinsics`` given to `Pipeline` (this camera of them, else the one named like
    #: the source) or a pinhole of ``field_of_view_deg`` (default
    #: `monocular.DEFAULT_FIELD_OF_VIEW_DEG`); False: MediaPipe's hip-centred world landmarks
    room_frame: bool = True
    intrinsics_camera: str | None = None
    field_of_view_deg: float | None = None
    #: one camera in its room frame: the person's measured height, metres; MediaPipe's
    #: average-sized skeleton is scaled to it (`monocular.stature`), kept in session.json
    subject_height_m: float | None = None
    #: one live camera (``iaso node camera``): estimate its frames nearest the ticks of a grid
    #: at this rate, shared with the other camera nodes (`capture.producer.ProducerSettings`)
    sample_hz: float | None = None
    #: files read ``realtime`` start playing at this wall-clock time (unix s; camera nodes
    #: playing files together, `capture.producer.ProducerSettings`)
    start_unix: float | None = None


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


class _PostureOnThread:
    """The live posture classifier, its model read and fitted on a thread of its own while
    the pose graphs load and the cameras open (``after``: called first on that thread, the
    graphs' loading, which must not share the interpreter with the model's imports). A take
    read from files waits for it at its first instant; a live one does not (``wait=False``):
    its first instants, if the model is not ready yet, are ``unknown``, as a live labeller's
    are until it decides. Set ``up_axis`` (the session's) before the first instant."""

    def __init__(self, *, wait: bool = True, after=None):
        self.wait = wait
        self.up_axis = SINGLE_UP_AXIS
        self._model = None
        self._classifier = None
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._build, args=(after,),
                                        name="posture-model", daemon=True)
        self._thread.start()

    def _build(self, after) -> None:
        try:
            if after is not None:
                after()
            from classifier.model import default_neighbours

            self._model = default_neighbours()  # the default model, without scikit-learn
            log_startup(log, "posture model ready")
        except Exception as err:  # raised again on the consumer's thread, at its first use
            self._error = err

    def update(self, points, t_s: float) -> tuple[str, float]:
        if self._classifier is None:
            if not self.wait and self._thread.is_alive():
                return "unknown", float("nan")
            self._thread.join()
            if self._error is not None:
                raise self._error
            from classifier.live import LivePostureClassifier

            self._classifier = LivePostureClassifier(self._model, up_axis=self.up_axis)
        return self._classifier.update(points, t_s)


class Pipeline:
    """One take from ``specs`` (``--source`` values), optionally recorded into ``folder``.

    Start-up: the pose graphs load (``estimators``, or its own `WarmEstimators`), the
    cameras open and the posture model is fitted, all at once, before the first frame.
    ``estimators``: warm pose estimators to use when they fit the settings and the number
    of sources (the command line starts them first thing; the app keeps them between takes
    and recycles them after each); the caller closes them. ``keep_images``: the views'
    images reach the listeners (the app's preview); the headless command line, whose
    listeners publish landmarks only, lets each go once recorded (`TakeConsumer`).
    """

    def __init__(self, specs: list[str], *, rig: Rig | None = None,
                 intrinsics: Rig | None = None, intrinsics_source: str = "--intrinsics",
                 settings: PipelineSettings | None = None, folder: Path | None = None,
                 listeners: list[Callable[[Instant], None]] | None = None,
                 latency: LatencyMeter | None = None,
                 estimators: WarmEstimators | None = None,
                 clock: Callable[[], float] = time.monotonic, keep_images: bool = True):
        if not specs:
            raise ValueError("at least one source is required")
        self.specs = list(specs)
        self.rig = rig
        self.intrinsics, self.intrinsics_source = intrinsics, intrinsics_source
        self.settings = settings or PipelineSettings()
        self.folder = Path(folder) if folder is not None else None
        self.listeners = list(listeners or [])
        self.keep_images = keep_images
        self.clock = clock
        self.stop_event = threading.Event()
        #: where the take's stages' latencies go (`capture.latency`); a publisher adds its own
        self.latency = latency if latency is not None else LatencyMeter()
        self.estimators = estimators
        self.sources: list[FrameSource] = []
        self.producer: LocalProducer | None = None
        self.consumer: TakeConsumer | None = None

    def stop(self) -> None:
        """Ask the take to end (from any thread); `run` then closes every file."""
        self.stop_event.set()

    def status(self) -> list[CameraStatus]:
        """Per-camera processed frames, recent fps, drops and unpaired frames."""
        prod, cons = self.producer, self.consumer
        sync = cons.sync if cons is not None else None
        return [CameraStatus(src.name, prod.processed(cam) if prod else 0,
                             prod.fps(cam) if prod else 0.0, prod.drops(cam) if prod else 0,
                             sync.stats.unpaired[cam] if sync else 0)
                for cam, src in enumerate(self.sources)]

    def run(self) -> RunSummary:
        st, n = self.settings, len(self.specs)
        own = self.estimators is None or not self.estimators.fits(st.pose, n)
        estimators = WarmEstimators(st.pose, n) if own else self.estimators
        posture = None
        if st.classify:
            live = st.realtime or any(source_kind(s) == "device" for s in self.specs)
            posture = _PostureOnThread(wait=not live, after=estimators.wait)
        try:
            with contextlib.ExitStack() as stack:
                self._open_sources(stack)
                rig = self._prepare_rig()
                return self._run_opened(rig, estimators, posture)
        finally:
            if own:
                estimators.close()

    def _open_sources(self, stack: contextlib.ExitStack) -> None:
        """Open every source at once (a camera device can take a second); the first error
        is raised once the others are open (and closed again by ``stack``)."""
        offsets = self.settings.time_offsets_s or (0.0,) * len(self.specs)

        def make(cam: int) -> FrameSource:
            return open_source(self.specs[cam], cam, clock=self.clock,
                               fps=self.settings.image_fps, time_offset_s=offsets[cam])

        sources = [LoopedSource(partial(make, cam)) if self.settings.loop else make(cam)
                   for cam in range(len(self.specs))]
        errors: list[IasoError | None] = [None] * len(sources)

        def open_one(cam: int) -> None:
            try:
                sources[cam].open()
            except IasoError as err:
                errors[cam] = err

        threads = [threading.Thread(target=open_one, args=(cam,), name=f"open-{cam}")
                   for cam in range(len(sources))]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        t0 = self.clock()
        for src, err in zip(sources, errors, strict=True):
            if err is None:
                stack.callback(src.close)
                src.set_clock_origin(t0)
        for err in errors:
            if err is not None:
                raise err
        self.sources = sources
        log_startup(log, "sources open")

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

    def _single_camera(self):
        """Camera 0's 3D stage without a calibration (`capture.single_camera`), or None for
        MediaPipe's world landmarks as they are."""
        from monocular import DEFAULT_FIELD_OF_VIEW_DEG
        from monocular.camera import assumed_camera, measured_camera

        st = self.settings
        if not st.room_frame:
            return None
        src = self.sources[0]
        if self.intrinsics is not None:
            cam = measured_camera(self.intrinsics, st.intrinsics_camera or src.name,
                                  self.intrinsics_source)
            check_frame_size(src.spec, src.size, Rig([cam.camera]), 0)
        else:
            cam = assumed_camera(src.name, src.size,
                                 st.field_of_view_deg or DEFAULT_FIELD_OF_VIEW_DEG)
        from capture.single_camera import SingleCameraFuser
        from monocular.live import LiveSettings

        return SingleCameraFuser(cam, smooth=st.smooth,
                                 settings=LiveSettings(subject_height_m=st.subject_height_m),
                                 live=st.realtime or src.live)

    def _session_info(self, rig: Rig | None, single=None) -> SessionInfo:
        now = time.time()
        sources = [SourceInfo(i, s.name, s.kind, s.spec, float(s.fps), s.size[0], s.size[1])
                   for i, s in enumerate(self.sources)]
        st = self.settings
        frame, up = (rig.world_frame, rig.up_axis) if rig else (SINGLE_WORLD_FRAME,
                                                                SINGLE_UP_AXIS)
        if single is not None:
            frame, up = single.world_frame, single.up_axis
        info = SessionInfo(
            sources=sources, mode="multi" if rig else "single", world_frame=frame,
            up_axis=up, start_unix=now,
            start_iso=datetime.fromtimestamp(now, timezone.utc).isoformat(timespec="seconds"),
            calibration=rig_to_dict(rig) if rig else None,
            settings={"realtime": st.realtime, "min_visibility": st.min_visibility,
                      "sync_tolerance_s": self._tolerance(), "smooth": st.smooth,
                      "min_detection_confidence": st.pose.min_detection_confidence,
                      "min_tracking_confidence": st.pose.min_tracking_confidence,
                      "pose_model": st.pose.name},
        )
        if single is not None:
            info.settings["intrinsics"] = single.camera.to_dict()
            if st.subject_height_m is not None:
                info.settings["subject_height_m"] = st.subject_height_m
            if single.camera.assumed:
                info.warnings.append(
                    f"the camera's intrinsics are assumed ({single.camera.source}): "
                    "distances towards or away from the camera may be off by about "
                    f"{100 * single.camera.focal_uncertainty:.0f} %")
        return info

    def _tolerance(self) -> float:
        if self.settings.sync_tolerance_s is not None:
            return self.settings.sync_tolerance_s
        return 0.5 / max(s.fps for s in self.sources)

    def _copy_sources(self) -> dict[int, FrameSource]:
        """Video files read to their end: their stream is copied into the session, every
        frame of it (read as fast as possible, each has its ``pose2d`` row; paced
        ``--realtime``, the rows name the frames that were estimated), where a copy decodes
        to exactly the frames read (`capture.recorder` decides). A take cut short by a
        frame or time limit re-encodes instead, so that its video ends where its rows end."""
        st = self.settings
        if st.max_frames is not None or st.duration_s is not None:
            return {}
        return {cam: s for cam, s in enumerate(self.sources)
                if s.kind == "video" and not s.live}

    def _run_opened(self, rig: Rig | None, estimators: WarmEstimators,
                    classifier: _PostureOnThread | None) -> RunSummary:
        st = self.settings
        if rig is not None and st.subject_height_m is not None:
            raise UsageError("the person's height (--height-m) is for a single camera; a "
                             "calibrated rig measures the body's size")
        if not st.room_frame and st.subject_height_m is not None:
            raise UsageError("the person's height (--height-m) scales a single camera's "
                             "room frame; MediaPipe's hip-centred world landmarks "
                             "(--hip-centred) are kept as they are")
        single = self._single_camera() if rig is None else None
        info = self._session_info(rig, single)
        if classifier is not None:
            classifier.up_axis = info.up_axis
        recorder = None
        if self.folder is not None:
            prepare_folder(self.folder, overwrite=st.overwrite)
            extra = (*POSTURE_COLUMNS,) if classifier else ()
            recorder = SessionRecorder(
                self.folder, info, [s.size for s in self.sources], [s.fps for s in self.sources],
                RecorderOptions(write_video=st.write_video, extra_columns=extra,
                                copy_sources=self._copy_sources()))
        self.producer = LocalProducer(
            self.sources, ProducerSettings(realtime=st.realtime, max_frames=st.max_frames,
                                           pose=st.pose, sample_hz=st.sample_hz,
                                           start_unix=st.start_unix),
            self.stop_event, estimators)
        live = self.producer.live
        self.consumer = TakeConsumer(
            info, fuser=single or Fuser(rig, len(self.sources),
                                        min_visibility=st.min_visibility, smooth=st.smooth),
            classifier=classifier, recorder=recorder, listeners=self.listeners,
            limits=Limits(st.max_frames, st.duration_s), eager=live,
            latency=self.latency if live else None, stop=self.stop_event, clock=self.clock,
            keep_images=self.keep_images)
        wall0 = time.monotonic()
        status = self.producer.take(
            self.consumer, Pairing(self._tolerance(), max(s.fps for s in self.sources), live))
        return RunSummary(self.folder, self.consumer.frames, time.monotonic() - wall0,
                          str(status), self.status(), info)
