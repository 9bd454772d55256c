"""Sequential frames for calibration from a device index, a video file, an image folder or a
quoted glob (``"calib/cam0_*.png"``).

A deliberately small reader: calibration needs frames in order, not the capture pipeline's
clocks and threads. Frames are immutable records stamped with their index and name.
"""

from __future__ import annotations

import glob
import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType

import numpy as np
import numpy.typing as npt

from iaso.errors import CameraError, InputFileError

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")
VIDEO_SUFFIXES = (".mp4", ".avi", ".mov", ".mkv", ".webm", ".m4v")


@dataclass(frozen=True)
class Frame:
    """One image of a source: ``index`` counts frames read (0-based) before any step."""

    index: int
    name: str
    image: npt.NDArray[np.uint8]


def source_kind(spec: str) -> str:
    """``"device"``, ``"video"`` or ``"images"``; `InputFileError` when none fits."""
    if spec.isdigit():
        return "device"
    path = Path(spec)
    if path.is_dir():
        return "images"
    if any(ch in spec for ch in "*?["):
        return "images"
    if path.suffix.lower() in VIDEO_SUFFIXES and path.is_file():
        return "video"
    if path.suffix.lower() in IMAGE_SUFFIXES and path.is_file():
        return "images"
    if not path.exists():
        raise InputFileError(f"--source {spec}: no such file, folder or camera index")
    raise InputFileError(f"--source {spec}: expected a camera index, a video "
                         f"({', '.join(VIDEO_SUFFIXES)}), an image folder or a glob")


def image_paths(spec: str) -> list[Path]:
    """The sorted images of a folder, a glob or a single image."""
    path = Path(spec)
    if path.is_dir():
        found = [p for p in path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES]
    elif path.is_file():
        found = [path]
    else:
        found = [Path(p) for p in glob.glob(os.path.expanduser(spec))
                 if Path(p).suffix.lower() in IMAGE_SUFFIXES]
    if not found:
        raise InputFileError(f"--source {spec}: no images ({', '.join(IMAGE_SUFFIXES)}) found")
    return sorted(found)


class FrameSource:
    """Frames of one source, in order; a context manager.

    Parameters
    ----------
    spec : str
        Device index, video path, image folder or glob.
    step : int
        Keep every ``step``-th frame (videos and devices; images are all kept).
    max_frames : int or None
        Stop after this many frames have been read (devices: required in tests).
    """

    def __init__(self, spec: str, *, step: int = 1, max_frames: int | None = None) -> None:
        if step < 1:
            raise ValueError(f"step must be >= 1, got {step}")
        self.spec = spec
        self.kind = source_kind(spec)
        self.step = step
        self.max_frames = max_frames
        self._capture = None

    @property
    def live(self) -> bool:
        return self.kind == "device"

    def __enter__(self) -> FrameSource:
        if self.kind != "images":
            import cv2

            target: int | str = int(self.spec) if self.kind == "device" else self.spec
            self._capture = cv2.VideoCapture(target)
            if not self._capture.isOpened():
                self._capture = None
                if self.kind == "device":
                    raise CameraError(f"camera {self.spec} cannot be opened (in use, or absent)")
                raise InputFileError(f"{self.spec}: cannot open video (unsupported or corrupt)")
        return self

    def __exit__(self, et: type[BaseException] | None, ev: BaseException | None,
                 tb: TracebackType | None) -> None:
        if self._capture is not None:
            self._capture.release()
            self._capture = None

    def __iter__(self) -> Iterator[Frame]:
        if self.kind == "images":
            yield from self._images()
            return
        if self._capture is None:
            raise RuntimeError("use FrameSource as a context manager: with FrameSource(...)")
        index = 0
        while self.max_frames is None or index < self.max_frames:
            if index % self.step:  # skipped: grab without converting the image
                if not self._capture.grab():
                    return
                index += 1
                continue
            ok, image = self._capture.read()
            if not ok:
                if self.kind == "device" and index == 0:
                    raise CameraError(f"camera {self.spec} opened but delivers no frames")
                return
            yield Frame(index, f"{Path(self.spec).name}#{index}", image)
            index += 1

    def _images(self) -> Iterator[Frame]:
        import cv2

        for index, path in enumerate(image_paths(self.spec)):
            if self.max_frames is not None and index >= self.max_frames:
                return
            image = cv2.imread(str(path))
            if image is None:
                raise InputFileError(f"{path}: cannot read image (corrupt or unsupported)")
            yield Frame(index, path.name, image)
