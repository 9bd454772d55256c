"""Frame sources: a camera device, a video file or an image folder/glob, behind one interface.

The one frame reader of the project: capture (``iaso record``, ``iaso process``) and
calibration (``iaso calibrate``) read through it, so they see the same pixels in the same
channel order, RGB (what MediaPipe takes; OpenCV's BGR is converted once, here). Video files
are decoded by PyAV (`iaso.videofile`), cameras read and images decoded by OpenCV.

``open_source(spec)`` picks the kind: an integer is a device index, an existing folder, a
pattern with ``*`` or an image file is a set of images, anything else is a video file.
Sources are context managers; ``read()`` returns the next `Frame` or None at the end,
``skip()`` passes over one without converting it.
"""

from __future__ import annotations

import glob
import logging
import os
import time
from abc import ABC, abstractmethod
from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np

from iaso.errors import CameraError, InputFileError
from iaso.frames import Frame, read_only

log = logging.getLogger(__name__)
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")


class FrameSource(ABC):
    """Base of all sources. ``kind`` is "device", "video" or "images"; ``live`` is True for
    devices (frames may be dropped, the clock is the capture clock)."""

    kind: str = ""
    live: bool = False
    channels: str = "rgb"  # the images' channel order (every source converts to RGB)

    def __init__(self, spec: str, camera: int, clock: Callable[[], float] = time.monotonic):
        self.spec = spec
        self.camera = camera
        self.clock = clock
        self.fps: float = 30.0
        self.size: tuple[int, int] = (0, 0)
        self.frame_count: int | None = None
        self._index = 0
        self._t0 = clock()

    @property
    def name(self) -> str:
        return Path(self.spec).stem if self.kind != "device" else f"device{self.spec}"

    def __enter__(self) -> FrameSource:
        self.open()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @abstractmethod
    def open(self) -> None: ...

    @abstractmethod
    def close(self) -> None: ...

    @abstractmethod
    def _grab(self) -> tuple[np.ndarray | Callable[[], np.ndarray], float | None] | None:
        """Next image (or a function that converts it, see `Frame.pixels`) and its media
        time (None: use index / fps); None at the end."""

    @property
    def frames_read(self) -> int:
        """Frames delivered so far (read or skipped)."""
        return self._index

    @property
    def frames_lost(self) -> int:
        """Frames of the source that could not be delivered (a damaged video's, see
        `iaso.videofile.VideoFileSource.frames_lost`); 0 for cameras and images."""
        return 0

    def skip(self) -> bool:
        """Pass over the next frame without converting it; False at the end."""
        if self._grab() is None:
            return False
        self._index += 1
        return True

    def read(self) -> Frame | None:
        got = self._grab()
        if got is None:
            return None
        image, media_t = got
        t_cap = self.clock()
        if self.live:
            time_s = t_cap - self._t0
        else:
            time_s = media_t if media_t is not None else self._index / self.fps
        frame = Frame(self.camera, self._index, float(time_s), t_cap, time.time(),
                      image if callable(image) else read_only(image), self.channels)
        self._index += 1
        return frame

    def set_clock_origin(self, t0: float) -> None:
        """Share one session clock across live sources so their times are comparable."""
        self._t0 = t0


def open_device(index: int) -> cv2.VideoCapture:
    """``cv2.VideoCapture(index)`` without OpenCV's own log lines: probing a missing device
    logs a warning per backend tried, and the caller's one-line error is what users need."""
    level = cv2.getLogLevel()
    cv2.setLogLevel(0)  # silent
    try:
        return cv2.VideoCapture(index)
    finally:
        cv2.setLogLevel(level)


class DeviceSource(FrameSource):
    """A camera device (``/dev/videoN`` on Linux), read with OpenCV (converted to RGB)."""

    kind = "device"
    live = True

    def __init__(self, spec: str, camera: int, clock=time.monotonic,
                 size: tuple[int, int] | None = None, fps: float | None = None):
        super().__init__(spec, camera, clock)
        self._want_size, self._want_fps = size, fps
        self._cap: cv2.VideoCapture | None = None

    def open(self) -> None:
        cap = open_device(int(self.spec))
        if not cap.isOpened():
            raise CameraError(f"camera {self.spec}: cannot open (no such device, or busy)")
        if self._want_size:
            cap.set(cv2.CAP_PROP_FRAME_WIDTH, self._want_size[0])
            cap.set(cv2.CAP_PROP_FRAME_HEIGHT, self._want_size[1])
        if self._want_fps:
            cap.set(cv2.CAP_PROP_FPS, self._want_fps)
        ok, img = cap.read()
        if not ok or img is None:
            cap.release()
            raise CameraError(f"camera {self.spec}: opened but delivers no frames (busy?)")
        self._first = img
        self.size = (img.shape[1], img.shape[0])
        self.fps = cap.get(cv2.CAP_PROP_FPS) or 30.0
        self._cap = cap

    def close(self) -> None:
        if self._cap is not None:
            self._cap.release()
            self._cap = None

    def _grab(self):
        if self._first is not None:
            img, self._first = self._first, None
        else:
            ok, img = self._cap.read()
            if not ok or img is None:
                raise self._stopped()
        return cv2.cvtColor(img, cv2.COLOR_BGR2RGB), None

    def _stopped(self) -> CameraError:
        """The error of a camera that stopped mid-take: which one, when, after how much."""
        t = self.clock() - self._t0
        return CameraError(f"camera {self.spec}: stopped delivering frames at {t:.1f} s of "
                           f"the take, after {self._index} frames")

    def skip(self) -> bool:
        if self._first is not None:
            self._first = None
        elif not self._cap.grab():
            raise self._stopped()
        self._index += 1
        return True


class ImageFolderSource(FrameSource):
    """Images from a folder (sorted by name), a glob pattern or one image file, at ``fps``
    (default 30); decoded by OpenCV, converted to RGB."""

    kind = "images"

    def __init__(self, spec: str, camera: int, clock=time.monotonic, fps: float = 30.0):
        super().__init__(spec, camera, clock)
        self.fps = fps
        self._files: list[Path] = []

    def open(self) -> None:
        files = image_paths(self.spec)
        first = cv2.imread(str(files[0]))
        if first is None:
            raise InputFileError(f"{files[0]}: cannot be read as an image (corrupt or "
                                 "unsupported)")
        self.size = (first.shape[1], first.shape[0])
        self.frame_count = len(files)
        self._files = files

    @property
    def files(self) -> list[Path]:
        """The images, in the order they are read."""
        return list(self._files)

    def close(self) -> None:
        self._files = []

    def _grab(self):
        if self._index >= len(self._files):
            return None
        f = self._files[self._index]
        img = cv2.imread(str(f))
        if img is None:
            raise InputFileError(f"{f}: cannot be read as an image (missing, corrupt or "
                                 "unsupported)")
        if (img.shape[1], img.shape[0]) != self.size:
            raise InputFileError(
                f"{f}: image is {img.shape[1]}x{img.shape[0]}, expected "
                f"{self.size[0]}x{self.size[1]} like {self._files[0].name}"
            )
        return cv2.cvtColor(img, cv2.COLOR_BGR2RGB), None

    def skip(self) -> bool:
        if self._index >= len(self._files):
            return False
        self._index += 1
        return True


def image_paths(spec: str) -> list[Path]:
    """The sorted images of a folder, a glob (``~`` expanded) or a single image file;
    `InputFileError` when there are none."""
    path = Path(spec)
    if path.is_dir():
        found = [p for p in path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES]
    elif path.is_file():
        found = [path] if path.suffix.lower() in IMAGE_SUFFIXES else []
    else:
        found = [Path(p) for p in glob.glob(os.path.expanduser(spec))
                 if Path(p).suffix.lower() in IMAGE_SUFFIXES]
    if not found:
        raise InputFileError(f"{spec}: no images ({', '.join(IMAGE_SUFFIXES)}) found")
    return sorted(found)


def source_kind(spec: str) -> str:
    """"device", "images" or "video" for a ``--source`` value: a number is a device, a
    folder, a pattern or an image file is images, anything else a video file."""
    if spec.isdigit():
        return "device"
    if os.path.isdir(spec) or any(c in spec for c in "*?[") or \
            Path(spec).suffix.lower() in IMAGE_SUFFIXES:
        return "images"
    return "video"


def open_source(
    spec: str, camera: int, *, clock=time.monotonic, fps: float | None = None,
    time_offset_s: float = 0.0,
) -> FrameSource:
    """Create (not yet opened) the source for a ``--source`` value; ``time_offset_s`` is
    added to a video file's media times."""
    kind = source_kind(spec)
    if kind == "device":
        return DeviceSource(spec, camera, clock, fps=fps)
    if kind == "images":
        return ImageFolderSource(spec, camera, clock, fps=fps or 30.0)
    from iaso.videofile import VideoFileSource

    return VideoFileSource(spec, camera, clock, time_offset_s)
