"""Live preview work, free of Tk: a latest-value slot filled by the pipeline, and the
rendering the GUI does at its poll rate (camera pictures with skeletons, live 3D points).

The pipeline thread only stores a reference to the newest `Instant` (its images are
read-only and never reused), so a listener costs microseconds; all drawing happens on the
GUI thread at the poll rate, whatever the camera rate.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from PIL import Image

from capture.pipeline import Instant
from replay.render_pil import draw_pose2d
from replay.view3d import Bounds, OrbitView, to_z_up

FloatArray = npt.NDArray[np.float64]
POLL_MS = 50  # the GUI's poll interval: 20 previews per second at most
LIVE_BOX_M = 2.5


class LatestInstant:
    """Pipeline listener keeping only the newest instant (thread-safe, never blocks long)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._latest: Instant | None = None
        self._serial = 0
        self._taken = 0
        self.received = 0

    def __call__(self, instant: Instant) -> None:
        with self._lock:
            self._latest = instant
            self._serial += 1
            self.received += 1

    def take(self) -> Instant | None:
        """The newest instant if it arrived since the last call, else None."""
        with self._lock:
            if self._serial == self._taken:
                return None
            self._taken = self._serial
            return self._latest


def fit_size(size: tuple[int, int], box: tuple[int, int]) -> tuple[int, int]:
    """Largest (w, h) with the aspect of ``size`` inside ``box``."""
    s = min(box[0] / max(1, size[0]), box[1] / max(1, size[1]))
    return max(1, round(size[0] * s)), max(1, round(size[1] * s))


def camera_preview(image: npt.NDArray[np.uint8], keypoints: FloatArray | None,
                   box: tuple[int, int], channels: str = "bgr") -> Image.Image:
    """The camera picture (channel order ``channels``) shrunk into ``box`` (w, h) with its
    2D skeleton, RGB.

    Plain bilinear resizing: some aliasing, but 1 ms instead of 6 for a 1080x1920 frame,
    and the preview runs beside the pipeline (the replay uses `replay.videos.shrink`)."""
    import cv2

    h, w = image.shape[:2]
    size = fit_size((w, h), box)
    small = cv2.resize(image, size, interpolation=cv2.INTER_LINEAR)
    img = Image.fromarray(small if channels == "rgb" else cv2.cvtColor(small, cv2.COLOR_BGR2RGB))
    draw_pose2d(img, keypoints, size[0] / w)
    return img


def live_bounds(points_z_up: FloatArray) -> Bounds | None:
    """A 2.5 m box on the floor under the person in ``points_z_up`` (33, 3), for the live
    3D view before the recording's own limits are known; None without finite points."""
    p = points_z_up[np.isfinite(points_z_up).all(axis=1)]
    if not len(p):
        return None
    c = np.median(p, axis=0)
    floor = float(p[:, 2].min())
    half = LIVE_BOX_M / 2
    return Bounds(np.array([c[0] - half, c[1] - half, floor]),
                  np.array([c[0] + half, c[1] + half, floor + 2.0]))


@dataclass
class PreviewFrame:
    """What the GUI shows for one instant."""

    frame: int
    time_s: float
    pictures: dict[int, Image.Image]
    points_z_up: FloatArray
    posture: str
    posture_confidence: float


def render_instant(instant: Instant, up_axis: str, box: tuple[int, int]) -> PreviewFrame:
    """All preview pictures (one per camera) and the Z-up 3D points of ``instant``."""
    pictures = {cam: camera_preview(s.frame.image, s.keypoints, box, s.frame.channels)
                for cam, s in instant.samples.items() if s.frame is not None}
    return PreviewFrame(instant.frame, instant.time_s, pictures,
                        to_z_up(instant.pose3d.points, up_axis), instant.posture,
                        instant.posture_confidence)


class LiveView3D:
    """Tk-free equivalent of the live 3D canvas update: project the points each poll."""

    def __init__(self, width: int = 360, height: int = 360):
        self.width, self.height = width, height
        self.view: OrbitView | None = None

    def project(self, points_z_up: FloatArray) -> FloatArray | None:
        """Screen coordinates (33, 2) of the points, framing on the first finite pose."""
        if self.view is None:
            b = live_bounds(points_z_up)
            if b is None:
                return None
            self.view = OrbitView.framing(b, self.width, self.height)
        return self.view.project(points_z_up)
