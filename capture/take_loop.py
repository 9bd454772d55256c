"""The consuming side of a take (`capture.pipeline.Pipeline.run`): pose results paired into
instants, each instant's 3D (views of unsynchronised cameras moved to its time first), live
posture, the session's rows, and the listeners.
"""

from __future__ import annotations

import queue
import time
from dataclasses import dataclass

import numpy as np

from capture.fusion import Fused, Fuser
from capture.pose import PoseResult
from capture.quality import take_quality
from capture.workers import EndOfStream, Sample
from iaso.skeleton import N_LANDMARKS
from triangulation.time_align import LiveAligner, max_gap_for

#: Instants fused together in a take read from files as fast as possible: nobody waits for
#: each one, and one batched triangulation leaves the pose workers most of the interpreter.
#: Live takes fuse each instant at once, and the instants already late when the pipeline
#: falls behind together (at most this many).
BATCH = 16
_NO_3D = Fused(np.full((N_LANDMARKS, 3), np.nan), np.full(N_LANDMARKS, np.nan),
               np.zeros(N_LANDMARKS, dtype=np.int64))


@dataclass(frozen=True)
class Instant:
    """One synchronised instant as listeners see it."""

    frame: int
    time_s: float
    unix_time_s: float
    samples: dict[int, Sample]
    pose3d: Fused
    posture: str
    posture_confidence: float


class TakeLoop:
    """The consuming side of `Pipeline.run`: pairing, 3D, posture, writing, listeners."""

    def __init__(self, pipe, fuser: Fuser, classifier, recorder, results, *,
                 fixed_batch: bool = False):
        self.pipe, self.fuser, self.classifier, self.recorder = pipe, fuser, classifier, recorder
        self.results = results
        #: True: fuse `BATCH` instants at a time (files read as fast as possible); False
        #: (live): each instant as soon as nothing else is waiting, those already late together
        self.fixed_batch = fixed_batch
        self._pending: list = []  # synchronised groups waiting for their batch
        # unsynchronised cameras: views moved to their instant's time
        self.aligner = LiveAligner(max_gap_for(min(s.fps for s in pipe.sources)))
        self.frames = 0
        self.first_time = 0.0
        self.last_time = 0.0
        self.end_status = "complete"
        self._points: list[np.ndarray] = []
        self._final: list[np.ndarray] = []

    def run(self) -> None:
        try:
            self._consume()
        finally:
            self._flush()  # what was paired is written, however the take ends

    def _consume(self) -> None:
        pipe, sync = self.pipe, self.pipe.sync
        while not sync.finished:
            if pipe.stop_event.is_set():
                self.end_status = "complete (stopped)"
                return
            try:
                item = self.results.get(timeout=0.1)
            except queue.Empty:
                continue
            if isinstance(item, EndOfStream):
                sync.end(item.camera)
                if item.error is not None:
                    raise item.error
            else:
                self._take_sample(item)
            # after an end too: the other cameras' frames waiting for this one are decided now
            for group in sync.pop_ready():
                self._pending.append(group)
                if len(self._pending) >= BATCH:
                    self._flush()
                if self._limit_reached():
                    self.end_status = "complete"
                    return
            if self._pending and not self.fixed_batch and self.results.empty():
                self._flush()  # live: at once when caught up, together when behind

    def _flush(self) -> None:
        groups, self._pending = self._pending, []
        if not groups:
            return
        if not self.pipe.settings.fuse:
            for group in groups:
                self._instant(group, _NO_3D)
            return
        fused = self.fuser.fuse_batch([g.time_s for g in groups],
                                      [self._aligned(g) for g in groups])
        for group, (final, raw) in zip(groups, fused, strict=True):
            self._instant(group, final, raw)

    def _aligned(self, group) -> dict[int, PoseResult]:
        views = {c: (s.frame.time_s, s.pose.keypoints, s.pose.world)
                 for c, s in group.members.items()}
        return {c: PoseResult(*v) for c, v in self.aligner.align(group.time_s, views).items()}

    def _take_sample(self, sample: Sample) -> None:
        cam = sample.frame.camera
        window = self.pipe.fps_window[cam]
        window.append(time.monotonic())
        if len(window) > 30:
            del window[0]
        if self.recorder is not None:
            self.recorder.add_frame(cam, sample.frame.image, sample.frame.time_s,
                                    sample.pose.keypoints, self.pipe.stop_event,
                                    sample.frame.channels, sample.frame.index)
        self.pipe.sync.push(cam, sample.frame.time_s, sample)

    def _instant(self, group, fused: Fused, raw: Fused | None = None) -> None:
        samples: dict[int, Sample] = group.members
        first = samples[min(samples)]
        if raw is None:  # no 3D in this take
            self._emit(group, samples, fused, "unknown", float("nan"), first)
            return
        label, conf = "unknown", float("nan")
        if self.classifier is not None:
            label, conf = self.classifier.update(fused.points, group.time_s)
        extra = (label, "" if conf != conf else f"{conf:.3f}") if self.classifier else ()
        if self.recorder is not None:
            self.recorder.add_pose3d(self.frames, group.time_s, first.frame.unix_time_s,
                                     fused.points, fused.err_px, fused.ncams, extra)
        self._points.append(raw.points)
        self._final.append(fused.points)
        self._emit(group, samples, fused, label, conf, first)

    def _emit(self, group, samples, fused: Fused, label: str, conf: float, first) -> None:
        if self.frames == 0:
            self.first_time = group.time_s
        self.last_time = group.time_s
        inst = Instant(self.frames, group.time_s, first.frame.unix_time_s, samples, fused,
                       label, conf)
        self.frames += 1
        for listener in self.pipe.listeners:
            listener(inst)

    def _limit_reached(self) -> bool:
        st = self.pipe.settings
        if st.max_frames is not None and self.frames + len(self._pending) >= st.max_frames:
            return True
        if st.duration_s is None:
            return False
        last = self._pending[-1].time_s if self._pending else self.last_time
        first = self.first_time if self.frames else \
            (self._pending[0].time_s if self._pending else 0.0)
        return last - first >= st.duration_s

    def quality(self, fuser: Fuser) -> dict:
        if not self._points:
            return {}
        return take_quality(fuser.results, np.stack(self._points), np.stack(self._final))
