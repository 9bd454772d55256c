"""The producing side of a local take: opened sources -> one pose worker per camera -> a
`capture.consumer.TakeConsumer` fed on the calling thread.

Threads live here and in `capture.workers`: per camera a reader (live cameras and files
read ``realtime``; a file read as fast as possible is read by its pose worker itself) and a
pose worker, which takes its camera's newest frame (`capture.frameset.LatestFrames`: frames
of one moment for several cameras, nothing queued); results reach the consumer through one
bounded queue; one stop event ends them all. `LocalProducer.take` is the one way a
local take runs: it starts the threads, feeds the consumer until the cameras end, a limit is
reached or the stop event is set, stops and joins every thread, and always ends the take
with `TakeConsumer.finish` (``failed`` when anything raised, the error then re-raised).
"""

from __future__ import annotations

import logging
import queue
import sys
import threading
import time
from dataclasses import dataclass, field

from capture.consumer import Pairing, TakeConsumer
from capture.frameset import LatestFrames, SampleGrid
from capture.latency import log_startup
from capture.pose import PoseSettings, WarmEstimators
from capture.workers import EndOfStream, InlineFrames, PoseWorker, SourceReader
from iaso.session import STOPPED_ON_REQUEST, SessionStatus, failure_reason
from iaso.sources import FrameSource

log = logging.getLogger(__name__)
FPS_WINDOW = 30  # recent pose results per camera the status line's fps is measured over
#: The interpreter's switch interval during a live take. A pose worker back from MediaPipe
#: (which runs without the interpreter lock) waits for the lock while the take's other
#: threads run Python: up to the switch interval, 5 ms by default, several times a frame.
#: At 1 ms it waits a fifth as long (median 1.2 ms instead of 5.2 ms beside a busy
#: thread, measured here), which is frames estimated sooner and more of them.
LIVE_SWITCH_INTERVAL_S = 0.001
#: Threads of the numeric library (OpenBLAS) during a take: the calling thread only. A
#: take's parallel work is its own threads (a reader and a pose worker per camera), and
#: what it computes with numpy is small (33 landmarks, a few thousand posture samples).
#: OpenBLAS's worker thread spins for a while after each product it shares, and in a live
#: two-camera take here it burnt 4.1 of the process's 16.6 CPU seconds, from MediaPipe.
TAKE_BLAS_THREADS = 1
MODEL_READY_TIMEOUT_S = 60.0


def take_blas_threads():
    """Context of a take's numeric work: BLAS on `TAKE_BLAS_THREADS` threads, the library's
    setting restored after."""
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=TAKE_BLAS_THREADS, user_api="blas")


@dataclass(frozen=True)
class ProducerSettings:
    """How the local cameras are read and estimated.

    realtime : pace files at their frame rate and drop frames like a live camera.
    max_frames : files read as fast as possible stop after this many frames each.
    pose : the estimators' settings (when the producer opens its own).
    sample_hz : one live camera (a camera node): estimate the frames nearest the ticks of a
        grid at this rate (`capture.frameset.SampleGrid`: on the wall clock for a camera,
        the media time for a file), so that nodes in other processes estimate frames of the
        same moments; None: the newest frame whenever the worker is free.
    """

    realtime: bool = False
    max_frames: int | None = None
    pose: PoseSettings = field(default_factory=PoseSettings)
    sample_hz: float | None = None
    #: files paced ``realtime`` hand on their first frame at this wall-clock time (unix s):
    #: processes playing files as cameras (camera nodes) then play the same moments together
    start_unix: float | None = None


class LocalProducer:
    """The local cameras of one take (``sources`` opened, in session order); ``estimators``
    the warm pose estimators to use (None: open and close its own)."""

    def __init__(self, sources: list[FrameSource], settings: ProducerSettings,
                 stop: threading.Event, estimators: WarmEstimators | None = None):
        self.sources = sources
        self.settings = settings
        self.stop = stop
        self.estimators = estimators
        self.live = settings.realtime or any(s.live for s in sources)
        self.readers: list[SourceReader | InlineFrames] = []
        self.workers: list[PoseWorker] = []
        self.board: LatestFrames | None = None
        self.results: queue.Queue = queue.Queue(maxsize=8 * len(sources))
        self._stamps: list[list[float]] = [[] for _ in sources]
        self._threads: list[threading.Thread] = []

    def take(self, consumer: TakeConsumer, pairing: Pairing) -> SessionStatus:
        """Run the take into ``consumer`` (paired by ``pairing``) and finish it; its status.
        Any exception, in any thread of the take, ends it ``failed`` with the reason, and is
        raised here."""
        with take_blas_threads():
            return self._take(consumer, pairing)

    def _take(self, consumer: TakeConsumer, pairing: Pairing) -> SessionStatus:
        status, reason = SessionStatus.FAILED, ""  # whatever escapes below ends it failed
        own = self.estimators is None
        if own:
            self.estimators = WarmEstimators(self.settings.pose, len(self.sources))
        switch_s = sys.getswitchinterval()
        if self.live:
            sys.setswitchinterval(min(switch_s, LIVE_SWITCH_INTERVAL_S))
        try:
            if self.live:
                self.board = LatestFrames(len(self.sources), pairing.tolerance_s,
                                          grid=self._grid())
            consumer.start(pairing, self.board.coming if self.board is not None else None)
            self._start()
            status, reason = self._feed(consumer)
        except KeyboardInterrupt:
            status, reason = SessionStatus.STOPPED, STOPPED_ON_REQUEST
        except BaseException as err:
            reason = failure_reason(err)
            raise
        finally:
            self.stop.set()
            for t in self._threads:
                t.join(timeout=10)
            sys.setswitchinterval(switch_s)
            for cam, src in enumerate(consumer.info.sources):
                src.drops = self.drops(cam)
                src.frames_lost = self.sources[cam].frames_lost
            if own:
                self.estimators.close()
            consumer.finish(status, reason)
        return status

    def _grid(self) -> SampleGrid | None:
        hz = self.settings.sample_hz
        if hz is None:
            return None
        grid = SampleGrid(hz, wall=self.sources[0].live)
        log.info("%s: estimating the frames nearest the ticks of a %g Hz grid on the %s",
                 self.sources[0].spec, hz, "wall clock" if grid.wall else "media time")
        return grid

    def _start(self) -> None:
        st = self.settings
        go = threading.Event()  # live sources start once the models are loaded
        for src in self.sources:
            if self.board is not None:
                self.readers.append(SourceReader(src, self.board, self.stop,
                                                 realtime=st.realtime, go=go,
                                                 start_unix=st.start_unix))
                frames = self.board.slot(src.camera)
            else:
                frames = InlineFrames(src, st.max_frames)
                self.readers.append(frames)
            self.workers.append(PoseWorker(src.camera, frames, self.results, self.stop,
                                           self.estimators))
        self._threads = [t for t in (*self.workers, *self.readers)
                         if isinstance(t, threading.Thread)]
        for t in self._threads:
            t.start()
        if self.board is not None:
            for w in self.workers:
                w.ready.wait(timeout=MODEL_READY_TIMEOUT_S)
            log_startup(log, "pose graphs ready")
            go.set()

    def _feed(self, consumer: TakeConsumer) -> tuple[SessionStatus, str]:
        wait_s = consumer.pairing.wait_s
        poll_s = wait_s / 2 if wait_s else None  # a live instant's wait runs out in time
        while not consumer.finished:
            if self.stop.is_set():
                return SessionStatus.STOPPED, STOPPED_ON_REQUEST
            try:
                item = self.results.get(timeout=poll_s if poll_s and consumer.waiting
                                        else 0.1)
            except queue.Empty:
                if not consumer.step():
                    return SessionStatus.STOPPED, consumer.limit_reason
                continue
            if isinstance(item, EndOfStream):
                consumer.end(item.camera)
                if item.error is not None:
                    raise item.error
            else:
                self._stamp(item.camera)
                consumer.add(item)
            # after an end too: the other cameras' views waiting for this one are decided now
            if not consumer.step(caught_up=self.results.empty()):
                return SessionStatus.STOPPED, consumer.limit_reason
        return SessionStatus.COMPLETE, ""

    def _stamp(self, cam: int) -> None:
        window = self._stamps[cam]
        window.append(time.monotonic())
        if len(window) > FPS_WINDOW:
            del window[0]

    def fps(self, cam: int) -> float:
        """Pose results per second of camera ``cam`` lately."""
        w = self._stamps[cam]
        return (len(w) - 1) / (w[-1] - w[0]) if len(w) > 1 and w[-1] > w[0] else 0.0

    def processed(self, cam: int) -> int:
        """Frames camera ``cam``'s pose worker estimated."""
        return self.workers[cam].processed if cam < len(self.workers) else 0

    def drops(self, cam: int) -> int:
        """Frames camera ``cam`` delivered that were never estimated."""
        return self.board.dropped[cam] if self.board is not None else 0
