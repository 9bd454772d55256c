"""The frame record that crosses threads."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt


@dataclass(frozen=True)
class Frame:
    """One image from one camera, stamped when it was grabbed.

    camera : position of the source in ``--source`` order.
    index : frame number within the source (0, 1, ...; gaps mean frames were dropped).
    time_s : the session time line used to pair cameras: media time for files, seconds since
        the session clock's start for live devices.
    t_capture_s : ``time.monotonic()`` when the frame was grabbed.
    unix_time_s : wall-clock time when the frame was grabbed.
    pixels : the image (`image`), or a function that makes it: a video frame is decoded by
        its reader but converted to an array only when someone looks at it, so the frames a
        live take drops (most of them, on two cores) cost no conversion.
    channels : the image's channel order: "rgb" from every `iaso.sources` source (what
        MediaPipe takes); "bgr" only for images made elsewhere with OpenCV.
    """

    camera: int
    index: int
    time_s: float
    t_capture_s: float
    unix_time_s: float
    pixels: npt.NDArray[np.uint8] | Callable[[], npt.NDArray[np.uint8]]
    channels: str = "rgb"

    @property
    def image(self) -> npt.NDArray[np.uint8]:
        """ndarray of shape (H, W, 3), uint8, contiguous and read-only; made on the first
        look when `pixels` is a function (and kept: a second look, from another thread too,
        gets the same array)."""
        pixels = self.pixels
        if callable(pixels):
            pixels = read_only(pixels())
            object.__setattr__(self, "pixels", pixels)  # the frame's one conversion, kept
        return pixels

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) in pixels."""
        return int(self.image.shape[1]), int(self.image.shape[0])


def read_only(image: npt.NDArray[np.uint8]) -> npt.NDArray[np.uint8]:
    """``image`` contiguous (a copy if it was a view) and not writeable, to cross threads."""
    image = np.ascontiguousarray(image)
    image.flags.writeable = False
    return image
