"""A video file or image folder played again and again, as an endless camera (``--loop``).

For trying a robot's nodes all day without cameras (the soak benchmark does that): each
pass opens the file again, its frames numbered and timed on from the previous pass (one
frame period after its last frame), so the take sees one long stream. Read ``--realtime``
it behaves like a live camera.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

from iaso.errors import UsageError
from iaso.frames import Frame
from iaso.sources import FrameSource


class LoopedSource:
    """The source ``make()`` returns (unopened; a video file or an image folder), looped;
    the `iaso.sources.FrameSource` interface."""

    live = False
    copyable = False  # a recorded video is encoded (the file's stream restarts each pass)

    def __init__(self, make: Callable[[], FrameSource]):
        self._make = make
        self.source = make()
        if self.source.kind not in ("video", "images"):
            raise UsageError(f"--loop plays video files and image folders, not "
                             f"{self.source.spec} (a {self.source.kind})")
        s = self.source
        self.spec, self.camera, self.kind, self.channels = s.spec, s.camera, s.kind, s.channels
        self.clock = s.clock
        self.passes = 0
        self._origin: float | None = None
        self._index = 0
        self._offset_s = 0.0
        self._first_s: float | None = None
        self._last_s: float | None = None
        self._lost_before = 0  # frames lost in the passes before this one

    @property
    def frames_lost(self) -> int:
        """Frames the file could not deliver, over all passes so far."""
        return self._lost_before + self.source.frames_lost

    @property
    def name(self) -> str:
        return self.source.name

    @property
    def fps(self) -> float:
        return self.source.fps

    @property
    def size(self) -> tuple[int, int]:
        return self.source.size

    @property
    def frame_count(self) -> None:
        return None  # endless

    def open(self) -> None:
        self.source.open()

    def close(self) -> None:
        self.source.close()

    def __enter__(self) -> LoopedSource:
        self.open()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def set_clock_origin(self, t0: float) -> None:
        self._origin = t0
        self.source.set_clock_origin(t0)

    def read(self) -> Frame | None:
        """The next frame, the first again (timed on) after the last; None only when the
        file holds no frame."""
        frame = self.source.read()
        if frame is None:
            if self._last_s is None:
                return None
            self._lost_before += self.source.frames_lost
            self.source.close()
            self.source = self._make()
            self.source.open()
            if self._origin is not None:
                self.source.set_clock_origin(self._origin)
            self._offset_s = self._last_s + 1.0 / self.fps
            self.passes += 1
            frame = self.source.read()
            if frame is None:
                return None
        if self._first_s is None:
            self._first_s = frame.time_s
        t = frame.time_s if not self.passes else frame.time_s - self._first_s + self._offset_s
        self._last_s = t
        out = dataclasses.replace(frame, index=self._index, time_s=t)
        self._index += 1
        return out
