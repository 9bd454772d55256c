"""Frame and time logic of the replay, free of any display.

The replay follows the 3D time line (``pose3d.csv`` ``time_s``); each camera video is mapped
onto it by time, so dropped or unpaired frames never shift the pictures against the skeleton.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from iaso.errors import InputFileError

FloatArray = npt.NDArray[np.float64]
SPEEDS: tuple[float, ...] = (0.25, 0.5, 1.0, 2.0, 4.0)
MIN_SPEED, MAX_SPEED = SPEEDS[0], SPEEDS[-1]


def nearest_index(times_s: FloatArray, t: float, tolerance_s: float | None = None) -> int:
    """Index of the element of sorted ``times_s`` (shape (M,)) closest to ``t``.

    ``times_s`` must be sorted and finite (see `clean_times`). Returns -1 when it is empty,
    ``t`` is not finite, or the closest time is further than ``tolerance_s``.
    """
    times = np.asarray(times_s, dtype=float)
    if times.size == 0 or not np.isfinite(t):
        return -1
    j = int(np.searchsorted(times, t))
    best, best_d = -1, np.inf
    for k in (j - 1, j):
        if 0 <= k < times.size and abs(times[k] - t) < best_d:
            best, best_d = k, abs(times[k] - t)
    if best >= 0 and tolerance_s is not None and best_d > tolerance_s:
        return -1
    return best


def map_frames(times_3d_s: FloatArray, video_times_s: FloatArray,
               tolerance_s: float | None = None) -> npt.NDArray[np.int64]:
    """For every 3D frame (times of shape (N,)) the video frame (row of ``pose2d_camN.csv`` =
    frame of ``camN.mp4``) closest in time; shape (N,), -1 where none is within tolerance."""
    return np.array([nearest_index(video_times_s, float(t), tolerance_s) for t in times_3d_s],
                    dtype=np.int64)


def clean_times(time_s: FloatArray, fps: float) -> FloatArray:
    """Time line of shape (N,) with NaNs filled from the frame index at ``fps``, made
    non-decreasing so that seeking by time is a binary search."""
    t = np.asarray(time_s, dtype=float).copy()
    bad = ~np.isfinite(t)
    if bad.any():
        t[bad] = np.arange(t.size)[bad] / fps + (np.nanmin(t) if (~bad).any() else 0.0)
    return np.maximum.accumulate(t) if t.size else t


class Timeline:
    """Current frame, play state and speed over a time line of shape (N,) seconds.

    Playback advances by wall-clock time times ``speed``; at the end it loops (``loop``) or
    stops on the last frame. Every setter clamps: no index outside ``0 .. N-1``.
    """

    def __init__(self, time_s: FloatArray, *, loop: bool = False):
        t = np.asarray(time_s, dtype=float)
        if t.ndim != 1 or t.size == 0:
            raise InputFileError(f"replay needs at least one frame, got time line of shape "
                                 f"{t.shape}")
        if not np.isfinite(t).all() or (np.diff(t) < 0).any():
            raise ValueError("time_s must be finite and non-decreasing (use clean_times)")
        self.time_s = t
        self.loop = loop
        self.index = 0
        self.playing = False
        self._speed = 1.0
        self._clock_t = float(t[0])

    def __len__(self) -> int:
        return int(self.time_s.size)

    @property
    def last(self) -> int:
        return len(self) - 1

    @property
    def current_time_s(self) -> float:
        return float(self.time_s[self.index])

    @property
    def duration_s(self) -> float:
        return float(self.time_s[-1] - self.time_s[0])

    @property
    def speed(self) -> float:
        return self._speed

    @speed.setter
    def speed(self, value: float) -> None:
        self._speed = float(min(MAX_SPEED, max(MIN_SPEED, value)))

    def faster(self) -> float:
        """Next speed up in `SPEEDS`."""
        higher = [s for s in SPEEDS if s > self._speed]
        self.speed = higher[0] if higher else MAX_SPEED
        return self._speed

    def slower(self) -> float:
        lower = [s for s in SPEEDS if s < self._speed]
        self.speed = lower[-1] if lower else MIN_SPEED
        return self._speed

    def seek_frame(self, index: int) -> int:
        """Go to frame ``index`` (clamped); pauses nothing, resets the play clock."""
        self.index = int(min(self.last, max(0, index)))
        self._clock_t = self.current_time_s
        return self.index

    def seek_time(self, t_s: float) -> int:
        """Go to the frame closest to session time ``t_s`` (clamped to the recording)."""
        return self.seek_frame(nearest_index(self.time_s, float(t_s)))

    def step(self, n: int = 1) -> int:
        """Move ``n`` frames (negative: back) and pause, as a frame-step button does."""
        self.playing = False
        if self.loop and len(self):
            return self.seek_frame((self.index + n) % len(self))
        return self.seek_frame(self.index + n)

    def home(self) -> int:
        return self.seek_frame(0)

    def end(self) -> int:
        return self.seek_frame(self.last)

    def play(self) -> None:
        if self.index >= self.last and not self.loop:
            self.seek_frame(0)
        self.playing = True
        self._clock_t = self.current_time_s

    def pause(self) -> None:
        self.playing = False

    def toggle(self) -> bool:
        self.pause() if self.playing else self.play()
        return self.playing

    def advance(self, wall_dt_s: float) -> int:
        """Advance playback by ``wall_dt_s`` of wall time; returns the new index."""
        if not self.playing:
            return self.index
        t = self._clock_t + max(0.0, wall_dt_s) * self._speed
        t_end = float(self.time_s[-1])
        if t > t_end:
            if self.loop and self.duration_s > 0:
                t = float(self.time_s[0]) + (t - t_end) % self.duration_s
            else:
                self.index = self.last
                self.playing = False
                self._clock_t = t_end
                return self.index
        # The shown frame is the last one whose time has come (no peeking ahead).
        self.index = int(max(0, np.searchsorted(self.time_s, t, side="right") - 1))
        self._clock_t = t
        return self.index


@dataclass(frozen=True)
class PhaseSpan:
    """A run of equal TUG phase: frames ``start .. end`` inclusive, times in seconds."""

    phase: str
    start: int
    end: int
    start_s: float
    end_s: float


def phase_spans(phases: list[str], time_s: FloatArray) -> list[PhaseSpan]:
    """Runs of equal labels in ``phases`` (one per 3D frame, "" = none) over ``time_s`` (N,)."""
    spans: list[PhaseSpan] = []
    start = 0
    for i in range(1, len(phases) + 1):
        if i == len(phases) or phases[i] != phases[start]:
            if phases[start]:
                spans.append(PhaseSpan(phases[start], start, i - 1, float(time_s[start]),
                                       float(time_s[i - 1])))
            start = i
    return spans


def span_at(spans: list[PhaseSpan], index: int) -> PhaseSpan | None:
    """The span containing frame ``index``, or None."""
    for s in spans:
        if s.start <= index <= s.end:
            return s
    return None
