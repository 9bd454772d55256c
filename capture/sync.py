"""Pairing frames across cameras by time stamp.

Frames arrive per camera in time order. The earliest waiting frame defines the instant; every
other camera contributes its frame within ``tolerance_s`` of it, or is missing from that
instant (its frame, if later, waits for a later instant). A camera with nothing waiting holds
the decision back until it delivers or ends, so no pairing is lost to thread timing.
A frame no later than an instant already decided without it (a camera that came back, or
was given up as behind) is counted late and dropped: instants only move forward in time.
"""

from __future__ import annotations

from collections import deque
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

    def __init__(self, n_cameras: int, tolerance_s: float, *, max_lag_s: float | None = None):
        """``max_lag_s``: for live cameras, stop waiting for a silent camera once the others
        have frames this much newer than the instant in question (None: wait for every
        camera until it ends, as for files)."""
        if n_cameras < 1:
            raise ValueError(f"n_cameras must be >= 1, got {n_cameras}")
        if tolerance_s < 0:
            raise ValueError(f"tolerance_s must be >= 0, got {tolerance_s}")
        self.n = n_cameras
        self.tolerance_s = tolerance_s
        self.max_lag_s = max_lag_s
        self._queues: list[deque[tuple[float, T]]] = [deque() for _ in range(n_cameras)]
        self._ended = [False] * n_cameras
        self.stats = SyncStats(unpaired=[0] * n_cameras, missing=[0] * n_cameras,
                               late=[0] * n_cameras)
        self._decided_s = float("-inf")  # time of the last instant decided

    def push(self, camera: int, time_s: float, item: T) -> bool:
        """Queue camera ``camera``'s item; False (counted late) when an instant at or after
        ``time_s`` was already decided."""
        if time_s <= self._decided_s:
            self.stats.late[camera] += 1
            return False
        self._queues[camera].append((time_s, item))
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

    def pop_ready(self) -> list[Group[T]]:
        """All groups that can be decided now."""
        out = []
        while True:
            g = self._next()
            if g is None:
                return out
            out.append(g)

    def _next(self) -> Group[T] | None:
        heads = [q[0][0] if q else None for q in self._queues]
        waiting = [c for c in range(self.n) if heads[c] is not None]
        if not waiting:
            return None
        t0 = min(heads[c] for c in waiting)  # type: ignore[type-var]
        newest = max(self._queues[c][-1][0] for c in waiting)
        gave_up = self.max_lag_s is not None and newest - t0 > self.max_lag_s
        if any(h is None and not self._ended[c] and not gave_up for c, h in enumerate(heads)):
            return None  # a camera with nothing waiting may still deliver a frame for t0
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
