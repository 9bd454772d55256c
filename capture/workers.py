"""The threads at the edge of the pipeline: one reader and one pose worker per camera.

Reader: source -> `capture.frameset.LatestFrames` (live sources and files read ``realtime``:
only the newest frames are kept, the others dropped and counted, so no frame waits). Pose
worker: its camera's newest frame -> MediaPipe -> results queue. Files read offline need no
reader thread: the pose worker reads them itself (`InlineFrames`), which never drops and
saves a thread hand-off per frame. All stop on one shared stop event; the end of a stream
(or its error) travels as a marker. Any exception in a thread (a model that does not
load, a bug) ends that thread's stream with it as the error, so the take fails with it
instead of waiting for ever.
"""

from __future__ import annotations

import dataclasses
import logging
import queue
import threading
import time
from dataclasses import dataclass

from capture.consumer import Sample
from capture.pose import WarmEstimators
from iaso.errors import IasoError
from iaso.frames import Frame
from iaso.sources import FrameSource

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class EndOfStream:
    """Marker: camera ``camera`` ended; ``error`` is set when it ended by failing."""

    camera: int
    error: BaseException | None = None


def _put(q: queue.Queue, item, stop: threading.Event) -> bool:
    while not stop.is_set():
        try:
            q.put(item, timeout=0.1)
            return True
        except queue.Full:
            continue
    return False


class SourceReader(threading.Thread):
    """Reads a live source (or a file paced ``realtime``) into ``frames`` (a
    `capture.frameset.LatestFrames`, which never waits) until the end or ``stop``.

    A file paced ``realtime`` is read ahead of its time and its frame handed on when that
    time comes, stamped then (as a camera stamps a frame when it delivers it). A machine
    that cannot decode in real time delivers its frames late rather than fewer: the
    cameras' frames stay frames of the same moments, which the pose workers then pair."""

    def __init__(self, source: FrameSource, frames, stop: threading.Event, *,
                 realtime: bool = False, go: threading.Event | None = None,
                 start_unix: float | None = None):
        """``go``: frames are handed on from when it is set (the pose graphs are ready); a
        paced file has its first frame decoded before. ``start_unix``: a paced file hands on
        its first frame at this wall-clock time (not before ``go``), so that files played as
        cameras in several processes play their moments at the same time."""
        super().__init__(name=f"reader-{source.camera}", daemon=True)
        self.source, self.frames, self.stop = source, frames, stop
        self.realtime = realtime
        self.go = go
        self.start_unix = start_unix
        self.read_count = 0

    def run(self) -> None:
        error = None
        paced = self.realtime and not self.source.live
        try:
            frame = self.source.read() if paced else None
            while self.go is not None and not self.go.wait(0.1):
                if self.stop.is_set():
                    return
            if not paced:
                frame = self.source.read()
            elif self.start_unix is not None:
                self._wait_for_start()
            t_start, t_first = time.monotonic(), frame.time_s if frame is not None else 0.0
            while frame is not None and not self.stop.is_set():
                self.read_count += 1
                if paced:
                    delay = t_start + frame.time_s - t_first - time.monotonic()
                    if delay > 0:
                        time.sleep(delay)
                    frame = dataclasses.replace(frame, t_capture_s=self.source.clock(),
                                                unix_time_s=time.time())
                self.frames.put(frame)
                frame = self.source.read()
        except IasoError as err:
            error = err
            log.error("%s", err)
        except Exception as err:  # any other: the take fails with it, never waits for ever
            error = err
        self.frames.end(EndOfStream(self.source.camera, error))

    def _wait_for_start(self) -> None:
        late = time.time() - self.start_unix
        if late > 0:
            log.warning("%s: ready %.2f s after the start time asked for; starting now",
                        self.source.spec, late)
        while not self.stop.is_set() and (left := self.start_unix - time.time()) > 0:
            time.sleep(min(left, 0.1))


class InlineFrames:
    """A queue-like view of an opened file source, read by the pose worker itself."""

    def __init__(self, source: FrameSource, max_frames: int | None = None):
        self.source, self.max_frames = source, max_frames
        self.read_count = 0
        self.drops = 0

    def get(self, timeout: float | None = None) -> Frame | EndOfStream:
        if self.max_frames is not None and self.read_count >= self.max_frames:
            return EndOfStream(self.source.camera)
        try:
            frame = self.source.read()
        except IasoError as err:
            log.error("%s", err)
            return EndOfStream(self.source.camera, err)
        except Exception as err:  # any other: the take fails with it
            return EndOfStream(self.source.camera, err)
        if frame is None:
            return EndOfStream(self.source.camera)
        self.read_count += 1
        return frame


class PoseWorker(threading.Thread):
    """Runs camera ``camera``'s `PoseEstimator` (from ``estimators``, warm) over its frames
    (`capture.frameset.CameraSlot` fed by a `SourceReader`, or `InlineFrames`: anything with
    ``get(timeout)``). An estimator that could not be opened ends the camera's stream with
    its error."""

    def __init__(self, camera: int, frames, results: queue.Queue, stop: threading.Event,
                 estimators: WarmEstimators):
        super().__init__(name=f"pose-{camera}", daemon=True)
        self.camera, self.frames, self.results, self.stop = camera, frames, results, stop
        self.estimators = estimators
        self.processed = 0
        self.busy_s = 0.0
        #: Set once the model is loaded and has run once, so live sources can start then.
        self.ready = threading.Event()

    def run(self) -> None:
        try:
            estimator = self.estimators.get(self.camera)
        except Exception as err:  # the take ends with it (one line, from the command)
            _put(self.results, EndOfStream(self.camera, err), self.stop)
            return
        finally:
            self.ready.set()  # never keep the live readers waiting for a worker that failed
        try:
            self._estimate(estimator)
        except Exception as err:  # a bug in estimating: end the take with it, never hang
            _put(self.results, EndOfStream(self.camera, err), self.stop)

    def _estimate(self, estimator) -> None:
        while not self.stop.is_set():
            try:
                item = self.frames.get(timeout=0.1)
            except queue.Empty:
                continue
            if isinstance(item, EndOfStream):
                _put(self.results, item, self.stop)
                return
            t = time.perf_counter()
            pose = estimator.estimate(item.image, item.time_s, channels=item.channels)
            self.busy_s += time.perf_counter() - t
            self.processed += 1
            sample = Sample(item.camera, item.index, item.time_s, item.unix_time_s,
                            pose.keypoints, pose.world, item.size, item.t_capture_s,
                            time.monotonic(), item)
            if not _put(self.results, sample, self.stop):
                return
