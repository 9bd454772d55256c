"""Random access to a session video, fast when played forwards (OpenCV decoding)."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import numpy.typing as npt

from iaso.errors import InputFileError

log = logging.getLogger(__name__)
MAX_SKIP = 12


def shrink(image: npt.NDArray[np.uint8], size: tuple[int, int]) -> npt.NDArray[np.uint8]:
    """``image`` resized to ``size`` (w, h): area averaging by a whole factor (OpenCV's fast
    path, no aliasing), then bilinear for the rest; 10x faster than area at odd factors."""
    import cv2

    h, w = image.shape[:2]
    k = int(min(w / size[0], h / size[1]))
    if k >= 2:
        image = cv2.resize(image, (w // k, h // k), interpolation=cv2.INTER_AREA)
    if (image.shape[1], image.shape[0]) == tuple(size):
        return image
    return cv2.resize(image, size, interpolation=cv2.INTER_LINEAR)


class VideoFrames:
    """Frames of one ``camN.mp4`` by index, downscaled to fit ``max_size`` (w, h).

    Reading index ``i + 1`` after ``i`` decodes one frame, a short jump forwards decodes the
    frames in between, any other jump seeks. The last
    picture is kept, so asking twice costs nothing. Use as a context manager.
    """

    def __init__(self, path: Path, max_size: tuple[int, int] | None = None):
        import cv2

        self.path = Path(path)
        self._cap = cv2.VideoCapture(str(self.path))
        if not self._cap.isOpened():
            raise InputFileError(f"{self.path}: cannot open video")
        self.frame_count = int(self._cap.get(cv2.CAP_PROP_FRAME_COUNT))
        w = int(self._cap.get(cv2.CAP_PROP_FRAME_WIDTH))
        h = int(self._cap.get(cv2.CAP_PROP_FRAME_HEIGHT))
        self.source_size = (w, h)
        self.scale = 1.0
        if max_size is not None and w > 0 and h > 0:
            self.scale = min(1.0, max_size[0] / w, max_size[1] / h)
        self._next = 0
        self._last: tuple[int, npt.NDArray[np.uint8]] | None = None

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) of the frames returned."""
        w, h = self.source_size
        return max(1, round(w * self.scale)), max(1, round(h * self.scale))

    def get(self, index: int) -> npt.NDArray[np.uint8] | None:
        """BGR frame ``index`` of shape (h, w, 3), or None past the end or on a decode error."""
        import cv2

        if index < 0 or self._cap is None:
            return None
        if self._last is not None and self._last[0] == index:
            return self._last[1]
        if 0 < index - self._next <= MAX_SKIP and self._next >= 0:
            # A short jump forwards (playback that skips frames): grabbing the frames in
            # between is cheaper than a seek, which decodes from the previous keyframe.
            for _ in range(index - self._next):
                if not self._cap.grab():
                    break
        elif index != self._next:
            self._cap.set(cv2.CAP_PROP_POS_FRAMES, index)
        ok, img = self._cap.read()
        if not ok or img is None:
            self._next = -1
            return None
        self._next = index + 1
        if self.scale != 1.0:
            img = shrink(img, self.size)
        self._last = (index, img)
        return img

    def close(self) -> None:
        if self._cap is not None:
            self._cap.release()
            self._cap = None

    def __enter__(self) -> VideoFrames:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
