"""Pairing frames across cameras by time stamp.

Frames arrive per camera in time order. The earliest waiting frame defines the instant; every
other camera contributes its frame within ``tolerance_s`` of it, or is missing from that
instant (its frame, if later, waits for a later instant). A camera with nothing waiting holds
the decision back until it delivers or ends, so no pairing is lost to thread timing.
A frame no later than an instant already decided without it (a camera that came back, or
was given up as behind) is counted late and dropped: instants only move forward in time.

Live cameras never hold an instant back for long (``max_wait_s``): a camera with nothing
waiting is waited for while its pose worker is estimating a frame of this moment, or is
to estimate one next (the producer says which, ``expected``), otherwise only
``max_wait_s`` after the instant's first view arrived; then the instant goes out with the
cameras it has. A camera silent for ``max_lag_s`` of the others' frames is given up too
(a worker that hangs).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Generic, TypeVar

T = TypeVar("T")


@dataclass
class Group(Generic[T]):
    """Items of one instant: ``members[camera]`` for the cameras that have one."""

    time_s: float
    members: dict[int, T]


@dataclass
class SyncStats:
    groups: int = 0
    complete: int = 0
    unpaired: list[int] = field(default_factory=list)  # per camera: frames with no partner
    missing: list[int] = field(default_factory=list)  # per camera: groups it is absent from
    late: list[int] = field(default_factory=list)  # per camera: frames after their instant


class Synchronizer(Generic[T]):
    """Online pairing of per-camera streams of ``(time_s, item)``."""

    def __init__(self, n_cameras: int, tolerance_s: float, *, max_lag_s: float | None = None,
                 max_wait_s: float | None = None,
                 coming: Callable[[int], Iterable[float]] | None = None):
        """``max_lag_s``: for live cameras, stop waiting for a silent camera once the others
        have frames this much newer than the instant in question (None: wait for every
        camera until it ends, as for files). ``max_wait_s``: live cameras, the longest an
        instant waits (clock of `push`'s ``arrived_s`` and `pop_ready`'s ``now_s``) for a
        camera with nothing waiting and, by ``coming(camera)`` (the times of the frames its
        estimator took or is to take next), no view of this moment coming."""
        if n_cameras < 1:
            raise ValueError(f"n_cameras must be >= 1, got {n_cameras}")
        if tolerance_s < 0:
            raise ValueError(f"tolerance_s must be >= 0, got {tolerance_s}")
        self.n = n_cameras
        self.tolerance_s = tolerance_s
        self.max_lag_s = max_lag_s
        self.max_wait_s = max_wait_s
        self.coming = coming
        self._queues: list[deque[tuple[float, T, float]]] = [deque() for _ in range(n_cameras)]
        self._pushed = [-math.inf] * n_cameras  # time of each camera's last frame
        self._ended = [False] * n_cameras
        self.stats = SyncStats(unpaired=[0] * n_cameras, missing=[0] * n_cameras,
                               late=[0] * n_cameras)
        self._decided_s = float("-inf")  # time of the last instant decided

    def push(self, camera: int, time_s: float, item: T, arrived_s: float = 0.0) -> bool:
        """Queue camera ``camera``'s item (arrived at ``arrived_s``); False (counted late)
        when it is no later than an instant already decided, or than the tolerance after it
        (the instant it belonged to went out without it)."""
        self._pushed[camera] = max(self._pushed[camera], time_s)
        if time_s <= self._decided_s + self.tolerance_s:
            self.stats.late[camera] += 1
            return False
        self._queues[camera].append((time_s, item, arrived_s))
        return True

    def end(self, camera: int) -> None:
        """Camera ``camera`` will deliver nothing more."""
        self._ended[camera] = True

    def resume(self, camera: int) -> None:
        """Camera ``camera`` delivers again after `end` (a remote camera that came back)."""
        self._ended[camera] = False

    @property
    def finished(self) -> bool:
        return all(self._ended) and not any(self._queues)

    @property
    def waiting(self) -> bool:
        """Frames are waiting for a decision (a live producer should call `pop_ready` again
        within ``max_wait_s`` even if nothing arrives)."""
        return any(self._queues)

    def pop_ready(self, now_s: float = 0.0) -> list[Group[T]]:
        """All groups that can be decided at ``now_s``."""
        out = []
        while True:
            g = self._next(now_s)
            if g is None:
                return out
            out.append(g)

    def _next(self, now_s: float) -> Group[T] | None:
        heads = [q[0][0] if q else None for q in self._queues]
        waiting = [c for c in range(self.n) if heads[c] is not None]
        if not waiting:
            return None
        first = min(waiting, key=lambda c: heads[c])  # type: ignore[arg-type, return-value]
        t0 = heads[first]
        newest = max(self._queues[c][-1][0] for c in waiting)
        if not (self.max_lag_s is not None and newest - t0 > self.max_lag_s):
            for c, h in enumerate(heads):
                if h is None and not self._ended[c] and self._wait_for(c, t0, now_s, first):
                    return None  # a camera with nothing waiting may still deliver for t0
        members: dict[int, T] = {
            c: self._queues[c].popleft()[1]
            for c in waiting if heads[c] <= t0 + self.tolerance_s  # type: ignore[operator]
        }
        self.stats.groups += 1
        self._decided_s = t0
        if len(members) == self.n:
            self.stats.complete += 1
        else:
            for c in range(self.n):
                if c in members:
                    self.stats.unpaired[c] += 1
                else:
                    self.stats.missing[c] += 1
        return Group(t0, members)

    def _wait_for(self, camera: int, t0: float, now_s: float, first: int) -> bool:
        """Hold the instant at ``t0`` back for ``camera`` (nothing waiting from it)?"""
        if self.max_wait_s is None:
            return True  # files: every camera delivers or ends
        if self.coming is not None:
            for t in self.coming(camera):
                if t > self._pushed[camera] and abs(t - t0) <= self.tolerance_s:
                    return True  # its view of this moment is being estimated
        return now_s - self._queues[first][0][2] < self.max_wait_s
