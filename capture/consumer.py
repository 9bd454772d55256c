"""The consuming side of every take, whoever produces its views.

One camera frame's landmarks (a `Sample`) go through the same stages in
``iaso record``, the app, ``iaso node camera``, ``iaso node fuser`` and ``iaso process``::

    add(sample) -> 2D row recorded -> pairing (`capture.sync`) -> instant
    instant -> views moved to its time (`triangulation.time_align.LiveAligner`)
            -> 3D (`capture.fusion.Fuser`) -> posture (`classifier.live`)
            -> 3D row recorded -> listeners -> `Instant`
    finish(status) -> quality (``session.json``) -> recorder closed with the status

Producers: `capture.pipeline.Pipeline` (local pose workers, one per camera) and
`robot.fuser_node.FuserNode` (the DDS intake); ``iaso process`` pairs and records the 2D
rows only (no fuser: it triangulates the whole take in one batch afterwards). A producer
calls `add`, `end` and `resume` as views and ends arrive, then `step` to decide and emit
what can be decided; the consumer never blocks and holds no thread of its own.

Hook points, for code that extends a take:

- ``fuser``: the 3D stage, `capture.fusion.Fuser` or any object with its ``rig`` and
  ``fuse_batch(times_s, poses) -> FusedBatch`` (the live single-camera fit,
  `capture.single_camera.SingleCameraFuser`); a ``quality() -> dict`` it has is merged into
  the take's ``quality``.
- ``listeners``: called with each `Instant` on the producer's thread; they must return at
  once (queue the work, as `robot.publisher.Publisher` does).
- `finish` is the one way a take ends, also when it fails: pending instants are emitted,
  the quality is computed and the recorder closed with the given `iaso.session.SessionStatus`
  and its reason (``failed`` when finishing itself fails). A producer that catches an error
  in any of its threads calls ``finish(SessionStatus.FAILED, failure_reason(err))`` and
  re-raises; one that stops at a limit gives `TakeConsumer.limit_reason`.

Nothing grows with the take's length: the quality and the latencies are accumulated
(`capture.quality`, `capture.latency`), and a listener that needs every instant
(``iaso process``) keeps them itself.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from capture.fusion import Fused, Fuser
from capture.latency import LatencyMeter, log_startup
from capture.pose import PoseResult
from capture.quality import TakeQuality
from capture.recorder import SessionRecorder
from capture.sync import Group, Synchronizer
from iaso.frames import Frame
from iaso.session import SessionInfo, SessionStatus, failure_reason
from iaso.skeleton import N_LANDMARKS
from triangulation.time_align import LiveAligner, max_gap_for

log = logging.getLogger(__name__)

#: Most instants fused in one call: a take read from files as fast as possible fuses this
#: many at once (one batched triangulation leaves the pose workers most of the interpreter);
#: a live take fuses each instant as soon as it is decided, and those already late together.
BATCH = 16
POSTURE_COLUMNS = ("posture", "posture_confidence")
_NO_3D = Fused(np.full((N_LANDMARKS, 3), np.nan), np.full(N_LANDMARKS, np.nan),
               np.zeros(N_LANDMARKS, dtype=np.int64))


@dataclass(frozen=True)
class Sample:
    """One camera frame's landmarks, as a producer (the local pose workers, the DDS intake)
    hands them to `TakeConsumer`.

    camera, index, time_s, unix_time_s : as `iaso.frames.Frame`.
    keypoints : ndarray of shape (33, 3)
        Pixel x, pixel y, visibility; NaN when no person.
    world : ndarray of shape (33, 3)
        MediaPipe world landmarks in metres; NaN when no person.
    size : (width, height) of the frame in pixels.
    t_capture_s : ``time.monotonic()`` of this machine when the frame was captured (for a
        frame captured on another machine: its unix capture time on this clock).
    t_pose_s : ``time.monotonic()`` when it left pose estimation (or arrived here).
    frame : the `iaso.frames.Frame` itself (its image) for local cameras; None from the DDS
        intake.
    """

    camera: int
    index: int
    time_s: float
    unix_time_s: float
    keypoints: np.ndarray
    world: np.ndarray
    size: tuple[int, int]
    t_capture_s: float
    t_pose_s: float
    frame: Frame | None = None


@dataclass(frozen=True)
class Instant:
    """One synchronised instant as listeners see it.

    samples : the views paired into it, by camera (empty dict when a producer sends none).
    pose3d : its 3D (all NaN in a take without a fuser).
    t_capture_s, t_paired_s, t_fused_s : ``time.monotonic()`` of the capture of the frame
        whose stamp (``unix_time_s``) it carries, of its pairing, and of its 3D, posture and
        rows being done (`capture.latency`); NaN when unknown.
    """

    frame: int
    time_s: float
    unix_time_s: float
    samples: dict[int, Sample]
    pose3d: Fused
    posture: str
    posture_confidence: float
    t_capture_s: float = math.nan
    t_paired_s: float = math.nan
    t_fused_s: float = math.nan


@dataclass(frozen=True)
class Pairing:
    """How a take's views are paired (`capture.sync.Synchronizer`).

    tolerance_s : views of one instant are within this of each other.
    fps : the cameras' (highest) frame rate.
    live : cameras that do not wait for us; else files (every view is waited for).
    max_wait_s : live: the longest an instant waits for a camera that is behind (default
        ``tolerance_s``; the robot's fuser, whose views cross a network, allows more).
    """

    tolerance_s: float
    fps: float
    live: bool
    max_wait_s: float | None = None

    @property
    def wait_s(self) -> float | None:
        """The pairing's ``max_wait_s``: None for files."""
        if not self.live:
            return None
        return self.tolerance_s if self.max_wait_s is None else self.max_wait_s


#: Live: a camera silent while the others delivered this much is given up by the pairing
#: (its worker hangs); a camera without a view for `STALL_S` is logged as stalled.
LIVE_MAX_LAG_S = 1.0
STALL_S = 1.0


class StallWatch:
    """Cameras of a live take that deliver nothing for `STALL_S`: each stall is logged with
    its time in the take when it starts and when the camera delivers again, and kept for
    ``session.json`` ``quality.stalls`` (the first `MAX_KEPT`; all are counted)."""

    MAX_KEPT = 100

    def __init__(self, names: Sequence[str], stall_s: float = STALL_S):
        self.names, self.stall_s = list(names), stall_s
        self._last: list[float | None] = [None] * len(names)  # clock of each camera's view
        self._open: list[float | None] = [None] * len(names)  # take time its stall began
        self.stalls: list[dict] = []
        self.count = 0

    def heard(self, cam: int, now: float, take_s: float) -> None:
        """Camera ``cam`` delivered a view at ``now`` (``take_s`` into the take)."""
        if self._last[cam] is None:  # the first view of the take starts every camera's clock
            self._last = [now if t is None else t for t in self._last]
        began = self._open[cam]
        if began is not None:
            self._open[cam] = None
            log.warning("camera %s delivers again after %.1f s without a frame", self.names[cam],
                        take_s - began)
            self._keep(cam, began, take_s - began)
        self._last[cam] = now

    def check(self, now: float, take_s: float, ended: Sequence[bool]) -> None:
        """Log the cameras that just passed `stall_s` without a view."""
        for cam, last in enumerate(self._last):
            if last is None or ended[cam] or self._open[cam] is not None:
                continue
            if now - last > self.stall_s:
                self._open[cam] = take_s - (now - last)
                others = [n for c, n in enumerate(self.names) if c != cam and not ended[c]]
                log.warning("camera %s: no frame for %.1f s, since %.1f s into the take; going "
                            "on with %s", self.names[cam], now - last, self._open[cam],
                            ", ".join(others) or "no camera")

    def summary(self, take_s: float) -> list[dict]:
        """The stalls, those still going on at ``take_s`` (the end) included."""
        out = list(self.stalls)
        for cam, began in enumerate(self._open):
            if began is not None and len(out) < self.MAX_KEPT:
                out.append({"camera": self.names[cam], "at_s": round(began, 3),
                            "for_s": round(take_s - began, 3), "until_end": True})
        return out

    def _keep(self, cam: int, began: float, for_s: float) -> None:
        self.count += 1
        if len(self.stalls) < self.MAX_KEPT:
            self.stalls.append({"camera": self.names[cam], "at_s": round(began, 3),
                                "for_s": round(for_s, 3)})


@dataclass(frozen=True)
class Limits:
    """Where a take stops by itself: after ``max_frames`` instants or ``duration_s``."""

    max_frames: int | None = None
    duration_s: float | None = None


class TakeConsumer:
    """align -> fuse -> classify -> record -> listeners -> `Instant`, then `finish`.

    Parameters
    ----------
    info : SessionInfo
        The take's description; `finish` completes it (counts, quality, status).
    fuser : Fuser or None
        The 3D stage; None for a take without per-instant 3D (``iaso process``).
    classifier : live posture classifier or None (``update(points, t_s) -> (label, conf)``).
    recorder : SessionRecorder or None
        Writes the rows; closed by `finish`.
    listeners : callables taking an `Instant`.
    limits : Limits
    eager : bool
        True (live): fuse as soon as the producer is caught up; False (files): `BATCH` at a
        time.
    latency : LatencyMeter or None
        Where the stages' latencies go (a live take's ``quality.latency_ms``).
    stop : threading.Event or None
        The take's stop event: a recorder waiting for its video encoder gives up when set.
    keep_images : bool
        The views' images stay with them into the instants (for a preview among the
        listeners). False lets each go once it is recorded: views wait to be paired, up to
        `BATCH` instants and more when a camera runs ahead, and a 1080p image is 6 MB.
    """

    def __init__(self, info: SessionInfo, *, fuser: Fuser | None, classifier=None,
                 recorder: SessionRecorder | None = None,
                 listeners: Sequence[Callable[[Instant], None]] = (), limits: Limits = Limits(),
                 eager: bool = False, latency: LatencyMeter | None = None,
                 stop: threading.Event | None = None,
                 clock: Callable[[], float] = time.monotonic, keep_images: bool = True):
        self.info = info
        self.keep_images = keep_images
        self.n = len(info.sources)
        self.fuser, self.classifier, self.recorder = fuser, classifier, recorder
        self.listeners = list(listeners)
        self.limits, self.eager = limits, eager
        self.latency = latency
        self.stop = stop
        self.clock = clock
        self.sync: Synchronizer[Sample] | None = None
        self.pairing: Pairing | None = None
        self.aligner: LiveAligner | None = None
        calibrated = fuser is not None and fuser.rig is not None
        self.quality = TakeQuality(tuple(fuser.rig.names) if calibrated else None) \
            if fuser is not None else None
        self.frames = 0
        self.first_time_s = math.nan
        self.last_time_s = math.nan
        self.received = [0] * self.n
        self._pending: list[tuple[Group[Sample], float]] = []  # with when it was paired
        self._ended = [False] * self.n
        self._stalls = StallWatch([s.name for s in info.sources])
        self._t0 = clock()

    # -- producer side ------------------------------------------------------------------

    def start(self, pairing: Pairing,
              coming: Callable[[int], Iterable[float]] | None = None) -> None:
        """Set the pairing (local takes at once; the DDS intake at the first view, whose
        message says the frame rate and time base). ``coming(camera)``: the times of the
        frames the camera's pose worker took or is to take next
        (`capture.frameset.LatestFrames.coming`), so a live instant waits for a view being
        estimated and for nothing else."""
        self.pairing = pairing
        self._t0 = self.clock()
        self.sync = Synchronizer(self.n, pairing.tolerance_s,
                                 max_lag_s=LIVE_MAX_LAG_S if pairing.live else None,
                                 max_wait_s=pairing.wait_s, coming=coming)
        for cam, ended in enumerate(self._ended):
            if ended:
                self.sync.end(cam)
        self.aligner = LiveAligner(max_gap_for(pairing.fps))
        self.info.settings["sync_tolerance_s"] = pairing.tolerance_s

    def add(self, sample: Sample) -> None:
        """One camera's view: its 2D row is recorded, then it waits for its instant (a view
        older than an instant already decided without it is counted late, not paired)."""
        if self.sync is None:
            raise RuntimeError("TakeConsumer.start(pairing) must come before the first view")
        cam = sample.camera
        if not any(self.received):
            log_startup(log, "first view")
        self.received[cam] += 1
        if self.latency is not None:
            self.latency.record("pose", sample.t_capture_s, sample.t_pose_s)
        if self.recorder is not None:
            frame = sample.frame
            self.recorder.add_frame(cam, frame.image if frame is not None else None,
                                    sample.time_s, sample.keypoints, self.stop,
                                    channels=frame.channels if frame is not None else "bgr",
                                    index=sample.index)
        if not self.keep_images and sample.frame is not None:
            sample = replace(sample, frame=None)
        now = self.clock()
        self._stalls.heard(cam, now, now - self._t0)
        self.sync.push(cam, sample.time_s, sample, now)

    def end(self, camera: int) -> None:
        """Camera ``camera`` sends nothing more (ended, or given up as silent)."""
        self._ended[camera] = True
        if self.sync is not None:
            self.sync.end(camera)

    def resume(self, camera: int) -> None:
        """Camera ``camera`` sends again after `end` (a remote camera that came back)."""
        self._ended[camera] = False
        if self.sync is not None:
            self.sync.resume(camera)

    @property
    def waiting(self) -> bool:
        """Views wait for their instant: a live producer should `step` again within the
        pairing's wait even when nothing arrives."""
        return self.sync is not None and self.sync.waiting

    @property
    def finished(self) -> bool:
        """Every camera ended and every view was paired."""
        return self.sync.finished if self.sync is not None else all(self._ended)

    def step(self, *, caught_up: bool = True) -> bool:
        """Decide the instants that can be decided now and emit them (eager takes: all of
        them once the producer is ``caught_up`` with its cameras); False once a limit is
        reached (the take should end: call `finish`)."""
        if self.sync is None:
            return True
        now = self.clock()
        if self.pairing.live:
            self._stalls.check(now, now - self._t0, self._ended)
        groups = self.sync.pop_ready(now)
        for group in groups:
            self._pending.append((group, now))
            if len(self._pending) >= BATCH:
                self._flush()
            if self._limit_reached():
                return False
        if self._pending and self.eager and caught_up:
            self._flush()
        return True

    @property
    def limit_reason(self) -> str:
        """The ``status_reason`` of a take `step` ended at its limit."""
        lim = self.limits
        if lim.max_frames is not None and self.frames + len(self._pending) >= lim.max_frames:
            return f"frame limit reached ({lim.max_frames} instants)"
        return f"duration limit reached ({lim.duration_s:g} s)"

    def finish(self, status: SessionStatus, reason: str = "") -> dict:
        """End the take: emit what is pending, complete ``info`` (frames, duration, views
        per camera, unpaired, quality) and close the recorder with ``status`` and its
        ``reason`` (``failed`` if emitting or closing fails; the error is raised after
        everything is closed). Returns the quality dict."""
        error: BaseException | None = None
        try:
            self._flush()
        except Exception as err:  # the take still closes, and says it failed
            error, status, reason = err, SessionStatus.FAILED, failure_reason(err)
        info = self.info
        info.frames_3d = self.frames
        info.duration_s = self.last_time_s - self.first_time_s if self.frames else 0.0
        for cam, src in enumerate(info.sources):
            src.frames = self.received[cam]
            src.unpaired = self.sync.stats.unpaired[cam] if self.sync is not None else 0
            lost = src.frames_lost
            if lost and not any(w.startswith(f"{src.name}: ") for w in info.warnings):
                # complete, but not the whole source: said where a reader of the session
                # (the app's list, a data officer) looks, not only in the summary line
                info.warnings.append(f"{src.name}: {lost} frames could not be read "
                                     "(damaged file); the take holds the others")
        quality = self.quality.summary() if self.quality is not None else {}
        if callable(extra := getattr(self.fuser, "quality", None)):  # a fuser's own figures
            quality.update(extra())
        if self.latency is not None and (lat := self.latency.summary()):
            quality["latency_ms"] = lat
        if self.pairing is not None and self.pairing.live:
            quality["stalls"] = self._stalls.summary(self.clock() - self._t0)
        info.quality = quality
        try:
            if self.recorder is not None:
                self.recorder.close(status, reason)
            else:
                info.status, info.status_reason = str(status), reason
        except Exception as err:
            error = error or err
        if error is not None:
            raise error
        return quality

    # -- the stages -----------------------------------------------------------------------

    def _flush(self) -> None:
        pending, self._pending = self._pending, []
        if not pending:
            return
        groups = [g for g, _ in pending]
        if self.fuser is None:
            for group, t_paired in pending:
                self._emit(group, _NO_3D, "unknown", math.nan, t_paired)
            return
        batch = self.fuser.fuse_batch([g.time_s for g in groups],
                                      [self._aligned(g) for g in groups])
        if self.quality is not None:
            self.quality.add(batch.result, np.stack([r.points for r in batch.raw]),
                             np.stack([f.points for f in batch.final]))
        for (group, t_paired), fused in zip(pending, batch.final, strict=True):
            label, conf = "unknown", math.nan
            if self.classifier is not None:
                label, conf = self.classifier.update(fused.points, group.time_s)
            if self.recorder is not None:
                extra = (label, "" if conf != conf else f"{conf:.3f}") \
                    if self.classifier is not None else ()
                first = group.members[min(group.members)]
                self.recorder.add_pose3d(self.frames, group.time_s, first.unix_time_s,
                                         fused.points, fused.err_px, fused.ncams, extra)
            self._emit(group, fused, label, conf, t_paired)

    def _aligned(self, group: Group[Sample]) -> dict[int, PoseResult]:
        views = {c: (s.time_s, s.keypoints, s.world) for c, s in group.members.items()}
        return {c: PoseResult(*v) for c, v in self.aligner.align(group.time_s, views).items()}

    def _emit(self, group: Group[Sample], fused: Fused, label: str, conf: float,
              t_paired_s: float) -> None:
        first = group.members[min(group.members)]
        if self.frames == 0:
            self.first_time_s = group.time_s
            # when the take's first instant came out (start-up time, for a benchmark or a log)
            self.info.extra["first_instant_unix"] = time.time()
            log_startup(log, "first instant")
        self.last_time_s = group.time_s
        t_fused = self.clock()
        if self.latency is not None:
            self.latency.record("paired", first.t_capture_s, t_paired_s)
            self.latency.record("fused", first.t_capture_s, t_fused)
        inst = Instant(self.frames, group.time_s, first.unix_time_s, group.members, fused,
                       label, conf, first.t_capture_s, t_paired_s, t_fused)
        self.frames += 1
        for listener in self.listeners:
            listener(inst)

    def _limit_reached(self) -> bool:
        lim = self.limits
        if lim.max_frames is not None and self.frames + len(self._pending) >= lim.max_frames:
            return True
        if lim.duration_s is None:
            return False
        last = self._pending[-1][0].time_s if self._pending else self.last_time_s
        first = self.first_time_s if self.frames else \
            (self._pending[0][0].time_s if self._pending else math.nan)
        return last - first >= lim.duration_s
