"""Live cameras: each pose worker takes its camera's newest frame, as frames of one moment.

When the pose workers cannot keep up with live cameras, frames must be dropped, and a frame
that waits for a busy worker is a late frame: latency. So nothing queues here: each camera
keeps its few newest frames (older ones are dropped and counted), and a worker that becomes
free takes one at once. Several cameras' views only pair if they show the same moment, so
frames are handed out as *sets*:

- a free worker whose camera has a frame opens a set at the newest moment every camera
  has a frame of (T: its own newest frame's time, or the newest frame of a camera up to
  `BEHIND_PERIODS` frames behind it, a reader that lags); it takes its frame of T, and every other
  camera's frame within the pairing tolerance of T is set aside for that camera's worker
  (taken at once if it is free, when it is free otherwise), or, if it has not come yet (its
  reader a little late), set aside when it comes;
- before opening a set, a free worker waits for the other workers to finish the frames they
  are estimating (a worker far later than its usual estimation time is not waited for), so
  the workers run in step: each set's views are estimated together from its newest moment
  and every one of them pairs;
- sets are paced: one opens no sooner than `SET_PACE` times the workers' mean estimation
  time after the one before. Workers estimating back to back keep every core busy, and
  then the readers, the fusion of the instant just paired and the next estimations all
  wait for one another: on two cores with two 60 fps 1080x1920 files played as cameras,
  frame to topic took a median of 126-140 ms (p95 188-199 ms) unpaced against 93-106 ms
  (p95 145-161 ms) with sets 1.5 estimation times apart, for 12-20 % fewer instants.
  Where the machine cannot keep up, frames are dropped, not time;
- a set whose frame of a camera is still to come holds both sides, for at most
  `PENDING_WAIT_S`: no worker opens the next set before that frame has come, and that
  camera's worker does not open a set of its own from its older frames. A reader that
  decodes late (a file played as a camera on a busy machine: its frames come 0.1-0.2 s
  after the other camera's) would otherwise never have its frame of a set's moment while
  that set was open: the worker of the camera ahead opened set after set at its own newest
  moment and the late camera's worker estimated nothing, or frames that paired with
  nothing, for seconds on end.

A camera estimated in a process of its own (``iaso node camera``: one camera per process,
maybe per machine) has no other worker to keep in step with, and two such nodes taking their
newest frames whenever free estimate frames of different moments, which the fuser cannot
pair. They share a `SampleGrid` instead: ticks at a fixed rate on the time line the nodes
share (the media time of files, the wall clock of live cameras), each worker estimating the
frame nearest a tick. A worker that cannot keep up with every tick takes every 2nd, 4th,
8th ... tick, the finest of these strides it keeps up with; the ticks of a coarser stride
are ticks of every finer one, so nodes of different speeds still meet on the slower one's.

No thread here: readers call `LatestFrames.put`, workers `LatestFrames.take`, under one
lock. `LatestFrames.coming` tells the pairing which moment a camera's worker is estimating
or will estimate next, so that it waits for that view and for no other (`capture.sync`).
"""

from __future__ import annotations

import math
import queue
import threading
import time
from collections import deque
from dataclasses import dataclass

from capture.workers import EndOfStream
from iaso.frames import Frame

KEEP = 4  # newest frames kept per camera
BEHIND_PERIODS = 3  # a camera this many frame periods behind the others still sets the set
_EMA = 0.2  # weight of the newest estimation time in a worker's running mean
HUNG_FACTOR = 3.0  # a worker busy this many times its mean estimation time is not waited for
MIN_WAIT_S = 0.05  # ... nor less than this
FIRST_ESTIMATE_S = 1.0  # a worker's first estimation (no mean yet) is waited for this long
PENDING_WAIT_S = 0.3  # a set's frame still to come from a late reader is waited for this long
#: A set opens no sooner than this many times the workers' mean estimation time after the
#: one before (module notes: the rest of the interval is left to the readers and the fusion)
SET_PACE = 1.5
STRIDE_MARGIN = 1.15  # a stride is kept up with when its period is this times the estimation
MAX_STRIDE = 64  # ticks: the coarsest stride (about 1 Hz on a 60 Hz grid)


@dataclass(frozen=True)
class SampleGrid:
    """Ticks at ``hz`` on a time line several camera processes share, whose frames nearest
    the ticks are the ones estimated (see the module notes).

    hz : the finest rate; ticks at whole multiples of ``1 / hz`` s of that time line.
    wall : the ticks are on the frames' wall-clock time (``Frame.unix_time_s``: live cameras,
        machines with synchronised clocks), else on their time line (``Frame.time_s``: the
        media time of files, the same in every process that reads them).
    """

    hz: float
    wall: bool = False

    def __post_init__(self) -> None:
        if not (math.isfinite(self.hz) and self.hz > 0):
            raise ValueError(f"a sample grid's rate must be a positive number, got {self.hz}")

    def time(self, frame: Frame) -> float:
        """Where ``frame`` lies on the grid's time line (seconds)."""
        return frame.unix_time_s if self.wall else frame.time_s

    def stride(self, current: int, estimate_s: float) -> int:
        """Ticks between estimations for a worker that takes ``estimate_s`` per frame and
        takes every ``current``-th tick now: a coarser stride when it cannot keep up, a
        finer one when it keeps up with half the period with room to spare (a worker near
        the edge of one does not switch back and forth)."""
        need = STRIDE_MARGIN * estimate_s * self.hz  # ticks one estimation takes
        stride = current
        while stride < MAX_STRIDE and need > stride:
            stride *= 2
        while stride > 1 and need < 0.8 * stride / 2:
            stride //= 2
        return stride


class LatestFrames:
    """The newest frames of ``n_cameras`` live cameras, for their pose workers.

    Parameters
    ----------
    tolerance_s : float
        The pairing tolerance: a set's frames are within it of the set's time.
    clock : callable
        ``time.monotonic`` (the workers' estimation times are measured on it).
    grid : SampleGrid, optional
        One camera only (a camera node): estimate the frames nearest the grid's ticks.
    """

    def __init__(self, n_cameras: int, tolerance_s: float, clock=time.monotonic,
                 grid: SampleGrid | None = None):
        if grid is not None and n_cameras != 1:
            raise ValueError("a sample grid is for one camera per process (the cameras of "
                             "one process are kept in step by their sets)")
        self.n, self.tolerance_s, self.clock = n_cameras, tolerance_s, clock
        self.grid = grid
        self._tick = -math.inf  # the grid tick (a whole number) estimated last
        #: ticks between estimations now (`SampleGrid.stride`)
        self.stride = 1
        self._lock = threading.Lock()
        #: one condition per camera's worker, so a frame wakes only the worker it is for
        self._ready = [threading.Condition(self._lock) for _ in range(n_cameras)]
        self._frames: list[deque[Frame]] = [deque() for _ in range(n_cameras)]
        self._ended: list[EndOfStream | None] = [None] * n_cameras
        self._set_aside: list[Frame | None] = [None] * n_cameras
        self._set_s = [-math.inf] * n_cameras  # a set's time whose frame has not come yet
        self._set_until = [-math.inf] * n_cameras  # ... waited for until then (clock)
        self._newest_s = [-math.inf] * n_cameras  # time of each camera's last frame put
        self._taken_s = [-math.inf] * n_cameras  # time of the frame each worker took last
        self._busy_since: list[float | None] = [None] * n_cameras
        self._busy_s = [0.0] * n_cameras  # running mean of each worker's estimation time
        self._opened = -math.inf  # when the last set opened (clock)
        #: per camera: frames replaced by newer ones before a worker took them
        self.dropped = [0] * n_cameras

    def put(self, frame: Frame) -> None:
        """A reader's new frame (never waits; the oldest kept frame goes if it must)."""
        cam = frame.camera
        with self._lock:
            self._newest_s[cam] = max(self._newest_s[cam], frame.time_s)
            if abs(frame.time_s - self._set_s[cam]) <= self.tolerance_s:
                self._aside(cam, frame)  # the frame of a set opened before it came
                return
            if frame.time_s > self._set_s[cam]:
                self._set_s[cam] = -math.inf
            frames = self._frames[cam]
            if len(frames) == KEEP:
                frames.popleft()
                self.dropped[cam] += 1
            frames.append(frame)
            self._ready[cam].notify()

    def end(self, marker: EndOfStream) -> None:
        """Camera ``marker.camera`` ended (its worker gets the marker after its frames)."""
        with self._lock:
            self._ended[marker.camera] = marker
            for ready in self._ready:  # a worker may be waiting for this camera's worker
                ready.notify()

    def coming(self, camera: int) -> tuple[float, ...]:
        """Times of camera ``camera``'s views still to come (if not delivered already): the
        frame its worker took last, the one set aside for it, a set waiting for its
        frame."""
        aside = self._set_aside[camera]
        return (self._taken_s[camera], aside.time_s if aside is not None else -math.inf,
                self._set_s[camera])

    def take(self, camera: int, timeout: float | None = None) -> Frame | EndOfStream:
        """The frame worker ``camera`` should estimate now (its previous one is done; see
        the module notes), or the end marker; `queue.Empty` after ``timeout`` without."""
        t_end = None if timeout is None else self.clock() + timeout
        with self._lock:
            self._done(camera)
            while True:
                aside = self._set_aside[camera]
                if aside is not None:
                    self._set_aside[camera] = None
                    return self._start(camera, aside)
                pending = self._pending(camera)
                if pending > 0:
                    wait = pending  # this camera's frame of an open set is still to come
                elif self._frames[camera] and self.grid is not None:
                    frame = self._open_tick(camera)
                    if frame is not None:
                        return frame
                    if self._ended[camera] is not None:
                        return self._ended[camera]  # no frame reaches the next tick
                    wait = math.inf  # the frame at or after the next tick is still to come
                elif self._frames[camera]:
                    wait = self._wait_for_others(camera)
                    if wait <= 0:
                        frame = self._open_set(camera)
                        if frame is not None:
                            return frame
                        continue  # its own frame of the set's moment is still to come
                elif self._ended[camera] is not None:
                    return self._ended[camera]
                else:
                    wait = math.inf
                if t_end is not None:
                    left = t_end - self.clock()
                    if left <= 0:
                        raise queue.Empty
                    wait = min(wait, left)
                self._ready[camera].wait(None if wait == math.inf else wait)

    def slot(self, camera: int) -> CameraSlot:
        """What camera ``camera``'s pose worker reads (a queue-like ``get``)."""
        return CameraSlot(self, camera)

    # -- under the lock -------------------------------------------------------------------

    def _done(self, camera: int) -> None:
        since = self._busy_since[camera]
        if since is not None:
            took = self.clock() - since
            mean = self._busy_s[camera]
            self._busy_s[camera] = took if mean == 0 else (1 - _EMA) * mean + _EMA * took
            self._busy_since[camera] = None
            for other, ready in enumerate(self._ready):  # one may be waiting for this one
                if other != camera:
                    ready.notify()

    def _pending(self, camera: int) -> float:
        """Seconds camera ``camera``'s frame of an open set is still waited for (0: none
        is, or no longer: the set is given up)."""
        if self._set_s[camera] == -math.inf or self._ended[camera] is not None:
            return 0.0
        return max(0.0, self._set_until[camera] - self.clock())

    def _wait_for_others(self, camera: int) -> float:
        """How long to wait for the other busy workers, and for the frames of an open set
        still to come from the other cameras (0: open a set now).

        A set opens only when no other worker is estimating: every worker then starts on
        the same, newest moment, so every view pairs (a worker that ran ahead would open
        sets whose other views are never estimated: instants of one view, no 3D, and
        older frames for the slower worker). On two cores two workers in step lose
        nothing: the one waiting leaves its core to the other. A worker much later than
        its usual time (`HUNG_FACTOR`, a hang) is not waited for any longer."""
        now = self.clock()
        wait = 0.0
        for other, since in enumerate(self._busy_since):
            if other == camera or since is None or self._ended[other] is not None:
                continue
            mean = self._busy_s[other]
            cap = HUNG_FACTOR * mean if mean > 0 else FIRST_ESTIMATE_S
            wait = max(wait, since + max(cap, MIN_WAIT_S) - now)
        for other in range(self.n):
            if other != camera:
                wait = max(wait, self._pending(other))
        if self.n > 1:  # paced (module notes); one camera's one pose graph leaves a core free
            wait = max(wait, self._opened + SET_PACE * max(self._busy_s) - now)
        return wait

    def _open_set(self, camera: int) -> Frame | None:
        """A set at the newest moment (see the module notes); camera ``camera``'s frame of
        it, or None when that frame is still to come: its reader is so far behind that the
        other cameras keep no frame of its newest moment, so the set is at theirs."""
        frames = self._frames[camera]
        t = frames[-1].time_s
        behind = [f[-1].time_s for f in self._frames
                  if f and t - BEHIND_PERIODS * 2 * self.tolerance_s <= f[-1].time_s < t]
        if behind:  # a camera whose newest frame is older: the set is at its moment
            k = _nearest(frames, min(behind))
            if abs(frames[k].time_s - min(behind)) <= self.tolerance_s:
                t = frames[k].time_s
        ahead = [f[-1].time_s for other, f in enumerate(self._frames)
                 if other != camera and self._ended[other] is None and f
                 and f[0].time_s > t + self.tolerance_s]
        if ahead and max(ahead) - t <= PENDING_WAIT_S:  # (further behind: on its own)
            t = max(ahead)
        for other in range(self.n):
            if other == camera or self._ended[other] is not None:
                continue
            cand = self._frames[other]
            k = _nearest(cand, t) if cand else -1
            if k >= 0 and abs(cand[k].time_s - t) <= self.tolerance_s:
                self._drop_oldest(other, k)
                self._aside(other, cand.popleft())
            elif not cand or cand[-1].time_s < t:
                self._expect(other, t)  # its frame of the moment is still to come
        self._opened = self.clock()
        k = _nearest(frames, t)
        if abs(frames[k].time_s - t) > self.tolerance_s:
            self._expect(camera, t)
            return None
        self._drop_oldest(camera, k)
        return self._start(camera, frames.popleft())

    def _open_tick(self, camera: int) -> Frame | None:
        """The frame nearest the newest tick of the worker's stride that its camera has a
        frame at or after, if that tick is not estimated yet (None: wait for the next)."""
        grid, frames = self.grid, self._frames[camera]
        self.stride = grid.stride(self.stride, self._busy_s[camera])
        newest = grid.time(frames[-1]) * grid.hz
        tick = math.floor(newest / self.stride + 1e-6) * self.stride
        if tick <= self._tick:
            return None
        self._drop_oldest(camera, _nearest(frames, tick / grid.hz, grid.time))
        self._tick = tick
        return self._start(camera, frames.popleft())

    def _drop_oldest(self, camera: int, k: int) -> None:
        """Camera ``camera``'s ``k`` oldest frames dropped (a newer one is taken)."""
        frames = self._frames[camera]
        for _ in range(k):
            frames.popleft()
        self.dropped[camera] += k

    def _expect(self, camera: int, t: float) -> None:
        """Camera ``camera``'s frame of a set at ``t`` is still to come: set aside when it
        comes, and waited for `PENDING_WAIT_S` if its reader is less than that behind (a
        camera that stalled or is further behind is not waited for)."""
        self._set_s[camera] = t
        self._set_until[camera] = -math.inf if self._newest_s[camera] < t - PENDING_WAIT_S \
            else self.clock() + PENDING_WAIT_S

    def _aside(self, camera: int, frame: Frame) -> None:
        if self._set_aside[camera] is not None:
            self.dropped[camera] += 1  # an older set its worker never got to
        self._set_aside[camera] = frame
        self._set_s[camera] = -math.inf
        self._ready[camera].notify()

    def _start(self, camera: int, frame: Frame) -> Frame:
        frames = self._frames[camera]
        while frames and frames[0].time_s <= frame.time_s:  # older than the one taken
            frames.popleft()
            self.dropped[camera] += 1
        self._taken_s[camera] = frame.time_s
        self._busy_since[camera] = self.clock()
        return frame


def _nearest(frames: deque[Frame], t: float, at=lambda f: f.time_s) -> int:
    """Index of the frame of ``frames`` nearest to time ``t`` (on the time line ``at``
    gives a frame: its ``time_s``, or `SampleGrid.time`)."""
    return min(range(len(frames)), key=lambda i: abs(at(frames[i]) - t))


class CameraSlot:
    """`LatestFrames.take` of one camera behind ``get(timeout)``, as `PoseWorker` reads."""

    def __init__(self, frames: LatestFrames, camera: int):
        self.frames, self.camera = frames, camera

    def get(self, timeout: float | None = None) -> Frame | EndOfStream:
        return self.frames.take(self.camera, timeout)
