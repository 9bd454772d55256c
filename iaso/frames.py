"""The frame record that crosses threads."""

from __future__ import annotations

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
    image : ndarray of shape (H, W, 3), uint8, read-only (copied before crossing threads).
    channels : the image's channel order: "rgb" from every `iaso.sources` source (what
        MediaPipe takes); "bgr" only for images made elsewhere with OpenCV.
    """

    camera: int
    index: int
    time_s: float
    t_capture_s: float
    unix_time_s: float
    image: npt.NDArray[np.uint8]
    channels: str = "rgb"

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) in pixels."""
        return int(self.image.shape[1]), int(self.image.shape[0])
