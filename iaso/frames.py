"""The frame record that crosses threads."""

from __future__ import annotations

import dataclasses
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
    image : ndarray of shape (H, W, 3), uint8, read-only (copied before crossing threads);
        None while the frame is *deferred*.
    channels : the image's channel order: "rgb" from every `iaso.sources` source (what
        MediaPipe takes); "bgr" only for images made elsewhere with OpenCV.
    convert : for a deferred frame (``FrameSource.read(deferred=True)``), what makes its
        image: a live take's readers hand on every frame but most are dropped, so only
        the frames a pose worker takes are converted to RGB (`materialised`).
    deferred_size : (width, height) of a deferred frame.
    """

    camera: int
    index: int
    time_s: float
    t_capture_s: float
    unix_time_s: float
    image: npt.NDArray[np.uint8] | None
    channels: str = "rgb"
    convert: Callable[[], npt.NDArray[np.uint8]] | None = None
    deferred_size: tuple[int, int] | None = None

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) in pixels."""
        if self.image is None and self.deferred_size is not None:
            return self.deferred_size
        return int(self.image.shape[1]), int(self.image.shape[0])

    def materialised(self) -> Frame:
        """This frame with its image made (itself when it has one)."""
        if self.convert is None:
            return self
        image = np.ascontiguousarray(self.convert())
        image.flags.writeable = False
        return dataclasses.replace(self, image=image, convert=None, deferred_size=None)
